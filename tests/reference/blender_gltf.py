"""Runs inside Blender: import a glTF file with Blender's own importer, report where named
nodes are in Blender's world.

Payload (JSON file named by ``sys.argv[1]``)::

    {"path": "/abs/robot.glb", "names": ["panda_hand", ...]}

Answer (JSON file named by ``sys.argv[2]``)::

    {"positions": {name: [x, y, z] or null, ...}}   # Blender's Z-up world, at frame 1

Blender's importer turns glTF's Y-up into its own Z-up (``+Y`` up, the default), so a
height in the file (its y) is a height in Blender (its z). A node becomes a bone of an
armature (its head reported, ``matrix_world`` applied) or an object (its world
translation).
"""

from __future__ import annotations

import json
import sys

import bpy  # type: ignore[import-not-found]


def main() -> None:
    with open(sys.argv[1]) as f:
        payload = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=payload["path"])
    scene = bpy.context.scene
    scene.frame_set(1)
    bpy.context.view_layer.update()
    found: dict[str, list[float] | None] = dict.fromkeys(payload["names"])
    for obj in scene.objects:
        if obj.name in found:
            found[obj.name] = list(obj.matrix_world.translation)
        if obj.type == "ARMATURE":
            for bone in obj.pose.bones:
                if bone.name in found:
                    found[bone.name] = list(obj.matrix_world @ bone.head)
    with open(sys.argv[2], "w") as f:
        json.dump({"positions": found}, f)


main()
