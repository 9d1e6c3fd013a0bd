"""glTF 2.0 in and out: :func:`save_gltf` and :func:`load_gltf`.

Export (``.glb``: binary container; ``.gltf``: JSON with the data embedded)::

    ak.io.save_gltf("walk.glb", ak.io.load_bvh("walk.bvh"))                  # a Motion
    ak.io.save_gltf("arm.glb", SkeletonAnimation(arm, {"joint1.angle": curve}, "arm"))
    ak.io.save_gltf("shot.gltf", scene)                                      # a scene

A skeleton becomes a node per joint (its rest translation and rotation as the node's TRS, in
the skeleton's length unit), a skin whose inverse bind matrices are those of the bind pose
(the rest pose), and a mesh of octahedral bones, each bound rigidly to its parent joint, so
that any viewer shows the figure (or, for a URDF whose mesh files are present, its link
meshes on the link nodes: :func:`animkit.io.load_urdf_visuals`). Scene objects become mesh
nodes; an object with a parent (an object or a skeleton joint) is a child node of its
parent's, its local transform sampled at every frame, so animated parents carry it; the
scene camera is a node with a glTF camera (perspective ``yfov``, ``aspectRatio``,
``znear``, ``zfar``, or orthographic), its position and orientation sampled at every
frame; an IK target is an empty ``<skeleton>_<joint>_target`` (a child of the object it
follows); the scene's frame range and fps are in ``scenes[0].extras`` (``animkit``,
``frame_start``, ``frame_end``). ``scale=`` multiplies every length written, figures,
objects and camera alike (see :mod:`animkit.io._gltf_graph`).

How the animation is written (one glTF animation, one channel per moving node property):

- A :class:`~animkit.skeleton.Motion` (BVH, IK results) is data at the frame rate: every
  moving joint gets LINEAR samples of its local rotation and translation at every frame.
- A :class:`SkeletonAnimation` (parameters following curves) keeps its curves exactly where
  glTF can: a property moved only by step curves becomes a STEP channel; a translation moved
  by linear curves a LINEAR one, by Hermite-family cubics (hermite, cubic splines,
  Catmull-Rom, cardinal, Kochanek-Bartels, monotone) a CUBICSPLINE one (in-tangent, value,
  out-tangent per key, in units per second, as the specification scales them by the key
  interval); a rotation about one axis by a linear curve becomes LINEAR (keys added where
  one segment would turn by more than a quarter turn, so that slerp takes the same way).
  Keys of several curves moving one property are merged. Everything else (easings,
  Lagrange, expressions, several rotations of one joint, curves that extrapolate) is
  sampled at the frame rate, LINEAR.
- Quaternions are written (x, y, z, w), and neighbouring keys never differ in sign.
- Key times are float32 in glTF: a time later than 16,777,216 frame intervals loses its
  frame; values lose digits past float32 (about 7 significant).

Import (:func:`load_gltf`) reads the node hierarchy, the skins and one animation into a
:class:`GLTFAnimation`: a :class:`~animkit.skeleton.Skeleton` of the skin joints and
animated nodes, a :class:`~animkit.channels.Clip` whose curves are the file's channels
exactly, and :meth:`GLTFAnimation.motion`, the animation sampled at a frame rate; the
cameras (:class:`GLTFCamera`, :meth:`GLTFAnimation.camera_to_world`) and the scene's frame
range. ``up_axis=`` and ``scale=`` convert once as the file is read (recorded as
``sk.up_axis`` and ``sk.unit``). The file is read in bounded memory: a GLB's header and
chunk lengths are checked from its first bytes, the JSON's depth, value count and length
block by block before it is parsed (:mod:`animkit.io._gltf_json`); the node hierarchy is
processed once per node.

Bad or unsupported files are refused with a :class:`~animkit.errors.FileFormatError` that
names the file and the JSON path: ``walk.glb: animations[0].channels[3].sampler: index 9 out
of range (4 samplers)``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from animkit._files import atomic_path
from animkit.errors import InputError
from animkit.io._gltf_export import Exporter, check_start
from animkit.io._gltf_tracks import motion_tracks, skeleton_tracks
from animkit.skeleton import Motion, Skeleton
from animkit.skeleton.frames import up_to_y

if TYPE_CHECKING:
    pass

from animkit.io._gltf_load import GLTFAnimation, GLTFCamera, load_gltf, positive_number
from animkit.typing import FloatArray

__all__ = ["GLTFAnimation", "GLTFCamera", "SkeletonAnimation", "load_gltf", "save_gltf"]


# ================================================================================ export
@dataclass(frozen=True)
class SkeletonAnimation:
    """A skeleton whose parameters follow channels (a URDF robot or any figure animated by
    curves, expressions or constants).

    Attributes:
        skeleton: the figure.
        channels: parameter name -> channel: a curve, a channel (anything with
            ``sample(t)``), or a number. Parameters without a channel stay at
            ``skeleton.rest``. Radians and the skeleton's length unit.
        name: the name of the skeleton in the file (its skin and bone mesh).
        to_world: (4, 4) where the figure's own frame stands in the file's Y-up world (a
            rigid transform times a uniform scale), or None: its up axis turned to +Y
            (:func:`animkit.skeleton.frames.up_to_y`).
        visuals: the figure's meshes (:func:`animkit.io.load_urdf_visuals`), each written
            as a mesh on its link's node instead of the bone mesh; None or empty: bones.
    """

    skeleton: Skeleton
    channels: Mapping[str, Any] = field(default_factory=dict)
    name: str = "skeleton"
    to_world: Any = None
    visuals: Any = None


def _key_range(channels: Sequence[Any]) -> tuple[float, float] | None:
    starts, ends = [], []
    for ch in channels:
        times = getattr(ch, "times", None)
        if isinstance(times, np.ndarray) and times.ndim == 1 and times.size:
            starts.append(float(times[0]))
            ends.append(float(times[-1]))
    if not starts:
        return None
    return min(starts), max(ends)


def _bind_channels(anim: SkeletonAnimation) -> tuple[dict[int, Any], FloatArray]:
    from animkit.channels import as_channel, channel_shape
    from animkit.channels.protocol import Constant

    sk = anim.skeleton
    base = np.array(sk.rest, dtype=np.float64)
    bound: dict[int, Any] = {}
    for name, value in anim.channels.items():
        p = sk.param_index(name)
        ch = as_channel(value, f"channels[{name!r}]")
        if channel_shape(ch, f"channels[{name!r}]") != ():
            raise InputError(f"channels[{name!r}]: expected a scalar channel for a parameter")
        if isinstance(ch, Constant):
            base[p] = float(ch.value)
        bound[p] = ch
    return bound, base


def _add_animation(
    ex: Exporter,
    anim: SkeletonAnimation,
    fps: float,
    time_range: tuple[float, float] | None,
    bones: bool,
    place: Any = None,
    visuals: Any = (),
) -> dict[str, int]:
    if not isinstance(anim.skeleton, Skeleton):
        raise InputError(
            f"SkeletonAnimation.skeleton: expected a Skeleton, found {type(anim.skeleton).__name__}"
        )
    bound, base = _bind_channels(anim)
    if time_range is None:
        time_range = _key_range(list(bound.values()))
        if time_range is None:
            if any(True for _ in bound):
                raise InputError(
                    f"{anim.name}: time_range: needed, since no channel has keys to take it from"
                )
            time_range = (0.0, 0.0)
    check_start(time_range[0], f"{anim.name}: the animation")
    to_world = place(anim.skeleton, anim.to_world) if place is not None else anim.to_world
    nodes = ex.add_skeleton(
        anim.name,
        anim.skeleton,
        base,
        np.asarray(anim.skeleton.rest),
        bones,
        to_world,
        anim.visuals if anim.visuals else visuals,
    )
    tracks, counts = skeleton_tracks(anim.skeleton, bound, base, nodes, time_range, fps)
    ex.tracks.extend(tracks)
    return counts


def _add_motion(
    ex: Exporter,
    motion: Motion,
    name: str,
    bones: bool,
    to_world: Any = None,
    visuals: Any = (),
) -> None:
    sk = motion.skeleton
    params = np.asarray(motion.params, dtype=np.float64)
    if params.ndim != 2 or params.shape[1] != sk.dof or params.shape[0] < 1:
        raise InputError(f"motion.params: expected shape (F, {sk.dof}), found {params.shape}")
    if not np.isfinite(params).all():
        frame = int(np.argwhere(~np.isfinite(params))[0, 0])
        raise InputError(f"motion.params[{frame}]: expected finite numbers")
    positive_number(motion.frame_time, "motion.frame_time")
    check_start(float(motion.start_time), "motion.start_time")
    rest = np.asarray(sk.rest)
    nodes = ex.add_skeleton(name, sk, rest, rest, bones, to_world, visuals)
    ex.tracks.extend(motion_tracks(sk, params, motion.times, nodes))


def _scene_items(scene: Any) -> tuple[list[Any], float, tuple[float, float] | None]:
    """(items, fps, time range) of a scene from :func:`animkit.io.load_scene`."""
    from animkit.io._gltf_scene import scene_items

    return scene_items(scene)


def save_gltf(
    path: str | os.PathLike[str],
    source: Motion | SkeletonAnimation | Any | Sequence[Motion | SkeletonAnimation],
    *,
    fps: float | None = None,
    time_range: tuple[float, float] | None = None,
    animation: str | None = None,
    bones: bool = True,
    up_axis: str | None = None,
    scale: float = 1.0,
    visuals: Sequence[Any] | None = None,
    clips: Sequence[tuple[str, Any]] = (),
) -> None:
    """Write a motion, an animated skeleton, several of them, or a scene as glTF 2.0.

    glTF is Y-up (section 3.4): a figure whose own frame is not (a URDF's Z-up) stands
    under a ``<name>_frame`` node that turns it up, so it stands in any glTF viewer.

    The file is written to a temporary file beside ``path`` and renamed over it.

    Args:
        path: ``.glb`` (binary) or ``.gltf`` (JSON, buffer embedded as a data URI).
        source: a :class:`~animkit.skeleton.Motion`, a :class:`SkeletonAnimation`, a
            sequence of them (several skeletons in one file), or a scene from
            :func:`animkit.io.load_scene`.
        fps: frame rate of what must be sampled (not a Motion's own frames); default the
            scene's, else 30.
        time_range: (start, end) seconds to sample over; default the scene's frame range,
            else from the first to the last key of the channels. Start >= 0.
        animation: the glTF animation's name; default the file name's stem.
        bones: write the skin's bone mesh (default True).
        up_axis: the figures' up axis, overriding what each skeleton records
            (``sk.up_axis``); scenes place their skeletons themselves.
        scale: multiplies every length written: the figures', and a scene's objects and
            camera (0.01: centimetres shown as metres).
        visuals: URDF link meshes (:func:`animkit.io.load_urdf_visuals`) for the figures
            whose joints are those links (a SkeletonAnimation's own ``visuals`` first): a
            mesh on each link's node instead of the bone mesh.
        clips: further animations after the first, ``(name, source)`` each: a source
            with the same nodes as ``source`` (a scene with other layers playing,
            :func:`animkit.io.scenefile.variants.with_layers`), its tracks written as
            the animation ``name`` over the same node hierarchy; a property it holds
            still that moves in another animation, or rests elsewhere, gets a constant
            track.

    Raises:
        InputError: an unknown suffix, a parameter name the skeleton does not have (an
            UnknownNameError listing them), non-finite motion data, an animation that starts
            before 0 s, or a time range that cannot be found.
    """
    target = Path(os.fspath(path))
    suffix = target.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise InputError(f"{target}: expected a .glb or .gltf file name, found {suffix!r}")
    stem = target.stem or "animation"
    ex, extras = _export(source, stem, fps, time_range, bones, up_axis, scale, visuals)
    for k, (clip_name, clip) in enumerate(clips):
        other, _ = _export(clip, stem, fps, time_range, bones, up_axis, scale, visuals)
        if [n.name for n in other.nodes] != [n.name for n in ex.nodes]:
            raise InputError(f"clips[{k}] ({clip_name!r}): expected the nodes of the source")
        ex.add_clip(str(clip_name), other)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        try:
            data = ex.encode(suffix == ".glb", animation or stem, extras)
        except InputError as exc:
            raise InputError(f"{target}: {exc}") from None
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)


def _export(
    source: Any,
    stem: str,
    fps: float | None,
    time_range: tuple[float, float] | None,
    bones: bool,
    up_axis: str | None,
    scale: float,
    visuals: Sequence[Any] | None,
) -> tuple[Exporter, dict[str, Any]]:
    """The exporter holding ``source`` (nodes and tracks) and the animation's extras."""
    ex = Exporter()
    extras: dict[str, Any] = {}
    scene_fps: float | None = None
    if isinstance(source, Motion | SkeletonAnimation):
        items: list[Any] = [source]
    elif isinstance(source, Sequence) and not isinstance(source, str):
        items = list(source)
    else:
        items, scene_fps, scene_range = _scene_items(source)
        if time_range is None:
            time_range = scene_range
        first, last = (int(f) for f in source.frame_range)
        ex.scene_extras = {
            "animkit": {"frame_range": [first, last], "fps": float(source.fps)},
            "frame_start": first,
            "frame_end": last,
        }
    rate = positive_number(fps, "fps") if fps is not None else (scene_fps or 30.0)
    if time_range is not None:
        t0, t1 = (float(v) for v in time_range)
        if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0):
            raise InputError(
                f"time_range: expected (start, end) with end >= start, found {time_range!r}"
            )
        time_range = (t0, t1)
        check_start(t0, "time_range" if scene_fps is None else "the scene's frame_range")
    factor = positive_number(scale, "scale")
    ex.scale = factor

    def place(sk: Skeleton, given: Any = None) -> Any:
        if given is not None and up_axis is None:
            m = np.array(given, dtype=np.float64)
        else:
            m = up_to_y(sk.up_axis if up_axis is None else up_axis)
        m[:3, :] *= factor
        return m

    motions = [m for m in items if isinstance(m, Motion)]
    # values beyond float32 become inf on the way: refused by name when written, not warned
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k, item in enumerate(items):
            if isinstance(item, Motion):
                name = stem if len(motions) == 1 else f"{stem}_{k}"
                _add_motion(ex, item, name, bones, place(item.skeleton), visuals or ())
            elif isinstance(item, SkeletonAnimation):
                _add_animation(ex, item, rate, time_range, bones, place, visuals or ())
            elif hasattr(item, "add_to"):
                item.add_to(ex, rate, time_range, place)
            else:
                raise InputError(
                    f"source[{k}]: expected a Motion or a SkeletonAnimation, found "
                    f"{type(item).__name__}"
                )
        if motions and len(motions) == len(items):
            extras = {
                "frame_time": float(motions[0].frame_time),
                "fps": 1.0 / float(motions[0].frame_time),
            }
        else:
            extras = {"fps": rate, "frame_time": 1.0 / rate}
    return ex, extras
