"""BVH in and out: ``animkit.io.load_bvh`` / ``save_bvh``.

References, none of them animkit:

- Blender's own BVH importer (``io_anim_bvh``, run through ``tests/reference/blender_bvh.py``)
  on the real files of ``../shared/data/bvh``, on small synthetic files written here that cover
  the layouts found in the wild, and on files written by ``save_bvh``.
- pybvh (float64) world positions of every frame of the real files; bvhio on one of them.
- SciPy's ``Rotation.from_euler`` composed joint by joint for the layouts Blender cannot import
  (fewer than three rotation channels, a repeated rotation axis) and for the three.js
  ("add") convention; that composition is itself checked against Blender first.

Blender works in single precision: its error grows with the distance from the origin (6e-5 per
operation at 500 units). Every joint is compared to 1e-4 in a recentred import (root at the
origin, see the reference script), the root itself to 1e-4 in the plain import, and every joint
of the plain import to 1e-4 plus Blender's single-precision spacing.
"""

from __future__ import annotations

import math
import os
import re
import stat
import tempfile
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from animkit.errors import FileFormatError, InputError
from animkit.io import load_bvh, save_bvh
from animkit.io.bvh import BVHWarning
from animkit.skeleton import (
    Ball,
    BallExp,
    BVHChannels,
    Fixed,
    Free,
    Mimic,
    Motion,
    Prismatic,
    Revolute,
    Skeleton,
    Universal,
)
from tests.reference.blender import run_blender

REAL = ("cmu_05_20_mb.bvh", "cmu_94_01.bvh", "freemocap_lafan1skel_bvhtools_test.bvh")
TOL = 1e-4  # file units
FLOAT32 = 2.0**-23  # relative spacing of Blender's single-precision numbers

# --- synthetic files: written here, independently of animkit ---------------------------------


@dataclass
class J:
    """A joint of a synthetic file: what the file says, nothing computed."""

    name: str
    offset: tuple[float, float, float]
    channels: list[str]
    children: list[J] = field(default_factory=list)
    end_sites: list[tuple[float, float, float]] = field(default_factory=list)
    keyword: str = "JOINT"


def rot(order: str) -> list[str]:
    return [f"{c}rotation" for c in order]


POS = ["Xposition", "Yposition", "Zposition"]


@dataclass
class Layout:
    """How a synthetic file is spelled."""

    newline: str = "\n"
    indent: str = "\t"
    blank_lines: bool = False
    trailing: str = ""
    frames_sep: str = " "
    keyword_case: Callable[[str], str] = str
    channel_case: Callable[[str], str] = str


def _all_joints(roots: list[J]) -> list[J]:
    out: list[J] = []

    def walk(j: J) -> None:
        out.append(j)
        for c in j.children:
            walk(c)

    for r in roots:
        walk(r)
    return out


def write_bvh(
    path: Path,
    roots: list[J],
    frames: int = 6,
    *,
    seed: int = 0,
    layout: Layout | None = None,
    frame_time: str = "0.0333333",
    declared_frames: int | None = None,
) -> NDArray[np.float64]:
    """Write a synthetic BVH file with random motion; return the numbers written (F, C)."""
    lay = layout or Layout()
    k = lay.keyword_case
    lines: list[str] = [k("HIERARCHY")]

    def emit(text: str, depth: int) -> None:
        lines.append(lay.indent * depth + text + lay.trailing)
        if lay.blank_lines:
            lines.append(lay.indent * depth)

    def node(j: J, depth: int) -> None:
        emit(f"{k('ROOT') if j.keyword == 'ROOT' else k('JOINT')} {j.name}", depth)
        emit("{", depth)
        emit(f"{k('OFFSET')} {j.offset[0]:.6f} {j.offset[1]:.6f} {j.offset[2]:.6f}", depth + 1)
        names = " ".join(lay.channel_case(c) for c in j.channels)
        emit(f"{k('CHANNELS')} {len(j.channels)} {names}".rstrip(), depth + 1)
        for c in j.children:
            node(c, depth + 1)
        for e in j.end_sites:
            emit(k("End Site"), depth + 1)
            emit("{", depth + 1)
            emit(f"{k('OFFSET')} {e[0]:.6f} {e[1]:.6f} {e[2]:.6f}", depth + 2)
            emit("}", depth + 1)
        emit("}", depth)

    for r in roots:
        r.keyword = "ROOT"
        node(r, 0)
    channels = [c for j in _all_joints(roots) for c in j.channels]
    rng = np.random.default_rng(seed)
    data = np.empty((frames, len(channels)))
    for i, c in enumerate(channels):
        if c.endswith("rotation"):
            data[:, i] = rng.uniform(-180.0, 180.0, frames)
        else:
            data[:, i] = rng.uniform(-60.0, 60.0, frames)
    data = np.round(data, 6)
    lines.append(k("MOTION"))
    n = frames if declared_frames is None else declared_frames
    lines.append(f"{k('Frames:')}{lay.frames_sep}{n}")
    lines.append(f"{k('Frame Time:')}{lay.frames_sep}{frame_time}")
    for row in data:
        lines.append(" ".join(f"{v:.6f}" for v in row) + lay.trailing)
        if lay.blank_lines:
            lines.append("")
    path.write_bytes((lay.newline.join(lines) + lay.newline).encode())
    return data


def _arm(prefix: str, order: str, *, channels: list[str] | None = None) -> J:
    """A three-joint arm ending in an End Site."""
    ch = channels if channels is not None else rot(order)
    return J(
        f"{prefix}Shoulder",
        (4.0, 1.5, -0.5),
        ch,
        [
            J(
                f"{prefix}Elbow",
                (9.0, 0.3, 0.2),
                ch,
                [J(f"{prefix}Wrist", (8.0, -0.2, 0.1), ch, end_sites=[(3.0, 0.5, 0.0)])],
            )
        ],
    )


