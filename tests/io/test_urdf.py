"""URDF loading: forward kinematics and Jacobians vs Pinocchio on the robots of
example-robot-data, the structure of the skeleton, and every refusal."""

from __future__ import annotations

import importlib.metadata
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray

from animkit.errors import FileFormatError
from animkit.io import load_urdf
from animkit.io.urdf import parse_urdf
from animkit.skeleton import Fixed, Mimic, Prismatic, Revolute, Skeleton


def robots_dir() -> Path:
    """The robots folder that the example-robot-data wheel installs."""
    dist = importlib.metadata.distribution("example-robot-data")
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    assert path.is_dir(), f"example-robot-data robots not found at {path}"
    return path


ROBOTS = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "talos": "talos_data/robots/talos_full_v2.urdf",  # 12 mimic joints in its grippers
    "talos_reduced": "talos_data/robots/talos_reduced.urdf",  # mimic tags on fixed joints
    "human": "human_description/robots/human.urdf",
}


def _mimics(root: ET.Element) -> dict[str, tuple[str, float, float]]:
    """URDF joint -> (first non-mimic master, multiplier, offset), read independently."""
    direct = {}
    for el in root.findall("joint"):
        m = el.find("mimic")
        if m is not None and el.get("type") != "fixed":
            direct[el.get("name")] = (
                m.get("joint"),
                float(m.get("multiplier", 1.0)),
                float(m.get("offset", 0.0)),
            )
    out = {}
    for name, (master, mult, off) in direct.items():
        while master in direct:
            master2, mult2, off2 = direct[master]
            master, mult, off = master2, mult * mult2, mult * off2 + off
        out[name] = (master, mult, off)
    return out  # type: ignore[return-value]


def compare_with_pinocchio(
    sk: Skeleton, model: pin.Model, root: ET.Element, poses: NDArray[np.float64]
) -> tuple[float, float]:
    """Largest differences of every link's placement and LOCAL_WORLD_ALIGNED Jacobian.

    Pinocchio's velocity of a mimic joint is multiplier * the master's (an affine map
    v = M @ p + b from our parameters); a continuous joint's q is (cos, sin) of its angle.
    """
    mimics = _mimics(root)
    data = model.createData()
    m = np.zeros((model.nv, sk.dof))
    b = np.zeros(model.nv)
    for jid in range(1, model.njoints):
        name, iv = model.names[jid], model.joints[jid].idx_v
        if name in mimics:
            master, mult, off = mimics[name]
            m[iv, sk.param_index(master)], b[iv] = mult, off
        else:
            m[iv, sk.param_index(name)] = 1.0
    frames = [model.getFrameId(link, pin.BODY) for link in sk.names]
    assert all(f < model.nframes for f in frames)
    world = sk.fk(poses)
    fk_err = jac_err = 0.0
    for n, p in enumerate(poses):
        v = m @ p + b
        q = np.zeros(model.nq)
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nq == 1:
                q[joint.idx_q] = v[joint.idx_v]
            else:
                assert joint.nq == 2  # continuous: unit complex number
                q[joint.idx_q : joint.idx_q + 2] = np.cos(v[joint.idx_v]), np.sin(v[joint.idx_v])
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        for j, fid in enumerate(frames):
            fk_err = max(fk_err, np.abs(data.oMf[fid].homogeneous - world[n, j]).max())
            expected = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED) @ m
            jac_err = max(jac_err, np.abs(sk.jacobian(p, j) - expected).max())
    return fk_err, jac_err


def random_poses(sk: Skeleton, n: int, seed: int) -> NDArray[np.float64]:
    """Uniform inside the limits; unlimited (continuous) joints in [-2 pi, 2 pi]."""
    lo = np.where(np.isfinite(sk.lower), sk.lower, -2 * np.pi)
    hi = np.where(np.isfinite(sk.upper), sk.upper, 2 * np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, sk.dof))


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_fk_and_jacobians_agree_with_pinocchio(robot: str) -> None:
    path = robots_dir() / ROBOTS[robot]
    sk = load_urdf(path)
    model = pin.buildModelFromUrdf(str(path))
    poses = random_poses(sk, 25, seed=len(robot))
    assert np.all(poses >= sk.lower) and np.all(poses <= sk.upper)
    fk_err, jac_err = compare_with_pinocchio(sk, model, ET.parse(path).getroot(), poses)
    assert fk_err < 1e-10
    assert jac_err < 1e-10


