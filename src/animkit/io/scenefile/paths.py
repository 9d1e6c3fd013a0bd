"""The scene files' clip paths, registered with :mod:`animkit.channels.clip` on import.

===============================================  ========  ==========================
path                                             value     default when not bound
===============================================  ========  ==========================
``objects/<name>/position``                      (3,)      (0, 0, 0)
``objects/<name>/rotation``                      (4,)      (1, 0, 0, 0): quaternion w x y z
``objects/<name>/scale``                         (3,)      (1, 1, 1)
``objects/<name>/color``                         (3,)      (1, 1, 1): RGB in [0, 1]
``objects/<name>/visibility``                    ()        1: visible when >= 0.5
``objects/<name>/stretch``                       (3, 3)    identity (squash and stretch)
``camera/position``, ``camera/look_at``          (3,)      (0, 0, 0)
``camera/fov``                                   ()        40 degrees (in radians)
``skeletons/<name>/<parameter>``                 ()        0, e.g. ``.../LeftKnee.x``
``skeletons/<name>/ik/<joint>/position``         (3,)      (0, 0, 0): an IK target
``skeletons/<name>/ik/<joint>/orientation``      (4,)      (1, 0, 0, 0)
``skeletons/<name>/ik/<joint>/pole``             (3,)      (0, 0, 0): an IK pole target
===============================================  ========  ==========================

One component of a vector property is bound by a suffix: ``.x .y .z`` (position, scale,
look_at, IK positions) or ``.r .g .b`` (color), e.g. ``objects/ball/position.y``.
Orientations (quaternions) are bound whole.

Importing this module is cheap (it needs only :mod:`animkit.channels`); the scene loader,
the glTF reader and the demos import it before they make clips with these paths.
"""

from __future__ import annotations

import math

import numpy as np

from animkit.channels.clip import Property, Target, path_error, property_target, register_root

__all__ = ["CAMERA_PROPERTIES", "IK_PROPERTIES", "OBJECT_PROPERTIES", "ROOTS"]

OBJECT_PROPERTIES = {
    "position": Property("vector", (3,), "xyz", (0.0, 0.0, 0.0)),
    "rotation": Property("rotation", (4,), "", (1.0, 0.0, 0.0, 0.0)),
    "scale": Property("scale", (3,), "xyz", (1.0, 1.0, 1.0)),
    "color": Property("vector", (3,), "rgb", (1.0, 1.0, 1.0)),
    "visibility": Property("visibility", (), "", (1.0,)),
    "stretch": Property("matrix", (3, 3), "", tuple(np.eye(3).ravel())),
}
CAMERA_PROPERTIES = {
    "position": Property("vector", (3,), "xyz", (0.0, 0.0, 0.0)),
    "look_at": Property("vector", (3,), "xyz", (0.0, 0.0, 0.0)),
    "fov": Property("vector", (), "", (math.radians(40.0),)),
}
IK_PROPERTIES = {
    "position": Property("vector", (3,), "xyz", (0.0, 0.0, 0.0)),
    "orientation": Property("rotation", (4,), "", (1.0, 0.0, 0.0, 0.0)),
    "pole": Property("vector", (3,), "xyz", (0.0, 0.0, 0.0)),
}
#: The roots of the scene's paths.
ROOTS = ("objects", "camera", "skeletons")


def _objects(path: str, parts: list[str]) -> Target:
    if len(parts) != 3:
        raise path_error(path, "expected objects/<name>/<property>")
    return property_target(path, f"objects/{parts[1]}", parts[2], OBJECT_PROPERTIES)


def _camera(path: str, parts: list[str]) -> Target:
    if len(parts) != 2:
        raise path_error(path, "expected camera/<property>")
    return property_target(path, "camera", parts[1], CAMERA_PROPERTIES)


def _skeletons(path: str, parts: list[str]) -> Target:
    if len(parts) == 3:
        default = np.zeros(())
        default.setflags(write=False)
        return Target(path, path, "vector", (), None, default)
    if len(parts) == 5 and parts[2] == "ik":
        return property_target(path, "/".join(parts[:4]), parts[4], IK_PROPERTIES)
    raise path_error(
        path,
        "expected skeletons/<name>/<parameter> or skeletons/<name>/ik/<joint>/position|orientation",
    )


register_root("objects", _objects)
register_root("camera", _camera)
register_root("skeletons", _skeletons)