@dataclass
class Synthetic:
    path: Path
    roots: list[J]
    data: NDArray[np.float64]  # the numbers written, (F, C), degrees for rotations


def synthetic_files(folder: Path) -> dict[str, Synthetic]:
    """Files that Blender imports, covering the layouts of files in the wild."""
    files: dict[str, Synthetic] = {}

    def add(name: str, roots: list[J], **kw: object) -> None:
        path = folder / f"{name}.bvh"
        data = write_bvh(path, roots, seed=len(files), **kw)  # type: ignore[arg-type]
        files[name] = Synthetic(path, roots, data)

    # 6 channels on every joint, mixed orders, several children, non-zero root offset
    add(
        "six_channels_everywhere",
        [
            J(
                "Hips",
                (12.0, 90.0, -35.0),
                POS + rot("ZYX"),
                [
                    J("Spine", (0.0, 10.0, 1.0), POS + rot("YXZ"), [_arm("L", "ZXY")]),
                    J("LeftUpLeg", (8.0, -4.0, 0.0), POS + rot("XYZ"), end_sites=[(0, -30, 2)]),
                    J("RightUpLeg", (-8.0, -4.0, 0.0), POS + rot("YZX"), end_sites=[(0, -30, 2)]),
                ],
            )
        ],
    )
    # position channels on children: all three, only one, two without rotations
    add(
        "child_positions",
        [
            J(
                "Hips",
                (3.0, 80.0, 5.0),
                POS + rot("ZXY"),
                [
                    J(
                        "Spine",
                        (0.0, 12.0, 0.5),
                        [*POS, *rot("ZXY")],
                        [
                            J(
                                "Neck",
                                (0.5, 14.0, -1.0),
                                ["Yposition", *rot("XZY")],
                                [_arm("", "ZXY")],
                            ),
                            J(
                                "Tail",
                                (0.0, -5.0, -9.0),
                                ["Xposition", "Zposition"],
                                end_sites=[(0, 0, -6)],
                            ),
                        ],
                    )
                ],
            )
        ],
    )
    # each of the six rotation orders, on the root (with its positions) and down an arm
    for order in ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"):
        add(f"order_{order}", [J("Root", (1.0, 2.0, 3.0), POS + rot(order), [_arm("", order)])])
    # the orders mixed in one file, the way some exporters write them
    mixed = J(
        "Hips",
        (0.0, 0.0, 0.0),
        POS + rot("ZYX"),
        [
            _arm("A", "XYZ"),
            _arm("B", "YXZ"),
            _arm("C", "ZXY"),
            _arm("D", "YZX"),
            _arm("E", "XZY"),
        ],
    )
    add("mixed_orders", [mixed])
    # tabs, CRLF, Frames:<tab>, blank lines, trailing whitespace, lower-case keywords/channels
    add(
        "tabs_crlf_blank_lines",
        [J("hips", (-224.7, 91.9, -431.6), POS + rot("ZYX"), [_arm("", "ZYX")])],
        layout=Layout(
            newline="\r\n",
            indent="\t",
            blank_lines=True,
            trailing=" \t",
            frames_sep="\t",
            keyword_case=str.lower,
            channel_case=str.lower,
        ),
    )
    add(
        "cr_only_spaces",
        [J("Hips", (0.0, 40.0, 0.0), POS + rot("ZXY"), [_arm("", "ZXY")])],
        layout=Layout(newline="\r", indent="  "),
    )
    # rotation channels listed before position channels
    add(
        "rotation_before_position",
        [
            J(
                "Hips",
                (5.0, 50.0, 5.0),
                rot("ZXY") + POS,
                [J("Chest", (0.0, 10.0, 0.0), rot("YXZ") + POS, [_arm("", "ZYX")])],
            )
        ],
    )
    # names: several words, repeated, and one that an End Site's name collides with
    add(
        "names",
        [
            J(
                "Hips",
                (0.0, 30.0, 0.0),
                POS + rot("ZYX"),
                [
                    J("Left Arm", (5.0, 0.0, 0.0), rot("ZYX"), end_sites=[(4.0, 0.0, 0.0)]),
                    J(
                        "Spine",
                        (0.0, 5.0, 0.0),
                        rot("ZYX"),
                        [
                            J(
                                "Spine",
                                (0.0, 5.0, 0.0),
                                rot("ZYX"),
                                [
                                    J(
                                        "Head",
                                        (0.0, 5.0, 0.0),
                                        rot("ZYX"),
                                        end_sites=[(0.0, 3.0, 0.0)],
                                    ),
                                    J(
                                        "Head_end",
                                        (2.0, 5.0, 0.0),
                                        rot("ZYX"),
                                        end_sites=[(0, 2, 0)],
                                    ),
                                ],
                            ),
                        ],
                    ),
                ],
            )
        ],
    )
    # a joint with no channels between others; End Sites of zero length; a childless joint
    add(
        "no_channel_joint",
        [
            J(
                "Hips",
                (1.0, 20.0, 1.0),
                POS + rot("ZYX"),
                [
                    J(
                        "Pelvis",
                        (0.0, 3.0, 0.0),
                        [],
                        [
                            _arm("L", "ZXY"),
                            _arm("R", "ZXY"),
                            J("Stub", (0.0, 0.0, 2.0), rot("XYZ")),
                        ],
                        end_sites=[],
                    ),
                    J("Tip", (0.0, 6.0, 0.0), rot("ZYX"), end_sites=[(0.0, 0.0, 0.0)]),
                ],
            )
        ],
    )
    add(
        "two_roots",
        [
            J("A", (10.0, 0.0, 0.0), POS + rot("ZYX"), [_arm("A", "ZYX")]),
            J("B", (-10.0, 0.0, 0.0), POS + rot("XYZ"), [_arm("B", "YXZ")]),
        ],
    )
    return files


