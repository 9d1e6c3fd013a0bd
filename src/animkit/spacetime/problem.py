"""A spacetime motion problem: what the animator asks for (Witkin & Kass 1988).

The animator says where the figure is at given times (poses, joint positions), when it
touches the ground (contact phases with friction) and when it flies (free phases), and
what to minimize (muscle effort, power); :func:`animkit.spacetime.solve` finds the motion.

Times are seconds from 0 to ``duration``; lengths are the skeleton's unit; forces newtons
(mass unit x length / s^2).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.spacetime.model import PlanarBody, PlanarModel

__all__ = ["Contact", "Obstacle", "Problem"]


@dataclass(frozen=True)
class Contact:
    """A contact phase: points of one joint's body held still on the ground, pushed by forces
    inside the friction cone.

    Attributes:
        joint: the joint whose body touches.
        points: (K, 3) contact points in the joint's frame, length unit.
        during: (start, end) seconds.
        friction: Coulomb coefficient mu: |tangential| <= mu * normal, normal >= 0.
        height: ground height under the points (length unit).
    """

    joint: str
    points: NDArray[np.float64]
    during: tuple[float, float]
    friction: float
    height: float


@dataclass(frozen=True)
class Obstacle:
    """A round obstacle (a bar seen end-on): figure points keep out of the disc.

    Attributes:
        center: (x, z) of the disc, length unit.
        radius: length unit.
    """

    center: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class Target:
    """One boundary condition: a pose (kind "pose", "velocity") or a point (kind "position")."""

    kind: str
    time: float
    values: NDArray[np.float64]
    params: NDArray[np.int64]  # parameter indices (pose, velocity) or ()
    joint: int = -1
    point: tuple[float, float] = (0.0, 0.0)


def _time(t: object, duration: float, what: str) -> float:
    try:
        v = float(t)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected a time in seconds, found {t!r}") from None
    if not (0.0 <= v <= duration + 1e-12):
        raise InputError(f"{what}: expected a time in [0, {duration}] s, found {v}")
    return min(v, duration)


def _interval(during: object, duration: float, what: str) -> tuple[float, float]:
    lo: object
    hi: object
    try:
        lo, hi = during  # type: ignore[misc]
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected (start, end) in seconds, found {during!r}") from None
    a, b = _time(lo, duration, what), _time(hi, duration, what)
    if not b > a:
        raise InputError(f"{what}: expected start < end, found ({a}, {b})")
    return a, b


def _planar_bodies(bodies: Mapping[str, Any]) -> dict[str, PlanarBody]:
    """PlanarBody per joint, from PlanarBody values or from :mod:`animkit.dynamics` bodies
    (mass, com (3,), inertia (3, 3) about the centre of mass: its yy moment is used)."""
    out = {}
    for name, b in bodies.items():
        if isinstance(b, PlanarBody):
            out[name] = b
            continue
        inertia = np.asarray(b.inertia, dtype=np.float64)
        iyy = float(inertia[1, 1] if inertia.ndim == 2 else inertia[1])
        com = np.asarray(b.com, dtype=np.float64)
        out[name] = PlanarBody(float(b.mass), (float(com[0]), float(com[1]), float(com[2])), iyy)
    return out


class Problem:
    """A spacetime problem on a planar figure, sampled at ``samples`` knots in time.

    Args:
        skeleton: a planar skeleton (see :class:`~animkit.spacetime.PlanarModel`).
        duration: seconds, > 0.
        samples: number of knot times (>= 3); the equations of motion hold at every knot
            and at the midpoint of every interval.
        bodies: joint name -> :class:`PlanarBody` (mass, com, inertia about y); default
            the skeleton's own ``bodies`` (:meth:`Skeleton.with_bodies`), whose yy moments
            are used.
        gravity: m/s^2 along -z (default 9.81).
        free_timing: let the optimizer move the times at which phases change (take-off
            and landing), keeping the total duration.
        min_phase: shortest phase with free timing, seconds.
        timing_range: with free timing, each phase lasts between these multiples of its
            given duration.
        com_root: the root's translation parameters stand for the centre of mass (see
            :meth:`PlanarModel.with_com_root`): then the flight is an exact parabola. Pose
            targets on those parameters are then centre-of-mass positions; results convert
            back with ``prob.model.skeleton_params``.
        flight_laws: in every phase without contact, impose the flight's conservation laws
            at every collocation row (the centre of mass on one parabola, the angular
            momentum about it constant) beside the root's equations of motion, with two
            more acceleration terms per flight interval and root coordinate (see
            :mod:`animkit.spacetime._flight`); off, the laws hold only to the collocation
            error (millimetres at 50 samples).

    Raises:
        InputError: on a bad duration, sample count, or a skeleton that is not planar.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        duration: float = 1.0,
        samples: int = 50,
        *,
        bodies: Mapping[str, PlanarBody] | None = None,
        gravity: float | None = None,
        free_timing: bool = False,
        min_phase: float | None = None,
        timing_range: tuple[float, float] = (0.5, 1.5),
        com_root: bool = False,
        flight_laws: bool = True,
    ) -> None:
        if not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
            raise InputError(f"Problem duration: expected seconds > 0, found {duration!r}")
        if not isinstance(samples, int) or samples < 3:
            raise InputError(f"Problem samples: expected an integer >= 3, found {samples!r}")
        if bodies is None:
            bodies = getattr(skeleton, "bodies", None)
        if not bodies:
            raise InputError(
                "Problem bodies: expected joint name -> PlanarBody(mass, com, inertia), or a "
                "skeleton with bodies"
            )
        self.skeleton = skeleton
        self.duration = float(duration)
        self.samples = samples
        self.model = PlanarModel(skeleton, _planar_bodies(bodies), gravity)
        if com_root:
            self.model = self.model.with_com_root()
        self.free_timing = bool(free_timing)
        self.flight_laws = bool(flight_laws)
        self.min_phase = 0.1 * self.duration / 3 if min_phase is None else float(min_phase)
        self.timing_range = (float(timing_range[0]), float(timing_range[1]))
        self.targets: list[Target] = []
        self._contacts: list[Contact] = []
        self._free: list[tuple[float, float]] = []
        self.effort = 1.0
        self.power = 0.0
        self.smoothness = 0.0
        self.torque_limit: NDArray[np.float64] | None = None
        self.obstacles: list[Obstacle] = []
        self.clearance_points: list[tuple[int, tuple[float, float]]] = self._default_points()
        self.initial_guess: NDArray[np.float64] | None = None

    def _default_points(self) -> list[tuple[int, tuple[float, float]]]:
        """Every joint's origin must stay above the ground."""
        return [(j, (0.0, 0.0)) for j in range(self.skeleton.num_joints)]

    # --- what the animator asks -------------------------------------------------------------

    def pose(
        self,
        t: float,
        p: ArrayLike,
        *,
        velocity: ArrayLike | None = None,
        params: Sequence[str] | None = None,
    ) -> Problem:
        """Fix the pose (and optionally its rate, e.g. ``velocity=0`` to stand still) at t.

        ``p``: (P,) or one value per name in ``params`` (a subset of the skeleton's
        parameter names). Returns the problem, for chaining.
        """
        t = _time(t, self.duration, "pose time")
        sk = self.skeleton
        idx = np.arange(sk.dof) if params is None else np.array([sk.param_index(n) for n in params])
        values = np.broadcast_to(np.asarray(p, dtype=np.float64), idx.shape).copy()
        if not np.isfinite(values).all():
            raise InputError(f"pose at t={t}: expected {idx.size} finite numbers, found {p!r}")
        self.targets.append(Target("pose", t, values, idx))
        if velocity is not None:
            vel = np.broadcast_to(np.asarray(velocity, dtype=np.float64), idx.shape).copy()
            self.targets.append(Target("velocity", t, vel, idx))
        return self

    def position(
        self,
        joint: str,
        t: float,
        xyz: ArrayLike,
        *,
        point: ArrayLike = (0.0, 0.0, 0.0),
        axes: str = "xz",
    ) -> Problem:
        """Put ``point`` (3,) of ``joint``'s frame at world ``xyz`` (3,) at time t (y is the
        plane's normal). ``axes``: which world coordinates to fix, "x", "z" or "xz"; fix only
        "x" where a contact already holds the height (a repeated constraint is redundant)."""
        t = _time(t, self.duration, f"position of {joint!r} time")
        j = self.skeleton.joint_index(joint)
        x = np.asarray(xyz, dtype=np.float64).reshape(-1)
        pt = np.asarray(point, dtype=np.float64).reshape(-1)
        if x.shape != (3,) or pt.shape != (3,) or not np.isfinite(x).all():
            raise InputError(f"position of {joint!r}: expected xyz and point of 3 numbers")
        if axes not in ("x", "z", "xz"):
            raise InputError(
                f"position of {joint!r} axes: expected 'x', 'z' or 'xz', found {axes!r}"
            )
        which = np.array([d for d, a in enumerate("xz") if a in axes], dtype=np.int64)
        target = Target("position", t, x[[0, 2]], which, j, (pt[0], pt[2]))
        self.targets.append(target)
        return self

    def contact(
        self,
        joint: str,
        points: ArrayLike,
        during: tuple[float, float],
        friction: float = 0.8,
        height: float = 0.0,
    ) -> Problem:
        """A stance phase: ``points`` (K, 3) of ``joint`` stay on the ground at ``height``."""
        self.skeleton.joint_index(joint)
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        span = _interval(during, self.duration, f"contact of {joint!r} during")
        if not (math.isfinite(friction) and friction >= 0):
            raise InputError(f"contact of {joint!r}: expected friction >= 0, found {friction}")
        self._contacts.append(Contact(joint, pts, span, float(friction), float(height)))
        return self

    def free(self, during: tuple[float, float]) -> Problem:
        """A flight phase: no external force but gravity."""
        self._free.append(_interval(during, self.duration, "free during"))
        return self

    def objective(
        self, effort: float = 1.0, power: float = 0.0, smoothness: float | None = None
    ) -> Problem:
        """Minimize effort * integral |tau|^2 dt + power * integral sum_i (tau_i pd_i)^2 dt
        over the actuated joints (the root is unactuated), plus ``smoothness`` times the
        mean squared acceleration (in the figure's own units, so a weight of 1e-3 is a
        small fraction of a typical effort): it keeps light parts from wandering."""
        if not (effort >= 0 and power >= 0 and effort + power > 0):
            raise InputError(
                f"objective: expected effort, power >= 0, not both 0; found {effort}, {power}"
            )
        self.effort, self.power = float(effort), float(power)
        if smoothness is not None:
            if not smoothness >= 0:
                raise InputError(f"objective smoothness: expected >= 0, found {smoothness}")
            self.smoothness = float(smoothness)
        return self

    def limit_torque(self, limit: ArrayLike) -> Problem:
        """|tau| <= limit on every actuated parameter, (P,) or one number (inf for none)."""
        lim = np.broadcast_to(np.asarray(limit, dtype=np.float64), (self.skeleton.dof,))
        if (lim <= 0).any():
            raise InputError(f"limit_torque: expected limits > 0, found {limit!r}")
        self.torque_limit = lim.copy()
        return self

    def obstacle(self, center: ArrayLike, radius: float) -> Problem:
        """A disc (x, z) the figure's clearance points keep out of, at every collocation time."""
        c = np.asarray(center, dtype=np.float64).reshape(-1)
        if c.shape != (2,) or not radius > 0:
            raise InputError(f"obstacle: expected center (x, z) and radius > 0, found {center!r}")
        self.obstacles.append(Obstacle((float(c[0]), float(c[1])), float(radius)))
        return self

    def clearance(self, points: Sequence[tuple[str, ArrayLike]]) -> Problem:
        """Replace the points that must stay above the ground: (joint, (3,) offset) pairs."""
        out = []
        for joint, off in points:
            o = np.asarray(off, dtype=np.float64).reshape(-1)
            out.append((self.skeleton.joint_index(joint), (float(o[0]), float(o[-1]))))
        self.clearance_points = out
        return self

    # --- what the solver reads ------------------------------------------------------------

    @property
    def contacts(self) -> tuple[Contact, ...]:
        """The contact phases, in the order given."""
        return tuple(self._contacts)

    def phases(self) -> list[tuple[float, float, tuple[int, ...]]]:
        """The phases (start, end, indices of the active contacts), tiling [0, duration].

        Raises:
            InputError: where a time is neither in contact nor declared free.
        """
        cuts = {0.0, self.duration}
        for c in self._contacts:
            cuts.update(c.during)
        for f in self._free:
            cuts.update(f)
        times = sorted(cuts)
        out = []
        for a, b in itertools.pairwise(times):
            if b - a < 1e-9:
                continue
            mid = 0.5 * (a + b)
            active = tuple(
                i for i, c in enumerate(self._contacts) if c.during[0] < mid < c.during[1]
            )
            free = any(f[0] < mid < f[1] for f in self._free)
            if not active and not free:
                raise InputError(
                    f"Problem phases: ({a}, {b}) s is neither a contact phase nor declared "
                    "free; add prob.contact(...) or prob.free(during=...)"
                )
            out.append((a, b, active))
        return out

    def knots_per_phase(self) -> list[int]:
        """Intervals per phase: samples - 1 intervals shared in proportion to duration."""
        spans = [b - a for a, b, _ in self.phases()]
        total = self.samples - 1
        if total < len(spans):
            raise InputError(
                f"Problem samples: expected at least {len(spans) + 1} for {len(spans)} phases"
            )
        raw = np.array(spans) / self.duration * total
        n = np.maximum(1, np.floor(raw).astype(int))
        while n.sum() < total:
            n[int(np.argmax(raw - n))] += 1
        while n.sum() > total:
            n[int(np.argmax(n - raw))] -= 1
        return [int(v) for v in n]

    def summary(self) -> dict[str, Any]:
        """A readable description of the problem."""
        return {
            "duration": self.duration,
            "samples": self.samples,
            "phases": self.phases(),
            "contacts": self.contacts,
            "targets": len(self.targets),
            "free_timing": self.free_timing,
        }
