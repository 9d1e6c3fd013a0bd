"""Retargeting the shared captures onto each other's skeletons and onto URDF humanoids."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import InputError
from animkit.skeleton import Skeleton


def _size(motion: ak.Motion) -> float:
    return float(np.ptp(motion.positions().reshape(-1, 3), axis=0).max())


def _key_error(out: ak.Motion, report: ak.mocap.RetargetReport) -> np.ndarray:
    """(F, K) distance of each mapped target joint from its target, target unit."""
    idx = [out.skeleton.joint_index(n) for n in report.position_joints]
    return np.linalg.norm(out.positions()[:, idx] - report.position_targets, axis=-1)


def _target_skate(out: ak.Motion, report: ak.mocap.RetargetReport) -> np.ndarray:
    return ak.mocap.foot_skate(out, report.target_contacts, report.target_contact_joints)


def _inside_limits(out: ak.Motion) -> bool:
    sk = out.skeleton
    p = out.params
    return bool(np.isfinite(p).all() and (p >= sk.lower).all() and (p <= sk.upper).all())


@pytest.mark.parametrize("clip", ["cmu", "lafan"])
def test_round_trip_onto_its_own_skeleton(clip, request):
    motion = request.getfixturevalue(clip)
    out = ak.mocap.retarget(motion, motion.skeleton, contacts=None)
    error = np.abs(out.positions() - motion.positions()).max()
    assert error <= 1e-6 * _size(motion)


@pytest.fixture(scope="module")
def onto_human(cmu_planted, human):
    return ak.mocap.retarget(cmu_planted, human, report=True)


def test_cmu_onto_the_human_urdf(cmu_planted, human, onto_human):
    cmu = cmu_planted
    out, report = onto_human
    assert out.skeleton.dof == human.dof + 6  # the fixed base became a free root
    assert out.num_frames == cmu.num_frames and out.frame_time == cmu.frame_time
    assert _inside_limits(out)
    # the CMU unit (1/0.45 inch) onto metres, by leg lengths
    assert 0.055 < report.scale < 0.07
    error = _key_error(out, report)
    assert np.median(error) < 0.02  # metres
    assert np.percentile(error, 95) < 0.1
    # planted feet stay put: at most 1 mm a frame, less than the capture's own skate
    assert report.target_contacts.any(axis=0).all()
    skate = _target_skate(out, report)
    assert (skate <= 1.0).all()
    source_skate = ak.mocap.foot_skate(cmu, report.contacts)[[0, 2]]  # the ankles
    assert (skate < source_skate).all()
    # it stands on the ground, Y up as the source
    x = out.positions()
    feet = [out.skeleton.joint_index(n) for n in ("left_foot", "right_foot")]
    head = out.skeleton.joint_index("middle_head")
    assert (x[:, head, 1] > x[:, feet, 1].min(axis=1) + 1.0).all()


def test_lafan_centimetres_onto_cmu(lafan, cmu_full):
    out, report = ak.mocap.retarget(lafan, cmu_full, report=True)
    assert out.skeleton is cmu_full.skeleton
    assert 0.1 < report.scale < 0.25  # centimetres onto the CMU unit
    assert (_target_skate(out, report) <= 1.0).all()
    error = _key_error(out, report) * 0.0254 / 0.45  # metres
    assert np.median(error) < 0.02
    # the walk covers the same ground, scaled by the leg lengths
    src = lafan.positions()[:, 0, [0, 2]]
    dst = out.positions()[:, 0, [0, 2]]
    np.testing.assert_allclose(
        np.linalg.norm(dst[-1] - dst[0]), report.scale * np.linalg.norm(src[-1] - src[0]), rtol=0.02
    )
    # and back onto the LAFAN skeleton (its first frame is the pose to start from)
    back = ak.mocap.retarget(out, lafan, contacts=None)
    assert np.median(np.abs(back.positions() - lafan.positions())) < 0.05 * _size(lafan)


def _scaled(sk: Skeleton, factor: float) -> Skeleton:
    offsets = sk.offsets.copy()
    offsets[:, :3, 3] *= factor
    return Skeleton(
        sk.names, sk.parents, offsets, sk.joints, lower=sk.lower, upper=sk.upper,
        param_names=sk.param_names,
    )  # fmt: skip


def test_the_same_in_centimetres_and_metres(lafan, human):
    short = ak.Motion(lafan.skeleton, lafan.params[:40], lafan.frame_time)
    metres = ak.mocap.retarget(short, human)
    centimetres = ak.mocap.retarget(short, _scaled(human, 100.0))
    np.testing.assert_allclose(
        centimetres.positions() / 100.0, metres.positions(), atol=1e-6 * _size(metres)
    )


def test_onto_talos_z_up(lafan, talos):
    short = ak.Motion(lafan.skeleton, lafan.params[:40], lafan.frame_time)
    out, report = ak.mocap.retarget(short, talos, report=True)
    assert _inside_limits(out)
    np.testing.assert_allclose(np.abs(report.source_to_target @ [0, 1, 0]), [0, 0, 1])
    x = out.positions()
    head = out.skeleton.joint_index("head_2_link")
    soles = [out.skeleton.joint_index(n) for n in ("left_sole_link", "right_sole_link")]
    assert (x[:, head, 2] > x[:, soles, 2].max(axis=1) + 0.8).all()


def test_bad_options(cmu, human):
    with pytest.raises(InputError, match="smoothness"):
        ak.mocap.retarget(cmu, human, smoothness=-1.0)
    with pytest.raises(InputError, match="scale"):
        ak.mocap.retarget(cmu, human, scale=0.0)
    with pytest.raises(InputError, match=r"contacts: expected shape \(180, 4\)"):
        ak.mocap.retarget(cmu, human, contacts=np.ones((180, 2), bool))
    with pytest.raises(InputError, match="target: expected a Skeleton or a Motion"):
        ak.mocap.retarget(cmu, "human.urdf")  # type: ignore[call-overload]


def _jerk(x: np.ndarray) -> float:
    """Mean |third difference| of (F, K, 3) positions, per frame cubed."""
    return float(np.linalg.norm(np.diff(x, n=3, axis=0), axis=-1).mean())


def test_cmu_onto_the_cmu_94_01_skeleton_stays_on_one_branch(cmu_full, cmu_old):
    """The 94_01 skeleton's joints have no limits: through the arm's near-singular poses of
    frames 760-790 every angle below the root stays within pi of the first guess (no winding
    round, no flip to the other Euler branch), and the motion is as smooth as the source's."""
    clip = ak.Motion(cmu_full.skeleton, np.array(cmu_full.params[640:880]), cmu_full.frame_time)
    target = cmu_old.skeleton
    assert np.isinf(target.lower[6:]).all()
    out, report = ak.mocap.retarget(clip, target, report=True)
    assert _inside_limits(out)
    drift = np.abs(out.params[:, 6:] - report.start[:, 6:]).max(axis=0)
    assert drift.max() <= np.pi, target.param_names[6 + int(drift.argmax())]
    idx = [out.skeleton.joint_index(n) for n in report.position_joints]
    jerk = _jerk(out.positions()[:, idx])
    own = _jerk(report.position_targets)  # the source's motion, in the target's proportions
    assert jerk <= 1.5 * own
    assert np.median(_key_error(out, report)) <= 0.02 * _size(out)