SYNTHETIC = (
    "six_channels_everywhere",
    "child_positions",
    "order_XYZ",
    "order_XZY",
    "order_YXZ",
    "order_YZX",
    "order_ZXY",
    "order_ZYX",
    "mixed_orders",
    "tabs_crlf_blank_lines",
    "cr_only_spaces",
    "rotation_before_position",
    "names",
    "no_channel_joint",
    "two_roots",
)


def model_positions(syn: Synthetic, *, add: bool = False) -> dict[str, NDArray[np.float64]]:
    """World positions (F, 3) by joint name, composed with SciPy from what the file says.

    Blender's semantics as its importer's source reads: a joint's translation (its position
    channels, 0 along a missing axis, or its OFFSET when it has none; with ``add`` the
    channels are added to the OFFSET as three.js does) comes first, then its rotation
    channels composed in the order listed (intrinsic). End Sites are named "<parent>_end".
    """
    frames = syn.data.shape[0]
    out: dict[str, NDArray[np.float64]] = {}
    column = 0

    def walk(j: J, parent_to_world: NDArray[np.float64]) -> None:
        nonlocal column
        values = syn.data[:, column : column + len(j.channels)]
        column += len(j.channels)
        local = np.tile(np.eye(4), (frames, 1, 1))
        translation = np.tile(np.array(j.offset, dtype=float), (frames, 1))
        positions = [(k, c) for k, c in enumerate(j.channels) if c.endswith("position")]
        if positions and not add:
            translation[:] = 0.0
        for k, c in positions:
            translation[:, "XYZ".index(c[0])] += values[:, k]
        local[:, :3, 3] = translation
        rotations = [(k, c) for k, c in enumerate(j.channels) if c.endswith("rotation")]
        if rotations:
            seq = "".join(c[0] for _, c in rotations)
            angles = values[:, [k for k, _ in rotations]]
            local[:, :3, :3] = Rotation.from_euler(seq, angles, degrees=True).as_matrix()
        to_world = parent_to_world @ local
        out[j.name] = to_world[:, :3, 3]
        for child in j.children:
            walk(child, to_world)
        for e in j.end_sites:
            out[f"{j.name}_end"] = (
                to_world[:, :3, :3] @ np.array(e, dtype=float) + to_world[:, :3, 3]
            )

    for root in syn.roots:
        walk(root, np.tile(np.eye(4), (frames, 1, 1)))
    return out


# --- the Blender run: one process for every file ---------------------------------------------


@dataclass
class BlenderRun:
    synthetic: dict[str, Synthetic]
    sources: dict[str, Path]  # every file compared, by name (real, synthetic, saved_*)
    answers: dict[tuple[str, bool], dict]  # (name, recentred) -> the script's answer


def generic_motion() -> Motion:
    """A skeleton of every joint type that BVH can hold, with a random motion."""
    sk = Skeleton(
        ["root", "spine", "arm", "slide", "wrist", "thumb", "mid", "tip", "tip2"],
        [-1, 0, 1, 2, 3, 4, 0, 6, 6],
        [
            [1, 2, 3],
            [0, 5, 0],
            [3, 0, 1],
            [4, 0, 0],
            [0, 3, 0],
            [1, 1, 0],
            [0, -4, 0],
            [0, -3, 1],
            [2, 0, 0],
        ],
        [
            Free("ZXY"),
            Ball("YXZ"),
            Revolute((0, 0, -1)),
            Prismatic((0, 1, 0)),
            Universal((1, 0, 0), (0, -1, 0)),
            Mimic(Revolute((0, 1, 0)), "arm.angle", 0.5, 0.1),
            Fixed(),
            Fixed(),
            Fixed(),
        ],
    )
    rng = np.random.default_rng(7)
    params = rng.uniform(-2.0, 2.0, (5, sk.dof))
    return Motion(sk, params, 1 / 24)


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Synthetic]:
    files = synthetic_files(tmp_path_factory.mktemp("bvh_synthetic"))
    assert tuple(files) == SYNTHETIC
    return files


@pytest.fixture(scope="session")
def blender(
    data_dir: Path, synthetic: dict[str, Synthetic], tmp_path_factory: pytest.TempPathFactory
) -> BlenderRun:
    folder = tmp_path_factory.mktemp("bvh_blender")
    sources: dict[str, Path] = {name: data_dir / "bvh" / name for name in REAL}
    sources.update({name: syn.path for name, syn in synthetic.items()})
    for name in [*REAL, *SYNTHETIC]:
        saved = folder / f"saved_{Path(name).stem}.bvh"
        save_bvh(saved, load_bvh(sources[name]))
        sources[f"saved_{name}"] = saved
    sources["saved_generic"] = folder / "saved_generic.bvh"
    save_bvh(sources["saved_generic"], generic_motion())
    items = []
    for name, path in sources.items():
        frames = load_bvh(path).num_frames
        chosen = np.unique(np.linspace(0, frames - 1, 10).astype(int)).tolist()
        for recentre in (False, True):
            items.append({"path": str(path), "frames": chosen, "recentre": recentre, "name": name})
    answer = run_blender("blender_bvh.py", {"files": items})
    answers = {
        (item["name"], item["recentre"]): got
        for item, got in zip(items, answer["files"], strict=True)
    }
    return BlenderRun(synthetic, sources, answers)


def roots_of(sk: Skeleton) -> NDArray[np.intp]:
    root = np.arange(sk.num_joints)
    for j in range(sk.num_joints):
        if sk.parents[j] >= 0:
            root[j] = root[sk.parents[j]]
    return root


