"""The loaded scene: an immutable object that samples its clip (see :mod:`animkit.io.scene`)."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels import Channel, Clip, Poses, frame_times
from animkit.errors import InputError, UnknownNameError
from animkit.io.scenefile.document import plain, rebase
from animkit.io.scenefile.settings import (
    CameraFrames,
    CameraSettings,
    FloatArray,
    RenderSettings,
    SceneObject,
    SceneSkeleton,
)
from animkit.rotations import matrix_from_quat
from animkit.skeleton import Motion

if TYPE_CHECKING:
    from animkit.curves import Curve
    from animkit.ik import Constraint
    from animkit.io.scenefile.evaluate import GraphEntry, SceneEvaluation, SceneLayer

__all__ = ["Scene"]


@dataclass(frozen=True, kw_only=True, repr=False, eq=False)
class Scene:
    """A loaded scene: settings, objects, skeletons and the clip that animates them.

    Immutable: built once by :func:`~animkit.io.load_scene` (its mappings are read-only).

    Attributes:
        path: the scene file, or None.
        base_dir: the folder that the file's references are relative to.
        fps: frames per second (> 0).
        frame_range: (first, last) frames, inclusive; frame f is at f / fps seconds.
        camera: :class:`CameraSettings`, or None when the file gives no camera.
        objects: name -> :class:`SceneObject`, in file order.
        skeletons: name -> :class:`SceneSkeleton`, in file order.
        render: :class:`RenderSettings`.
        clip: the :class:`~animkit.channels.Clip` binding every channel: object
            properties (``objects/<name>/position`` ...; constants where not animated),
            ``camera/position``, ``camera/look_at``, ``camera/fov`` (radians),
            ``skeletons/<name>/<parameter>`` and IK targets
            ``skeletons/<name>/ik/<joint>/position|orientation``. Where layers or the
            scene graph act, the property is bound to the evaluated (blended, parented,
            constrained: world) value.
        layers: the :class:`~animkit.io.scenefile.evaluate.SceneLayer` objects, bottom
            first (each skeleton's, then the scene's), muted ones included.
        graph: one :class:`~animkit.io.scenefile.evaluate.GraphEntry` per owner with a
            parent or constraints.
        evaluation: the :class:`~animkit.io.scenefile.evaluate.SceneEvaluation` (the
            scene's own channels in ``evaluation.base``; ``evaluation.blended(t)`` the
            layers without the graph), or None.
        curves: clip path -> the :class:`~animkit.curves.Curve` built from the keys of
            that channel (before modifiers; angles in radians): what a graph editor draws.
        document: the validated document as plain data (what :func:`save_scene` writes;
            read it through :meth:`to_dict`, which copies).
        description: the file's description, or None.
        spacetime: the ``spacetime:`` section's problem, ready to solve
            (:class:`~animkit.io.scenefile.spacetime.SpacetimeSetup`), or None.
    """

    path: Path | None
    base_dir: Path
    fps: float
    frame_range: tuple[int, int]
    camera: CameraSettings | None
    objects: Mapping[str, SceneObject]
    skeletons: Mapping[str, SceneSkeleton]
    render: RenderSettings
    clip: Clip
    layers: tuple[SceneLayer, ...] = ()
    graph: tuple[GraphEntry, ...] = ()
    evaluation: SceneEvaluation | None = None
    curves: Mapping[str, Curve]
    document: Mapping[str, Any]
    description: str | None
    spacetime: Any = None

    def __post_init__(self) -> None:
        for name in ("objects", "skeletons", "curves", "document"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))
        ev = self.evaluation
        if ev is not None and ev.graph is not None:
            for name, placement in ev.skeletons.items():
                if placement.joints and self.skeletons[name].ik and self.num_frames >= 2:
                    ev.param_sources[name] = self._solved_source(name)
            ev.forget()  # sampled while building, before the solved poses were known

    def _solved_source(self, name: str) -> Any:
        """Skeleton ``name``'s IK-solved poses (with its secondary chains) as a function of
        time (linear between the solved frames), for the objects parented to its joints;
        None while solving (the solve sees the channel-driven pose)."""
        state: dict[str, Any] = {}

        def params(t: FloatArray) -> FloatArray | None:
            if "solving" in state:
                return None
            if "motion" not in state:
                assert self.evaluation is not None
                state["solving"] = True
                try:
                    state["motion"] = self.evaluation.nested(lambda: self.solve_ik(name))
                finally:
                    del state["solving"]
            motion = state["motion"]
            dof = motion.params.shape[1]
            flat = np.asarray(t, dtype=np.float64).reshape(-1)
            cols = [np.interp(flat, motion.times, motion.params[:, k]) for k in range(dof)]
            out = np.stack(cols, axis=-1) if cols else np.zeros((flat.size, 0))
            return out.reshape(*np.shape(t), dof)

        return params

    def __repr__(self) -> str:
        first, last = self.frame_range
        return (
            f"Scene({str(self.path) if self.path else '<text>'!r}, fps={self.fps:g}, "
            f"frames={first}..{last}, objects={list(self.objects)}, "
            f"skeletons={list(self.skeletons)})"
        )

    # --------------------------------------------------------------------- time
    @property
    def times(self) -> FloatArray:
        """Times (F,) in seconds of every frame of :attr:`frame_range`."""
        return frame_times(self.frame_range[0], self.frame_range[1], self.fps)

    @property
    def num_frames(self) -> int:
        """F, the number of frames in :attr:`frame_range`."""
        return self.frame_range[1] - self.frame_range[0] + 1

    def render_times(self) -> FloatArray:
        """Times (N,) in seconds to render: every frame, or at ``render.fps`` when set,
        over the same span (first / fps .. last / fps)."""
        rate = self.render.fps
        if rate is None or rate == self.fps:
            return self.times
        first, last = self.frame_range
        span = (last - first) / self.fps
        n = math.floor(span * rate + 1e-9) + 1
        return first / self.fps + np.arange(n, dtype=np.float64) / rate

    @property
    def channels(self) -> dict[str, Channel]:
        """Clip path -> the channel bound there (after modifiers)."""
        return {path: ch for path, (_, ch) in self.clip.bindings.items()}

    # ----------------------------------------------------------------- sampling
    def sample(self, t: ArrayLike) -> Poses:
        """Every bound property at times ``t`` (seconds, any shape) -> :class:`Poses`."""
        return self.clip.sample(t)

    def sample_frames(self, frames: ArrayLike | None = None) -> Poses:
        """Every bound property at frame numbers ``frames`` (any shape, may be fractional;
        default every frame of :attr:`frame_range`) -> :class:`Poses`."""
        if frames is None:
            return self.clip.sample(self.times)
        return self.clip.sample(np.asarray(frames, dtype=np.float64) / self.fps)

    def object_to_world(self, name: str, poses: Poses) -> FloatArray:
        """Placement of object ``name`` in ``poses``: ``times.shape + (4, 4)``.

        ``T @ M @ R @ S @ O``: the translation, the squash-and-stretch matrix (when a
        modifier drives it), the rotation, the scale and the shape's offset. Apply it to
        the shape built around its own origin (``animkit.render.sphere(**dimensions)``).
        """
        obj = self._object(name)
        pos = poses[obj.paths["position"]]
        rot = matrix_from_quat(poses[obj.paths["rotation"]])
        scale = poses[obj.paths["scale"]]
        linear = rot * scale[..., None, :]
        if "stretch" in obj.paths:
            linear = poses[obj.paths["stretch"]] @ linear
        out = np.zeros((*pos.shape[:-1], 4, 4))
        out[..., :3, :3] = linear
        out[..., :3, 3] = pos + linear @ obj.offset
        out[..., 3, 3] = 1.0
        return out

    def camera_frames(self, poses: Poses) -> CameraFrames:
        """The camera in ``poses`` (its position, look_at and fov may be animated; with a
        parent or constraints, its up is its evaluated frame's +Y at every time)."""
        cam = self.camera
        if cam is None:
            raise InputError("camera: this scene gives no camera")
        up = cam.up
        ev = self.evaluation
        if ev is not None and ev.graph is not None and "camera" in ev.evaluated:
            up = ev.world(poses.times)["camera"][..., :3, 1]  # a parent may roll it
        return CameraFrames(
            poses["camera/position"],
            poses["camera/look_at"],
            up,
            poses["camera/fov"],
            cam.projection,
            cam.height,
            cam.near,
        )

    # --------------------------------------------------------------- skeletons
    def _object(self, name: str) -> SceneObject:
        if name not in self.objects:
            raise UnknownNameError(f"object {name!r}: known: {', '.join(self.objects) or 'none'}")
        return self.objects[name]

    def _skeleton(self, name: str) -> SceneSkeleton:
        if name not in self.skeletons:
            raise UnknownNameError(
                f"skeleton {name!r}: known: {', '.join(self.skeletons) or 'none'}"
            )
        return self.skeletons[name]

    def skeleton_params(self, name: str, poses: Poses) -> FloatArray:
        """Pose vectors of skeleton ``name`` in ``poses``: ``times.shape + (P,)``
        (parameters no channel drives are at the skeleton's rest pose)."""
        sk = self._skeleton(name).skeleton
        return poses.skeleton_params(name, sk.param_names, sk.rest, sk.param_aliases)

    def skeleton_to_world(self, name: str, t: ArrayLike | None = None) -> FloatArray:
        """Where skeleton ``name`` stands in the scene: (4, 4), its ``transform`` after its
        up axis is turned to +Y (see :attr:`SceneSkeleton.to_world`); with times ``t``
        (seconds, any shape) ``t.shape + (4, 4)``, following its ``parent`` when it has one."""
        entry = self._skeleton(name)
        if t is None:
            return np.array(entry.to_world)
        tt = np.asarray(t, dtype=np.float64)
        if self.evaluation is not None and self.evaluation.graph is not None:
            placed = self.evaluation.skeleton_to_world(name, tt)
            if placed is not None:
                return placed
        return np.broadcast_to(entry.to_world, (*tt.shape, 4, 4)).copy()

    def joint_to_world(
        self, name: str, params: ArrayLike, t: ArrayLike | None = None
    ) -> FloatArray:
        """Joints of skeleton ``name`` in the scene's (Y-up) frame at poses ``params``
        ``(..., P)``: ``(..., J, 4, 4)`` (``sk.fk`` keeps the figure's own frame). With the
        poses' times ``t`` (``params.shape[:-1]``) a skeleton with a ``parent`` follows it."""
        entry = self._skeleton(name)
        fk = entry.skeleton.fk(params)
        if t is None:
            out: FloatArray = entry.to_world @ fk
            return out
        return np.asarray(self.skeleton_to_world(name, t)[..., None, :, :] @ fk)

    def motion(self, name: str) -> Motion:
        """Skeleton ``name`` over every frame, driven by its channels (forward kinematics;
        IK is :meth:`solve_ik`, and so are the ``secondary`` chains of a skeleton with IK):
        a :class:`~animkit.Motion` of :attr:`num_frames` frames."""
        entry = self._skeleton(name)
        params = self.skeleton_params(name, self.sample_frames())
        first = self.frame_range[0]
        return Motion(entry.skeleton, params, 1.0 / self.fps, start_time=first / self.fps)

    def ik_constraints(self, name: str, t: ArrayLike | None = None) -> list[Constraint]:
        """The IK constraints of skeleton ``name`` as :mod:`animkit.ik` objects.

        Their targets are the scene's channels (time-varying); with ``t`` (seconds, any
        shape) they are sampled there (:meth:`animkit.ik.Constraint.at`).
        """
        from animkit.channels.adapters import PoseTarget
        from animkit.ik import Orientation, PolePlane, Pose, Position

        entry = self._skeleton(name)
        out: list[Constraint] = []
        for spec in entry.ik:
            c: Constraint
            if spec.kind == "position":
                assert spec.position_path is not None
                target = self.clip[spec.position_path]
                c = Position(spec.joint, target, spec.point, weight=spec.weight)
            elif spec.kind == "pole":
                assert spec.position_path is not None
                assert spec.root is not None and spec.effector is not None
                pole = self.clip[spec.position_path]
                c = PolePlane(spec.joint, spec.root, spec.effector, pole, weight=spec.weight)
            elif spec.kind == "orientation":
                assert spec.orientation_path is not None
                c = Orientation(spec.joint, self.clip[spec.orientation_path], weight=spec.weight)
            else:
                assert spec.position_path is not None and spec.orientation_path is not None
                target = PoseTarget(self.clip[spec.position_path], self.clip[spec.orientation_path])
                c = Pose(spec.joint, target, spec.point, weight=spec.weight)
            out.append(c if t is None else c.at(t))
        return out

    def solve_ik(self, name: str, *, secondary: bool = True, **options: Any) -> Motion:
        """Skeleton ``name`` over every frame with its IK constraints solved.

        Each frame is solved from the previous one (:func:`animkit.ik.solve_motion`),
        the first from the channel-driven pose (:meth:`motion`), with the skeleton's
        ``ik_method``; ``options`` go to :func:`animkit.ik.solve_motion`.

        The skeleton's ``secondary`` modifiers then act on the solved motion: each chain
        is integrated (:func:`animkit.dynamics.secondary`) from the solved motion, the
        chains of several modifiers each from the solved one, a later one overwriting the
        parameters it shares with an earlier one (as for a skeleton without IK, whose
        chains are driven by its keys). The solve does not see the chains: a chain joint
        that an IK constraint depends on is refused when the scene loads. This is what
        renders, converts and carries the objects parented to the skeleton's joints;
        ``secondary=False`` gives the solved motion alone.
        """
        from animkit.ik import solve_motion

        entry = self._skeleton(name)
        if not entry.ik:
            raise InputError(f"skeleton {name!r}: has no ik constraints to solve")
        if self.num_frames < 2:
            raise InputError("frame_range: solving IK over time needs 2 frames or more")
        start = self.motion(name)
        options.setdefault("method", entry.ik_method)
        result: Any = solve_motion(
            entry.skeleton, self.ik_constraints(name), self.times, p0=start.params[0], **options
        )
        if not secondary or not entry.secondary:
            return cast(Motion, result)
        solved: Motion = result[0] if options.get("return_result") else result
        params = np.array(solved.params, dtype=np.float64)
        for chain in entry.secondary:
            moved = chain(solved).params
            for i in chain.params(entry.skeleton):
                params[:, i] = moved[:, i]
        out = Motion(solved.skeleton, params, solved.frame_time, start_time=solved.start_time)
        return cast(Motion, (out, result[1]) if options.get("return_result") else out)

    # ------------------------------------------------------------------- saving
    def to_dict(self, folder: str | os.PathLike[str] | None = None) -> dict[str, Any]:
        """The document as plain data; with ``folder``, the relative references to input
        files (``bvh``, ``urdf``, ``image``) rewritten to be relative to it (``render.output`` stays
        relative to wherever the scene is saved)."""
        data = plain(dict(self.document))
        if folder is not None:
            rebase(data, self.base_dir, Path(folder))
        return data
