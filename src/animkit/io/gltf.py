"""glTF 2.0 in and out: :func:`save_gltf` and :func:`load_gltf`.

Export (``.glb``: binary container; ``.gltf``: JSON with the data embedded)::

    ak.io.save_gltf("walk.glb", ak.io.load_bvh("walk.bvh"))                  # a Motion
    ak.io.save_gltf("arm.glb", SkeletonAnimation(arm, {"joint1.angle": curve}, "arm"))
    ak.io.save_gltf("shot.gltf", scene)                                      # a scene

A skeleton becomes a node per joint (its rest translation and rotation as the node's TRS, in
the skeleton's length unit), a skin whose inverse bind matrices are those of the bind pose
(the rest pose), and a mesh of octahedral bones, each bound rigidly to its parent joint, so
that any viewer shows the figure. Scene objects become mesh nodes.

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
exactly, and :meth:`GLTFAnimation.motion`, the animation sampled at a frame rate.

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
from numpy.typing import ArrayLike, NDArray

from animkit._files import atomic_path
from animkit.errors import InputError
from animkit.io import _gltf_import as imp
from animkit.io._gltf_export import Exporter, check_start, motion_tracks, skeleton_tracks
from animkit.io._gltf_files import MAX_FRAMES, MAX_VALUES
from animkit.rotations import euler_from_quat, matrix_from_quat, quat_from_matrix
from animkit.skeleton import Channels, Fixed, JointType, Motion, Skeleton, SkeletonBuilder
from animkit.skeleton.frames import up_to_y, with_frame

if TYPE_CHECKING:
    from animkit.channels import Clip

__all__ = ["GLTFAnimation", "SkeletonAnimation", "load_gltf", "save_gltf"]

FloatArray = NDArray[np.float64]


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
    """

    skeleton: Skeleton
    channels: Mapping[str, Any] = field(default_factory=dict)
    name: str = "skeleton"
    to_world: Any = None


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


def _positive(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise InputError(f"{what}: expected a positive number, found {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{what}: expected a positive number, found {value!r}")
    return v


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
        anim.name, anim.skeleton, base, np.asarray(anim.skeleton.rest), bones, to_world
    )
    tracks, counts = skeleton_tracks(anim.skeleton, bound, base, nodes, time_range, fps)
    ex.tracks.extend(tracks)
    return counts


def _add_motion(ex: Exporter, motion: Motion, name: str, bones: bool, to_world: Any = None) -> None:
    sk = motion.skeleton
    params = np.asarray(motion.params, dtype=np.float64)
    if params.ndim != 2 or params.shape[1] != sk.dof or params.shape[0] < 1:
        raise InputError(f"motion.params: expected shape (F, {sk.dof}), found {params.shape}")
    if not np.isfinite(params).all():
        frame = int(np.argwhere(~np.isfinite(params))[0, 0])
        raise InputError(f"motion.params[{frame}]: expected finite numbers")
    _positive(motion.frame_time, "motion.frame_time")
    check_start(float(motion.start_time), "motion.start_time")
    nodes = ex.add_skeleton(name, sk, np.asarray(sk.rest), np.asarray(sk.rest), bones, to_world)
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
        scale: multiplies the figures' lengths (0.01: centimetres shown as metres).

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
    rate = _positive(fps, "fps") if fps is not None else (scene_fps or 30.0)
    if time_range is not None:
        t0, t1 = (float(v) for v in time_range)
        if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0):
            raise InputError(
                f"time_range: expected (start, end) with end >= start, found {time_range!r}"
            )
        time_range = (t0, t1)
        check_start(t0, "time_range" if scene_fps is None else "the scene's frame_range")
    factor = _positive(scale, "scale")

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
                _add_motion(ex, item, name, bones, place(item.skeleton))
            elif isinstance(item, SkeletonAnimation):
                _add_animation(ex, item, rate, time_range, bones, place)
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
        try:
            data = ex.encode(suffix == ".glb", animation or stem, extras)
        except InputError as exc:
            raise InputError(f"{target}: {exc}") from None
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)


# ================================================================================ import
_POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")


def _joint_layout(
    node: imp.Node, translates: bool, rotates: bool, order: str
) -> tuple[list[str], str]:
    """The BVH-style channel list of an imported joint and its rotation order."""
    hint = node.extras.get("channels")
    if isinstance(hint, list) and all(isinstance(c, str) for c in hint):
        pos = [c for c in hint if c in _POSITION_CHANNELS]
        rot = [c for c in hint if c not in _POSITION_CHANNELS]
        letters = "".join(c[:1] for c in rot)
        good = (
            hint == pos + rot
            and len(pos) in (0, 3)
            and sorted(letters) == ["X", "Y", "Z"]
            and all(c[1:] == "rotation" for c in rot)
        )
        if good and (len(pos) == 3 or not translates):
            return list(hint), letters
    channels: list[str] = list(_POSITION_CHANNELS) if translates else []
    if rotates:
        channels += [f"{c}rotation" for c in order]
    return channels, order