def end_sites(sk: Skeleton) -> list[int]:
    """The Fixed leaves: the End Sites of a loaded file (Blender makes no bone for them)."""
    has_child = np.zeros(sk.num_joints, dtype=bool)
    has_child[sk.parents[sk.parents >= 0]] = True
    return [j for j in range(sk.num_joints) if isinstance(sk.joints[j], Fixed) and not has_child[j]]


def check_against_blender(run: BlenderRun, name: str, motion: Motion) -> int:
    """Every joint of ``motion`` where Blender puts it, in ``run``'s answers for ``name``.

    Returns the number of End Sites compared with their parent bone's tail.
    """
    sk = motion.skeleton
    plain, recentred = run.answers[(name, False)], run.answers[(name, True)]
    assert plain["error"] is None, plain["error"]
    assert recentred["error"] is None, recentred["error"]
    ends = end_sites(sk)
    bones = plain["bones"]
    assert sorted(bones) == sorted(n for j, n in enumerate(sk.names) if j not in ends)
    index = [sk.joint_index(b) for b in bones]
    frames = plain["frames"]
    positions = motion.positions()[frames]  # (frames, J, 3)
    root = roots_of(sk)
    # plain import: the roots exactly, every joint within Blender's single precision
    heads = np.array(plain["heads"])
    ours = positions[:, index]
    is_root = sk.parents[index] < 0
    np.testing.assert_allclose(ours[:, is_root], heads[:, is_root], rtol=0, atol=TOL)
    scale = max(1.0, float(np.abs(heads).max()))
    np.testing.assert_allclose(ours, heads, rtol=0, atol=TOL + 4 * FLOAT32 * scale)
    # recentred import: every joint relative to its root, to 1e-4
    relative = positions - positions[:, root]
    np.testing.assert_allclose(relative[:, index], np.array(recentred["heads"]), rtol=0, atol=TOL)
    # End Sites: the tail of their parent's bone, when Blender uses the End Site for it
    tails = np.array(recentred["tails"])
    checked = 0
    for e in ends:
        parent = int(sk.parents[e])
        siblings = [k for k in ends if sk.parents[k] == parent]
        if len(siblings) == 1 and np.linalg.norm(sk.offsets[e, :3, 3]) > 1e-3:
            np.testing.assert_allclose(
                relative[:, e], tails[:, bones.index(sk.names[parent])], rtol=0, atol=TOL
            )
            checked += 1
    return checked


@pytest.mark.parametrize("name", REAL)
def test_real_file_positions_match_blender(blender: BlenderRun, name: str) -> None:
    checked = check_against_blender(blender, name, load_bvh(blender.sources[name]))
    assert checked >= 4 or name.startswith("freemocap")  # LAFAN's End Sites have length 0


@pytest.mark.parametrize("name", SYNTHETIC)
def test_synthetic_layout_positions_match_blender(blender: BlenderRun, name: str) -> None:
    check_against_blender(blender, name, load_bvh(blender.sources[name]))


@pytest.mark.parametrize("name", REAL + SYNTHETIC)
def test_saved_file_reads_in_blender_as_the_motion(blender: BlenderRun, name: str) -> None:
    """save_bvh's file, imported by Blender, puts the joints where the original motion does."""
    check_against_blender(blender, f"saved_{name}", load_bvh(blender.sources[name]))


def test_saved_generic_joint_types_read_in_blender(blender: BlenderRun) -> None:
    """Free, Ball, Revolute about -Z, Prismatic, Universal, Mimic, Fixed: written as channels."""
    check_against_blender(blender, "saved_generic", generic_motion())


def test_reference_model_matches_blender(blender: BlenderRun) -> None:
    """The SciPy composition used below for what Blender cannot import agrees with Blender."""
    for name in ("six_channels_everywhere", "child_positions", "rotation_before_position"):
        syn = blender.synthetic[name]
        answer = blender.answers[(name, False)]
        model = model_positions(syn)
        heads = np.array(answer["heads"])
        for k, bone in enumerate(answer["bones"]):
            np.testing.assert_allclose(model[bone][answer["frames"]], heads[:, k], atol=TOL)


@pytest.mark.parametrize("name", REAL + SYNTHETIC)
def test_rest_pose_is_blenders_rest_armature(blender: BlenderRun, name: str) -> None:
    """sk.rest puts position channels at the OFFSET: Blender's rest (edit-mode) armature.

    Joints with some but not all position channels (and what hangs below them) are left
    out: in the pose Blender puts them at 0 along a missing axis, which no rest parameter
    can undo.
    """
    motion = load_bvh(blender.sources[name])
    sk = motion.skeleton
    answer = blender.answers[(name, False)]
    rest = sk.fk(sk.rest)[:, :3, 3]
    partial = np.zeros(sk.num_joints, dtype=bool)
    for j, joint in enumerate(sk.joints):
        if isinstance(joint, BVHChannels):
            n = sum(c.endswith("position") for c in joint.channels)
            partial[j] = 0 < n < 3
        if sk.parents[j] >= 0:
            partial[j] |= partial[sk.parents[j]]
    compared = 0
    for bone, head in zip(answer["bones"], answer["rest_heads"], strict=True):
        j = sk.joint_index(bone)
        if not partial[j]:
            np.testing.assert_allclose(rest[j], head, rtol=0, atol=TOL + 4 * FLOAT32 * 500)
            compared += 1
    assert compared >= 2


# --- second references: pybvh (float64), bvhio ---------------------------------------------


@pytest.mark.parametrize("name", REAL)
def test_real_file_positions_match_pybvh_every_frame(data_dir: Path, name: str) -> None:
    import pybvh

    path = data_dir / "bvh" / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pybvh guesses the up axis and says so
        ref = pybvh.read_bvh_file(path)
        ref_positions = ref.node_positions()  # (F, N, 3)
        ref_names = [n.name for n in ref.nodes]
    motion = load_bvh(path)
    sk = motion.skeleton
    mapped = [
        sk.joint_index(f"{n.parent.name}_end" if n.name.startswith("EndSite") else n.name)
        for n in ref.nodes
    ]
    assert len(set(mapped)) == len(ref_names) == sk.num_joints
    np.testing.assert_allclose(motion.positions()[:, mapped], ref_positions, rtol=0, atol=1e-9)


