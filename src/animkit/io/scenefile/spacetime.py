"""The ``spacetime:`` section of a scene: a Spacetime Constraints problem, checked and built.

Loading a scene builds the :class:`~animkit.spacetime.Problem` (cheap) and reports every
problem with its place in the file; solving it (seconds) is ``animkit solve`` and
:meth:`SpacetimeSetup.solve`. The character is the built-in Luxo lamp
(:func:`animkit.spacetime.luxo_skeleton`, with ``jump:`` for the classic jump's phases)
or a planar skeleton of the scene given bodies by the ``physics:`` section.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from animkit.errors import InputError
from animkit.io.scenefile.context import Section
from animkit.io.scenefile.messages import DataPath, known_list, suggest
from animkit.io.scenefile.schema_physics import EndSpec, SpacetimeSpec
from animkit.io.scenefile.settings import SceneSkeleton
from animkit.skeleton import Skeleton
from animkit.skeleton.frames import up_to_y
from animkit.typing import FloatArray

__all__ = ["SpacetimeSection", "SpacetimeSetup"]

#: The built-in character's name.
LUXO = "luxo"


@dataclass(frozen=True, eq=False)
class SpacetimeSetup:
    """A scene's spacetime problem, ready to solve.

    Attributes:
        problem: the :class:`~animkit.spacetime.Problem` (do not change it between solves).
        character: ``"luxo"`` or the scene skeleton's name.
        skeleton: the character's :class:`~animkit.Skeleton` (its own frame: z up).
        to_world: (4, 4) the character's frame in the scene's (y up).
        max_iterations, tolerance: for :func:`animkit.spacetime.solve`.
    """

    problem: Any
    character: str
    skeleton: Skeleton
    to_world: FloatArray
    max_iterations: int
    tolerance: float

    def solve(self, callback: Callable[[int, dict[str, float]], None] | None = None) -> Any:
        """Solve the problem: a :class:`~animkit.spacetime.Result` (read ``converged``)."""
        from animkit.spacetime import solve

        return solve(
            self.problem,
            max_iterations=self.max_iterations,
            tolerance=self.tolerance,
            callback=callback,
        )


class SpacetimeSection(Section):
    """Builds the spacetime section, reporting each problem at its place."""

    def build(
        self, spec: SpacetimeSpec | None, skeletons: Mapping[str, SceneSkeleton]
    ) -> SpacetimeSetup | None:
        if spec is None:
            return None
        before = self.count()
        base: DataPath = ("spacetime",)
        prob = self._problem(spec, skeletons)
        if prob is None:
            return None
        sk = prob.skeleton
        duration = spec.duration
        for key, t, end in (("start", 0.0, spec.start), ("land", duration, spec.land)):
            if end is not None:
                self._end(prob, end, t, (*base, key))
        for k, pt in enumerate(spec.poses):
            path = (*base, "poses", k)
            self._pose(prob, pt.pose, pt.velocity, pt.time, path)
        for k, pos in enumerate(spec.positions):
            path = (*base, "positions", k)
            fn = partial(prob.position, pos.joint, pos.time, pos.at, point=pos.point, axes=pos.axes)
            self._call(path, fn)
        for k, c in enumerate(spec.contacts):
            path = (*base, "contacts", k)
            if self._joint(sk, c.joint, (*path, "joint")):
                fn = partial(prob.contact, c.joint, c.points, tuple(c.during), c.friction, c.height)
                self._call(path, fn)
        for k, during in enumerate(spec.free):
            self._call((*base, "free", k), partial(prob.free, tuple(during)))
        if spec.objective is not None:
            o = spec.objective
            self._call(
                (*base, "objective"), lambda: prob.objective(o.effort, o.power, o.smoothness)
            )
        for k, ob in enumerate(spec.obstacles):
            self._call((*base, "obstacles", k), partial(prob.obstacle, ob.center, ob.radius))
        if spec.torque_limit is not None:
            self._call((*base, "torque_limit"), lambda: prob.limit_torque(spec.torque_limit))
        if self.count() > before:
            return None
        if not self._call(base, prob.knots_per_phase):
            return None
        name = spec.character
        if name == LUXO:
            to_world = up_to_y("z")
        else:
            to_world = np.asarray(skeletons[name].to_world, dtype=np.float64)
        return SpacetimeSetup(prob, name, sk, to_world, spec.max_iterations, spec.tolerance)

    # --------------------------------------------------------------------- pieces
    def _call(self, path: DataPath, fn: Callable[[], Any]) -> bool:
        try:
            fn()
        except InputError as exc:
            self.add(path, str(exc))
            return False
        return True

    def _joint(self, sk: Skeleton, joint: str, path: DataPath) -> bool:
        if joint in sk.names:
            return True
        self.add(
            path,
            f"unknown joint {joint!r}{suggest(joint, list(sk.names))}; the "
            f"character's joints: {known_list(list(sk.names))}",
        )
        return False

    def _problem(self, spec: SpacetimeSpec, skeletons: Mapping[str, SceneSkeleton]) -> Any:
        from animkit import spacetime as st

        path: DataPath = ("spacetime",)
        name = spec.character
        smooth = spec.objective.smoothness if spec.objective is not None else None
        try:
            if name == LUXO:
                if spec.jump is not None:
                    if spec.contacts or spec.free:
                        self.add(
                            (*path, "jump"),
                            "jump gives the contact and free phases: "
                            "give no contacts or free with it",
                        )
                        return None
                    j = spec.jump
                    prob = st.luxo_jump(
                        j.distance,
                        j.height,
                        spec.base_mass_scale,
                        duration=spec.duration,
                        samples=spec.samples,
                        friction=j.friction,
                        smoothness=1e-3 if smooth is None else smooth,
                    )
                    if spec.gravity is not None or spec.free_timing:
                        self.add(path, "with jump, gravity is 9.81 and the timing is free")
                    return prob
                return st.Problem(
                    st.luxo_skeleton(),
                    spec.duration,
                    spec.samples,
                    bodies=st.luxo_bodies(spec.base_mass_scale),
                    gravity=spec.gravity,
                    free_timing=spec.free_timing,
                )
            if spec.jump is not None:
                self.add((*path, "jump"), f"jump is the luxo character's; found {name!r}")
                return None
            if name not in skeletons:
                known = [LUXO, *skeletons]
                self.add(
                    (*path, "character"),
                    f"unknown character {name!r}{suggest(name, known)}; known: {', '.join(known)}",
                )
                return None
            sk = skeletons[name].skeleton
            if sk.bodies is None:
                self.add(
                    (*path, "character"),
                    f"skeleton {name!r} has no bodies: give it "
                    "bodies in physics.skeletons (with simulate: false)",
                )
                return None
            return st.Problem(
                sk, spec.duration, spec.samples, gravity=spec.gravity, free_timing=spec.free_timing
            )
        except InputError as exc:
            self.add((*path, "character"), str(exc))
            return None

    def _pose(self, prob: Any, pose: Any, velocity: float | None, t: float, path: DataPath) -> None:
        sk = prob.skeleton
        if isinstance(pose, dict):
            bad = [n for n in pose if not sk.has_param(n)]  # names or aliases
            if bad:
                self.add(
                    (*path, "pose", bad[0]),
                    f"unknown parameter {bad[0]!r}"
                    f"{suggest(bad[0], list(sk.param_names))}; the character's: "
                    f"{known_list(list(sk.param_names))}",
                )
                return
            names, values = [sk.param_name(n) for n in pose], [pose[n] for n in pose]
        else:
            if len(pose) != sk.dof:
                self.add(
                    (*path, "pose"),
                    f"expected {sk.dof} values (one per parameter: "
                    f"{known_list(list(sk.param_names))}), found {len(pose)}",
                )
                return
            names, values = list(sk.param_names), list(pose)
        self._call(path, lambda: prob.pose(t, values, velocity=velocity, params=names))

    def _end(self, prob: Any, end: EndSpec, t: float, path: DataPath) -> None:
        if end.pose is None and end.position is None:
            self.add(path, "expected a pose, a position or both")
            return
        if end.pose is not None:
            self._pose(prob, end.pose, end.velocity, t, path)
        elif end.velocity is not None:
            self.add((*path, "velocity"), "a velocity needs the pose it is the rate of")
        if end.position is not None:
            pos = end.position
            if self._joint(prob.skeleton, pos.joint, (*path, "position", "joint")):
                self._call(
                    (*path, "position"),
                    lambda: prob.position(pos.joint, t, pos.at, point=pos.point, axes=pos.axes),
                )
