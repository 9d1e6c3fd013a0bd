"""Planning glTF animation tracks: which node properties keep their curves exactly (STEP,
LINEAR, CUBICSPLINE) and which are sampled at the frame rate, for motions, skeletons whose
parameters follow channels, and scene objects (see :mod:`animkit.io._gltf_export`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from animkit.errors import InputError
from animkit.io._gltf_files import MAX_FRAMES
from animkit.rotations import continuous_signs, quat_from_matrix
from animkit.skeleton import Mimic, Skeleton
from animkit.typing import FloatArray

__all__ = [
    "Source",
    "TimeRange",
    "Track",
    "classify",
    "decompose",
    "distinct_f32",
    "export_grid",
    "frame_grid",
    "joint_structure",
    "motion_tracks",
    "one_sided",
    "skeleton_tracks",
    "source_keys",
]

Interpolation = Literal["STEP", "LINEAR", "CUBICSPLINE"]
Path_ = Literal["translation", "rotation", "scale"]
TimeRange = tuple[float, float] | None
"""An export's time range (start, end), seconds; None: the single frame at 0."""

_HERMITE_KINDS = frozenset(
    {"hermite", "cubic_spline", "catmull_rom", "cardinal", "kochanek_bartels", "monotone"}
)
_MAX_SLERP_STEP = 0.5 * math.pi  # radians: LINEAR rotation keys closer than this slerp right


@dataclass
class Track:
    """One animated property of one node.

    Attributes:
        node: node index.
        path: "translation", "rotation" (quaternions w, x, y, z) or "scale".
        interpolation: glTF sampler interpolation.
        times: key times (K,), seconds, strictly increasing, >= 0.
        values: (K, D) values at the keys.
        tangents: the (in, out) slopes (K, D) per second (CUBICSPLINE only).
    """

    node: int
    path: Path_
    interpolation: Interpolation
    times: FloatArray
    values: FloatArray
    tangents: tuple[FloatArray, FloatArray] | None = None

    def scaled(self, factor: float) -> Track:
        """This track with its values and tangents times ``factor`` (lengths, scales)."""
        tangents = self.tangents
        if tangents is not None:
            tangents = (tangents[0] * factor, tangents[1] * factor)
        return replace(self, values=self.values * factor, tangents=tangents)


def frame_grid(start: float, end: float, fps: float) -> FloatArray:
    """Times from ``start`` to ``end`` (seconds) at ``fps``; ``end`` is always included.
    More than :data:`MAX_FRAMES` frames are refused (InputError) before any is made."""
    if not (span := (end - start) * fps) < MAX_FRAMES:
        at = f"sampling {start:g}..{end:g} s at {fps:g} fps: {span + 1:.4g} frames"
        raise InputError(f"{at}, more than the limit of {MAX_FRAMES} frames")
    n = max(math.ceil(span - 1e-6), 0)
    times = start + np.arange(n + 1, dtype=np.float64) / fps
    times[-1] = max(end, start) if n > 0 else start
    return times


def export_grid(fps: float, time_range: TimeRange) -> FloatArray:
    """The frame times of an export's ``time_range`` at ``fps`` (:func:`frame_grid`)."""
    start, end = time_range if time_range is not None else (0.0, 0.0)
    return frame_grid(start, end, fps)


# ------------------------------------------------------------------ skeleton structure
@dataclass(frozen=True)
class JointStructure:
    """Which parameters move a joint's translation and rotation.

    Attributes:
        translation: parameter indices that move the joint's local translation (its
            translations, and rotations applied before a translation).
        rotation: parameter indices that move its local rotation.
        single_axis: parameter index -> |angle per unit of the parameter| when it drives
            exactly one "rotate" primitive of the joint (a rotation about a fixed axis,
            affine in the parameter).
    """

    translation: frozenset[int]
    rotation: frozenset[int]
    single_axis: Mapping[int, float] = field(default_factory=dict)


def joint_structure(sk: Skeleton, j: int) -> JointStructure:
    """The :class:`JointStructure` of joint ``j`` of ``sk``."""
    jt = sk.joints[j]
    start = sk.param_slice(j).start
    prims: list[tuple[str, list[int]]] = []
    gain: dict[int, float] = {}
    for prim in jt.primitives:
        if prim.kind == "exp":
            prims.append(("exp", [start + prim.param + k for k in range(3)]))
        elif isinstance(jt, Mimic):
            master = sk.param_index(jt.master[prim.param])
            prims.append((prim.kind, [master]))
            gain[master] = abs(jt.multiplier[prim.param])
        else:
            prims.append((prim.kind, [start + prim.param]))
    last_translate = max((i for i, (k, _) in enumerate(prims) if k == "translate"), default=-1)
    translation: set[int] = set()
    rotation: set[int] = set()
    count: dict[int, int] = {}
    for i, (kind, params) in enumerate(prims):
        if kind == "translate":
            translation.update(params)
            continue
        rotation.update(params)
        if i < last_translate:
            translation.update(params)
        for p in params:
            count[p] = count.get(p, 0) + (1 if kind == "rotate" else 100)
    single = {p: gain.get(p, 1.0) for p, c in count.items() if c == 1}
    return JointStructure(frozenset(translation), frozenset(rotation), single)


