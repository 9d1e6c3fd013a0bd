"""The ``physics:`` section and the ``secondary`` modifier of a scene: bodies, simulation.

Run once the frame range is known and every channel is bound. Skeletons get their bodies
(explicit, ``anthropometric``, ``bodies_from_bones`` or a URDF's inertials); each
``secondary`` modifier re-binds its chain's parameters to the spring motion driven by the
skeleton's primary animation (:func:`animkit.dynamics.secondary`), or, on a skeleton with IK,
is kept as a :class:`SecondaryChain` that :meth:`Scene.solve_ik` applies to the solved
motion (a chain joint that an IK constraint depends on is refused); each simulated skeleton
or object starts from its keyed pose at the first frame (its rates from the keys there)
and the simulation (:func:`animkit.dynamics.simulate`) over the frame range replaces its
channels, so that what plays, renders, plots and converts is the simulated motion.

Gravity and grounds are given in the scene's frame (+y up) and turned into each figure's
own frame (its ``transform`` and up axis). Objects are simulated as free rigid bodies
against the grounds; a sphere or capsule touches the ground with its surface below its
centre line (it slides, it does not roll). Two or more simulated objects are simulated
together, as the free roots of one skeleton, and touch each other by their collision
shapes (:class:`animkit.dynamics.Spheres`: a sphere or capsule by its own surface, a box
or cylinder by its bounding sphere about its centre), with the friction and restitution of the
first ground (0.8 and 0 without one); a single object is simulated alone.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from animkit import curves
from animkit import dynamics as dyn
from animkit.channels import Clip, Poses, frame_times
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.context import Section
from animkit.io.scenefile.messages import DataPath, known_list, suggest
from animkit.io.scenefile.physics_objects import collision_shape, rigid_body
from animkit.io.scenefile.schema_physics import PhysicsGroundSpec, PhysicsSpec
from animkit.io.scenefile.settings import SceneObject, SceneSkeleton
from animkit.rotations import continuous_signs, euler_from_quat, quat_from_matrix
from animkit.skeleton import Free, Motion, SkeletonBuilder
from animkit.typing import FloatArray

__all__ = ["PhysicsSection", "SecondaryChain"]

_PROBE = 1e-4  # seconds: the forward difference that gives the start rates
_SIMULATED_SHAPES = ("sphere", "box", "cylinder", "capsule")


class _Run(NamedTuple):
    """What every simulation of one scene shares: the physics section, the poses sampled
    at [t0, t0 + probe, frames...] and gravity (3,) in scene units per second squared."""

    spec: PhysicsSpec
    poses: Poses
    gravity: FloatArray


class PhysicsSection(Section):
    """Applies the physics section and the secondary modifiers to a built scene."""

    def apply(
        self,
        spec: PhysicsSpec | None,
        skeleton_specs: Sequence[tuple[int, S.SkeletonSpec]],
        skeletons: dict[str, SceneSkeleton],
        objects: dict[str, SceneObject],
        first: int,
        last: int,
    ) -> None:
        """Bodies, secondary motion and simulation, in place (``skeletons``, ``objects``
        and the context's bindings); problems are added to the context."""
        secondaries = [
            (i, s, j, m.secondary)
            for i, s in skeleton_specs
            for j, m in enumerate(s.modifiers)
            if m.secondary is not None and s.name in skeletons
        ]
        if spec is None and not secondaries:
            return
        spec = spec if spec is not None else PhysicsSpec.model_validate({})
        gravity = self._gravity(spec)
        entries = self._skeleton_entries(spec, skeletons)
        bodied = {name for name, _ in entries.values()}
        for k, (name, entry) in entries.items():
            bodies = self._bodies(entry, skeletons[name], ("physics", "skeletons", k))
            if bodies is not None:
                self._give_bodies(skeletons, name, bodies, ("physics", "skeletons", k))
        for i, s, j, _ in secondaries:
            if s.name not in bodied:
                self._default_bodies(skeletons, s.name, ("skeletons", i, "modifiers", j))
        objs = self._object_entries(spec, objects)
        if self.ctx.problems or last <= first:
            return
        self.frames = (first, last)
        self.times = frame_times(first, last, self.ctx.fps)
        try:
            poses = Clip(self.ctx.bindings).sample(
                np.concatenate([self.times[:1], self.times[:1] + _PROBE, self.times])
            )
        except InputError:
            return  # the clip's own problem is reported by the build
        simulated = {name for name, e in entries.values() if e.simulate}
        for i, s, j, sec in secondaries:
            path: DataPath = ("skeletons", i, "modifiers", j, "secondary")
            if s.name in simulated:
                self.add(
                    path,
                    f"skeleton {s.name!r} is simulated (physics.skeletons): its "
                    "keys, and so a secondary motion, do not play",
                )
                continue
            if skeletons[s.name].ik:
                self._secondary_after_ik(sec, s, i, skeletons, poses, gravity, path)
                continue
            paths = self._secondary(sec, skeletons[s.name], poses, gravity, path)
            skeletons[s.name] = dataclasses.replace(skeletons[s.name], paths=paths)
        run = _Run(spec, poses, gravity)
        for k, (name, entry) in entries.items():
            if entry.simulate:
                self._simulate_skeleton(run, entry, skeletons, name, ("physics", "skeletons", k))
        if len(objs) >= 2:  # together, so that they collide
            self._simulate_objects(run, [(k, e, objects[n]) for k, (n, e) in objs.items()])
            return
        for k, (name, entry) in objs.items():
            self._simulate_object(run, entry, objects[name], ("physics", "objects", k))

    # ---------------------------------------------------------------------- checks
    def _gravity(self, spec: PhysicsSpec) -> FloatArray:
        if isinstance(spec.gravity, list):
            return np.array(spec.gravity, dtype=np.float64)
        return np.array([0.0, -float(spec.gravity), 0.0])

    def _named_entries(
        self,
        part: str,
        noun: str,
        entries: Sequence[Any],
        known: Mapping[str, Any],
        refuse: Callable[[Any], str | None] | None = None,
    ) -> dict[int, tuple[str, Any]]:
        """index -> (name, entry) for the entries of ``physics.<part>`` that name a known
        ``noun`` once (``refuse``: a further check, its message or None); each other entry
        is reported at its name (an unknown name only when its part did not fail to build)."""
        out: dict[int, tuple[str, Any]] = {}
        seen: dict[str, int] = {}
        for k, e in enumerate(entries):
            path = ("physics", part, k, "name")
            if e.name in seen:
                self.add(
                    path, f"{noun} {e.name!r} appears twice (also physics.{part}[{seen[e.name]}])"
                )
            elif e.name not in known:
                if not self._failed(part, e.name):
                    self.add(
                        path,
                        f"unknown {noun} {e.name!r}{suggest(e.name, list(known))}; "
                        f"the scene's {part}: {known_list(list(known))}",
                    )
            elif refuse is not None and (message := refuse(known[e.name])) is not None:
                self.add(path, message)
            else:
                seen[e.name] = k
                out[k] = (e.name, e)
        return out

    def _skeleton_entries(
        self, spec: PhysicsSpec, skeletons: Mapping[str, SceneSkeleton]
    ) -> dict[int, tuple[str, Any]]:
        return self._named_entries("skeletons", "skeleton", spec.skeletons, skeletons)

    def _failed(self, part: str, name: str) -> bool:
        """Whether a part of that name failed to build (its problem is reported)."""
        return bool(self.ctx.problems) and any(p[:1] == (part,) for p, _, _ in self.ctx.problems)

    def _object_entries(
        self, spec: PhysicsSpec, objects: Mapping[str, SceneObject]
    ) -> dict[int, tuple[str, Any]]:
        def refuse(obj: SceneObject) -> str | None:
            if obj.shape in _SIMULATED_SHAPES:
                return None
            return (
                f"object {obj.name!r} is a {obj.shape}: expected a "
                "sphere, box, cylinder or capsule to simulate"
            )

        return self._named_entries("objects", "object", spec.objects, objects, refuse)

    # ---------------------------------------------------------------------- bodies
    def _bodies(self, entry: Any, ss: SceneSkeleton, path: DataPath) -> dyn.Bodies | None:
        kinds = [k for k in ("bodies", "anthropometric", "bodies_from_bones") if getattr(entry, k)]
        if len(kinds) > 1:
            self.add(
                path,
                f"expected one of bodies, anthropometric, bodies_from_bones; found "
                f"{', '.join(kinds)}",
            )
            return None
        sk = ss.skeleton
        try:
            if not kinds:
                if ss.source == "urdf" and ss.file is not None:
                    return dyn.urdf_bodies(ss.file)
                self.add(
                    path,
                    "no bodies: give bodies (joint -> mass, com, inertia), "
                    "anthropometric: {total_mass} or bodies_from_bones: {density}",
                )
                return None
            if kinds[0] == "anthropometric":
                return dyn.anthropometric(sk, entry.anthropometric.total_mass)
            if kinds[0] == "bodies_from_bones":
                b = entry.bodies_from_bones
                return dyn.bodies_from_bones(sk, density=b.density, radius=b.radius)
        except InputError as exc:
            self.add((*path, kinds[0] if kinds else "name"), str(exc))
            return None
        out: dict[str, dyn.Body] = {}
        for joint, body in entry.bodies.items():
            bp = (*path, "bodies", joint)
            if joint not in sk.names:
                self.add(
                    bp,
                    f"unknown joint {joint!r}{suggest(joint, list(sk.names))}; the "
                    f"skeleton's joints: {known_list(list(sk.names))}",
                )
                continue
            try:
                out[joint] = dyn.Body(body.mass, body.com, body.inertia)
            except InputError as exc:
                self.add(bp, str(exc))
        return dyn.Bodies(out) if len(out) == len(entry.bodies) else None

    def _give_bodies(
        self, skeletons: dict[str, SceneSkeleton], name: str, bodies: dyn.Bodies, path: DataPath
    ) -> None:
        try:
            sk = skeletons[name].skeleton.with_bodies(bodies)
        except InputError as exc:
            self.add(path, str(exc))
            return
        skeletons[name] = dataclasses.replace(skeletons[name], skeleton=sk)

    def _default_bodies(
        self, skeletons: dict[str, SceneSkeleton], name: str, path: DataPath
    ) -> None:
        """Bodies for a secondary chain when the physics section gives none: a URDF's
        inertials, else water-dense capsules along the bones."""
        ss = skeletons[name]
        if ss.skeleton.bodies is not None:
            return
        try:
            if ss.source == "urdf" and ss.file is not None:
                bodies = dyn.urdf_bodies(ss.file)
            else:
                bodies = dyn.bodies_from_bones(ss.skeleton)
        except InputError as exc:
            self.add(path, str(exc))
            return
        self._give_bodies(skeletons, name, bodies, path)

    # ---------------------------------------------------------------- figure frames
    def _in_figure(self, ss: SceneSkeleton, v: FloatArray) -> FloatArray:
        """A scene direction (3,) in the figure's frame (lengths in its own unit)."""
        out = np.asarray(np.linalg.solve(np.asarray(ss.to_world)[:3, :3], v), dtype=np.float64)
        return out

    def _grounds(
        self,
        spec: PhysicsSpec,
        to_world: FloatArray,
        lift: float = 0.0,
        points: Sequence[Any] | None = None,
    ) -> list[dyn.Ground]:
        """The section's grounds in a figure's frame (``to_world`` (4, 4)), raised by
        ``lift`` scene units, holding ``points``."""
        g = spec.ground
        specs = [] if g is False else [PhysicsGroundSpec.model_validate({})] if g is True else g
        if not isinstance(specs, list):
            specs = [specs]
        inv = np.linalg.inv(to_world)
        up = inv[:3, :3] @ np.array([0.0, 1.0, 0.0])
        up = np.asarray(up / np.linalg.norm(up), dtype=np.float64)
        out = []
        for gs in specs:
            origin = inv @ np.array([0.0, gs.height + lift, 0.0, 1.0])
            bounds = None
            if gs.bounds is not None:
                corners = (
                    np.array(
                        [
                            [x, y, z, 1.0]
                            for x in (gs.bounds[0][0], gs.bounds[1][0])
                            for y in (gs.bounds[0][1], gs.bounds[1][1])
                            for z in (gs.bounds[0][2], gs.bounds[1][2])
                        ]
                    )
                    @ inv.T
                )
                lo, hi = corners[:, :3].min(axis=0), corners[:, :3].max(axis=0)
                bounds = (tuple(lo), tuple(hi))
            out.append(
                dyn.Ground(
                    height=float(up @ origin[:3]),
                    friction=gs.friction,
                    restitution=gs.restitution,
                    points=points,
                    bounds=bounds,
                    up=tuple(up),
                )
            )
        return out

    def _substeps(self, spec: PhysicsSpec) -> int:
        if spec.substeps is not None:
            return spec.substeps
        return max(1, math.ceil(1.0 / self.ctx.fps / spec.dt - 1e-9))

    def _rebind(self, clip_path: str, channel: Any, origin: DataPath) -> None:
        self.bind(clip_path, channel, origin)
        self.ctx.curves.pop(clip_path, None)

    # -------------------------------------------------------------------- secondary
    def _chain(
        self, sec: Any, ss: SceneSkeleton, poses: Poses, gravity: FloatArray, path: DataPath
    ) -> tuple[SecondaryChain, Motion] | None:
        """The modifier as a :class:`SecondaryChain` and the keyed primary motion; None
        (noted) for an unknown joint."""
        sk = ss.skeleton
        unknown = [j for j in sec.joints if j not in sk.names]
        if unknown:
            self.add(
                (*path, "joints", sec.joints.index(unknown[0])),
                f"unknown joint {unknown[0]!r}{suggest(unknown[0], list(sk.names))}; the "
                f"skeleton's joints: {known_list(list(sk.names))}",
            )
            return None
        params = poses.skeleton_params(ss.name, sk.param_names, sk.rest)[2:]
        primary = Motion(sk, params, 1.0 / self.ctx.fps, start_time=float(self.times[0]))
        g = self._in_figure(ss, gravity)
        return SecondaryChain(
            tuple(sec.joints), sec.stiffness, sec.damping, g, sec.max_step
        ), primary

    def _secondary(
        self, sec: Any, ss: SceneSkeleton, poses: Poses, gravity: FloatArray, path: DataPath
    ) -> dict[str, str]:
        """The chain re-bound to its spring motion; the skeleton's new clip paths."""
        made = self._chain(sec, ss, poses, gravity, path)
        if made is None:
            return ss.paths
        chain, primary = made
        try:
            moved = chain(primary)
        except InputError as exc:
            self.add(path, str(exc))
            return ss.paths
        sk = ss.skeleton
        paths = dict(ss.paths)
        for i in chain.params(sk):
            name = sk.param_names[i]
            paths[name] = f"skeletons/{ss.name}/{name}"
            self._rebind(paths[name], curves.linear(self.times, moved.params[:, i]), path)
        return paths

    def _secondary_after_ik(
        self,
        sec: Any,
        spec: S.SkeletonSpec,
        index: int,
        skeletons: dict[str, SceneSkeleton],
        poses: Poses,
        gravity: FloatArray,
        path: DataPath,
    ) -> None:
        """A chain of a skeleton with IK: kept on the skeleton, to be integrated from the
        IK-solved motion (:meth:`Scene.solve_ik`). A chain joint that an IK constraint
        depends on (the constrained joints and their ancestors) is refused."""
        ss = skeletons[spec.name]
        made = self._chain(sec, ss, poses, gravity, path)
        if made is None:
            return
        chain, primary = made
        sk = ss.skeleton
        for n, entry in enumerate(spec.ik):
            kind = next(
                k
                for k in ("position", "orientation", "pose", "pole")
                if getattr(entry, k) is not None
            )
            c = getattr(entry, kind)
            named = [c.joint, c.root, c.effector] if kind == "pole" else [c.joint]
            moved = {j for name in named for j in sk.ancestors(name)}
            for k, joint in enumerate(sec.joints):
                if sk.joint_index(joint) in moved:
                    self.add(
                        (*path, "joints", k),
                        f"joint {joint!r} is moved by the IK constraint skeletons[{index}]."
                        f"ik[{n}].{kind} (on {c.joint!r}): expected secondary joints that no "
                        "IK constraint depends on (not a constrained joint or its ancestor)",
                    )
                    return
        try:  # its settings checked on the first two keyed frames
            chain(Motion(sk, primary.params[:2], primary.frame_time, primary.start_time))
        except InputError as exc:
            self.add(path, str(exc))
            return
        skeletons[spec.name] = dataclasses.replace(ss, secondary=(*ss.secondary, chain))

    # ------------------------------------------------------------------- simulation
    def _start(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(p0, ṗ0) from samples at [t0, t0 + probe, frames...]."""
        return values[0], (values[1] - values[0]) / _PROBE

    def _simulated(
        self,
        spec: PhysicsSpec,
        sk: Any,
        p0: FloatArray,
        pd0: FloatArray,
        path: DataPath,
        **options: Any,
    ) -> Any | None:
        """``dyn.simulate`` from (p0, ṗ0) over the scene's frames at its frame rate, with the
        section's substeps and ``options``; None (noted at ``path``) where it refuses them."""
        first, last = self.frames
        try:
            return dyn.simulate(
                sk,
                p0,
                pd0,
                (last - first) / self.ctx.fps,
                dt=1.0 / self.ctx.fps,
                substeps=self._substeps(spec),
                **options,
            )
        except InputError as exc:
            self.add(path, str(exc))
            return None

    def _simulate_skeleton(
        self, run: _Run, entry: Any, skeletons: dict[str, SceneSkeleton], name: str, path: DataPath
    ) -> None:
        ss = skeletons[name]
        sk = ss.skeleton
        if sk.bodies is None:
            return  # its bodies' problem is reported
        points = None
        if entry.contacts is not None:
            bad = [c for c in entry.contacts if c not in sk.names]
            if bad:
                self.add(
                    (*path, "contacts", entry.contacts.index(bad[0])),
                    f"unknown joint {bad[0]!r}{suggest(bad[0], list(sk.names))}",
                )
                return
            points = list(entry.contacts)
        values = run.poses.skeleton_params(name, sk.param_names, sk.rest)
        p0, pd0 = self._start(values)
        motion = self._simulated(
            run.spec,
            sk,
            np.clip(p0, sk.lower, sk.upper),
            pd0,
            path,
            contacts=self._grounds(run.spec, ss.to_world, 0.0, points),
            damping=entry.damping,
            gravity=self._in_figure(ss, run.gravity),
        )
        if motion is None:
            return
        new_paths = {}
        for i, pname in enumerate(sk.param_names):
            new_paths[pname] = f"skeletons/{name}/{pname}"
            self._rebind(new_paths[pname], curves.linear(self.times, motion.params[:, i]), path)
        skeletons[name] = dataclasses.replace(ss, paths=new_paths)

    def _object_start(
        self, run: _Run, entry: Any, obj: SceneObject
    ) -> tuple[dyn.Body, list[Any], float, Any, FloatArray, FloatArray]:
        """(body, ground points, ground lift, collision capsule, p0, ṗ0) of a simulated
        object as the free joint of its name (x, y, z, then ZYX angles)."""
        scale = np.asarray(run.poses[obj.paths["scale"]][0], dtype=np.float64)
        body, points, lift = rigid_body(obj, scale, entry)
        pos = np.asarray(run.poses[obj.paths["position"]], dtype=np.float64)
        quat = continuous_signs(np.asarray(run.poses[obj.paths["rotation"]], dtype=np.float64)[:2])
        angles = euler_from_quat(quat, "ZYX")
        p0, pd0 = self._start(np.concatenate([pos[:2], angles], axis=-1))
        shape = (obj.name, *collision_shape(obj, scale))
        return body, [(obj.name, q) for q in points], lift, shape, p0, pd0

    def _simulate_object(self, run: _Run, entry: Any, obj: SceneObject, path: DataPath) -> None:
        body, points, lift, _, p0, pd0 = self._object_start(run, entry, obj)
        sk = (
            SkeletonBuilder()
            .add(obj.name, Free("ZYX"))
            .build()
            .with_bodies(dyn.Bodies({obj.name: body}))
        )
        motion = self._simulated(
            run.spec,
            sk,
            p0,
            pd0,
            path,
            contacts=self._grounds(run.spec, np.eye(4), lift, points),
            gravity=run.gravity,
        )
        if motion is not None:
            self._bind_object(obj, sk.fk(motion.params)[:, 0], path)

    def _simulate_objects(self, run: _Run, items: Sequence[tuple[int, Any, SceneObject]]) -> None:
        """Two or more objects as the free roots of one skeleton, touching each other by
        their collision capsules with the friction and restitution of the first ground."""
        builder = SkeletonBuilder()
        bodies, contacts, spheres = {}, [], []
        starts = []
        for _, entry, obj in items:
            body, points, lift, shape, p0, pd0 = self._object_start(run, entry, obj)
            builder.add(obj.name, Free("ZYX"))
            bodies[obj.name] = body
            contacts += self._grounds(run.spec, np.eye(4), lift, points)
            spheres.append(shape)
            starts.append((p0, pd0))
        sk = builder.build().with_bodies(dyn.Bodies(bodies))
        g = run.spec.ground
        first = g[0] if isinstance(g, list) and g else g
        kw = {}
        if isinstance(first, PhysicsGroundSpec):
            kw = {"friction": first.friction, "restitution": first.restitution}
        motion = self._simulated(
            run.spec,
            sk,
            np.concatenate([s[0] for s in starts]),
            np.concatenate([s[1] for s in starts]),
            ("physics", "objects"),
            contacts=[*contacts, dyn.Spheres(spheres, **kw)],
            gravity=run.gravity,
        )
        if motion is None:
            return
        frames = sk.fk(motion.params)
        for k, _, obj in items:
            self._bind_object(obj, frames[:, sk.joint_index(obj.name)], ("physics", "objects", k))

    def _bind_object(self, obj: SceneObject, frames: FloatArray, path: DataPath) -> None:
        """Re-bind an object's position and rotation to its simulated frames (F, 4, 4)."""
        for c in "xyz":
            for key in (f"objects/{obj.name}/position.{c}",):
                self.ctx.bindings.pop(key, None)
                self.ctx.origins.pop(key, None)
                self.ctx.curves.pop(key, None)
        self._rebind(obj.paths["position"], curves.linear(self.times, frames[:, :3, 3]), path)
        q = continuous_signs(quat_from_matrix(frames[:, :3, :3]))
        self._rebind(obj.paths["rotation"], curves.slerp(self.times, q), path)


@dataclasses.dataclass(frozen=True)
class SecondaryChain:
    """A ``secondary`` modifier as a function of the primary motion: ``chain(motion)`` is
    :func:`animkit.dynamics.secondary` with its joints, stiffness, damping, gravity (3,) in
    the figure's frame and longest step (seconds)."""

    joints: tuple[str, ...]
    stiffness: float | list[float]
    damping: float | list[float]
    gravity: FloatArray
    max_step: float

    def __call__(self, motion: Motion) -> Motion:
        return dyn.secondary(
            motion,
            list(self.joints),
            stiffness=self.stiffness,
            damping=self.damping,
            gravity=self.gravity,
            max_step=self.max_step,
        )

    def params(self, sk: Any) -> list[int]:
        """The indices of the chain's parameters in skeleton ``sk``'s pose vector."""
        return sorted({i for j in self.joints for i in range(*sk.param_slice(j).indices(sk.dof))})
