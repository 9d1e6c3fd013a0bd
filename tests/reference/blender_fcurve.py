"""Build F-curves in Blender and report their handles and values (runs inside Blender).

Run by ``tests/reference/blender.py``: ``argv[1]`` is the JSON payload, ``argv[2]`` the
answer file. Payload::

    {"curves": [{"keys": [{"time", "value", "interpolation", "easing",
                           "handle_left_type", "handle_right_type",
                           "handle_left", "handle_right", "back", "amplitude", "period"}],
                 "insert": false,            # true: keyframe_points.insert(time, value) only
                 "extrapolation": ["constant", "cycle"],
                 "smoothing": "cont_accel",  # or "none"; null keeps Blender's default
                 "times": [...]}]}

Names are animkit's (lower case); they map onto Blender's enums here. With ``insert``
the keys are inserted the way a user or a script inserts them, with Blender's defaults
(no other field is used), so the answer also tells what those defaults are. Otherwise
the keys are added with ``keyframe_points.add`` and every field is set, the left handles
selected, and ``fcurve.update()`` sorts the keys and recalculates the handles.

Answer: ``{"version": "5.0.1", "curves": [{"handle_left": [[t, v], ...], "handle_right":
..., "handle_left_type": [...], "handle_right_type": [...], "interpolation": [...],
"easing": [...], "back": [...], "amplitude": [...], "period": [...],
"auto_smoothing": "CONT_ACCEL", "values": [...]}]}``.
"""

from __future__ import annotations

import json
import sys

import bpy  # type: ignore[import-not-found]
from bpy_extras import anim_utils  # type: ignore[import-not-found]

EASING = {"auto": "AUTO", "in": "EASE_IN", "out": "EASE_OUT", "in_out": "EASE_IN_OUT"}
CYCLES = {
    "constant": "NONE",
    "linear": "NONE",
    "cycle": "REPEAT",
    "cycle_offset": "REPEAT_OFFSET",
    "mirror": "MIRROR",
}


def channelbag():  # type: ignore[no-untyped-def]
    """A channelbag of a layered action (Blender 4.4+) bound to a fresh empty object."""
    obj = bpy.data.objects.new("animkit_reference", None)
    bpy.context.scene.collection.objects.link(obj)
    action = bpy.data.actions.new("animkit_reference")
    obj.animation_data_create()
    obj.animation_data.action = action
    slot = action.slots.new(id_type="OBJECT", name="animkit_reference")
    obj.animation_data.action_slot = slot
    return anim_utils.action_ensure_channelbag_for_slot(action, slot)


def build(bag, index: int, spec: dict):  # type: ignore[no-untyped-def]
    fc = bag.fcurves.new(f'["curve_{index}"]', index=0)
    if spec.get("smoothing") is not None:
        fc.auto_smoothing = spec["smoothing"].upper()
    before, after = spec.get("extrapolation", ["constant", "constant"])
    fc.extrapolation = "LINEAR" if "linear" in (before, after) else "CONSTANT"
    if CYCLES[before] != "NONE" or CYCLES[after] != "NONE":
        mod = fc.modifiers.new("CYCLES")
        mod.mode_before = CYCLES[before]
        mod.mode_after = CYCLES[after]
        mod.cycles_before = mod.cycles_after = 0  # infinite
    keys = spec["keys"]
    if spec.get("insert"):
        for key in keys:
            fc.keyframe_points.insert(key["time"], key["value"])
        return fc
    points = fc.keyframe_points
    points.add(len(keys))
    for kp, key in zip(points, keys, strict=True):
        kp.co = (key["time"], key["value"])
        kp.interpolation = key["interpolation"].upper()
        kp.easing = EASING[key["easing"]]
        kp.back = key["back"]
        kp.amplitude = key["amplitude"]
        kp.period = key["period"]
        kp.handle_left_type = key["handle_left_type"].upper()
        kp.handle_right_type = key["handle_right_type"].upper()
        t, v = key["time"], key["value"]
        kp.handle_left = key["handle_left"] or (t - 1.0, v)
        kp.handle_right = key["handle_right"] or (t + 1.0, v)
        kp.select_control_point = True
        kp.select_left_handle = True
        kp.select_right_handle = True
    fc.update()
    return fc


def report(fc, times: list[float]) -> dict:  # type: ignore[no-untyped-def]
    kps = list(fc.keyframe_points)
    return {
        "time": [kp.co[0] for kp in kps],
        "value": [kp.co[1] for kp in kps],
        "handle_left": [list(kp.handle_left) for kp in kps],
        "handle_right": [list(kp.handle_right) for kp in kps],
        "handle_left_type": [kp.handle_left_type.lower() for kp in kps],
        "handle_right_type": [kp.handle_right_type.lower() for kp in kps],
        "interpolation": [kp.interpolation.lower() for kp in kps],
        "easing": [kp.easing for kp in kps],
        "back": [kp.back for kp in kps],
        "amplitude": [kp.amplitude for kp in kps],
        "period": [kp.period for kp in kps],
        "auto_smoothing": fc.auto_smoothing,
        "extrapolation": fc.extrapolation,
        "values": [fc.evaluate(t) for t in times],
    }


def main() -> None:
    with open(sys.argv[1]) as f:
        payload = json.load(f)
    bag = channelbag()
    answers = []
    for i, spec in enumerate(payload["curves"]):
        fc = build(bag, i, spec)
        answers.append(report(fc, spec["times"]))
    with open(sys.argv[2], "w") as f:
        json.dump({"version": bpy.app.version_string, "curves": answers}, f)


main()
