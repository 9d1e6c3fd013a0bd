"""A scene's evaluation: its own channels, the layers over them, then the scene graph.

At times ``t`` a :class:`SceneEvaluation` samples the scene's own channels (the base
clip), blends the playing layers over them bottom to top (:class:`~animkit.channels.LayerStack`:
vectors lerp or add, rotations slerp or multiply by a partial quaternion), and then
evaluates the scene graph (:class:`~animkit.scenegraph.SceneGraph`): parents and
constraints in dependency order. The result is one :class:`~animkit.channels.Poses` in
which the objects' ``position`` and ``rotation`` (and the camera's ``position`` and
``look_at``) are world values.

The scene's clip binds these results through :class:`EvaluatedChannel`, so everything
that samples the clip (the renderer, the viewer, glTF export, plots) sees the blended,
constrained motion. Parenting is rigid: a child follows its parent's position and
rotation; scale and squash-and-stretch stay the object's own.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels import Channel, Clip, Layer, LayerStack, Poses
from animkit.channels.protocol import ChannelBase
from animkit.io.scenefile.messages import DataPath
from animkit.rotations import matrix_from_quat, quat_from_matrix, quat_multiply
from animkit.scenegraph import SceneGraph
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = [
    "EvaluatedChannel",
    "GraphEntry",
    "SceneEvaluation",
    "SceneLayer",
    "SkeletonPlacement",
    "camera_frame",
]


@dataclass(frozen=True)
class SceneLayer:
    """One layer of a scene file.

    Attributes:
        name: the layer's name.
        scope: ``"scene"`` or ``"skeletons/<name>"`` (where it was written; ``solo``
            acts among the layers of one scope).
        mode: ``"override"`` or ``"additive"``.
        weight: scalar channel.
        mute, solo: as written; ``playing`` says whether it is blended.
        clip: the layer's channels, bound by clip path.
        curves: clip path -> the curve of keyed channels (for graph editors).
        origin: the field path of the layer in the file.
    """

    name: str
    scope: str
    mode: str
    weight: Channel
    mute: bool
    solo: bool
    playing: bool
    clip: Clip
    curves: Mapping[str, Any] = field(default_factory=dict)
    origin: DataPath = ()


@dataclass(frozen=True)
class GraphEntry:
    """What the scene graph does to one owner (for ``animkit info``).

    Attributes:
        owner: ``objects/<name>``, ``camera`` or ``skeletons/<name>``.
        parent: the parent node (``objects/<name>`` or ``skeletons/<name>/<joint>``) or None.
        constraints: one line per constraint: ``"aim -> objects/ball"``.
    """

    owner: str
    parent: str | None
    constraints: tuple[str, ...]


@dataclass(frozen=True)
class SkeletonPlacement:
    """A skeleton in the graph: its scale (the placement's uniform factor) and its joints
    used as parents or targets (joint node name -> joint index)."""

    skeleton: Skeleton
    param_path: str  # "skeletons/<name>"
    scale: float
    joints: Mapping[str, int]


def camera_frame(position: FloatArray, look_at: FloatArray, up: FloatArray) -> FloatArray:
    """``camera_to_world`` (T..., 4, 4) of a look-at camera: −Z towards ``look_at``, +Y
    towards ``up`` (position, look_at (T..., 3); up (3,))."""
    z = position - look_at
    m = np.abs(z).max(axis=-1, keepdims=True)
    z = z / np.where(m > 0.0, m, 1.0)  # scaled first: the norm of a 1e200 offset overflows
    n = np.linalg.norm(z, axis=-1, keepdims=True)
    with np.errstate(over="ignore"):  # m n: the true distance, inf beyond 1e308
        near = ~(m * n > 1e-12)
    z = np.where(near, np.array([0.0, 0.0, 1.0]), z / np.maximum(n, 1e-300))
    x = np.cross(np.broadcast_to(up, z.shape), z)
    nx = np.linalg.norm(x, axis=-1, keepdims=True)
    fallback = np.cross(np.array([1.0, 0.0, 0.0]), z)
    x = np.where(nx > 1e-12, x / np.maximum(nx, 1e-300), fallback)
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    out = np.zeros((*z.shape[:-1], 4, 4))
    out[..., :3, 0], out[..., :3, 1], out[..., :3, 2] = x, y, z
    out[..., :3, 3] = position
    out[..., 3, 3] = 1.0
    return out


class SceneEvaluation:
    """The base clip, the layers and the graph of one scene, evaluated at times ``t``.

    Made without the base clip (the graph's nodes are checked first); :meth:`attach`
    gives it before the evaluation is used.

    Args:
        layers: every layer, bottom first (the muted ones included; they do not play).
        graph: the scene graph, or None.
        evaluated: node names whose world transforms replace the clip's values
            (``objects/<name>``, ``camera``).
        skeletons: skeleton name -> :class:`SkeletonPlacement`.
        camera_up: the camera's up vector (3,), when the scene has a camera.
    """

    def __init__(
        self,
        layers: Sequence[SceneLayer] = (),
        graph: SceneGraph | None = None,
        evaluated: Sequence[str] = (),
        skeletons: Mapping[str, SkeletonPlacement] | None = None,
        camera_up: ArrayLike | None = None,
    ) -> None:
        self.layers = tuple(layers)
        self.base = Clip({})
        self.stack: LayerStack | None = None
        self.graph = graph
        self.evaluated = tuple(evaluated)
        self.skeletons = dict(skeletons or {})
        self.camera_up = None if camera_up is None else np.asarray(camera_up, dtype=np.float64)
        self._key: tuple[Any, ...] | None = None
        self._poses: Poses | None = None
        self._world: dict[str, FloatArray] = {}
        self._blended: Poses | None = None
        self._fk: dict[str, FloatArray] = {}
        #: skeleton name -> its solved poses (t (T...,) -> (T..., P)) for the joints used
        #: as parents or targets of a skeleton with IK; None while it is being solved
        self.param_sources: dict[str, Callable[[FloatArray], FloatArray | None]] = {}
        #: re-blends skeleton joint rotations (layers.JointRotations), or None
        self.joint_blend: Callable[[LayerStack, FloatArray, Poses], Poses] | None = None
        self.joint_paths: tuple[str, ...] = ()  # the parameters it re-blends

    def attach(self, base: Clip) -> None:
        """Give the scene's own channels (the bottom of the stack)."""
        self.base = base
        playing = [
            Layer(layer.clip, layer.weight, layer.mode, layer.name)
            for layer in self.layers
            if layer.playing
        ]
        self.stack = LayerStack([Layer(base), *playing]) if playing else None
        self._key = None

    @property
    def active(self) -> bool:
        """Whether anything replaces the base clip's values (a playing layer, a graph)."""
        return self.stack is not None or self.graph is not None

    # ----------------------------------------------------------------- paths
    def replaced(self) -> dict[str, tuple[int, ...]]:
        """Property path -> shape, for every property the evaluation replaces."""
        out: dict[str, tuple[int, ...]] = {}
        if self.stack is not None:
            for layer in self.stack.layers[1:]:
                for prop, target in layer.source.targets.items():
                    out[prop] = target.shape
            for prop in self.joint_paths:
                out[prop] = ()
        for node in self.evaluated:
            if node == "camera":
                out["camera/position"] = (3,)
                out["camera/look_at"] = (3,)
            else:
                out[f"{node}/position"] = (3,)
                out[f"{node}/rotation"] = (4,)
        return out

    def clip(self) -> Clip:
        """The scene's clip: the base bindings, with every replaced property bound to an
        :class:`EvaluatedChannel`."""
        replaced = self.replaced()
        bindings: dict[str, Channel] = {}
        for path, (target, channel) in self.base.bindings.items():
            if target.property_path not in replaced:
                bindings[path] = channel
        for prop, shape in replaced.items():
            bindings[prop] = EvaluatedChannel(self, prop, shape)
        return Clip(bindings)

    # ------------------------------------------------------------ evaluation
    def blended(self, t: ArrayLike) -> Poses:
        """The base channels with the layers blended over them at ``t`` (no graph)."""
        self.evaluate(t)
        assert self._blended is not None
        return self._blended

    def world(self, t: ArrayLike) -> dict[str, FloatArray]:
        """Node name -> ``node_to_world`` (T..., 4, 4) at ``t`` (empty without a graph)."""
        self.evaluate(t)
        return dict(self._world)

    def skeleton_to_world(self, name: str, t: ArrayLike) -> FloatArray | None:
        """Where skeleton ``name`` stands at ``t``: (T..., 4, 4) with its scale, or None
        when it has no node in the graph."""
        node = f"skeletons/{name}"
        world = self.world(t)
        if node not in world:
            return None
        out = np.array(world[node])
        out[..., :3, :3] *= self.skeletons[name].scale
        return out

    def forget(self) -> None:
        """Drop the cached evaluation (a source of skeleton poses changed)."""
        self._key, self._poses = None, None

    def nested(self, run: Callable[[], Any]) -> Any:
        """``run()`` (which may evaluate the scene again) with this evaluation's
        in-progress state kept; the cache is dropped afterwards."""
        saved = (self._current, self._fk, self._blended)
        try:
            return run()
        finally:
            self._current, self._fk, self._blended = saved
            self.forget()

    def evaluate(self, t: ArrayLike) -> Poses:
        """Every property at ``t`` (seconds, any shape), layers blended, graph applied."""
        tt = np.asarray(t, dtype=np.float64)
        key = (tt.shape, tt.tobytes())
        if key == self._key and self._poses is not None:
            return self._poses
        blended = self.stack.sample(tt) if self.stack is not None else self.base.sample(tt)
        if self.stack is not None and self.joint_blend is not None:
            blended = self.joint_blend(self.stack, tt, blended)
        self._blended = blended
        self._fk = {}
        values = {path: blended[path] for path in blended}
        world: dict[str, FloatArray] = {}
        if self.graph is not None:
            self._current = blended
            world = self.graph.evaluate(tt)
            for node in self.evaluated:
                x = world[node]
                if node == "camera":
                    pos = blended["camera/position"]
                    dist = np.linalg.norm(blended["camera/look_at"] - pos, axis=-1, keepdims=True)
                    dist = np.where(dist > 1e-12, dist, 1.0)
                    values["camera/position"] = x[..., :3, 3]
                    values["camera/look_at"] = x[..., :3, 3] - dist * x[..., :3, 2]
                else:
                    values[f"{node}/position"] = x[..., :3, 3]
                    values[f"{node}/rotation"] = quat_from_matrix(x[..., :3, :3])
        poses = Poses(tt, values, blended.targets, blended.bound)
        self._key, self._poses, self._world = key, poses, world
        return poses

    # --------------------------------------------- node sources (graph locals)
    def object_local(self, name: str) -> Any:
        """``object_to_parent`` of object ``name`` as a function of time (rigid: T R)."""

        def local(t: FloatArray) -> FloatArray:
            poses = self._current
            out = np.zeros((*t.shape, 4, 4))
            out[..., :3, :3] = matrix_from_quat(poses[f"objects/{name}/rotation"])
            out[..., :3, 3] = poses[f"objects/{name}/position"]
            out[..., 3, 3] = 1.0
            return out

        return local

    def camera_local(self) -> Any:
        """``camera_to_parent`` as a function of time (the look-at frame)."""

        def local(t: FloatArray) -> FloatArray:
            poses = self._current
            up = self.camera_up if self.camera_up is not None else np.array([0.0, 1.0, 0.0])
            return camera_frame(poses["camera/position"], poses["camera/look_at"], up)

        return local

    def joint_local(self, skeleton: str, joint: int) -> Any:
        """``joint_to_skeleton`` of one joint as a function of time, its translation in
        scene units (the skeleton node is rigid; its scale goes into the offsets)."""

        def local(t: FloatArray) -> FloatArray:
            placement = self.skeletons[skeleton]
            if skeleton not in self._fk:
                sk = placement.skeleton
                source = self.param_sources.get(skeleton)
                params = source(t) if source is not None else None
                if params is None:  # driven by its channels (or being solved)
                    params = self._current.gather(placement.param_path, sk.param_names, sk.rest)
                self._fk[skeleton] = sk.fk(params)
            out = np.array(self._fk[skeleton][..., joint, :, :])
            out[..., :3, 3] *= placement.scale
            return out

        return local

    _current: Poses


class MovingFrame(ChannelBase):
    """A world position (3,) or rotation (4,) channel seen from a skeleton's frame that
    its ``parent`` moves: ``skeleton_from_world(t)`` applied at every time (the IK
    targets of a figure carried by another object)."""

    def __init__(
        self, source: Channel, evaluation: SceneEvaluation, skeleton: str, rotation: bool
    ) -> None:
        self.source = source
        self.evaluation = evaluation
        self.skeleton = skeleton
        self.rotation = rotation
        self.shape = (4,) if rotation else (3,)

    def __repr__(self) -> str:
        return f"MovingFrame({self.source!r}, {self.skeleton!r})"

    def sample(self, t: ArrayLike) -> FloatArray:
        tt = np.asarray(t, dtype=np.float64)
        v = np.asarray(self.source.sample(tt), dtype=np.float64)
        world = self.evaluation.skeleton_to_world(self.skeleton, tt)
        assert world is not None
        linear = world[..., :3, :3]
        scale = np.cbrt(np.linalg.det(linear))[..., None, None]
        turn = linear / scale  # skeleton_to_world's rotation
        if self.rotation:
            return np.asarray(quat_multiply(quat_from_matrix(np.swapaxes(turn, -1, -2)), v))
        local = np.einsum("...ji,...j->...i", turn, v - world[..., :3, 3])
        return np.asarray(local / scale[..., 0])


class EvaluatedChannel(ChannelBase):
    """One property of a :class:`SceneEvaluation` as a channel (``sample(t)``)."""

    def __init__(self, evaluation: SceneEvaluation, path: str, shape: tuple[int, ...]) -> None:
        self.evaluation = evaluation
        self.path = path
        self.shape = shape

    def __repr__(self) -> str:
        return f"EvaluatedChannel({self.path!r})"

    def sample(self, t: ArrayLike) -> FloatArray:
        return np.array(self.evaluation.evaluate(t)[self.path])
