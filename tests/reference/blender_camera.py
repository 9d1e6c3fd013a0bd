"""Runs inside Blender: project points through Blender's own camera, report pixel positions.

Payload (JSON file named by ``sys.argv[1]``)::

    {"size": [W, H],
     "cameras": [{"position": [x, y, z], "target": [x, y, z], "fov": radians,
                  "projection": "perspective" | "orthographic", "height": world units,
                  "points": [[x, y, z], ...]}, ...]}

Answer (JSON file named by ``sys.argv[2]``)::

    {"cameras": [{"uv": [[u, v], ...],          # pixels from the top-left corner
                  "depth": [d, ...],            # distance in front of the camera, along its axis
                  "camera_to_world": [[...4...], ...4 rows]}, ...]}

Blender places each camera at ``position`` and turns it with its own look-at
(``Vector.to_track_quat("-Z", "Y")``: the camera's -Z axis at the target, its +Y axis as
close as it gets to Blender's world up, +Z). The vertical field of view is set with
``sensor_fit = "VERTICAL"`` (``angle_y = fov``); an orthographic camera gets
``ortho_scale = height`` over the same vertical fit. Points are projected with
``bpy_extras.object_utils.world_to_camera_view``, which gives normalized coordinates from
the bottom-left corner and the view depth.
"""

from __future__ import annotations

import json
import sys

import bpy
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector


def main() -> None:
    with open(sys.argv[1]) as fh:
        payload = json.load(fh)
    w, h = payload["size"]
    scene = bpy.context.scene
    scene.render.resolution_x = w
    scene.render.resolution_y = h
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = 1.0
    scene.render.pixel_aspect_y = 1.0
    answers = []
    for spec in payload["cameras"]:
        data = bpy.data.cameras.new("probe")
        data.sensor_fit = "VERTICAL"
        data.clip_start = 1e-4
        data.clip_end = 1e6
        if spec["projection"] == "orthographic":
            data.type = "ORTHO"
            data.ortho_scale = spec["height"]
        else:
            data.type = "PERSP"
            data.angle_y = spec["fov"]
        cam = bpy.data.objects.new("probe", data)
        scene.collection.objects.link(cam)
        scene.camera = cam
        position = Vector(spec["position"])
        cam.location = position
        cam.rotation_mode = "QUATERNION"
        cam.rotation_quaternion = (Vector(spec["target"]) - position).to_track_quat("-Z", "Y")
        bpy.context.view_layer.update()
        uv, depth = [], []
        for p in spec["points"]:
            c = world_to_camera_view(scene, cam, Vector(p))
            uv.append([c.x * w, (1.0 - c.y) * h])
            depth.append(c.z)
        answers.append(
            {
                "uv": uv,
                "depth": depth,
                "camera_to_world": [list(row) for row in cam.matrix_world],
            }
        )
        bpy.data.objects.remove(cam)
    with open(sys.argv[2], "w") as fh:
        json.dump({"cameras": answers}, fh)


main()