def decompose(local: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Translations (..., 3) and unit quaternions (..., 4) of rigid transforms (..., 4, 4)."""
    return local[..., :3, 3].copy(), quat_from_matrix(local[..., :3, :3])


def motion_tracks(
    sk: Skeleton, params: FloatArray, times: FloatArray, nodes: Sequence[int]
) -> list[Track]:
    """LINEAR tracks of every moving joint's local translation and rotation, one key per
    frame (``params`` (F, P) at ``times`` (F,)); ``nodes[j]`` is joint j's node."""
    local = sk.local_transforms(params)  # (F, J, 4, 4)
    tracks: list[Track] = []
    for j in range(sk.num_joints):
        s = joint_structure(sk, j)
        if s.translation:
            tracks.append(Track(nodes[j], "translation", "LINEAR", times, local[:, j, :3, 3]))
        if s.rotation:
            q = continuous_signs(quat_from_matrix(local[:, j, :3, :3]))
            tracks.append(Track(nodes[j], "rotation", "LINEAR", times, q))
    return tracks


# ------------------------------------------------------------------ exact curve tracks
@dataclass(frozen=True)
class Source:
    """How one parameter varies: its class and, for curves, key times and the curve."""

    kind: Literal["const", "step", "linear", "cubic", "other"]
    channel: Any
    times: FloatArray | None = None


def classify(channel: Any, time_range: tuple[float, float]) -> Source:
    from animkit.channels.protocol import Constant
    from animkit.curves import PiecewiseCubic

    if isinstance(channel, Constant):
        return Source("const", channel)
    fcurve_cls: Any = None
    try:
        from animkit.curves.fcurve import FCurve

        fcurve_cls = FCurve
    except ImportError:  # pragma: no cover - the F-curve module is optional
        pass
    if isinstance(channel, PiecewiseCubic):
        kind = channel.kind
        times = channel.times
    elif fcurve_cls is not None and isinstance(channel, fcurve_cls) and channel.is_scalar:
        ipo = {k.interpolation for k in channel.keys[:-1]}
        kind = "step" if ipo <= {"constant"} else "linear" if ipo == {"linear"} else "other"
        times = channel.times
    else:
        return Source("other", channel)
    if times.shape[0] == 1:
        return Source("const", channel)
    covers = times[0] <= time_range[0] and times[-1] >= time_range[1]
    if channel.extrapolation != ("constant", "constant") and not covers:
        return Source("other", channel)
    if kind == "step":
        return Source("step", channel, times)
    if kind == "linear":
        return Source("linear", channel, times)
    if kind in _HERMITE_KINDS and isinstance(channel, PiecewiseCubic):
        return Source("cubic", channel, times)
    return Source("other", channel, times)


def source_keys(source: Source) -> FloatArray:
    assert source.times is not None
    return source.times


def one_sided(source: Source, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Left and right slopes (per second) of a curve at times ``t`` (K,)."""
    c = source.channel
    keys = source.times
    assert keys is not None
    right = np.asarray(c.derivative(t, 1), dtype=np.float64)
    left = right.copy()
    at_key = np.isin(t, keys)
    if at_key.any():
        index = np.searchsorted(keys, t[at_key])
        left[at_key] = np.asarray(c.in_tangents)[index]
        right[at_key] = np.asarray(c.out_tangents)[index]
    outside_left = t < keys[0]
    outside_right = t > keys[-1]
    left[outside_left | outside_right] = 0.0
    right[outside_left | outside_right] = 0.0
    left[t == keys[0]] = 0.0
    right[t == keys[-1]] = 0.0
    return left, right


def subdivide_linear(times: FloatArray, angles: FloatArray) -> FloatArray:
    """Times with extra keys wherever a segment turns by more than a quarter turn."""
    steps = np.ceil(np.abs(np.diff(angles)) / _MAX_SLERP_STEP).astype(np.int64)
    if not (steps > 1).any():
        return times
    pieces = [times[:1]]
    for k, n in enumerate(steps):
        n = max(int(n), 1)
        pieces.append(times[k] + (times[k + 1] - times[k]) * np.arange(1, n + 1) / n)
    out = np.concatenate(pieces)
    out[-1] = times[-1]
    return out


def distinct_f32(times: FloatArray) -> bool:
    t32 = times.astype(np.float32)
    return bool(np.all(np.diff(t32) > 0))


def skeleton_tracks(
    sk: Skeleton,
    channels: Mapping[int, Any],
    base: FloatArray,
    nodes: Sequence[int],
    time_range: tuple[float, float],
    fps: float,
) -> tuple[list[Track], dict[str, int]]:
    """Tracks of a skeleton whose parameters follow channels.

    Args:
        sk: the skeleton.
        channels: parameter index -> channel (curves, expressions, anything with ``sample``).
        base: (P,) value of every parameter without a channel.
        nodes: node index of each joint.
        time_range: (start, end) seconds of the animation; start >= 0.
        fps: frame rate of the properties that must be sampled.

    Returns:
        The tracks and a count of tracks per interpolation kind ("STEP", "LINEAR",
        "CUBICSPLINE", "sampled").
    """
    sources = {p: classify(ch, time_range) for p, ch in channels.items()}
    varying = {p for p, s in sources.items() if s.kind != "const"}
    grid = frame_grid(time_range[0], time_range[1], fps)

    def params_at(t: FloatArray) -> FloatArray:
        out = np.broadcast_to(base, (t.shape[0], base.shape[0])).copy()
        for p, ch in channels.items():
            out[:, p] = np.asarray(ch.sample(t), dtype=np.float64).reshape(t.shape[0])
        return out

    def rates_at(t: FloatArray, params: Sequence[int]) -> tuple[FloatArray, FloatArray]:
        left = np.zeros((t.shape[0], base.shape[0]))
        right = np.zeros((t.shape[0], base.shape[0]))
        for p in params:
            left[:, p], right[:, p] = one_sided(sources[p], t)
        return left, right

    tracks: list[Track] = []
    counts = {"STEP": 0, "LINEAR": 0, "CUBICSPLINE": 0, "sampled": 0}
    sampled_local: FloatArray | None = None

    def sampled(j: int) -> FloatArray:
        nonlocal sampled_local
        if sampled_local is None:
            sampled_local = sk.local_transforms(params_at(grid))
        return sampled_local[:, j]

    for j in range(sk.num_joints):
        s = joint_structure(sk, j)
        for path in ("translation", "rotation"):
            affecting = s.translation if path == "translation" else s.rotation
            moving = sorted(affecting & varying)
            if not moving:
                continue
            kinds = {sources[p].kind for p in moving}
            plan: str = "sampled"
            if "other" not in kinds:
                merged = np.unique(np.concatenate([source_keys(sources[p]) for p in moving]))
                rotating = bool(s.rotation & set(moving)) if path == "translation" else True
                if kinds == {"step"}:
                    plan = "STEP"
                elif path == "translation" and not rotating and kinds <= {"linear", "cubic"}:
                    plan = "LINEAR" if kinds == {"linear"} else "CUBICSPLINE"
                elif (
                    path == "rotation"
                    and kinds == {"linear"}
                    and len(moving) == 1
                    and moving[0] in s.single_axis
                ):
                    plan = "LINEAR"
                    angle = params_at(merged)[:, moving[0]] * s.single_axis[moving[0]]
                    merged = subdivide_linear(merged, angle)
                if plan != "sampled" and (merged[0] < 0.0 or not distinct_f32(merged)):
                    plan = "sampled"
            if plan == "sampled":
                local = sampled(j)
                times = grid
            else:
                local = sk.local_transforms(params_at(merged))[:, j]
                times = merged
            counts[plan] += 1
            interp: Interpolation = "LINEAR" if plan == "sampled" else plan  # type: ignore[assignment]
            if path == "rotation":
                q = continuous_signs(quat_from_matrix(local[:, :3, :3]))
                tracks.append(Track(nodes[j], "rotation", interp, times, q))
                continue
            translation = local[:, :3, 3].copy()
            if interp != "CUBICSPLINE":
                tracks.append(Track(nodes[j], "translation", interp, times, translation))
                continue
            # translation is affine in the moving parameters: slope = M @ dp/dt, with M read
            # from unit steps of each parameter about the pose at the keys
            p_keys = params_at(times)
            left, right = rates_at(times, moving)
            m = np.empty((times.shape[0], 3, len(moving)))
            for i, p in enumerate(moving):
                bumped = p_keys.copy()
                bumped[:, p] += 1.0
                m[:, :, i] = sk.local_transforms(bumped)[:, j, :3, 3] - translation
            cols = np.array(moving)
            t_in = np.einsum("kdi,ki->kd", m, left[:, cols])
            t_out = np.einsum("kdi,ki->kd", m, right[:, cols])
            tracks.append(
                Track(nodes[j], "translation", "CUBICSPLINE", times, translation, (t_in, t_out))
            )
    return tracks, counts
