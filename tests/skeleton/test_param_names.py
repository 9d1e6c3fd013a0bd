"""One naming rule for parameters, whatever the source: ``<joint>.<channel>``.

The channel vocabulary is tx/ty/tz (translation along the joint frame's axes), rx/ry/rz
(rotation about them), t/r (a prismatic/revolute joint along/about another axis), r1/r2 (a
universal joint), with ``_2``, ``_3`` for a channel repeated within a joint. Former names and
URDF joint names are aliases that every API taking a parameter name accepts; an unknown name
is refused naming the closest one.
"""

from __future__ import annotations

import importlib.metadata
import re
from pathlib import Path

import numpy as np
import pytest

import animkit as ak
from animkit import curves as C
from animkit.errors import UnknownNameError
from animkit.io.bvh import load_bvh, save_bvh
from animkit.io.gltf import SkeletonAnimation, load_gltf, save_gltf
from animkit.io.scene import load_scene, parse_scene
from animkit.io.urdf import load_urdf
from animkit.skeleton import Ball, Free, Prismatic, Revolute, SkeletonBuilder, Universal

RULE = re.compile(r"^(?P<joint>.+)\.(?P<channel>t[xyz]?|r[xyz12]?)(_[0-9]+)?$")


def robots_dir() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


PANDA = robots_dir() / "panda_description/urdf/panda.urdf"


def assert_rule(sk: ak.Skeleton) -> None:
    """Every parameter is <joint>.<channel> of the joint that owns it."""
    for i, name in enumerate(sk.param_names):
        m = RULE.match(name)
        assert m is not None, name
        assert m["joint"] == sk.names[int(sk.param_joint[i])], name


def test_inline_joints_follow_the_rule_and_keep_their_former_names() -> None:
    sk = (
        SkeletonBuilder()
        .add("root", Free("ZXY"))
        .add("knee", Revolute((1, 0, 0)), parent="root")
        .add("tilt", Revolute((0, 1, 1)), parent="knee")
        .add("slide", Prismatic((0, 0, 3)), parent="tilt")
        .add("rail", Prismatic((1, -1, 0)), parent="slide")
        .add("wrist", Universal((1, 0, 0), (0, 1, 0)), parent="rail")
        .add("hip", Ball("XYX"), parent="wrist")
        .build()
    )
    assert sk.param_names == (
        "root.tx", "root.ty", "root.tz", "root.rz", "root.rx", "root.ry",
        "knee.rx", "tilt.r", "slide.tz", "rail.t", "wrist.r1", "wrist.r2",
        "hip.rx", "hip.ry", "hip.rx_2",
    )  # fmt: skip
    assert_rule(sk)
    former = {"root.z": 3, "knee.angle": 6, "tilt.angle": 7, "slide.offset": 8,
              "wrist.angle2": 11, "hip.x_2": 14}  # fmt: skip
    assert {n: sk.param_index(n) for n in former} == former
    assert sk.param_name("knee.angle") == "knee.rx"


def test_bvh_parameters_follow_the_rule_and_survive_a_round_trip(
    tmp_path: Path, data_dir: Path
) -> None:
    path = data_dir / "bvh" / "cmu_94_01.bvh"
    motion = load_bvh(path)
    sk = motion.skeleton
    assert_rule(sk)
    root = sk.names[0]
    assert sk.param_names[:3] == (f"{root}.tx", f"{root}.ty", f"{root}.tz")
    # a BVH Zrotation channel is <joint>.rz; the former <joint>.z still answers
    rz = sk.param_index(f"{root}.rz")
    assert sk.param_index(f"{root}.z") == rz
    save_bvh(tmp_path / "again.bvh", motion)
    again = load_bvh(tmp_path / "again.bvh").skeleton
    assert again.param_names == sk.param_names


def test_urdf_parameters_follow_the_rule_with_the_joint_names_as_aliases() -> None:
    import pinocchio as pin

    sk = load_urdf(PANDA)
    assert_rule(sk)
    model = pin.buildModelFromUrdf(str(PANDA))
    # Pinocchio's joints in q order (its build makes the mimic finger a joint of its own)
    urdf_names = [n for n in model.names[1:] if n != "panda_finger_joint2"]
    assert [sk.param_index(n) for n in urdf_names] == list(range(len(urdf_names)))
    assert sk.param_name("panda_joint4") == "panda_link4.rz"
    with pytest.raises(UnknownNameError, match=r"'panda_joint_4' \(did you mean 'panda_joint4'"):
        sk.param_index("panda_joint_4")


def test_ik_locks_and_the_viewer_names_accept_aliases() -> None:
    sk = load_urdf(PANDA)
    from animkit.ik.setup import locked_mask

    by_alias = locked_mask(sk, ["panda_joint2", "panda_link3.rz", "panda_link4.angle"])
    assert np.flatnonzero(by_alias).tolist() == [1, 2, 3]
    with pytest.raises(UnknownNameError, match=r"locked\[0\]: .*'panda_jiont2' \(did you mean "):
        locked_mask(sk, ["panda_jiont2"])