@dataclass(frozen=True)
class _JointPlan:
    node: int
    name: str
    parent: int  # node index or -1
    channels: tuple[str, ...]
    order: str
    offset: FloatArray  # (4, 4)


_NO_SCALE = imp.Track(-1, "scale", "STEP", np.zeros(1), np.ones((1, 3)), None, None, "")


class GLTFAnimation:
    """One animation of a glTF file with the nodes it moves (see :func:`load_gltf`).

    Attributes:
        name: the animation's name.
        skeleton: the figure: one joint per skin joint and animated node (and their
            ancestors), named after the nodes. A joint whose translation is animated has
            position parameters ``<joint>.tx/.ty/.tz`` (its offset is then a rotation only);
            one whose rotation is animated or not the identity at rest, Euler angles in the
            joint's BVH channel order when the file says it (files from animkit do) or
            ``euler_order``; other joints are Fixed at their rest translation.
        clip: the file's channels as curves, exactly: paths ``objects/<node>/position``,
            ``.../rotation`` (w, x, y, z) and ``.../scale``; STEP channels are step curves,
            LINEAR ones linear curves (rotations: slerp), CUBICSPLINE ones Hermite curves
            with the file's in and out tangents (rotations normalized when sampled).
        node_names: the unique name of every node of the file, in file order.
        joint_nodes: (J,) node index of each skeleton joint.
        start_time, end_time: first and last key time, seconds.
        fps: the file's frame rate when animkit wrote it, else inferred from the key
            spacing (at least 24).
    """

    def __init__(self, scene: imp.Scene, path: str, euler_order: str) -> None:
        self._scene = scene
        rotations = np.array([n.rotation for n in scene.nodes]).reshape(-1, 4)
        self._rest_rot = matrix_from_quat(rotations)  # (N, 3, 3) of every node, at once
        self._path = path
        self.name = scene.animation
        self.node_names = tuple(n.name for n in scene.nodes)
        self._by_node: dict[int, dict[str, imp.Track]] = {}
        for tr in scene.tracks:
            self._by_node.setdefault(tr.node, {})[tr.path] = tr
        self.start_time = min(float(tr.times[0]) for tr in scene.tracks)
        self.end_time = max(float(tr.times[-1]) for tr in scene.tracks)
        self.fps = self._frame_rate()
        self._plans = self._plan(euler_order)
        self.joint_nodes = tuple(p.node for p in self._plans)
        self.skeleton = self._build()
        self._clip: Clip | None = None

    def __repr__(self) -> str:
        return (
            f"GLTFAnimation({self.name!r}, {len(self.node_names)} nodes, "
            f"{self.skeleton.num_joints} joints, {self.start_time:g}..{self.end_time:g} s)"
        )

    # ----------------------------------------------------------------------- building
    def _frame_rate(self) -> float:
        extras = self._scene.extras
        ft = extras.get("frame_time")
        if isinstance(ft, int | float) and not isinstance(ft, bool) and ft > 0:
            rate = 1.0 / float(ft)
            if math.isfinite(rate):
                return rate
        longest = max(self._scene.tracks, key=lambda tr: tr.times.shape[0])
        if longest.times.shape[0] < 2:
            return 30.0
        fps = 1.0 / float(np.median(np.diff(longest.times)))
        if not math.isfinite(fps):
            return 30.0
        if abs(fps - round(fps)) < 1e-3 * fps:
            fps = float(round(fps))
        return fps if fps >= 24.0 else 30.0

    def _plan(self, euler_order: str) -> list[_JointPlan]:
        nodes = self._scene.nodes
        wanted: set[int] = set()
        for joints in self._scene.skins:
            wanted.update(joints)
        scales = np.array([node.scale for node in nodes]).reshape(-1, 3)
        rest_scales = np.abs(scales - 1.0).max(axis=1, initial=0.0) > 1e-6  # (N,), at once
        turned = np.abs(self._rest_rot - np.eye(3)).max(axis=(1, 2), initial=0.0) > 1e-12
        scaling = set(np.flatnonzero(rest_scales).tolist()) | {
            n
            for n, props in self._by_node.items()
            if np.abs(props.get("scale", _NO_SCALE).values - 1.0).max() > 1e-6
        }

        under_scale = [False] * len(nodes)  # the node or an ancestor scales
        for n in self._scene.order:  # parents first
            parent = nodes[n].parent
            under_scale[n] = n in scaling or (parent >= 0 and under_scale[parent])
        for n in self._by_node:
            if n not in wanted and not under_scale[n]:
                wanted.add(n)  # scaling objects stay in the clip, out of the rigid skeleton
        closed: set[int] = set()
        for n in wanted:
            k = n
            while k >= 0 and k not in closed:
                closed.add(k)
                k = nodes[k].parent
        plans = []
        names: set[str] = set()
        for n in self._scene.order:
            if n not in closed:
                continue
            node = nodes[n]
            where = f"{self._path}: nodes[{n}] ({node.name!r})"
            if rest_scales[n]:
                raise InputError(
                    f"{where}.scale: {node.scale.tolist()}: a skeleton joint must not scale "
                    "(animkit skeletons are rigid)"
                )
            scale_track = self._by_node.get(n, {}).get("scale")
            if scale_track is not None and np.abs(scale_track.values - 1.0).max() > 1e-6:
                raise InputError(
                    f"{self._path}: {scale_track.where}: a skeleton joint's scale is animated; "
                    "animkit skeletons are rigid"
                )
            props = self._by_node.get(n, {})
            translates = "translation" in props
            rest_rot = self._rest_rot[n]
            # a joint that turns at rest gets rotation parameters too (constant ones when it
            # is not animated), so that its offset stays a translation, as BVH needs
            rotates = "rotation" in props or bool(turned[n])
            channels, order = _joint_layout(node, translates, rotates, euler_order)
            offset = np.eye(4)
            if not translates:
                offset[:3, 3] = node.translation
            if not rotates:
                offset[:3, :3] = rest_rot
            joint = node.extras.get("joint")
            name = joint if isinstance(joint, str) and joint and joint not in names else node.name
            while name in names:
                name = f"{name}.dup"
            names.add(name)
            plans.append(_JointPlan(n, name, node.parent, tuple(channels), order, offset))
        return plans

    def _build(self) -> Skeleton:
        b = SkeletonBuilder()
        name_of = {p.node: p.name for p in self._plans}
        for p in self._plans:
            jt: JointType = Channels(list(p.channels)) if p.channels else Fixed()
            rest = self._params_of(p, self._rest_local(p.node)[None])[0]
            b.add(
                p.name,
                jt,
                parent=name_of.get(p.parent),
                offset=p.offset,
                rest=rest if rest.size else None,
            )
        return with_frame(b.build(), up_axis="y", unit="m")  # glTF 2.0 section 3.4

    def _rest_local(self, n: int) -> FloatArray:
        node = self._scene.nodes[n]
        m = np.eye(4)
        m[:3, :3] = self._rest_rot[n] * node.scale
        m[:3, 3] = node.translation
        return m

    def _params_of(self, plan: _JointPlan, local: FloatArray) -> FloatArray:
        """Parameters (F, dof) of a joint whose local transforms are ``local`` (F, 4, 4)."""
        cols = []
        pos = [c for c in plan.channels if c in _POSITION_CHANNELS]
        for c in pos:
            cols.append(local[:, "XYZ".index(c[0]), 3])
        if len(plan.channels) > len(pos):
            q = quat_from_matrix(local[:, :3, :3])
            angles = euler_from_quat(q, plan.order)
            angles = np.unwrap(angles, axis=0)
            cols.extend(angles[:, i] for i in range(3))
        if not cols:
            return np.zeros((local.shape[0], 0))
        return np.stack(cols, axis=1)

    # ------------------------------------------------------------------------ sampling
    def node_local(self, t: ArrayLike, snap: float = 0.0) -> FloatArray:
        """Local (node_to_parent) transforms of every node at times ``t`` (N,), seconds:
        (N, num_nodes, 4, 4), scale included, as glTF interpolates the channels."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64)).ravel()
        nodes = self._scene.nodes
        out = np.empty((tt.shape[0], len(nodes), 4, 4))
        for n in range(len(nodes)):
            out[:, n] = self._local_of(n, tt, snap)
        return out

    def _local_of(self, n: int, tt: FloatArray, snap: float) -> FloatArray:
        """Local transforms (N, 4, 4) of node ``n`` at times ``tt`` (N,)."""
        node = self._scene.nodes[n]
        props = self._by_node.get(n, {})
        tr = imp.sample(props["translation"], tt, snap) if "translation" in props else None
        ro = imp.sample(props["rotation"], tt, snap) if "rotation" in props else None
        sc = imp.sample(props["scale"], tt, snap) if "scale" in props else None
        rot = matrix_from_quat(ro) if ro is not None else self._rest_rot[n]
        scale = sc if sc is not None else node.scale
        m = np.zeros((tt.shape[0], 4, 4))
        m[:, :3, :3] = rot * np.reshape(scale, (-1, 1, 3))
        m[:, :3, 3] = tr if tr is not None else node.translation
        m[:, 3, 3] = 1.0
        return m

    def node_to_world(self, t: ArrayLike) -> FloatArray:
        """World transforms of every node at times ``t`` (N,): (N, num_nodes, 4, 4)."""
        local = self.node_local(t)
        world = np.empty_like(local)
        for n in self._scene.order:
            parent = self._scene.nodes[n].parent
            world[:, n] = local[:, n] if parent < 0 else world[:, parent] @ local[:, n]
        return world

    def motion(self, fps: float | None = None) -> Motion:
        """The animation sampled from its first to its last key at ``fps`` (default
        :attr:`fps`): a :class:`~animkit.skeleton.Motion` of :attr:`skeleton`.

        Frame times within float32 precision of a key take the key's value exactly, so a
        file written from a Motion reads back to that Motion's poses.
        """
        rate = self.fps if fps is None else _positive(fps, "fps")
        frame_time = 1.0 / rate
        ft = self._scene.extras.get("frame_time")
        if fps is None and isinstance(ft, int | float) and not isinstance(ft, bool):
            frame_time = float(ft) if 0.0 < ft < math.inf else frame_time
        span = (self.end_time - self.start_time) / frame_time if frame_time > 0 else math.inf
        if not span < MAX_FRAMES:
            raise InputError(
                f"{self._path}: the animation runs from {self.start_time:g} to "
                f"{self.end_time:g} s: {span + 1:.4g} frames at {1.0 / frame_time:.6g} fps, "
                f"more than the limit of {MAX_FRAMES} frames"
            )
        n = max(round(span), 0)
        joints = max(len(self._plans), 1)
        if (n + 1) * joints > MAX_VALUES:
            raise InputError(
                f"{self._path}: {n + 1} frames of {joints} joints: {(n + 1) * joints} samples, "
                f"more than the limit of {MAX_VALUES}"
            )
        times = self.start_time + frame_time * np.arange(n + 1, dtype=np.float64)
        snap = 4.0 * float(np.spacing(np.float32(max(abs(self.end_time), 1.0))))
        cols = [self._params_of(p, self._local_of(p.node, times, snap)) for p in self._plans]
        params = np.concatenate(cols, axis=1) if cols else np.zeros((times.shape[0], 0))
        return Motion(self.skeleton, params, frame_time, self.start_time)

    @property
    def clip(self) -> Clip:
        """The channels as exact curves (see the class docstring)."""
        if self._clip is None:
            self._clip = self._make_clip()
        return self._clip

    def _make_clip(self) -> Clip:
        import animkit.io.scenefile.paths  # noqa: F401  (registers objects/<node>/... paths)
        from animkit.channels import Clip
        from animkit.curves import hermite, linear, slerp, step

        prop = {"translation": "position", "rotation": "rotation", "scale": "scale"}
        bindings: dict[str, Any] = {}
        for tr in self._scene.tracks:
            path = f"objects/{self.node_names[tr.node]}/{prop[tr.path]}"
            if tr.times.shape[0] == 1 or tr.interpolation == "STEP":
                curve = step(tr.times, tr.values)
            elif tr.interpolation == "LINEAR":
                curve = (
                    slerp(tr.times, tr.values)
                    if tr.path == "rotation"
                    else linear(tr.times, tr.values)
                )
            else:
                curve = hermite(
                    tr.times, tr.values, in_tangents=tr.in_tangents, out_tangents=tr.out_tangents
                )
            bindings[path] = curve
        return Clip(bindings)


def load_gltf(
    path: str | os.PathLike[str],
    *,
    animation: int | str | None = None,
    euler_order: str = "ZYX",
) -> GLTFAnimation:
    """Read one animation of a ``.gltf`` or ``.glb`` file with the nodes it moves.

    Args:
        path: the file (the container is recognized by its bytes).
        animation: which animation: an index, a name, or None for the first.
        euler_order: rotation order of the Euler parameters of animated joints that the
            file does not give one for (intrinsic, as BVH channels compose).

    Returns:
        A :class:`GLTFAnimation`: ``.skeleton``, ``.clip`` (exact curves), ``.motion(fps)``.

    Raises:
        FileFormatError: a file that is not glTF 2.0, has no animation, needs an extension,
            animates morph target weights or a node given by a matrix, points past its
            arrays or buffers, or lacks a buffer; the message names the file and the JSON
            path.
        InputError: a skeleton joint that scales (animkit skeletons are rigid).
        UnknownNameError: an animation name or index the file does not have.
    """
    from animkit.skeleton.joints import EULER_ORDERS

    if euler_order not in EULER_ORDERS[:6]:
        raise InputError(
            f"euler_order: expected one of {', '.join(EULER_ORDERS[:6])}, found {euler_order!r}"
        )
    name = os.fspath(path)
    scene = imp.read(name, animation)
    return GLTFAnimation(scene, name, euler_order)