def test_real_file_positions_match_bvhio(data_dir: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PendingDeprecationWarning)  # bvhio's "import glm"
        import bvhio

    path = data_dir / "bvh" / "cmu_05_20_mb.bvh"
    root = bvhio.readAsHierarchy(str(path))
    joints = [j for j, _, _ in root.layout()]
    motion = load_bvh(path)
    frames = range(0, motion.num_frames, 37)
    ref = np.empty((len(frames), len(joints), 3))
    for i, f in enumerate(frames):
        root.loadPose(f)
        ref[i] = [tuple(j.PositionWorld) for j in joints]
    index = [motion.skeleton.joint_index(j.Name) for j in joints]
    scale = float(np.abs(ref).max())
    ours = motion.positions()[list(frames)][:, index]
    np.testing.assert_allclose(ours, ref, rtol=0, atol=TOL + 8 * FLOAT32 * scale)


# --- what Blender cannot import: partial and repeated rotations, the three.js convention -----


def test_partial_and_repeated_rotation_channels_match_scipy(tmp_path: Path) -> None:
    """1 or 2 rotation channels, a proper Euler order (Z X Z): composed in the order listed."""
    roots = [
        J(
            "Hips",
            (0.0, 10.0, 0.0),
            [*POS, "Zrotation"],
            [
                J(
                    "A",
                    (3.0, 0.0, 0.0),
                    ["Xrotation", "Yrotation"],
                    [
                        J(
                            "B",
                            (0.0, 4.0, 1.0),
                            ["Zrotation", "Xrotation", "Zrotation"],
                            [
                                J("C", (1.0, 2.0, 0.0), ["Yrotation"], end_sites=[(2.0, 0.0, 0.0)]),
                            ],
                        ),
                    ],
                ),
            ],
        )
    ]
    syn = Synthetic(tmp_path / "partial.bvh", roots, write_bvh(tmp_path / "partial.bvh", roots))
    motion = load_bvh(syn.path)
    model = model_positions(syn)
    for name, expected in model.items():
        got = motion.positions()[:, motion.skeleton.joint_index(name)]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_add_convention_is_offset_plus_channels(blender: BlenderRun) -> None:
    """position_channels="add": three.js adds the channels to the OFFSET (missing axes keep it)."""
    for name in ("child_positions", "six_channels_everywhere", "tabs_crlf_blank_lines"):
        syn = blender.synthetic[name]
        motion = load_bvh(syn.path, position_channels="add")
        for joint, expected in model_positions(syn, add=True).items():
            got = motion.positions()[:, motion.skeleton.joint_index(joint)]
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
        assert not np.allclose(motion.positions(), load_bvh(syn.path).positions())


def test_add_convention_rest_pose_is_the_offsets(blender: BlenderRun) -> None:
    motion = load_bvh(blender.sources["child_positions"], position_channels="add")
    sk = motion.skeleton
    assert np.all(sk.rest == 0.0)
    answer = blender.answers[("child_positions", False)]
    rest = sk.fk(sk.rest)[:, :3, 3]
    for bone, head in zip(answer["bones"], answer["rest_heads"], strict=True):
        np.testing.assert_allclose(rest[sk.joint_index(bone)], head, rtol=0, atol=TOL)


def test_unknown_position_convention_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "a.bvh"
    path.write_text(BASE)
    with pytest.raises(InputError, match=r"position_channels: expected 'replace' or 'add'.*'sum'"):
        load_bvh(path, position_channels="sum")  # type: ignore[arg-type]


# --- what a loaded motion looks like --------------------------------------------------------

BASE = """HIERARCHY
ROOT Hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Knee
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.04
0 0 0 0 0 0 10 20 30
1 0 0 0 0 0 10 20 30
2 0 0 0 90 0 -45 20.5 30
"""


def write(tmp_path: Path, text: str, name: str = "f.bvh") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode())
    return path


