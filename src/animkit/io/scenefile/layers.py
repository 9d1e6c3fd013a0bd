"""Building a scene's layers: ``layers:`` on the scene and on its skeletons.

A scene layer binds channels by clip path (``objects/ball/position.y``, ``camera/fov``,
``skeletons/walker/LeftKnee.x``); a skeleton's layer by parameter name. Each layer has a
``mode`` (override or additive), a ``weight`` (a number or a channel), ``mute`` and
``solo``: when a layer of a scope (the scene, or one skeleton) is solo, only the solo
layers of that scope play. The scene's own channels are always the bottom of the stack.

A skeleton's parameters blend one by one (lerp, or add), except the three of a rotational
joint of three degrees of freedom (a ball joint's Euler angles, a rotation vector of the
exponential map, the three rotations of a BVH joint): :class:`JointRotations` blends those
as rotations, as :class:`~animkit.channels.LayerStack` does for object rotations; an
override layer by ``slerp(below, layer, w)``, an additive layer by
``below ⊗ slerp(1, layer, w)``, in the joint's own frame. The layer's rotation takes the
parameters it binds, the others from the rotation below (override) or zero (additive);
the result goes back to the joint's parameters (Euler angles on the branch nearest to
the per-parameter blend).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from animkit.channels import Channel, Clip, Constant
from animkit.curves import Curve
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import (
    CAMERA_SLOTS,
    OBJECT_SLOTS,
    SCALAR,
    Context,
    Section,
    Slot,
)
from animkit.io.scenefile.evaluate import SceneLayer
from animkit.io.scenefile.messages import DataPath, known_list, suggest, unknown_name
from animkit.io.scenefile.settings import SceneObject, SceneSkeleton
from animkit.rotations import (
    EULER_ORDERS,
    euler_from_quat,
    quat_from_euler,
    quat_from_rotvec,
    quat_multiply,
    rotvec_from_quat,
    slerp,
)
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["JointRotations", "LayerSection", "rotation_groups"]

_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def rotation_groups(sk: Skeleton) -> list[tuple[tuple[int, int, int], str]]:
    """The rotational 3-DOF parameter triples of ``sk``: (parameter indices, ``"exp"`` or
    the Euler order of the three rotations, intrinsic)."""
    from animkit.skeleton import Mimic

    out: list[tuple[tuple[int, int, int], str]] = []
    for j, jt in enumerate(sk.joints):
        if isinstance(jt, Mimic):
            continue
        start = sk.param_slice(j).start
        rotations = [p for p in jt.primitives if p.kind in ("rotate", "exp")]
        if len(rotations) == 1 and rotations[0].kind == "exp":
            k = start + rotations[0].param
            out.append(((k, k + 1, k + 2), "exp"))
            continue
        if len(rotations) != 3 or any(p.kind != "rotate" for p in rotations):
            continue
        letters: dict[tuple[float, ...], str] = {
            (1.0, 0.0, 0.0): "X",
            (0.0, 1.0, 0.0): "Y",
            (0.0, 0.0, 1.0): "Z",
        }
        order = "".join(letters.get(tuple(map(float, p.axis)), "?") for p in rotations)
        if order in EULER_ORDERS:
            a, b, c = (start + p.param for p in rotations)
            out.append(((a, b, c), order))
    return out


def _to_quat(p: FloatArray, kind: str) -> FloatArray:
    return quat_from_rotvec(p) if kind == "exp" else quat_from_euler(p, kind)


def _from_quat(q: FloatArray, kind: str, near: FloatArray) -> FloatArray:
    if kind == "exp":
        return rotvec_from_quat(q)
    angles = euler_from_quat(q, kind)
    return angles + 2.0 * np.pi * np.round((near - angles) / (2.0 * np.pi))


class JointRotations:
    """Blends the rotational 3-DOF joints of the skeletons that playing layers drive (see
    the module's text); called with the stack, the times and the per-parameter blend."""

    def __init__(self, layers: Sequence[SceneLayer], skeletons: Mapping[str, SceneSkeleton]):
        driven = {p for layer in layers if layer.playing for p in layer.clip.targets}
        #: (parameter paths (3), the rest values (3), "exp" or an Euler order)
        self.groups: list[tuple[tuple[str, str, str], FloatArray, str]] = []
        for name, entry in skeletons.items():
            sk = entry.skeleton
            for idx, kind in rotation_groups(sk):
                paths = tuple(f"skeletons/{name}/{sk.param_names[k]}" for k in idx)
                if driven.intersection(paths):
                    rest = np.asarray(sk.rest, dtype=np.float64)[list(idx)]
                    self.groups.append((paths, rest, kind))  # type: ignore[arg-type]

    def __bool__(self) -> bool:
        return bool(self.groups)

    @property
    def paths(self) -> tuple[str, ...]:
        """The clip paths of every parameter it re-blends."""
        return tuple(p for paths, _, _ in self.groups for p in paths)

    def __call__(self, stack: Any, tt: FloatArray, blended: Any) -> Any:
        """``blended`` (:class:`~animkit.channels.Poses`) with the joint rotations of
        ``stack`` (a :class:`~animkit.channels.LayerStack`, the base first) re-blended."""
        from animkit.channels import Poses

        needed = {p for paths, _, _ in self.groups for p in paths}
        sampled = []
        for layer in stack.layers:
            values: dict[str, FloatArray] = {}
            for target, channel in layer.source.bindings.values():
                if target.property_path in needed:
                    values[target.property_path] = np.broadcast_to(
                        np.asarray(channel.sample(tt), dtype=np.float64), tt.shape
                    )
            w = np.broadcast_to(np.asarray(layer.weight.sample(tt), dtype=np.float64), tt.shape)
            sampled.append((layer.mode, w, values))
        out = {path: blended[path] for path in blended}
        for paths, rest, kind in self.groups:
            _, _, base = sampled[0]
            p = np.stack(
                [base.get(path, np.full(tt.shape, r)) for path, r in zip(paths, rest, strict=True)],
                axis=-1,
            )
            q = _to_quat(p, kind)
            moved = np.zeros(tt.shape, dtype=bool)
            for mode, w, values in sampled[1:]:
                if not any(path in values for path in paths):
                    continue
                fill = p if mode == "override" else np.zeros_like(p)
                own = np.stack(
                    [values.get(path, fill[..., i]) for i, path in enumerate(paths)], axis=-1
                )
                q_layer = _to_quat(own, kind)
                if mode == "override":
                    q = slerp(q, q_layer, w)
                else:
                    q = quat_multiply(q, slerp(np.broadcast_to(_IDENTITY, q.shape), q_layer, w))
                moved = moved | (w != 0.0)
                near = np.stack([np.asarray(blended[path]) for path in paths], axis=-1)
                p = np.where(moved[..., None], _from_quat(q, kind, near), p)
            for i, path in enumerate(paths):
                if path in out:
                    out[path] = p[..., i]
        return Poses(tt, out, blended.targets, blended.bound)


def _canonical(entry: SceneSkeleton, param: str) -> str:
    """The parameter name ``param`` (a name or an alias) stands for (itself if unknown:
    the caller reports it)."""
    sk = entry.skeleton
    return sk.param_name(param) if sk.has_param(param) else param


def _canonical_path(key: str, skeletons: Mapping[str, SceneSkeleton]) -> str:
    """A scene layer's clip path with a skeleton parameter's alias turned to its name."""
    parts = key.split("/")
    if len(parts) == 3 and parts[0] == "skeletons" and parts[1] in skeletons:
        return f"skeletons/{parts[1]}/{_canonical(skeletons[parts[1]], parts[2])}"
    return key


class LayerSection(Section):
    """Builds the layers; :meth:`layers` returns them bottom first."""

    def __init__(self, ctx: Context, channels: ChannelSection) -> None:
        super().__init__(ctx)
        self.channels = channels
        #: (skeleton, parameter) pairs a layer drives that the scene's own channels do not
        self.unbound: list[tuple[str, str]] = []
        #: the skeleton joints whose rotations the layers blend (after :meth:`layers`)
        self.rotations = JointRotations((), {})

    def slot_of(
        self,
        key: str,
        path: DataPath,
        objects: Mapping[str, SceneObject],
        skeletons: Mapping[str, SceneSkeleton],
        camera: bool,
    ) -> Slot | None:
        """The slot a scene layer's clip path drives, or None (problem added)."""
        parts = key.split("/")
        root = parts[0]
        if root == "objects" and len(parts) == 3:
            name, prop = parts[1], parts[2]
            if name not in objects:
                self.add(path, unknown_name("object", name, list(objects)))
                return None
            slot = OBJECT_SLOTS.get(prop)
            if slot is None:
                known = list(OBJECT_SLOTS)
                self.add(path, f"unknown object property {prop!r}; known: {known_list(known)}")
            return slot
        if root == "camera" and len(parts) == 2:
            if not camera:
                self.add(path, "the scene has no camera")
                return None
            slot = CAMERA_SLOTS.get(parts[1])
            if slot is None:
                known = list(CAMERA_SLOTS)
                self.add(path, f"unknown camera property {parts[1]!r}; known: {known_list(known)}")
            return slot
        if root == "skeletons" and len(parts) == 3:
            name, param = parts[1], parts[2]
            if name not in skeletons:
                self.add(path, unknown_name("skeleton", name, list(skeletons)))
                return None
            return self.param_slot(param, path, skeletons[name])
        self.add(
            path,
            "expected a clip path: objects/<name>/<property>, camera/<property> or "
            f"skeletons/<name>/<parameter>; found {key!r}",
        )
        return None

    def param_slot(self, param: str, path: DataPath, entry: SceneSkeleton) -> Slot | None:
        names = list(entry.skeleton.param_names)
        if not entry.skeleton.has_param(param):  # a name or an alias
            self.add(
                path,
                f"unknown parameter {param!r} of skeleton {entry.name!r}{suggest(param, names)}; "
                f"known: {known_list(names)}",
            )
            return None
        return SCALAR

    def layer(
        self,
        spec: S.LayerSpec,
        path: DataPath,
        scope: str,
        keys: Sequence[tuple[str, str, Slot | None]],
    ) -> SceneLayer | None:
        """One layer: ``keys`` are (file key, clip path, slot) of its channels."""
        before = self.count()
        weight = self.channels.param(spec.weight, (*path, "weight"))
        if isinstance(weight, float) and spec.mode == "override" and not 0.0 <= weight <= 1.0:
            self.add((*path, "weight"), f"an override weight lies in [0, 1]; found {weight:g}")
        bindings: dict[str, Channel] = {}
        curves: dict[str, Curve] = {}
        for key, clip_path, slot in keys:
            cp = (*path, "channels", key)
            if slot is None:
                continue
            if spec.mode == "additive" and clip_path.endswith("/visibility"):
                self.add(cp, "visibility cannot be blended additively; use an override layer")
                continue
            c = self.channels.channel(spec.channels[key], cp, slot, None)
            if c is not None:
                bindings[clip_path] = c
                if isinstance(c, Curve):
                    curves[clip_path] = c
        if not spec.channels:
            self.add((*path, "channels"), "expected at least one channel")
        if self.count() > before or weight is None or not bindings:
            return None
        try:
            clip = Clip(bindings)
        except InputError as exc:
            self.add((*path, "channels"), str(exc))
            return None
        w: Channel = Constant(np.array(weight)) if isinstance(weight, float) else weight
        return SceneLayer(
            spec.name, scope, spec.mode, w, spec.mute, spec.solo, True, clip, curves, path
        )

    def layers(
        self,
        scene_layers: Sequence[tuple[int, S.LayerSpec]],
        skeleton_specs: Sequence[tuple[int, Any]],
        objects: Mapping[str, SceneObject],
        skeletons: Mapping[str, SceneSkeleton],
        camera: bool,
    ) -> list[SceneLayer]:
        """Every layer, bottom first: each skeleton's, then the scene's."""
        out: list[SceneLayer] = []
        group: list[tuple[S.LayerSpec, SceneLayer | None]] = []
        for i, sspec in skeleton_specs:
            entry = skeletons.get(sspec.name)
            if entry is None or not sspec.layers:
                continue
            group = []
            for j, spec in enumerate(sspec.layers):
                path: DataPath = ("skeletons", i, "layers", j)
                keys = [
                    (
                        k,
                        f"skeletons/{entry.name}/{_canonical(entry, k)}",
                        self.param_slot(k, (*path, "channels", k), entry),
                    )
                    for k in spec.channels
                ]
                group.append((spec, self.layer(spec, path, f"skeletons/{entry.name}", keys)))
            out.extend(self._scope(group, ("skeletons", i, "layers")))
        group = []
        for i, spec in scene_layers:
            lpath: DataPath = ("layers", i)
            keys = [
                (
                    k,
                    _canonical_path(k, skeletons),
                    self.slot_of(k, (*lpath, "channels", k), objects, skeletons, camera),
                )
                for k in spec.channels
            ]
            group.append((spec, self.layer(spec, lpath, "scene", keys)))
        out.extend(self._scope(group, ("layers",)))
        self.rotations = JointRotations(out, skeletons)
        props = [prop for layer in out for prop in layer.clip.targets]
        props += [prop for paths, _, _ in self.rotations.groups for prop in paths]
        for prop in dict.fromkeys(props):
            parts = prop.split("/")
            if parts[0] == "skeletons" and prop not in self.ctx.bindings:
                self.unbound.append((parts[1], parts[2]))
        return out

    def _scope(
        self, group: Sequence[tuple[S.LayerSpec, SceneLayer | None]], path: DataPath
    ) -> list[SceneLayer]:
        seen: dict[str, int] = {}
        for j, (spec, _) in enumerate(group):
            if spec.name in seen:
                self.add(
                    (*path, j, "name"),
                    f"duplicate layer name {spec.name!r} (also {path[-1]}[{seen[spec.name]}])",
                )
            seen.setdefault(spec.name, j)
        solo = any(spec.solo for spec, _ in group)
        out = []
        for spec, layer in group:
            if layer is None:
                continue
            playing = not spec.mute and (spec.solo or not solo)
            out.append(
                SceneLayer(
                    layer.name,
                    layer.scope,
                    layer.mode,
                    layer.weight,
                    layer.mute,
                    layer.solo,
                    playing,
                    layer.clip,
                    layer.curves,
                    layer.origin,
                )
            )
        return out
