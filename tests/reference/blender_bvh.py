"""Runs inside Blender: import BVH files with Blender's own importer, report joint positions.

Payload (JSON file named by ``sys.argv[1]``)::

    {"files": [{"path": "/abs/walk.bvh", "frames": [0, 10, 1095]}, ...]}

Answer (JSON file named by ``sys.argv[2]``), one entry per file, in payload order::

    {"files": [{"path": ..., "bones": [name, ...], "frames": [0, 10, ...],
                "heads": [[[x, y, z], ...], ...],    # (frames, bones, 3)
                "tails": [[[x, y, z], ...], ...],    # (frames, bones, 3)
                "frame_time": float | null,          # what Blender set the scene to
                "error": null}]}

Every position is in the file's own axes and length unit: the importer is asked for no axis
conversion (``axis_forward="Y"``, ``axis_up="Z"`` is Blender's own frame, so the conversion
matrix is the identity) and ``global_scale=1``, and the armature's ``matrix_world`` is applied
anyway, so a conversion that did happen would be undone. Frame ``i`` of the file (0-based) is
Blender frame ``frame_start + i`` with ``frame_start=1`` and no fps scaling.

A pose bone's head is its BVH joint. Its tail is the End Site when the joint has one (Blender
sets the bone's tail from it), else a point between the children, so tails are only comparable
for End Sites. A file that Blender cannot import gets ``"error"`` (the exception's text) and
empty positions, so one bad file does not hide the answers for the others.
"""

from __future__ import annotations

import json
import sys

import bpy  # type: ignore[import-not-found]  # first: it puts addon_utils on the path

import addon_utils  # type: ignore[import-not-found]


def _import(path: str) -> object:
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


def _positions(arm: object, frames: list[int]) -> tuple[list[str], list, list]:
    scene = bpy.context.scene
    names = [pb.name for pb in arm.pose.bones]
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
    return names, heads, tails


def main() -> None:
    with open(sys.argv[1]) as f:
        payload = json.load(f)
    answers = []
    for item in payload["files"]:
        frames = [int(i) for i in item["frames"]]
        answer = {"path": item["path"], "frames": frames, "bones": [], "heads": [], "tails": []}
        try:
            arm = _import(item["path"])
            answer["bones"], answer["heads"], answer["tails"] = _positions(arm, frames)
            answer["error"] = None
        except Exception as exc:  # reported per file, see the module docstring
            answer["error"] = f"{type(exc).__name__}: {exc}"
        answers.append(answer)
    with open(sys.argv[2], "w") as f:
        json.dump({"files": answers}, f)


if __name__ == "__main__":
    main()