def test_every_example_robot_agrees_with_pinocchio() -> None:
    """Every URDF of example-robot-data that Pinocchio reads and that moves."""
    checked = 0
    for path in sorted(robots_dir().rglob("*.urdf")):
        try:
            model = pin.buildModelFromUrdf(str(path))
        except ValueError:  # an empty <robot> (ur3.urdf): we refuse it too
            with pytest.raises(FileFormatError, match="<robot> has no <link>"):
                load_urdf(path)
            continue
        root = ET.parse(path).getroot()
        if model.nv == 0:  # nothing moves (and Pinocchio's frame Jacobian crashes on nv = 0)
            assert load_urdf(path).dof == 0
            continue
        if any(
            m not in {j.get("name") for j in root.findall("joint")}
            for m, *_ in _mimics(root).values()
        ):
            with pytest.raises(FileFormatError, match="mimic: unknown joint"):
                load_urdf(path)  # a broken file: Pinocchio ignores its mimic tags
            continue
        sk = load_urdf(path)
        fk_err, jac_err = compare_with_pinocchio(sk, model, root, random_poses(sk, 3, seed=1))
        assert fk_err < 1e-10, path
        assert jac_err < 1e-10, path
        checked += 1
    assert checked >= 60


def test_panda_structure() -> None:
    sk = load_urdf(robots_dir() / ROBOTS["panda"])
    assert sk.names == (
        "panda_link0", "panda_link1", "panda_link2", "panda_link3", "panda_link4",
        "panda_link5", "panda_link6", "panda_link7", "panda_link8", "panda_hand",
        "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger",
    )  # fmt: skip
    # named by the rule, <link>.<channel>; the URDF joint names are aliases
    assert sk.param_names == (*(f"panda_link{i}.rz" for i in range(1, 8)), "panda_leftfinger.ty")
    names = [*(f"panda_joint{i}" for i in range(1, 8)), "panda_finger_joint1"]
    assert [sk.param_index(n) for n in names] == list(range(8))
    np.testing.assert_array_equal(sk.lower[:4], [-2.8973, -1.7628, -2.8973, -3.0718])
    np.testing.assert_array_equal(sk.upper[3], -0.0698)
    np.testing.assert_array_equal(sk.rest, np.zeros(8))
    assert isinstance(sk.joints[0], Fixed) and sk.parents[0] == -1
    assert sk.joints[1] == Revolute((0, 0, 1))
    finger = sk.joints[sk.joint_index("panda_rightfinger")]
    assert isinstance(finger, Mimic)
    assert finger.master == ("panda_leftfinger.ty",) and finger.multiplier == (1.0,)
    assert isinstance(finger.joint, Prismatic)
    assert sk.param_slice("panda_rightfinger") == slice(8, 8)


EDGE_CASES = """<?xml version="1.0"?>
<robot name="edge">
  <link name="base"/>
  <joint name="late_joint" type="revolute">
    <parent link="arm"/> <child link="late"/>
    <origin xyz="0.1 0 0.2" rpy="0.3 -0.4 1.2"/>
    <axis xyz="0 0 -2"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="arm"/>
  <link name="late"/>
  <joint name="spin" type="continuous">
    <parent link="base"/> <child link="arm"/>
    <origin xyz="0 0 0.5" rpy="-1.1 0.7 0.2"/>
    <axis xyz="0.3 -0.4 0.5"/>
  </joint>
  <joint name="default_axis" type="continuous">
    <parent link="late"/> <child link="tip"/>
  </joint>
  <link name="tip"/>
  <joint name="slide" type="prismatic">
    <parent link="arm"/> <child link="carriage"/>
    <origin rpy="0 0 0.5"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.2" upper="0.3" effort="1" velocity="1"/>
  </joint>
  <link name="carriage"/>
  <joint name="follow_slide" type="prismatic">
    <parent link="carriage"/> <child link="follower"/>
    <origin xyz="0 0.1 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="slide" multiplier="-2.5" offset="0.05"/>
  </joint>
  <link name="follower"/>
  <joint name="follow_follower" type="revolute">
    <parent link="follower"/> <child link="follower2"/>
    <origin xyz="0 0 0.1" rpy="0.2 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="follow_slide" multiplier="3" offset="-0.1"/>
  </joint>
  <link name="follower2"/>
  <joint name="follow_spin" type="continuous">
    <parent link="tip"/> <child link="spinner"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/>
    <mimic joint="spin" multiplier="0.5"/>
  </joint>
  <link name="spinner"/>
  <joint name="weld" type="fixed">
    <parent link="spinner"/> <child link="welded"/>
    <origin xyz="0 0 0.05" rpy="3.1 0 -0.2"/>
    <mimic joint="spin"/>
  </joint>
  <link name="welded"/>
</robot>
"""


