"""Joint maps: roles found by name and topology in real skeletons and in the common naming
conventions; maps that miss a chain are refused, naming the chain."""

from __future__ import annotations

from pathlib import Path

import pytest

import animkit as ak
from animkit.errors import FileFormatError, InputError, UnknownNameError
from animkit.skeleton import Ball, Fixed, Free, SkeletonBuilder

LEFT_LEG = ("left_hip", "left_knee", "left_ankle")


def test_real_skeletons(cmu, cmu_old, lafan, human, talos):
    roles = ak.mocap.find_roles(cmu.skeleton)
    assert (roles["left_hip"], roles["left_knee"], roles["left_ankle"]) == (
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
    )
    assert (roles["left_clavicle"], roles["left_shoulder"]) == ("LeftShoulder", "LeftArm")
    old = ak.mocap.find_roles(cmu_old.skeleton)  # LeftShoulder is the upper arm here
    assert (old["left_clavicle"], old["left_shoulder"], old["left_wrist"]) == (
        "LeftCollar",
        "LeftShoulder",
        "LeftWrist",
    )
    assert ak.mocap.find_roles(lafan.skeleton)["chest"] == "Spine2"
    h = ak.mocap.find_roles(human)
    assert (h["pelvis"], h["left_knee"], h["right_wrist"], h["head"]) == (
        "middle_pelvis",
        "left_lowerleg",
        "right_hand",
        "middle_head",
    )
    t = ak.mocap.find_roles(talos)
    assert (t["pelvis"], t["left_knee"], t["right_elbow"], t["head"]) == (
        "base_link",
        "leg_left_4_link",
        "arm_right_4_link",
        "head_2_link",
    )


def _figure(names: dict[str, str], root: str = "pelvis"):
    """A humanoid whose joints are named by ``names`` (role -> joint name)."""
    b = SkeletonBuilder().add(names[root], Free(), offset=(0, 1, 0))
    b.add(names["head"], Ball(), parent=names[root], offset=(0, 0.6, 0))
    for side, x in (("left", 1.0), ("right", -1.0)):
        up = names[root]
        for part, off in (
            ("hip", (0.1 * x, 0, 0)),
            ("knee", (0, -0.45, 0)),
            ("ankle", (0, -0.45, 0)),
        ):
            b.add(names[f"{side}_{part}"], Ball(), parent=up, offset=off)
            up = names[f"{side}_{part}"]
        up = names["head"]
        for part, off in (
            ("clavicle", (0.05 * x, 0, 0)),
            ("shoulder", (0.15 * x, 0, 0)),
            ("elbow", (0.3 * x, 0, 0)),
            ("wrist", (0.25 * x, 0, 0)),
        ):
            b.add(names[f"{side}_{part}"], Ball(), parent=up, offset=off)
            up = names[f"{side}_{part}"]
        b.add(f"{up}_end", Fixed(), parent=up, offset=(0.1 * x, 0, 0))
    return b.build()


def _names(pattern: dict[str, str], center: dict[str, str]) -> dict[str, str]:
    out = dict(center)
    for side in ("left", "right"):
        for part, word in pattern.items():
            out[f"{side}_{part}"] = word.format(L=side[0].upper(), l=side[0], Side=side.title())
    return out


CONVENTIONS = {
    "mixamo": _names(
        {"hip": "mixamorig:{Side}UpLeg", "knee": "mixamorig:{Side}Leg",
         "ankle": "mixamorig:{Side}Foot", "clavicle": "mixamorig:{Side}Shoulder",
         "shoulder": "mixamorig:{Side}Arm", "elbow": "mixamorig:{Side}ForeArm",
         "wrist": "mixamorig:{Side}Hand"},
        {"pelvis": "mixamorig:Hips", "head": "mixamorig:Head"},
    ),
    "bandai": _names(
        {"hip": "UpperLeg_{L}", "knee": "LowerLeg_{L}", "ankle": "Foot_{L}",
         "clavicle": "Shoulder_{L}", "shoulder": "UpperArm_{L}", "elbow": "LowerArm_{L}",
         "wrist": "Hand_{L}"},
        {"pelvis": "Hips", "head": "Head"},
    ),
    "daz": _names(
        {"hip": "{l}Thigh", "knee": "{l}Shin", "ankle": "{l}Foot", "clavicle": "{l}Collar",
         "shoulder": "{l}Shldr", "elbow": "{l}ForeArm", "wrist": "{l}Hand"},
        {"pelvis": "hip", "head": "head"},
    ),
    "perfume": _names(
        {"hip": "{Side}Hip", "knee": "{Side}Knee", "ankle": "{Side}Ankle",
         "clavicle": "{Side}Collar", "shoulder": "{Side}Shoulder", "elbow": "{Side}Elbow",
         "wrist": "{Side}Wrist"},
        {"pelvis": "Hips", "head": "Head"},
    ),
}  # fmt: skip


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_conventions(convention):
    names = CONVENTIONS[convention]
    roles = ak.mocap.find_roles(_figure(names))
    for role, name in names.items():
        assert roles[role] == name, role


def test_auto_map_between_conventions(cmu, lafan):
    m = ak.mocap.joint_map(cmu.skeleton, lafan.skeleton)
    assert m["left_toe"] == ("LeftToeBase", "LeftToe")
    assert m["chest"] == ("Spine1", "Spine2")
    # the same skeleton maps every joint to itself
    same = ak.mocap.joint_map(cmu.skeleton, cmu.skeleton)
    assert {s for s, _ in same.values()} == set(cmu.skeleton.names)
    assert all(s == t for s, t in same.values())


def test_missing_chain_is_named(cmu, human):
    names = dict(CONVENTIONS["mixamo"])
    names["left_elbow"] = "mixamorig:Thing"  # the left arm has no elbow any more
    armless = _figure(names)
    with pytest.raises(InputError, match="left arm chain"):
        ak.mocap.joint_map(armless, human)
    m = ak.mocap.joint_map(cmu.skeleton, human)
    del m["right_knee"]
    with pytest.raises(InputError, match=r"right leg chain is missing \(right_knee\)"):
        ak.mocap.retarget(cmu, human, m)
    m = ak.mocap.joint_map(cmu.skeleton, human)
    m["left_knee"] = ("LeftLeg", "left_upperarm")  # not below the target's hip
    with pytest.raises(InputError, match="left leg chain"):
        ak.mocap.retarget(cmu, human, m)
    m["left_knee"] = ("LeftLeg", "no_such_joint")
    with pytest.raises(UnknownNameError, match="no_such_joint"):
        ak.mocap.retarget(cmu, human, m)


def test_yaml_map(tmp_path: Path, cmu, human):
    m = ak.mocap.joint_map(cmu.skeleton, human)
    text = "".join(f"{role}: [{s}, {t}]\n" for role, (s, t) in m.items())
    (tmp_path / "map.yaml").write_text(text)
    loaded = ak.mocap.load_map(tmp_path / "map.yaml")
    assert {k: tuple(v) for k, v in loaded.items()} == m
    (tmp_path / "bad.yaml").write_text("pelvis: [Hips, middle_pelvis]\nleft_knee: LeftLeg\n")
    with pytest.raises(FileFormatError, match=r"bad.yaml:2: left_knee: expected \[source joint"):
        ak.mocap.load_map(tmp_path / "bad.yaml")
    (tmp_path / "notyaml.yaml").write_text("a: [b\n")
    with pytest.raises(FileFormatError, match=r"notyaml\.yaml:"):
        ak.mocap.load_map(tmp_path / "notyaml.yaml")
