"""``animkit info``: the cameras of a scene or a glTF file, and the glTF nodes' parents."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["gltf_lines", "scene_camera_lines"]


def _clipping(near: float, far: float | None) -> str:
    return f"clipping {near:g}..{'infinity' if far is None else f'{far:g}'}"


def scene_camera_lines(camera: Any) -> list[str]:
    """The line of a scene's camera (:class:`animkit.io.scene.CameraSettings` or None)."""
    if camera is None:
        return ["  camera: none (framed to fit what moves)"]
    if camera.projection == "orthographic":
        view = "orthographic, view height " + (
            "fitted" if camera.height is None else f"{camera.height:g}"
        )
    else:
        view = f"perspective, fov {math.degrees(camera.fov):g} deg"
    animated = f"animated ({', '.join(camera.animated)})" if camera.animated else "still"
    return [f"  camera: {view}, {_clipping(camera.near, None)}, {animated}"]


def _camera_line(anim: Any, k: int, cam: Any) -> str:
    parents = anim.node_parents
    if cam.projection == "orthographic":
        view = f"orthographic, half size {cam.xmag:g} x {cam.ymag:g}"
    else:
        view = f"perspective, yfov {math.degrees(cam.yfov):g} deg"
        if cam.aspect is not None:
            view += f", aspect {cam.aspect:g}"
    moving = []  # the camera's node or an ancestor is driven, or its field of view
    n = cam.node
    while n >= 0:
        if n in anim.animated_nodes:
            moving.append("its node" if n == cam.node else f"parent {anim.node_names[n]}")
        n = parents[n]
    if cam.yfov_times is not None:
        moving.append("fov")
    animated = f"animated ({', '.join(moving)})" if moving else "still"
    return (
        f"  camera {k} {cam.name!r} on node {anim.node_names[cam.node]}: {view}, "
        f"{_clipping(cam.znear, cam.zfar)}, {animated}"
    )


def gltf_lines(anim: Any) -> list[str]:
    """Lines for a loaded glTF file (:class:`animkit.io.GLTFAnimation`): its cameras, then
    the parent of every node that is not a joint of the skeleton (objects, cameras)."""
    lines = [_camera_line(anim, k, cam) for k, cam in enumerate(anim.cameras)]
    if not anim.cameras:
        lines.append("  cameras: none")
    joints = set(anim.joint_nodes)
    names, parents = anim.node_names, anim.node_parents
    others = [n for n in range(len(names)) if n not in joints]
    if others:
        lines.append(f"  nodes outside the skeleton: {len(others)}")
    for n in others:
        parent = parents[n]
        where = f"parent {names[parent]}" if parent >= 0 else "a root"
        still = "" if n in anim.animated_nodes else ", still"
        lines.append(f"    {names[n]}: {where}{still}")
    return lines