def test_gltf_parameters_follow_the_rule(tmp_path: Path) -> None:
    sk = (
        SkeletonBuilder()
        .add("base", Free("XYZ"))
        .add("arm", Revolute((0, 0, 1)), parent="base", offset=(0, 0.5, 0))
        .add("hand", Ball("ZXY"), parent="arm", offset=(0.3, 0, 0))
        .build()
    )
    anim = SkeletonAnimation(
        sk, {"arm.angle": C.linear([0, 1], [0, 1.0]), "hand.rx": C.linear([0, 1], [0, 0.5])}
    )
    save_gltf(tmp_path / "rig.glb", anim)
    back = load_gltf(tmp_path / "rig.glb").skeleton
    assert_rule(back)
    # the rotation of a glTF node is read as Euler angles about its own axes: r<axis>
    assert {RULE.match(n)["channel"] for n in back.param_names} <= {  # type: ignore[index]
        "tx", "ty", "tz", "rx", "ry", "rz",
    }  # fmt: skip


URDF_SCENE = """
fps: 10
frame_range: [0, 10]
skeletons:
  - name: robot
    urdf: {urdf}
    channels:
      panda_joint1: {{interpolation: linear, keys: [{{time: 0, value: 0}}, {{time: 1, value: 1}}]}}
      panda_link2.rz: {{expression: "0.5*t"}}
      panda_link4.angle: {{expression: "-1"}}
"""


def test_scene_channels_take_names_and_aliases(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text(URDF_SCENE.format(urdf=PANDA))
    scene = load_scene(path)
    p = scene.skeleton_params("robot", scene.sample(np.array([0.5, 1.0])))
    np.testing.assert_allclose(p[:, :4], [[0.5, 0.25, 0, -1], [1.0, 0.5, 0, -1]])


def test_scene_refuses_a_misspelt_name_located_and_one_bound_twice(tmp_path: Path) -> None:
    text = URDF_SCENE.format(urdf=PANDA).replace("panda_joint1:", "panda_joint_1:")
    text += '      panda_link4.rz: {expression: "1"}\n'
    with pytest.raises(ak.errors.AnimkitError) as info:
        parse_scene(text, format="yaml", name="robot.yaml", base_dir=tmp_path)
    lines = str(info.value).splitlines()
    assert any(
        "robot.yaml:8: skeletons[0].channels.panda_joint_1: unknown parameter 'panda_joint_1'"
        in line
        and "(did you mean 'panda_joint1'?)" in line
        for line in lines
    ), lines
    assert any(
        "robot.yaml:11: skeletons[0].channels.panda_link4.rz: binds 'panda_link4.rz', which "
        "'panda_link4.angle' binds too" in line
        for line in lines
    ), lines


def test_a_python_clip_binds_a_skeleton_by_alias_and_refuses_a_misspelling() -> None:
    sk = load_urdf(PANDA)
    clip = ak.channels.Clip({"skeletons/robot/panda_joint3": ak.channels.Constant(0.7)})
    poses = clip.sample(np.zeros(2))
    p = poses.skeleton_params("robot", sk.param_names, None, sk.param_aliases)
    assert p[:, 2].tolist() == [0.7, 0.7]
    bad = ak.channels.Clip({"skeletons/robot/panda_joint_3": ak.channels.Constant(0.7)})
    with pytest.raises(UnknownNameError, match=r"did you mean 'panda_joint3'"):
        bad.sample(np.zeros(1)).skeleton_params("robot", sk.param_names, None, sk.param_aliases)


def test_an_inline_figure_keeps_its_names_through_bvh(tmp_path: Path) -> None:
    sk = (
        SkeletonBuilder()
        .add("root", Free("ZXY"))
        .add("knee", Revolute((1, 0, 0)), parent="root", offset=(0, 1, 0))
        .add("slide", Prismatic((0, 1, 0)), parent="knee", offset=(0, 1, 0))
        .add("hip", Ball("ZXY"), parent="slide", offset=(0, 1, 0))
        .build()
    )
    p = np.tile(np.linspace(0.1, 0.5, sk.dof), (3, 1))
    save_bvh(tmp_path / "fig.bvh", ak.Motion(sk, p, 1 / 24))
    back = load_bvh(tmp_path / "fig.bvh")
    assert set(sk.param_names) <= set(back.skeleton.param_names)
    for i, name in enumerate(sk.param_names):  # the same angle under the same name
        if not sk.length_params[i]:  # (positions are read with the OFFSET in them)
            np.testing.assert_allclose(back.params[:, back.skeleton.param_index(name)], p[:, i])
    np.testing.assert_allclose(back.positions()[:, :4], sk.fk(p)[:, :, :3, 3], atol=1e-9)
