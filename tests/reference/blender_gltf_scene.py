"""Import a glTF file with Blender's importer; report the scene's frame range and fps, the
custom properties it made from the scene's extras, and the world matrices (Blender's Z-up
frame) and parents of named objects at the given frames.

Payload: {"file": path, "objects": [names], "frames": [numbers]}.
"""

import json
import sys

import bpy

with open(sys.argv[1]) as fh:
    payload = json.loads(fh.read())
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=payload["file"])
scene = bpy.context.scene
found = {}
for name in payload["objects"]:
    obj = bpy.data.objects.get(name)
    if obj is None:
        continue
    found[name] = obj
out = {
    "frame_start": scene.frame_start,
    "frame_end": scene.frame_end,
    "fps": scene.render.fps / scene.render.fps_base,
    "props": {
        k: (v.to_dict() if hasattr(v, "to_dict") else v)
        for k, v in scene.items()
        if isinstance(v, (int, float, str)) or hasattr(v, "to_dict")
    },
    "types": {n: o.type for n, o in found.items()},
    "parents": {n: (o.parent.name if o.parent else None) for n, o in found.items()},
    "parent_bones": {n: o.parent_bone for n, o in found.items()},
    "all": sorted(o.name for o in bpy.data.objects),
    "lens": {
        n: [o.data.angle_y, o.data.clip_start, o.data.clip_end, o.data.sensor_fit]
        for n, o in found.items()
        if o.type == "CAMERA"
    },
    "matrices": [],
}
for f in payload["frames"]:
    whole = int(f // 1)
    scene.frame_set(whole, subframe=float(f - whole))
    bpy.context.view_layer.update()
    out["matrices"].append({n: [list(r) for r in o.matrix_world] for n, o in found.items()})
with open(sys.argv[2], "w") as fh:
    fh.write(json.dumps(out))
