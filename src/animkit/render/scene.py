"""Rendering a scene file: objects, skeletons and the camera, frame by frame, to a video.

The scene (:class:`animkit.io.Scene`) is sampled once for all rendered times; each frame
then places the objects' meshes and the skeletons' poses and streams to the writer, so
memory does not grow with the frame count.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.render import shapes
from animkit.render._motion import motion_style
from animkit.render.camera import Camera
from animkit.render.image import ImagePlane, image_plane
from animkit.render.renderer import Ground, OnionSkin, Sky, render_frames
from animkit.render.shapes import Mesh, SkeletonPose
from animkit.render.writers import write_video
from animkit.typing import FloatArray

if TYPE_CHECKING:
    from animkit.io.scene import Scene

__all__ = ["render_scene", "scene_frames", "urdf_link_meshes"]


def _frame_selection(n: int, frames: slice | None) -> NDArray[np.intp]:
    idx = np.arange(n)[frames if frames is not None else slice(None)]
    if idx.size == 0:
        raise InputError(f"frames: {frames} selects none of the {n} rendered frames")
    return idx


def _link_meshes(entry: Any) -> list[tuple[int, Mesh]]:
    """:func:`urdf_link_meshes` of a scene skeleton loaded from a URDF; else empty."""
    if getattr(entry, "source", None) != "urdf" or getattr(entry, "file", None) is None:
        return []
    return urdf_link_meshes(entry.file, entry.skeleton)


def urdf_link_meshes(path: str | os.PathLike[str], skeleton: Any) -> list[tuple[int, Mesh]]:
    """(joint index, mesh in the joint's frame) of the URDF visual meshes at ``path``
    (:func:`animkit.io.load_urdf_visuals`) on the links of ``skeleton`` (its joint names);
    empty when none of the files is present."""
    from animkit.io.urdf_visual import load_urdf_visuals

    index = {n: j for j, n in enumerate(skeleton.names)}
    return [
        (index[v.link], Mesh(v.vertices, v.faces, v.color, normals=v.normals, name=v.link))
        for v in load_urdf_visuals(path)
        if v.link in index
    ]


def _kwargs(
    settings: Any, names: Sequence[str], given: Mapping[str, Callable[[Any], Any]]
) -> dict[str, Any]:
    """Keyword arguments from ``settings``: its attributes ``names`` as they are, and those of
    ``given`` that are set (not None), converted by their function."""
    out = {name: getattr(settings, name) for name in names}
    for name, convert in given.items():
        if getattr(settings, name) is not None:
            out[name] = convert(getattr(settings, name))
    return out


def scene_frames(
    scene: Scene, times: FloatArray
) -> tuple[Iterator[list[object]], Camera, dict[str, Any]]:
    """Drawables of every frame at ``times`` (N,) seconds, the camera, and render options.

    Returns an iterator of per-frame drawable lists (meshes placed in the world and
    skeleton poses), the (animated) :class:`Camera` and the keyword options for
    :func:`animkit.render.render_frames` taken from the scene's render settings.
    """
    poses = scene.sample(times)
    # objects: the shape built once, placed per frame
    placed: list[tuple[Mesh, FloatArray, NDArray[np.bool_] | None]] = []
    recolor: dict[int, FloatArray] = {}  # animated colours, by index into placed
    images: list[tuple[ImagePlane, FloatArray, NDArray[np.bool_] | None]] = []
    for name, obj in scene.objects.items():
        if obj.shape == "image":  # a cel: a textured plane, placed per frame
            dims = obj.dimensions
            plane = image_plane(dims["image"], dims["size"], alpha=dims["alpha"])
            vis = None
            if "visibility" in obj.paths:
                vis = np.asarray(poses[obj.paths["visibility"]]).reshape(times.shape) > 0.5
            images.append((plane, scene.object_to_world(name, poses), vis))
            continue
        builder = shapes.PRIMITIVES[obj.shape]
        kwargs = dict(obj.dimensions)
        if obj.color is not None:
            kwargs["color"] = tuple(obj.color)
        mesh = builder(**kwargs)
        if "color" in obj.paths:
            rgb = np.clip(np.asarray(poses[obj.paths["color"]]).reshape(-1, 3), 0.0, 1.0)
            if rgb.shape[0] == times.shape[0] and np.ptp(rgb, axis=0).max() > 0.0:
                recolor[len(placed)] = rgb
        matrices = scene.object_to_world(name, poses)
        visible = None
        if "visibility" in obj.paths:
            visible = np.asarray(poses[obj.paths["visibility"]]).reshape(times.shape) > 0.5
        elif not obj.visible:
            visible = np.zeros(times.shape, dtype=bool)
        placed.append((mesh, matrices, visible))
    # skeletons: joint positions at every time (IK solved where the scene asks for it)
    skeletons: list[tuple[FloatArray, NDArray[np.int64], Any]] = []
    for name, entry in scene.skeletons.items():
        sk = entry.skeleton
        if entry.ik:
            motion = scene.solve_ik(name)
            params = (
                np.stack(
                    [np.interp(times, motion.times, motion.params[:, k]) for k in range(sk.dof)],
                    axis=-1,
                )
                if sk.dof
                else np.zeros((times.shape[0], 0))
            )
        else:
            params = scene.skeleton_params(name, poses)
        joint_world = scene.joint_to_world(name, params, times)  # Y-up, following any parent
        link_meshes = _link_meshes(entry)
        if link_meshes:  # a URDF whose visual meshes are present: drawn instead of sticks
            placed.extend((mesh, joint_world[:, j], None) for j, mesh in link_meshes)
            continue
        positions = joint_world[..., :3, 3]
        skeletons.append((positions, np.asarray(sk.parents), motion_style(list(sk.names))))

    if scene.camera is not None:
        cf = scene.camera_frames(poses)
        camera = Camera(
            cf.position,
            target=cf.look_at,
            up=cf.up,
            fov=cf.fov,
            projection=cf.projection,  # type: ignore[arg-type]
            height=cf.height,
            near=cf.near,
        )
    else:
        points = [m[..., :3, 3].reshape(-1, 3) for _, m, _ in placed]
        points += [p.reshape(-1, 3) for p, _, _ in skeletons]
        points += [m[..., :3, 3].reshape(-1, 3) for _, m, _ in images]
        if not points:
            raise InputError("scene: nothing to render (no objects, no skeletons)")
        camera = Camera.fit(np.concatenate(points), scene.render.size)

    def frames() -> Iterator[list[object]]:
        for i in range(times.shape[0]):
            items: list[object] = []
            for k, (mesh, matrices, visible) in enumerate(placed):
                if visible is None or visible[i]:
                    m = mesh.transformed(matrices[i])
                    items.append(m.with_color(recolor[k][i]) if k in recolor else m)
            for positions, parents, style in skeletons:
                items.append(SkeletonPose(positions[i], parents, style))
            for plane, matrices, visible in images:
                if visible is None or visible[i]:
                    items.append(plane.placed(matrices[i]))
            yield items

    settings = scene.render
    options: dict[str, Any] = {"supersample": settings.supersample}
    g = settings.ground
    if g is None:
        options["ground"] = None
    else:
        colors = {"colors": lambda cs: tuple(tuple(c) for c in cs)}
        options["ground"] = Ground(**_kwargs(g, ("height", "kind", "tile", "shadow"), colors))
    if settings.background is not None:
        top, horizon = settings.background
        options["sky"] = Sky(top=tuple(top), horizon=tuple(horizon))
    if settings.onion_skin is not None:
        plain = ("before", "after", "step", "opacity")
        tints = {"tint_before": tuple, "tint_after": tuple}
        options["onion"] = OnionSkin(**_kwargs(settings.onion_skin, plain, tints))
    return frames(), camera, options


def render_scene(
    scene: Scene,
    path: str | os.PathLike[str] | None = None,
    *,
    size: tuple[int, int] | None = None,
    fps: float | None = None,
    frames: slice | None = None,
    progress: bool | None = None,
) -> Path:
    """Render ``scene`` to ``path`` (.mp4, .gif, or a folder of PNGs).

    Args:
        scene: a loaded scene (:func:`animkit.io.load_scene`).
        path: the output; default the scene's ``render.output``.
        size: (width, height) pixels; default the scene's render size.
        fps: frames per second of the output; default the scene's render rate.
        frames: which of the rendered frames (a slice of frame indices from the first).
        progress: show a progress bar (default: when stderr is a terminal).

    Returns:
        The path written. Nothing is left at ``path`` if rendering fails part-way.
    """
    out = path if path is not None else scene.render.output
    if out is None:
        raise InputError("render: no output given (-o OUT) and the scene has no render.output")
    rate = fps if fps is not None else (scene.render.fps or scene.fps)
    if not rate > 0:
        raise InputError(f"fps: expected a positive number, found {rate}")
    first, last = scene.frame_range
    start, stop = first / scene.fps, last / scene.fps
    n = int(np.floor((stop - start) * rate + 1e-9)) + 1
    times = start + np.arange(n, dtype=np.float64) / rate
    times = times[_frame_selection(n, frames)]
    dims = size if size is not None else scene.render.size
    drawables, camera, options = scene_frames(scene, times)
    images = render_frames(drawables, camera, dims, **options)
    return write_video(out, images, rate, total=int(times.shape[0]), progress=progress)
