"""URDF files at and past the loader's limits: long chains, mimic chains, huge numbers.

Pinocchio (an independent URDF parser and FK) is the reference where the file loads; where
it does not, the error must name the file, the line and the joint. The 20,000-link files
check that loading is O(n) or O(n log n) (a quadratic step would take minutes); nothing is
timed.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from animkit.errors import FileFormatError
from animkit.io import load_urdf
from animkit.skeleton import Mimic

N = 20_000
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def chain(n: int, kind: str = "revolute", mimic: str | None = None, extra: str = "") -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(
        f'<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>{LIMIT}'
        + (f'<mimic joint="j{i - 1}" multiplier="{mimic}"/>' if mimic is not None and i else "")
        + (extra if i == 0 else "")
        + "</joint>\n"
        for i in range(n - 1)
    )
    return f'<robot name="r">\n{links}\n{joints}</robot>\n'


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "limits.urdf"
    path.write_text(text)
    return path


def test_a_chain_of_twenty_thousand_links_loads(tmp_path: Path) -> None:
    sk = load_urdf(write(tmp_path, chain(N, kind="prismatic")))
    assert sk.num_joints == N and list(sk.parents) == list(range(-1, N - 1)) and sk.dof == N - 1
    # every prismatic joint slides along z: at q = 0.01 the tip is 0.11 per link up
    tip = sk.fk(np.full(sk.dof, 0.01))[-1, :3, 3]
    assert tip == pytest.approx([0.0, 0.0, 0.11 * (N - 1)])


def test_a_mimic_chain_of_twenty_thousand_joints_follows_the_first(tmp_path: Path) -> None:
    sk = load_urdf(write(tmp_path, chain(N, kind="prismatic", mimic="1")))
    assert sk.dof == 1 and sk.param_names == ("l1.tz",) and sk.param_index("j0") == 0
    assert all(isinstance(j, Mimic) for j in sk.joints[2:])
    assert sk.fk(np.array([0.01]))[-1, 2, 3] == pytest.approx(0.11 * (N - 1))


def test_a_mimic_chain_agrees_with_pinocchio(tmp_path: Path) -> None:
    path = write(tmp_path, chain(6, kind="revolute", mimic="-0.5"))
    sk = load_urdf(path)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q = np.array([0.7])
    # pinocchio keeps every mimic joint as a coordinate: fill them in from the master
    full = np.array([0.7 * (-0.5) ** i for i in range(model.nq)])
    pin.forwardKinematics(model, data, full)
    ours = sk.fk(q)[sk.joint_index("l5")]
    theirs = data.oMi[model.getJointId("j4")].homogeneous
    np.testing.assert_allclose(ours, theirs, atol=1e-12)
    assert sk.joints[-1].multiplier[0] == pytest.approx((-0.5) ** 4)


def test_a_mimic_chain_whose_multiplier_overflows_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, chain(4, mimic="1e7"))
    with pytest.raises(FileFormatError) as info:
        load_urdf(path)
    assert str(info.value) == (
        f"{path}:5: joint 'j2': mimic: following 'j0' through a chain of mimic joints gives "
        "multiplier 1e+14 and offset 0: expected at most 1e+12 in size"
    )


@pytest.mark.parametrize(
    ("attribute", "text"),
    [
        ('<origin xyz="0 1e300 0"/>', "<origin xyz>: expected 3 finite number(s) of at most 1e+12"),
        ('<origin rpy="0 inf 0"/>', "<origin rpy>: expected 3 finite number(s), found '0 inf 0'"),
        ('<origin rpy="0 1e999 0"/>', "<origin rpy>: expected 3 finite number(s), found"),
        ('<mimic joint="j0" multiplier="1e200"/>', "<mimic multiplier>: expected 1 finite"),
        ('<mimic joint="j0" offset="nan"/>', "<mimic offset>: expected 1 finite number(s)"),
    ],
)
def test_numbers_too_large_are_refused_with_file_line_and_joint(
    tmp_path: Path, attribute: str, text: str
) -> None:
    base = chain(3)
    joint = base.index('<joint name="j1"')
    close = base.index("</joint>", joint)
    segment = base[joint:close]
    if attribute.startswith("<origin"):
        segment = segment.replace('<origin xyz="0 0 0.1"/>', attribute)
    else:
        segment += attribute
    path = write(tmp_path, base[:joint] + segment + base[close:])
    with pytest.raises(FileFormatError) as info:
        load_urdf(path)
    assert str(info.value).startswith(f"{path}:4: joint 'j1': {text}"), str(info.value)


def test_an_axis_of_huge_numbers_is_normalized_without_overflow(tmp_path: Path) -> None:
    text = chain(2).replace('<axis xyz="0 0 1"/>', '<axis xyz="1e300 1e300 0"/>')
    sk = load_urdf(write(tmp_path, text))
    rotation = sk.fk(np.array([math.pi]))[-1, :3, :3]
    half_turn_about_xy = 2 * np.outer([1, 1, 0], [1, 1, 0]) / 2 - np.eye(3)
    np.testing.assert_allclose(rotation, half_turn_about_xy, atol=1e-12)


def test_a_cycle_beside_a_long_chain_is_named(tmp_path: Path) -> None:
    cycle = (
        '<link name="x"/><link name="y"/>'
        '<joint name="xy" type="fixed"><parent link="x"/><child link="y"/></joint>'
        '<joint name="yx" type="fixed"><parent link="y"/><child link="x"/></joint>'
    )
    path = write(tmp_path, chain(N).replace("</robot>", cycle + "</robot>"))
    with pytest.raises(
        FileFormatError, match=r"not reachable from root link 'l0' \(a cycle\): x, y$"
    ):
        load_urdf(path)


@pytest.mark.parametrize("axis", [(0, 0, 1e300), (1e308, -1e308, 1e308), (0, 3e-12, 0)])
def test_joint_axes_of_extreme_size_are_normalized(axis: tuple[float, float, float]) -> None:
    from animkit.skeleton import Prismatic, Revolute

    for joint in (Revolute(axis), Prismatic(axis)):
        got = np.array(joint.primitives[0].axis)
        want = np.sign(axis) / np.sqrt(np.count_nonzero(axis))
        np.testing.assert_allclose(got, want, rtol=1e-15)
