"""Clips: channels bound to targets by path, sampled over a whole frame range at once.

A *path* names what a channel drives, ``root/...``; its first segment picks a resolver
that the layer defining those names registers with :func:`register_root` (the scene
files' names, ``objects/<name>/position``, ``camera/fov``, ``skeletons/<name>/<param>``
..., are registered by :mod:`animkit.io.scenefile.paths`). A resolver turns a path into
a :class:`Target`: its shape, how it blends (one of :data:`BLEND_KINDS`), its default value,
and, for ``name.c`` paths, the one component bound (:func:`property_target` does this
from a table of :class:`Property`). A component takes a scalar channel and overrides
that component of the whole-vector channel, if any.

:meth:`Clip.sample` returns :class:`Poses`: property path -> values ``t.shape + shape``
(quaternions normalized), for every property the clip binds.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels.protocol import (
    Channel,
    ChannelError,
    ChannelLike,
    FloatArray,
    as_channel,
    channel_shape,
    frame_times,
)
from animkit.errors import InputError, UnknownNameError

__all__ = [
    "BLEND_KINDS",
    "Animation",
    "Clip",
    "Poses",
    "Property",
    "Resolver",
    "Target",
    "default_poses",
    "parse_path",
    "path_error",
    "property_target",
    "register_root",
]

#: How properties blend in layers: "vector" (lerp / add), "scale" (lerp / multiply),
#: "rotation" (slerp / quaternion product), "visibility" (lerp; no additive),
#: "matrix" (lerp / matrix product).
BLEND_KINDS = ("vector", "scale", "rotation", "visibility", "matrix")


@dataclass(frozen=True)
class Property:
    """A named property of a path vocabulary.

    Attributes:
        kind: how it blends, one of :data:`BLEND_KINDS`.
        shape: shape of its value.
        components: one letter per bindable component (``"xyz"``), or "" (bound whole).
        default: the value when nothing is bound, flattened.
    """

    kind: str
    shape: tuple[int, ...]
    components: str
    default: tuple[float, ...]


@dataclass(frozen=True)
class Target:
    """What a path names.

    Attributes:
        path: the path as given (``"objects/ball/position.y"``).
        property_path: the whole property's path (``"objects/ball/position"``).
        kind: how it blends, one of :data:`BLEND_KINDS`.
        shape: shape of the property's value (``(3,)``).
        component: index of the bound component, or None for the whole value.
        default: the value when nothing is bound, shape ``shape``.
    """

    path: str
    property_path: str
    kind: str
    shape: tuple[int, ...]
    component: int | None
    default: FloatArray = field(repr=False, compare=False)

    @property
    def channel_shape(self) -> tuple[int, ...]:
        """Shape of the channel this path takes: ``()`` for a component, else ``shape``."""
        return () if self.component is not None else self.shape

    def whole(self) -> Target:
        """The target of the whole property."""
        return Target(
            self.property_path, self.property_path, self.kind, self.shape, None, self.default
        )


#: A resolver: (the whole path, its segments) -> the :class:`Target` it names.
Resolver = Callable[[str, list[str]], "Target"]
_ROOTS: dict[str, Resolver] = {}
# Modules that register roots, imported (once) the first time a path needs a root: the
# scene layer's vocabulary (objects/, camera/, skeletons/) is there, and a Clip made in
# Python binds the same paths as a scene file without importing the scene layer first.
_PROVIDERS = ["animkit.io.scenefile.paths"]


def register_root(root: str, resolve: Resolver) -> None:
    """Let paths ``root/...`` be bound: ``resolve(path, segments)`` names their target or
    raises :func:`path_error`. Registering a root again replaces its resolver."""
    if not root or "/" in root:
        raise ChannelError(f"root: expected one path segment, found {root!r}")
    _ROOTS[root] = resolve


def path_error(path: str, reason: str, known: Sequence[str] | None = None) -> InputError:
    """The error for a path that names nothing: ``path: reason; known: ...``."""
    if known is not None:
        return UnknownNameError(f"{path}: {reason}; known: {', '.join(known) or 'none'}")
    return ChannelError(f"{path}: {reason}")


def property_target(path: str, owner: str, segment: str, table: Mapping[str, Property]) -> Target:
    """The target of ``segment`` (``"position"`` or ``"position.y"``) among the properties
    ``table`` of ``owner`` (the path up to the segment, e.g. ``"objects/ball"``)."""
    name, dot, comp = segment.partition(".")
    if name not in table:
        raise path_error(path, f"unknown property {name!r}", list(table))
    prop = table[name]
    whole = f"{owner}/{name}"
    default = np.array(prop.default, dtype=np.float64).reshape(prop.shape)
    default.setflags(write=False)
    if not dot:
        return Target(path, whole, prop.kind, prop.shape, None, default)
    if not prop.components:
        raise path_error(path, f"{name} is bound whole; it has no components")
    if comp not in prop.components:
        raise path_error(path, f"unknown component {comp!r} of {name}", list(prop.components))
    return Target(path, whole, prop.kind, prop.shape, prop.components.index(comp), default)


def parse_path(path: str) -> Target:
    """The :class:`Target` a path names (see the module docstring), or an error naming it.

    Raises:
        UnknownNameError: an unknown root, property or component (the known ones listed).
        ChannelError: a malformed path.
    """
    if not isinstance(path, str) or not path:
        raise ChannelError(f"path: expected a non-empty string, found {path!r}")
    parts = path.split("/")
    if any(not p for p in parts):
        raise path_error(path, "empty path segment (a doubled or trailing '/')")
    resolve = _ROOTS.get(parts[0])
    while resolve is None and _PROVIDERS:
        importlib.import_module(_PROVIDERS.pop(0))
        resolve = _ROOTS.get(parts[0])
    if resolve is None:
        raise path_error(path, f"unknown target {parts[0]!r}", list(_ROOTS))
    return resolve(path, parts)


# -------------------------------------------------------------------------- poses
class Poses(Mapping[str, FloatArray]):
    """Sampled values of every bound property: a read-only mapping path -> array.

    ``poses["objects/ball/position"]`` is ``times.shape + (3,)``;
    ``poses["objects/ball/position.y"]`` reads one component. Iterating gives the
    property paths.

    Attributes:
        times: the sampled times (seconds), any shape.
        targets: property path -> :class:`Target` (whole property).
        bound: property path -> bool mask (one per component, shape ``shape[:1]`` or
            ``()``) of the components that some channel drives; the rest hold defaults.
    """

    def __init__(
        self,
        times: FloatArray,
        values: Mapping[str, FloatArray],
        targets: Mapping[str, Target],
        bound: Mapping[str, np.ndarray],
    ) -> None:
        self.times = times
        self._values = dict(values)
        self.targets = dict(targets)
        self.bound = dict(bound)

    def __getitem__(self, path: str) -> FloatArray:
        if path in self._values:
            return self._values[path]
        target = parse_path(path)
        if target.property_path not in self._values:
            raise UnknownNameError(
                f"{path}: not in these poses; known: {', '.join(self._values) or 'none'}"
            )
        value = self._values[target.property_path]
        return value if target.component is None else value[..., target.component]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"Poses(times={self.times.shape}, paths={list(self._values)})"

    def gather(
        self,
        owner: str,
        names: Sequence[str],
        rest: ArrayLike | None = None,
        aliases: Mapping[str, str] | None = None,
    ) -> FloatArray:
        """Scalar properties ``<owner>/<name>`` side by side: ``times.shape + (N,)`` in
        ``names`` order (a skeleton's pose vectors ``p`` from ``owner="skeletons/walker"``).

        Names not bound take ``rest`` (N,) (default zeros). A bound scalar directly
        under ``owner`` that is not among ``names`` or ``aliases`` (alias -> name, a
        skeleton's :attr:`~animkit.skeleton.Skeleton.param_aliases`) is refused, naming the
        closest and listing the known names; a name bound twice (by an alias) is refused.
        """
        names = list(names)
        prefix = f"{owner}/"
        depth = prefix.count("/")
        r = np.zeros(len(names)) if rest is None else np.asarray(rest, dtype=np.float64)
        if r.shape != (len(names),):
            raise ChannelError(f"rest: expected shape ({len(names)},), found {r.shape}")
        index = {n: i for i, n in enumerate(names)}
        for alias, name in (aliases or {}).items():
            if alias not in index and name in index:
                index[alias] = index[name]
        seen: dict[int, str] = {}
        out = np.broadcast_to(r, (*self.times.shape, len(names))).copy()
        for path, value in self._values.items():
            if not path.startswith(prefix) or path.count("/") != depth:
                continue
            pname = path[len(prefix) :]
            if pname not in index:
                close = difflib.get_close_matches(pname, list(index), n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise UnknownNameError(
                    f"{path}: {owner} has no parameter {pname!r}{hint}; known: {', '.join(names)}"
                )
            if index[pname] in seen:
                raise UnknownNameError(
                    f"{path}: binds {names[index[pname]]!r}, which {seen[index[pname]]} binds "
                    "too: bind it once"
                )
            seen[index[pname]] = path
            out[..., index[pname]] = value
        return out

    def skeleton_params(
        self,
        skeleton: str,
        param_names: Sequence[str],
        rest: ArrayLike | None = None,
        aliases: Mapping[str, str] | None = None,
    ) -> FloatArray:
        """``gather("skeletons/<skeleton>", param_names, rest, aliases)``: a scene
        skeleton's pose vectors ``times.shape + (P,)``."""
        return self.gather(f"skeletons/{skeleton}", param_names, rest, aliases)


class Animation(Protocol):
    """What clips and layer stacks share: the properties they drive and ``sample``."""

    @property
    def targets(self) -> Mapping[str, Target]: ...

    def sample(self, t: ArrayLike) -> Poses: ...


def sample_frames(anim: Animation, first: int, last: int, fps: float) -> Poses:
    """``anim`` sampled at frames ``first`` to ``last`` inclusive, ``fps`` frames a second."""
    return anim.sample(frame_times(first, last, fps))


def default_poses(
    targets: Mapping[str, Target], t: FloatArray
) -> tuple[dict[str, FloatArray], dict[str, np.ndarray]]:
    """(values, bound) of ``targets`` before any channel drives them: each property's
    default at times ``t`` (``t.shape + target.shape``, writable) and, per property, which
    of its components are driven ((C,) bool, all False)."""
    values: dict[str, FloatArray] = {}
    bound: dict[str, np.ndarray] = {}
    for path, target in targets.items():
        values[path] = np.broadcast_to(target.default, t.shape + target.shape).copy()
        bound[path] = np.zeros(target.shape[:1], dtype=bool)
    return values, bound


# --------------------------------------------------------------------------- clip
class Clip:
    """Channels bound to targets by path.

    ``Clip({"objects/ball/position": curve, "objects/ball/position.y": expr,
    "skeletons/walker/LeftKnee.x": knee})``. Each channel is checked against its path's
    shape when the clip is made.

    Attributes:
        bindings: path -> (target, channel), in the order given.
        targets: property path -> whole-property :class:`Target`, for every property
            driven.
    """

    def __init__(self, bindings: Mapping[str, ChannelLike]) -> None:
        if not isinstance(bindings, Mapping):
            raise ChannelError(
                f"bindings: expected a mapping path -> channel, found {type(bindings).__name__}"
            )
        self.bindings: dict[str, tuple[Target, Channel]] = {}
        self.targets: dict[str, Target] = {}
        for path, value in bindings.items():
            target = parse_path(path)
            channel = as_channel(value, path)
            shape = channel_shape(channel, path)
            if shape != target.channel_shape:
                what = "a scalar" if target.channel_shape == () else f"shape {target.channel_shape}"
                raise ChannelError(
                    f"{path}: expected a channel of {what} ({target.kind}), found shape {shape}"
                )
            self.bindings[path] = (target, channel)
            self.targets.setdefault(target.property_path, target.whole())

    def __repr__(self) -> str:
        return f"Clip({list(self.bindings)})"

    def __getitem__(self, path: str) -> Channel:
        """The channel bound at ``path``."""
        if path not in self.bindings:
            raise UnknownNameError(f"{path}: not bound; bound: {', '.join(self.bindings)}")
        return self.bindings[path][1]

    @property
    def paths(self) -> tuple[str, ...]:
        """The bound paths, in order."""
        return tuple(self.bindings)

    def sample(self, t: ArrayLike) -> Poses:
        """Every driven property at times ``t`` (seconds, any shape) -> :class:`Poses`."""
        tt = np.asarray(t, dtype=np.float64)
        values, bound = default_poses(self.targets, tt)
        # whole properties first, components over them
        for whole_first in (True, False):
            for target, channel in self.bindings.values():
                if (target.component is None) != whole_first:
                    continue
                v = np.asarray(channel.sample(tt), dtype=np.float64)
                if target.component is None:
                    values[target.property_path][...] = v
                    bound[target.property_path][...] = True
                else:
                    values[target.property_path][..., target.component] = v
                    bound[target.property_path][target.component] = True
        for prop, target in self.targets.items():
            if target.kind == "rotation":
                q = values[prop]
                values[prop] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return Poses(tt, values, self.targets, bound)

    def sample_frames(self, first: int, last: int, fps: float) -> Poses:
        """Frames ``first .. last`` (inclusive, frame f at f / fps seconds) -> :class:`Poses`."""
        return sample_frames(self, first, last, fps)
