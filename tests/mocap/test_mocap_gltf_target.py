"""Retargeting onto a skeleton read from a .glb that animkit wrote from another capture, and
onto a skeleton whose rest pose differs (arms lowered from the capture's rest)."""

from __future__ import annotations

import numpy as np

import animkit as ak
from animkit.skeleton import Skeleton


def _size(motion: ak.Motion) -> float:
    return float(np.ptp(motion.positions().reshape(-1, 3), axis=0).max())


def _key_error(out: ak.Motion, report: ak.mocap.RetargetReport) -> np.ndarray:
    idx = [out.skeleton.joint_index(n) for n in report.position_joints]
    return np.linalg.norm(out.positions()[:, idx] - report.position_targets, axis=-1)


def _inside_limits(out: ak.Motion) -> bool:
    sk, p = out.skeleton, out.params
    return bool(np.isfinite(p).all() and (p >= sk.lower).all() and (p <= sk.upper).all())


def test_onto_a_glb_skeleton_written_from_another_capture(cmu_planted, lafan, tmp_path):
    cmu = cmu_planted
    path = tmp_path / "lafan.glb"
    ak.io.save_gltf(path, lafan)
    loaded = ak.io.load_gltf(path).motion()
    assert loaded.skeleton.names == lafan.skeleton.names
    via_glb, report = ak.mocap.retarget(cmu, loaded, report=True)
    via_bvh, report_bvh = ak.mocap.retarget(cmu, lafan, report=True)
    assert via_glb.skeleton is loaded.skeleton and _inside_limits(via_glb)
    np.testing.assert_allclose(report.scale, report_bvh.scale, rtol=1e-6)
    assert report.target_contacts[:, [0, 2]].any(axis=0).all()  # both ankles planted
    assert report.contact_error <= 1e-3 * _size(via_bvh)  # planted feet held
    # the same figure, however it was stored: the same motion, to 0.5 % of its size
    gap = np.linalg.norm(via_glb.positions() - via_bvh.positions(), axis=-1)
    assert np.median(gap) < 0.005 * _size(via_bvh)
    assert np.median(_key_error(via_glb, report)) < 0.03 * _size(via_bvh)


def test_onto_a_skeleton_whose_rest_pose_differs(cmu, lafan):
    sk = lafan.skeleton
    rest = sk.rest.copy()
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        for part, degrees in (("Arm", 50.0), ("ForeArm", 20.0)):
            rest[sk.param_index(f"{side}{part}.z")] += sign * np.radians(degrees)
    lowered = Skeleton(
        sk.names, sk.parents, sk.offsets, sk.joints, lower=sk.lower, upper=sk.upper,
        rest=rest, param_names=sk.param_names, up_axis=sk.up_axis, unit=sk.unit,
    )  # fmt: skip
    hand = sk.joint_index("LeftHand")
    moved = np.linalg.norm(lowered.fk(rest)[hand, :3, 3] - sk.fk(sk.rest)[hand, :3, 3])
    assert moved > 0.1 * _size(lafan)  # the rest poses do differ
    plain, report_plain = ak.mocap.retarget(cmu, sk, report=True)
    other, report = ak.mocap.retarget(cmu, lowered, report=True)
    assert _inside_limits(other)
    # aligned at the source's pose, not at the target's rest: the same motion
    gap = np.linalg.norm(other.positions() - plain.positions(), axis=-1)
    assert np.median(gap) < 0.02 * _size(plain)
    assert np.median(_key_error(other, report)) < 1.5 * np.median(_key_error(plain, report_plain))
