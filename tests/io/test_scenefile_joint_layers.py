"""Skeleton layers on rotational 3-DOF joints (ball joints' Euler angles, exp-map rotation
vectors, a free root's rotation) blend as rotations: override layers by slerp, additive
layers by a quaternion product, checked against SciPy's Slerp and Rotation."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from animkit.io import parse_scene

SCENE = """
fps: 24
frame_range: [0, 24]
skeletons:
  - name: rig
    joints:
      - {name: hip, type: free}
      - {name: knee, parent: hip, type: ball, order: ZXY, offset: [0, -1, 0]}
      - {name: wrist, parent: hip, type: ball_exp, offset: [1, 0, 0]}
      - {name: elbow, parent: hip, type: revolute, axis: [0, 0, 1], offset: [0, 1, 0]}
    channels:
      knee.z: {expression: "1.2*sin(2*t)"}
      knee.x: {expression: "0.8*t"}
      knee.y: {value: 2.5}
      wrist.rx: {expression: "0.3 + t"}
      wrist.ry: {value: -0.6}
      hip.tx: {expression: "t"}
      hip.x: {expression: "0.5*t"}
      elbow.angle: {value: 0.2}
    layers:
      - name: pose
        weight: {W_OVERRIDE}
        channels:
          knee.z: {value: -2.0}
          knee.x: {expression: "0.4 - t"}
          knee.y: {value: -2.9}
          wrist.rx: {value: 2.0}
          wrist.ry: {value: 1.5}
          wrist.rz: {expression: "-t"}
          hip.z: {value: 1.0}
          hip.tx: {value: 3.0}
          elbow.angle: {value: 1.0}
      - name: shake
        mode: additive
        weight: {W_ADD}
        channels:
          knee.x: {expression: "1.5*cos(5*t)"}
          wrist.rz: {value: 2.8}
          hip.y: {value: 0.7}
          elbow.angle: {value: 0.5}
"""


def _scene(w_override: float, w_add: float) -> object:
    text = SCENE.replace("{W_OVERRIDE}", repr(w_override)).replace("{W_ADD}", repr(w_add))
    return parse_scene(text)


def _expected(t: np.ndarray, w_o: float, w_a: float) -> dict[str, Rotation]:
    """The joints' rotations from SciPy: base, then Slerp toward the override layer, then
    the additive layer's rotation scaled by its weight (in the joint's frame)."""

    def blend(base: Rotation, over: Rotation, add: Rotation) -> Rotation:
        out = []
        for k in range(len(t)):
            pair = Rotation.concatenate([base[k], over[k]])
            mid = Slerp([0.0, 1.0], pair)([w_o])[0]
            out.append(mid * Rotation.from_rotvec(w_a * add[k].as_rotvec()))
        return Rotation.concatenate(out)

    one = np.ones_like(t)
    knee = blend(
        Rotation.from_euler("ZXY", np.stack([1.2 * np.sin(2 * t), 0.8 * t, 2.5 * one], -1)),
        Rotation.from_euler("ZXY", np.stack([-2.0 * one, 0.4 - t, -2.9 * one], -1)),
        Rotation.from_euler("ZXY", np.stack([0 * one, 1.5 * np.cos(5 * t), 0 * one], -1)),
    )
    wrist = blend(
        Rotation.from_rotvec(np.stack([0.3 + t, -0.6 * one, 0 * one], -1)),
        Rotation.from_rotvec(np.stack([2.0 * one, 1.5 * one, -t], -1)),
        Rotation.from_rotvec(np.stack([0 * one, 0 * one, 2.8 * one], -1)),
    )
    hip = blend(  # a free root's rotation (ZYX): its x from the base under the override
        Rotation.from_euler("ZYX", np.stack([0 * one, 0 * one, 0.5 * t], -1)),
        Rotation.from_euler("ZYX", np.stack([1.0 * one, 0 * one, 0.5 * t], -1)),
        Rotation.from_euler("ZYX", np.stack([0 * one, 0.7 * one, 0 * one], -1)),
    )
    return {"knee": knee, "wrist": wrist, "hip": hip}


def _check(w_o: float, w_a: float) -> None:
    sc = _scene(w_o, w_a)
    t = sc.times  # type: ignore[attr-defined]
    sk = sc.skeletons["rig"].skeleton  # type: ignore[attr-defined]
    params = sc.skeleton_params("rig", sc.sample_frames())  # type: ignore[attr-defined]
    got = {
        "knee": Rotation.from_euler("ZXY", params[:, sk.param_slice("knee")]),
        "wrist": Rotation.from_rotvec(params[:, sk.param_slice("wrist")]),
        "hip": Rotation.from_euler("ZYX", params[:, sk.param_slice("hip")][:, 3:]),
    }
    for name, want in _expected(t, w_o, w_a).items():
        err = (got[name] * want.inv()).magnitude()
        assert err.max() < 1e-9, (name, float(err.max()))
    # the joint's local frame in FK agrees: the knee's rotation relative to the hip
    fk = sk.fk(params)
    rel = (
        np.linalg.inv(fk[:, sk.joint_index("hip"), :3, :3]) @ fk[:, sk.joint_index("knee"), :3, :3]
    )
    np.testing.assert_allclose(rel, got["knee"].as_matrix(), atol=1e-9)
    # the other parameters still blend one by one
    tx = params[:, sk.param_index("hip.tx")]
    np.testing.assert_allclose(tx, (1 - w_o) * t + w_o * 3.0, atol=1e-12)
    elbow = params[:, sk.param_index("elbow.angle")]
    np.testing.assert_allclose(elbow, (1 - w_o) * 0.2 + w_o * 1.0 + w_a * 0.5, atol=1e-12)


def test_override_slerps_and_additive_multiplies_joint_rotations() -> None:
    _check(0.35, 0.6)


@settings(max_examples=12, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_any_weights_blend_as_scipy_does(w_o: float, w_a: float) -> None:
    _check(w_o, w_a)


def test_weights_of_zero_keep_the_base_parameters_exactly() -> None:
    sc = _scene(0.0, 0.0)
    base = parse_scene(SCENE.split("    layers:")[0])
    params = sc.skeleton_params("rig", sc.sample_frames())  # type: ignore[attr-defined]
    np.testing.assert_array_equal(params, base.skeleton_params("rig", base.sample_frames()))