def test_edge_cases_agree_with_pinocchio(tmp_path: Path) -> None:
    """Continuous joints, unnormalized and negative axes, rpy origins, a joint listed before
    its parent link's joint, mimic joints (of a mimic too) with multipliers and offsets."""
    path = tmp_path / "edge.urdf"
    path.write_text(EDGE_CASES)
    sk = load_urdf(path)
    assert sk.names == (
        "base", "arm", "late", "tip", "spinner", "welded", "carriage", "follower", "follower2"
    )  # fmt: skip
    # axes other than +X, +Y, +Z give "r" and "t"; URDF's default axis is +X
    assert sk.param_names == ("arm.r", "late.r", "tip.rx", "carriage.t")
    names = ["spin", "late_joint", "default_axis", "slide"]
    assert [sk.param_name(n) for n in names] == list(sk.param_names)
    np.testing.assert_array_equal(sk.lower, [-np.inf, -1, -np.inf, -0.2])
    np.testing.assert_array_equal(sk.upper, [np.inf, 1.5, np.inf, 0.3])
    follower2 = sk.joints[sk.joint_index("follower2")]
    assert isinstance(follower2, Mimic)
    assert follower2.master == ("carriage.t",)
    assert follower2.multiplier == (-7.5,) and follower2.offset == pytest.approx((0.05,))
    assert isinstance(sk.joints[sk.joint_index("welded")], Fixed)
    assert sk.joints[sk.joint_index("tip")] == Revolute((1, 0, 0))
    model = pin.buildModelFromXML(EDGE_CASES)
    poses = random_poses(sk, 30, seed=3)
    fk_err, jac_err = compare_with_pinocchio(sk, model, ET.fromstring(EDGE_CASES), poses)
    assert fk_err < 1e-10
    assert jac_err < 1e-10


def test_rpy_is_extrinsic_roll_pitch_yaw() -> None:
    text = """<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/>
      <origin xyz="1 2 3" rpy="0.1 0.2 0.3"/></joint></robot>"""
    sk = parse_urdf(text)
    cr, sr, cp, sp, cy, sy = (
        np.cos(0.1),
        np.sin(0.1),
        np.cos(0.2),
        np.sin(0.2),
        np.cos(0.3),
        np.sin(0.3),
    )
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    np.testing.assert_allclose(sk.offsets[1, :3, :3], rz @ ry @ rx, atol=1e-15)
    np.testing.assert_array_equal(sk.offsets[1, :3, 3], (1, 2, 3))


def robot(body: str) -> str:
    return f'<?xml version="1.0"?>\n<robot name="r">\n{body}\n</robot>\n'


LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
ARM = """<link name="a"/>
<link name="b"/>
<joint name="j" type="{type}">
  <parent link="a"/>
  <child link="b"/>
  {extra}
</joint>"""


def arm(type: str = "revolute", extra: str = LIMIT) -> str:
    return robot(ARM.format(type=type, extra=extra))