def test_loaded_motion_layout(tmp_path: Path) -> None:
    motion = load_bvh(write(tmp_path, BASE))
    sk = motion.skeleton
    assert sk.names == ("Hips", "Knee", "Knee_end")
    assert sk.parents.tolist() == [-1, 0, 1]
    assert sk.joints == (BVHChannels([*POS, *rot("ZXY")]), BVHChannels(rot("ZXY")), Fixed())
    assert sk.param_names == (
        "Hips.tx", "Hips.ty", "Hips.tz", "Hips.rz", "Hips.rx", "Hips.ry",
        "Knee.rz", "Knee.rx", "Knee.ry",
    )  # fmt: skip
    # replace: the root's OFFSET is in its rest parameters, not in its offset
    np.testing.assert_array_equal(sk.offsets[:, :3, 3], [[0, 0, 0], [0, -10, 0], [0, -10, 0]])
    np.testing.assert_array_equal(sk.rest, [1, 2, 3, 0, 0, 0, 0, 0, 0])
    assert motion.frame_time == 0.04
    assert motion.params.shape == (3, 9)
    np.testing.assert_array_equal(motion.params[:, :3], [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    np.testing.assert_allclose(np.degrees(motion.params[2, 3:]), [0, 90, 0, -45, 20.5, 30])


def test_rotation_channels_before_position_channels_are_reordered(blender: BlenderRun) -> None:
    """Blender translates before it rotates whatever the order: positions come first."""
    motion = load_bvh(blender.sources["rotation_before_position"])
    sk = motion.skeleton
    assert sk.joints[0] == BVHChannels([*POS, *rot("ZXY")])
    assert sk.param_names[:6] == ("Hips.tx", "Hips.ty", "Hips.tz", "Hips.rz", "Hips.rx", "Hips.ry")
    data = blender.synthetic["rotation_before_position"].data  # file columns: z x y tx ty tz
    np.testing.assert_array_equal(motion.params[:, :3], data[:, 3:6])
    np.testing.assert_allclose(motion.params[:, 3:6], np.radians(data[:, :3]), rtol=1e-15)


def test_names_follow_blender(blender: BlenderRun) -> None:
    sk = load_bvh(blender.sources["names"]).skeleton
    assert sk.names == (
        "Hips", "Left_Arm", "Left_Arm_end", "Spine", "Spine.001", "Head", "Head_end.001",
        "Head_end", "Head_end_end",
    )  # fmt: skip
    assert set(blender.answers[("names", False)]["bones"]) == {
        "Hips", "Left_Arm", "Spine", "Spine.001", "Head", "Head_end",
    }  # fmt: skip


def test_braces_on_the_name_line(tmp_path: Path) -> None:
    text = BASE.replace("ROOT Hips\n{", "ROOT Hips {").replace("End Site\n    {", "End Site {")
    text = text.replace("JOINT Knee\n  {", "JOINT Knee{ ").replace("Knee{", "Knee {")
    a, b = load_bvh(write(tmp_path, text)), load_bvh(write(tmp_path, BASE, "b.bvh"))
    assert a.skeleton.names == b.skeleton.names
    np.testing.assert_array_equal(a.positions(), b.positions())


def test_no_frames(tmp_path: Path) -> None:
    text = BASE.split("Frames:")[0] + "Frames: 0\nFrame Time: 0.01\n"
    motion = load_bvh(write(tmp_path, text))
    assert motion.params.shape == (0, 9)
    assert motion.positions().shape == (0, 3, 3)


def test_frames_count_that_disagrees_warns_and_reads_what_is_there(tmp_path: Path) -> None:
    path = write(tmp_path, BASE.replace("Frames: 3", "Frames: 5"))
    with pytest.warns(BVHWarning, match=rf"^{path}:17: 'Frames: 5' but the file has 3 frames"):
        motion = load_bvh(path)
    assert motion.num_frames == 3
    path = write(tmp_path, BASE.replace("Frames: 3", "Frames: 2"))
    with pytest.warns(BVHWarning, match="'Frames: 2' but the file has 3 frames"):
        assert load_bvh(path).num_frames == 3


# --- errors: one per kind of bad file, each naming the file and the line -------------------


def cut_after_line(n: int) -> Callable[[str], str]:
    return lambda text: "\n".join(text.split("\n")[:n]) + "\n"


def replace_line(n: int, line: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        lines = text.split("\n")
        lines[n - 1] = line
        return "\n".join(lines)

    return edit


def delete_line(n: int) -> Callable[[str], str]:
    def edit(text: str) -> str:
        lines = text.split("\n")
        del lines[n - 1]
        return "\n".join(lines)

    return edit


BAD_FILES = {
    "truncated hierarchy": (
        cut_after_line(9),
        9,
        r"the file ends inside the hierarchy \(joint 'Knee' \(line 6\) is not closed\): "
        r"expected JOINT, End Site or '\}'",
    ),
    "frame with too few numbers": (
        replace_line(20, "1 0 0 0 0 0 10 20"),
        20,
        r"frame 1: expected 9 numbers \(one per channel\), found 8",
    ),
    "frame with too many numbers": (
        replace_line(21, "1 0 0 0 0 0 10 20 30 40"),
        21,
        r"frame 2: expected 9 numbers \(one per channel\), found 10",
    ),
    "last frame cut short": (
        lambda text: text[: text.rindex("20.5") + 2],
        21,
        r"frame 2: expected 9 numbers \(one per channel\), found 8",
    ),
    "unknown channel": (
        replace_line(9, "    CHANNELS 3 Zrotation Xrot Yrotation"),
        9,
        r"joint 'Knee' \(line 6\): unknown channel 'Xrot'; known channels: Xposition, "
        r"Yposition, Zposition, Xrotation, Yrotation, Zrotation",
    ),
    "non-numeric token in a frame": (
        replace_line(20, "1 0 0 0 abc 0 10 20 30"),
        20,
        r"frame 1: expected a finite number in column 5, found 'abc'",
    ),
    "NaN in a frame": (
        replace_line(19, "0 0 nan 0 0 0 10 20 30"),
        19,
        r"frame 0: expected a finite number in column 3, found 'nan'",
    ),
    "non-numeric OFFSET": (
        replace_line(8, "    OFFSET 0 x 0"),
        8,
        r"joint 'Knee' \(line 6\): expected 3 numbers after OFFSET, found 'x'",
    ),
    "OFFSET with 2 numbers": (
        replace_line(8, "    OFFSET 0 1"),
        9,
        r"joint 'Knee' \(line 6\): expected 3 numbers after OFFSET, found 'CHANNELS'",
    ),
    "Frame Time of zero": (
        replace_line(18, "Frame Time: 0"),
        18,
        r"expected a Frame Time from 1e-06 to 3600 seconds, found '0'",
    ),
    "negative Frame Time": (
        replace_line(18, "Frame Time: -0.01"),
        18,
        r"expected a Frame Time from 1e-06 to 3600 seconds, found '-0.01'",
    ),
    "missing Frame Time": (
        delete_line(18),
        18,
        r"expected 'Frame Time: <seconds>', found '0 0 0 0 0 0 10 20 30'",
    ),
    "Frames that is no count": (
        replace_line(17, "Frames: many"),
        17,
        r"expected a whole number of frames \(digits 0-9\) after Frames:, found 'many'",
    ),
    "missing opening brace": (
        delete_line(7),
        7,
        r"joint 'Knee' \(line 6\): expected '\{', found 'OFFSET'",
    ),
    "missing closing brace": (
        delete_line(14),
        15,
        r"joint 'Hips' \(line 2\): expected JOINT, End Site or '\}', found 'MOTION'",
    ),
    "extra closing brace": (
        replace_line(15, "}\n}"),
        16,
        r"'\}' closes no joint: there are more '\}' than '\{'",
    ),
    "End Site with channels": (
        replace_line(12, "      OFFSET 0 -10 0\n      CHANNELS 0"),
        13,
        r"End Site of 'Knee' \(line 10\): expected '\}' after the OFFSET, found 'CHANNELS'",
    ),
    "CHANNELS count that disagrees": (
        replace_line(9, "    CHANNELS 4 Zrotation Xrotation Yrotation"),
        9,
        r"joint 'Knee' \(line 6\): CHANNELS 4 is followed by 3 names",
    ),
    "repeated position channel": (
        replace_line(5, "  CHANNELS 6 Xposition Xposition Zposition Zrotation Xrotation Yrotation"),
        5,
        r"joint 'Hips' \(line 2\): channel Xposition is listed twice",
    ),
    "no HIERARCHY": (
        delete_line(1),
        1,
        r"expected HIERARCHY at the start of a BVH file, found 'ROOT'",
    ),
    "no MOTION": (
        cut_after_line(15),
        15,
        r"the file ends after the hierarchy: expected MOTION",
    ),
    "JOINT at the top": (
        replace_line(2, "JOINT Hips"),
        2,
        r"expected ROOT or MOTION, found 'JOINT'",
    ),
    "empty file": (
        lambda text: "",
        0,
        r"the file ends inside the hierarchy \(start of file\): expected HIERARCHY",
    ),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_bad_file_is_refused_naming_file_and_line(tmp_path: Path, case: str) -> None:
    edit, line, message = BAD_FILES[case]
    path = write(tmp_path, edit(BASE))
    with pytest.raises(FileFormatError, match=rf"^{re.escape(str(path))}:{line}: {message}$"):
        load_bvh(path)


def test_bad_frame_is_found_in_a_crlf_file_with_blank_lines(tmp_path: Path) -> None:
    text = BASE.replace("1 0 0 0 0 0 10 20 30\n", "\n1 0 0 0 0 0 10 20 30\n\n")
    text = text.replace("2 0 0 0 90", "2 0 0 90").replace("\n", "\r\n")
    path = write(tmp_path, text)
    with pytest.raises(FileFormatError, match=rf"^{path}:23: frame 2: expected 9 numbers"):
        load_bvh(path)


# --- save_bvh -------------------------------------------------------------------------------


def assert_same_motion(a: Motion, b: Motion, precision: int = 6) -> None:
    """b is a read back to the printed precision (same layout)."""
    sa, sb = a.skeleton, b.skeleton
    assert sb.names == sa.names
    assert sb.param_names == sa.param_names
    assert sb.joints == sa.joints
    np.testing.assert_array_equal(sb.parents, sa.parents)
    np.testing.assert_allclose(sb.offsets, sa.offsets, rtol=0, atol=0.5 * 10.0**-6)
    np.testing.assert_allclose(sb.rest, sa.rest, rtol=0, atol=0.5 * 10.0**-6)
    assert b.frame_time == a.frame_time
    is_rotation = np.array([not n.split(".")[-1].startswith("t") for n in sa.param_names])
    step = 0.5 * 10.0**-precision * (1 + 1e-9)
    tol = np.where(is_rotation, math.radians(step), step) + 1e-12 * np.abs(a.params)
    assert np.all(np.abs(b.params - a.params) <= tol)


@pytest.mark.parametrize("name", REAL + SYNTHETIC)
def test_round_trip(
    data_dir: Path, synthetic: dict[str, Synthetic], tmp_path: Path, name: str
) -> None:
    source = data_dir / "bvh" / name if name in REAL else synthetic[name].path
    motion = load_bvh(source)
    save_bvh(tmp_path / "out.bvh", motion)
    assert_same_motion(motion, load_bvh(tmp_path / "out.bvh"))


def test_round_trip_at_low_precision(data_dir: Path, tmp_path: Path) -> None:
    motion = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    save_bvh(tmp_path / "out.bvh", motion, precision=2)
    text = (tmp_path / "out.bvh").read_text().split("\n")
    first = text[text.index("MOTION") + 3].split()
    assert len(first) == motion.skeleton.dof
    assert all(re.fullmatch(r"-?\d+\.\d\d", v) for v in first)
    assert_same_motion(motion, load_bvh(tmp_path / "out.bvh"), precision=2)


def test_saved_add_convention_motion_reads_back_with_replace(
    synthetic: dict[str, Synthetic], tmp_path: Path
) -> None:
    """An axis with an offset but no position channel gets a constant channel of its own."""
    motion = load_bvh(synthetic["child_positions"].path, position_channels="add")
    save_bvh(tmp_path / "out.bvh", motion)
    back = load_bvh(tmp_path / "out.bvh")
    assert back.skeleton.names == motion.skeleton.names
    np.testing.assert_allclose(back.positions(), motion.positions(), rtol=0, atol=1e-5)
    neck = back.skeleton.joints[back.skeleton.joint_index("Neck")]
    assert neck == BVHChannels(["Yposition", "Xposition", "Zposition", *rot("XZY")])


def test_save_generic_joint_types(tmp_path: Path) -> None:
    motion = generic_motion()
    save_bvh(tmp_path / "out.bvh", motion)
    back = load_bvh(tmp_path / "out.bvh")
    names = [n for n in motion.skeleton.names if n not in ("tip", "tip2")]
    ours = back.positions()[
        :, [back.skeleton.joint_index(n) for n in [*names, "mid_end", "mid_end.001"]]
    ]
    original = motion.positions()[
        :, [motion.skeleton.joint_index(n) for n in [*names, "tip", "tip2"]]
    ]
    np.testing.assert_allclose(ours, original, rtol=0, atol=1e-5)
    joints = dict(zip(back.skeleton.names, back.skeleton.joints, strict=True))
    assert joints["root"] == BVHChannels([*POS, *rot("ZXY")])
    assert joints["arm"] == BVHChannels(rot("ZXY"))  # Revolute about -Z, completed to three
    assert joints["slide"] == BVHChannels(["Yposition", "Xposition"])  # offset x needs a channel
    assert joints["thumb"] == BVHChannels(rot("YXZ"))  # the Mimic, from its master
    assert joints["mid"] == BVHChannels([])
    arm = back.skeleton.param_slice("arm")
    np.testing.assert_allclose(
        back.params[:, arm.start],
        -motion.params[:, motion.skeleton.param_index("arm.angle")],
        atol=1e-7,
    )


@st.composite
def channel_motions(draw: st.DrawFn) -> tuple[Motion, int]:
    n = draw(st.integers(1, 6))
    parents = [-1] + [draw(st.integers(0, j - 1)) for j in range(1, n)]
    joints = []
    for _ in range(n):
        positions = draw(st.lists(st.sampled_from(POS), unique=True, max_size=3))
        rotations = draw(st.lists(st.sampled_from(rot("XYZ")), max_size=3))
        joints.append(BVHChannels(positions + rotations))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    offsets = rng.uniform(-10, 10, (n, 3)) * rng.integers(0, 2, (n, 1))
    sk = Skeleton([f"j{k}" for k in range(n)], parents, offsets, joints)
    frames = draw(st.integers(1, 4))
    is_rotation = np.array([n.split(".")[-1][0] != "t" for n in sk.param_names], dtype=bool)
    params = np.where(
        is_rotation,
        rng.uniform(-np.pi, np.pi, (frames, sk.dof)),
        rng.uniform(-20, 20, (frames, sk.dof)),
    )
    return Motion(sk, params, draw(st.sampled_from([1 / 24, 1 / 30, 0.0083333]))), draw(
        st.integers(3, 8)
    )


@given(channel_motions())
def test_any_channel_layout_reads_back_to_the_same_positions(case: tuple[Motion, int]) -> None:
    motion, precision = case
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "m.bvh"
        save_bvh(path, motion, precision=precision)
        back = load_bvh(path)
    assert back.frame_time == motion.frame_time
    # written depth first: a skeleton in another topological order comes back reordered
    assert sorted(back.skeleton.names) == sorted(motion.skeleton.names)
    order = [back.skeleton.joint_index(n) for n in motion.skeleton.names]
    assert back.skeleton.dof >= motion.skeleton.dof
    # each number is off by half a unit of its last digit, degrees for angles
    reach = 6 * (10 * math.sqrt(3) + 20 * math.sqrt(3))
    tol = 6 * (math.sqrt(3) + 3 * math.radians(1) * reach) * 0.5 * 10.0**-precision
    np.testing.assert_allclose(back.positions()[:, order], motion.positions(), rtol=0, atol=tol)


def one_joint_motion(joint: object, offsets: object = ((0.0, 0.0, 0.0),)) -> Motion:
    sk = Skeleton(["b"], [-1], offsets, [joint])  # type: ignore[list-item]
    return Motion(sk, np.zeros((2, sk.dof)), 0.04)


REFUSED = {
    "BallExp": (
        lambda: one_joint_motion(BallExp()),
        "joint 'b': a BallExp (rotation vector) joint has no BVH channels",
    ),
    "oblique axis": (
        lambda: one_joint_motion(Revolute((1.0, 1.0, 0.0))),
        "joint 'b': a rotate about/along (0.7071067811865475, 0.7071067811865475, 0.0) has no "
        "BVH channel",
    ),
    "translation after rotation": (
        lambda: one_joint_motion(BVHChannels(["Zrotation", "Xposition"])),
        "joint 'b': translates after it rotates",
    ),
    "rotated offset": (
        lambda: one_joint_motion(
            Fixed(), [[[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]]
        ),
        "joint 'b': its offset rotates; a BVH OFFSET is a translation only",
    ),
    "NaN": (
        lambda: Motion(
            one_joint_motion(Ball("XYZ")).skeleton, np.array([[0, 0, 0], [0, np.nan, 0.0]]), 0.1
        ),
        "motion.params[1]: expected finite numbers",
    ),
    "not a motion": (lambda: "walk", "motion: expected a Motion, found str"),
}


@pytest.mark.parametrize("case", REFUSED)
def test_save_refuses_what_bvh_cannot_hold(tmp_path: Path, case: str) -> None:
    make, message = REFUSED[case]
    with pytest.raises(InputError, match=f"^{re.escape(message)}"):
        save_bvh(tmp_path / "out.bvh", make())  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("precision", [-1, 18, 2.5, True])
def test_save_refuses_a_bad_precision(tmp_path: Path, precision: object) -> None:
    with pytest.raises(InputError, match=r"^precision: expected a whole number from 0 to 17"):
        save_bvh(tmp_path / "out.bvh", generic_motion(), precision=precision)  # type: ignore[arg-type]


def test_failed_save_leaves_the_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "walk.bvh"
    target.write_text("old")

    def fail(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savetxt", fail)
    with pytest.raises(OSError, match="disk full"):
        save_bvh(target, generic_motion())
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.bvh"]


def test_saved_file_has_ordinary_permissions(tmp_path: Path) -> None:
    save_bvh(tmp_path / "out.bvh", generic_motion())
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE((tmp_path / "out.bvh").stat().st_mode) == 0o666 & ~umask
