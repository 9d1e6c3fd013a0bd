"""Runs inside Blender: import BVH files with Blender's own importer, report joint positions.

Payload (JSON file named by ``sys.argv[1]``)::

    {"files": [{"path": "/abs/walk.bvh", "frames": [0, 10, 1095], "recentre": false}, ...]}

Answer (JSON file named by ``sys.argv[2]``), one entry per file, in payload order::

    {"files": [{"path": ..., "recentre": bool, "bones": [name, ...], "frames": [0, 10, ...],
                "heads": [[[x, y, z], ...], ...],    # (frames, bones, 3)
                "tails": [[[x, y, z], ...], ...],    # (frames, bones, 3)
                "rest_heads": [[x, y, z], ...],      # (bones, 3): the rest armature
                "error": null}]}

Every position is in the file's own axes and length unit: the importer is asked for no axis
conversion (``axis_forward="Y"``, ``axis_up="Z"`` is Blender's own frame, so the conversion
matrix is the identity) and ``global_scale=1``, and the armature's ``matrix_world`` is applied
anyway, so a conversion that did happen would be undone. Frame ``i`` of the file (0-based) is
Blender frame ``frame_start + i`` with ``frame_start=1`` and no fps scaling.

Blender computes poses in single precision, whose spacing is 6e-5 at 500 units: on a file
whose root wanders far from the origin that alone makes errors of 1e-4. With
``"recentre": true`` the script imports a copy of the file in which every ROOT's OFFSET and
position channels are 0, so that Blender works at the scale of the skeleton, not of the
capture volume; its positions are then the joints' positions minus their root's (the root's
head is its translation, OFFSET or position channels, which the copy makes 0).

A pose bone's head is its BVH joint. Its tail is the End Site when the joint has one (Blender
sets the bone's tail from it), else a point between the children, so tails are only comparable
for End Sites. A file that Blender cannot import gets ``"error"`` (the exception's text) and
empty positions, so one bad file does not hide the answers for the others.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile

import bpy  # type: ignore[import-not-found]


def _recentred_copy(path: str, folder: str) -> str:
    """Write a copy of ``path`` whose ROOT OFFSETs and ROOT position channels are 0."""
    with open(path, newline="") as f:
        lines = f.read().replace("\r\n", "\n").replace("\r", "\n").split("\n")
    out = []
    zero_columns = set()
    column = 0
    in_root = False  # between a ROOT line and its CHANNELS line
    i = 0
    while i < len(lines):
        words = lines[i].split()
        key = words[0].upper() if words else ""
        if key == "ROOT":
            in_root = True
        elif key == "OFFSET" and in_root:
            lines[i] = "OFFSET 0 0 0"
        elif key == "CHANNELS":
            for name in words[2:]:
                if in_root and name.lower().endswith("position"):
                    zero_columns.add(column)
                column += 1
            in_root = False
        out.append(lines[i])
        i += 1
        if key == "MOTION":
            break
    header = 0  # Frames: and Frame Time: lines
    for line in lines[i:]:
        words = line.split()
        if words and header < 2:
            header += 1
        elif words:
            line = " ".join("0" if k in zero_columns else w for k, w in enumerate(words))
        out.append(line)
    copy = os.path.join(folder, "recentred_" + os.path.basename(path))
    with open(copy, "w") as f:
        f.write("\n".join(out))
    return copy


def _import(path: str) -> object:
    import addon_utils  # type: ignore[import-not-found]  # on the path once bpy is imported

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon_utils.enable("io_anim_bvh", default_set=True)
    result = bpy.ops.import_anim.bvh(
        filepath=path,
        target="ARMATURE",
        global_scale=1.0,
        frame_start=1,
        use_fps_scale=False,
        update_scene_fps=False,
        update_scene_duration=False,
        use_cyclic=False,
        rotate_mode="QUATERNION",
        axis_forward="Y",
        axis_up="Z",
    )
    if "FINISHED" not in result:
        raise RuntimeError(f"import_anim.bvh returned {result}")
    armatures = [ob for ob in bpy.context.scene.objects if ob.type == "ARMATURE"]
    if len(armatures) != 1:
        raise RuntimeError(f"expected one armature after import, found {len(armatures)}")
    return armatures[0]


def _positions(arm: object, frames: list[int]) -> tuple[list[str], list, list, list]:
    scene = bpy.context.scene
    names = [pb.name for pb in arm.pose.bones]
    rest = [list(arm.matrix_world @ arm.data.bones[n].head_local) for n in names]
    heads = []
    tails = []
    for frame in frames:
        scene.frame_set(1 + frame)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        evaluated = arm.evaluated_get(depsgraph)
        to_world = evaluated.matrix_world
        bones = evaluated.pose.bones
        heads.append([list(to_world @ bones[n].head) for n in names])
        tails.append([list(to_world @ bones[n].tail) for n in names])
    return names, heads, tails, rest


def main() -> None:
    with open(sys.argv[1]) as f:
        payload = json.load(f)
    answers = []
    for item in payload["files"]:
        frames = [int(i) for i in item["frames"]]
        answer = {
            "path": item["path"],
            "recentre": bool(item.get("recentre", False)),
            "frames": frames,
            "bones": [],
            "heads": [],
            "tails": [],
            "rest_heads": [],
        }
        try:
            if item.get("recentre", False):
                with tempfile.TemporaryDirectory() as folder:
                    arm = _import(_recentred_copy(item["path"], folder))
            else:
                arm = _import(item["path"])
            positions = _positions(arm, frames)
            answer["bones"], answer["heads"], answer["tails"], answer["rest_heads"] = positions
            answer["error"] = None
        except Exception as exc:  # reported per file, see the module docstring
            answer["error"] = f"{type(exc).__name__}: {exc}"
        answers.append(answer)
    with open(sys.argv[2], "w") as f:
        json.dump({"files": answers}, f)


if __name__ == "__main__":
    main()