BAD_FILES = {
    "malformed": ("<robot><link name='a'></robot>", "1: malformed XML: mismatched tag"),
    "truncated": ("<robot>\n<link name='a'/>\n", "3: malformed XML: no element found"),
    "not-a-robot": ("<model/>", "1: expected a <robot> root element, found <model>"),
    "no-links": (robot(""), "2: <robot> has no <link>"),
    "link-without-name": (robot("<link/>"), "3: link: <link> has no 'name' attribute"),
    "duplicate-link": (
        robot('<link name="a"/>\n<link name="a"/>'),
        "4: link 'a' defined twice (first at line 3)",
    ),
    "joint-without-name": (
        robot('<link name="a"/><joint type="fixed"/>'),
        "3: joint: <joint> has no 'name' attribute",
    ),
    "joint-without-type": (
        robot('<link name="a"/><joint name="j"/>'),
        "3: joint 'j': <joint> has no 'type' attribute",
    ),
    "planar": (
        arm("planar"),
        "5: joint 'j' is of type 'planar', which animkit does not "
        "support (supported: revolute, continuous, prismatic, fixed)",
    ),
    "floating": (arm("floating"), "5: joint 'j' is of type 'floating', which animkit does not"),
    "unknown-type": (
        arm("ball"),
        "5: joint 'j': unknown joint type 'ball'; expected one of "
        "revolute, continuous, prismatic, fixed",
    ),
    "no-parent": (
        robot('<link name="a"/>\n<joint name="j" type="fixed"><child link="a"/></joint>'),
        "4: joint 'j': no <parent link=...> element",
    ),
    "parent-without-link": (
        robot('<link name="a"/>\n<joint name="j" type="fixed"><parent/><child link="a"/></joint>'),
        "4: joint 'j': <parent> has no 'link' attribute",
    ),
    "unknown-parent": (
        robot(
            '<link name="a"/>\n<link name="b"/>\n<joint name="j" type="fixed">'
            '<parent link="A"/><child link="b"/></joint>'
        ),
        "5: joint 'j': unknown parent link 'A'; links: a, b",
    ),
    "unknown-child": (
        robot(
            '<link name="a"/>\n<joint name="j" type="fixed">'
            '<parent link="a"/><child link="c"/></joint>'
        ),
        "4: joint 'j': unknown child link 'c'; links: a",
    ),
    "two-roots": (
        robot(
            '<link name="a"/>\n<link name="b"/>\n<link name="c"/>\n'
            '<joint name="j" type="fixed"><parent link="a"/><child link="b"/>'
            "</joint>"
        ),
        "5: expected one root link (a link that is no joint's child), found 2: a, c",
    ),
    "two-parents": (
        robot(
            '<link name="a"/><link name="b"/><link name="c"/>\n'
            '<joint name="j" type="fixed"><parent link="a"/><child link="c"/>'
            '</joint>\n<joint name="k" type="fixed"><parent link="b"/>'
            '<child link="c"/></joint>'
        ),
        "5: joint 'k': link 'c' already has parent joint 'j' (line 4); a link has one parent",
    ),
    "cycle": (
        robot(
            '<link name="a"/>\n<link name="b"/>\n'
            '<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>\n'
            '<joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint>'
        ),
        "2: no root link: every link is some joint's child (a cycle)",
    ),
    "unreachable-cycle": (
        robot(
            '<link name="r"/>\n<link name="a"/>\n<link name="b"/>\n'
            '<joint name="j" type="fixed"><parent link="a"/>'
            '<child link="b"/></joint>\n<joint name="k" type="fixed">'
            '<parent link="b"/><child link="a"/></joint>'
        ),
        "4: links not reachable from root link 'r' (a cycle): a, b",
    ),
    "duplicate-joint": (
        robot(
            '<link name="a"/><link name="b"/><link name="c"/>\n'
            '<joint name="j" type="fixed"><parent link="a"/><child link="b"/>'
            '</joint>\n<joint name="j" type="fixed"><parent link="b"/>'
            '<child link="c"/></joint>'
        ),
        "5: joint 'j' defined twice (first at line 4)",
    ),
    "bad-xyz": (
        arm("fixed", '<origin xyz="0 0 abc"/>'),
        "8: joint 'j': <origin xyz>: expected 3 finite number(s), found '0 0 abc'",
    ),
    "short-rpy": (
        arm("fixed", '<origin rpy="0 1"/>'),
        "8: joint 'j': <origin rpy>: expected 3 finite number(s), found '0 1'",
    ),
    "nan-xyz": (arm("fixed", '<origin xyz="0 nan 0"/>'), "<origin xyz>: expected 3 finite"),
    "zero-axis": (
        arm("revolute", '<axis xyz="0 0 0"/>' + LIMIT),
        "8: joint 'j': expected a non-zero axis, found '0 0 0'",
    ),
    "limit-without-effort": (
        arm("revolute", '<limit lower="0" upper="1" velocity="1"/>'),
        "8: joint 'j': <limit> has no 'effort' attribute",
    ),
    "limit-bad-velocity": (
        arm("prismatic", '<limit effort="1" velocity="fast"/>'),
        "8: joint 'j': <limit velocity>: expected 1 finite number(s)",
    ),
    "no-limit": (
        arm("revolute", ""),
        "5: joint 'j' (revolute): no <limit> element (URDF requires one)",
    ),
    "prismatic-no-limit": (
        arm("prismatic", '<axis xyz="0 0 1"/>'),
        "5: joint 'j' (prismatic): no <limit> element",
    ),
    "bad-limit": (
        arm("revolute", '<limit lower="x" upper="1" effort="1" velocity="1"/>'),
        "8: joint 'j': <limit lower>: expected 1 finite number(s), found 'x'",
    ),
    "inverted-limits": (
        arm("revolute", '<limit lower="1" upper="-1" effort="1" velocity="1"/>'),
        "8: joint 'j': expected lower <= upper, found 1.0 > -1.0",
    ),
    "mimic-without-joint": (
        arm("continuous", "<mimic/>"),
        "8: joint 'j': mimic: <mimic> has no 'joint' attribute",
    ),
    "mimic-unknown": (
        arm("continuous", '<mimic joint="q"/>'),
        "8: joint 'j': mimic: unknown joint 'q'; joints: j",
    ),
    "mimic-bad-multiplier": (
        arm("continuous", '<mimic joint="j" multiplier="two"/>'),
        "8: joint 'j': <mimic multiplier>: expected 1 finite number(s)",
    ),
    "mimic-itself": (
        arm("continuous", '<mimic joint="j"/>'),
        "8: joint 'j': mimic: mimic joints follow each other in a cycle",
    ),
    "mimic-fixed": (
        robot(
            '<link name="a"/><link name="b"/><link name="c"/>\n'
            '<joint name="w" type="fixed"><parent link="a"/><child link="b"/>'
            '</joint>\n<joint name="j" type="continuous"><parent link="b"/>'
            '<child link="c"/>\n<mimic joint="w"/></joint>'
        ),
        "6: joint 'j': mimic: master joint 'w' is fixed; it has no value",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_files_are_refused_naming_file_and_line(case: str, tmp_path: Path) -> None:
    text, message = BAD_FILES[case]
    path = tmp_path / f"{case}.urdf"
    path.write_text(text)
    with pytest.raises(FileFormatError) as info:
        load_urdf(path)
    assert str(info.value).startswith(f"{path}:"), str(info.value)
    assert message in str(info.value), str(info.value)


def test_string_sources_are_named_in_errors() -> None:
    with pytest.raises(FileFormatError, match=re.escape("arm.urdf:5: joint 'j' is of type")):
        parse_urdf(arm("floating"), "arm.urdf")
    with pytest.raises(FileFormatError, match=re.escape("<string>:1: malformed XML")):
        parse_urdf("<robot")


def test_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        load_urdf(tmp_path / "missing.urdf")


@pytest.mark.parametrize(
    "encoding",
    [
        "utftftf" * 700,
        "rot13",
        "base64",
        "zlib",
        "hex",
        "utf-7",
        "utf-32",
        "big5",
        "idna",
        "punycode",
        "undefined",
        "mbcs",
    ],
)
def test_an_xml_declaration_naming_an_unreadable_encoding_is_refused_at_line_1(
    tmp_path: Path, encoding: str
) -> None:
    """seed 47 urdf #4734: `encoding="utftftf..."` reached Python's codecs through expat and
    left as a LookupError; codecs that are not text encodings, multi-byte ones and ones
    that fail to decode are the same class."""
    path = tmp_path / "robot.urdf"
    path.write_bytes(
        f'<?xml version="1.0" encoding="{encoding}"?>\n<robot name="r"><link name="a"/>'
        "</robot>".encode()
    )
    with pytest.raises(
        FileFormatError, match=r"robot\.urdf:1: the XML declaration's encoding"
    ) as e:
        load_urdf(path)
    assert len(str(e.value)) < 400


def test_a_single_byte_encoding_that_python_decodes_is_read(tmp_path: Path) -> None:
    path = tmp_path / "robot.urdf"
    path.write_bytes(
        '<?xml version="1.0" encoding="cp1252"?>\n<robot name="r"><link name="caf\u00e9"/>'
        "</robot>".encode("cp1252")
    )
    assert load_urdf(path).dof == 0
