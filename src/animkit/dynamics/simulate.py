"""Simulation of a figure with bodies: a symplectic integrator with joint limits and ground
contact, returning a :class:`~animkit.skeleton.Motion`.

The state is the parameters p and the generalized momentum π = M(p) ṗ. Each step of length
h is the generalized leapfrog (Störmer-Verlet for a Lagrangian system, second order and
symplectic; its implicit halves are solved by Newton's method with the analytic
Jacobians of the RNEA derivatives):

    π½ = π + h/2 (∂L/∂p (p, ṗ½) + τ - c ṗ½)         kick
    π½ += Gᵀ λ                                      constraint impulses (limits, contact)
    p' = p + h/2 (M(p)⁻¹ + M(p')⁻¹) π½              drift
    π' = π½ + h/2 (∂L/∂p (p', ṗ') + τ - c ṗ')       kick

A parameter that no coordinate couples to (a root translation) keeps its momentum exactly,
so the linear momentum of a free figure changes only by its weight; the energy of a passive
figure oscillates within O(h²) of its start and does not drift. A floating figure's
angular momentum about its centre of mass, which the step keeps only to O(h²), is restored
after every step in flight (no contact, no force or damping on its root), so both momenta
hold to rounding there (:mod:`animkit.dynamics._flight`).

Constraints act on the velocity of the drift, as impulses λ from a projected Gauss-Seidel
solve of the contact problem (Delassus matrix G M⁻¹ Gᵀ): a joint limit is one-sided
(ṗ may not carry p past it within the step), a contact point may not move into the ground
(its gap closes at most to zero within the step; a penetration is pushed out over a few
steps), with restitution on impact and Coulomb friction inside the cone |λ_t| <= μ λ_n. The
impulses act on the linearized step, so after the drift what it still pushed into the
ground or past a limit is lifted back by the smallest correction δp in the kinetic metric
(post-stabilization, from the same solve on the position rows): steps of 1/240 s hold a
tumbling figure on the ground and in its limits to a millimetre.

A step that gains energy beyond the forces' work (the explicit kicks amplifying a light
finger or toe that an impact set moving) is done as two halves, recursively; a step that
still moves an angle by more than half a turn or a length by more than the figure's size
is refused with an :class:`~animkit.errors.InputError` (:mod:`animkit.dynamics._guard`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.channels.clip import Animation
from animkit.dynamics import _kernels as K
from animkit.dynamics import _kernels_derivatives as KD
from animkit.dynamics._flight import Flight, root_params
from animkit.dynamics._guard import JUMP, advance, check_step
from animkit.dynamics._model import compiled, gravity_vectors, up_vector
from animkit.dynamics.collide import (
    ContactRows,
    SpherePairs,
    Spheres,
    normal_target,
    push_out,
    tangent_pair,
)
from animkit.dynamics.quantities import center_of_mass
from animkit.errors import InputError
from animkit.skeleton import Motion, Skeleton
from animkit.skeleton.frames import translation_params
from animkit.typing import FloatArray

__all__ = ["Ground", "SimulatedMotion", "simulate"]


_GRADIENT: Any = K.lagrangian_gradient_kernel
_DERIVATIVES: Any = KD.rnea_derivatives_composite_kernel
_ABA: Any = K.aba_kernel
_CRBA: Any = K.crba_kernel
_NEWTON = 2  # Newton iterations of each implicit half step
_PGS_ITERATIONS = 60
_SLOP = 1e-6  # penetrations and limit violations below this are left to the impulses
_CORRECTIONS = 3  # position corrections after a step, at most
_DEEP = 1e-2  # ... and so are those deeper than this before the step (x the figure's size)


@dataclass(frozen=True)
class Ground:
    """A ground plane, normal to ``up`` (default the figure's up axis), at ``height`` along
    it.

    Args:
        height: the plane's height (length unit).
        friction: Coulomb coefficient μ >= 0.
        restitution: in [0, 1]; the normal speed kept after an impact.
        points: the contact points: None for every joint's origin, or a sequence of joint
            names or (joint, (x, y, z)) pairs with points in the joint's frame.
        bounds: None for an endless plane, or ((x0, y0, z0), (x1, y1, z1)): the plane holds
            only points inside this box's extent across the up axis (a ledge, a table top).
        up: the plane's normal (3,), or None for the figure's up axis.
    """

    height: float = 0.0
    friction: float = 0.8
    restitution: float = 0.0
    points: Sequence[str | tuple[str, Sequence[float]]] | None = None
    bounds: tuple[Sequence[float], Sequence[float]] | None = None
    up: Sequence[float] | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.height):
            raise InputError(f"Ground.height: expected a finite number, found {self.height!r}")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise InputError(f"Ground.friction: expected a number >= 0, found {self.friction!r}")
        if self.bounds is not None:
            lo, hi = (np.asarray(b, dtype=np.float64) for b in self.bounds)
            if lo.shape != (3,) or hi.shape != (3,) or np.isnan(lo).any() or (lo > hi).any():
                raise InputError("Ground.bounds: expected ((x0, y0, z0), (x1, y1, z1)), x0 <= x1")
        if self.up is not None:
            u = np.asarray(self.up, dtype=np.float64)
            if u.shape != (3,) or not np.isfinite(u).all() or np.linalg.norm(u) == 0:
                raise InputError(f"Ground.up: expected a non-zero 3-vector, found {self.up!r}")
        if not (0.0 <= self.restitution <= 1.0):
            raise InputError(
                f"Ground.restitution: expected a number in [0, 1], found {self.restitution!r}"
            )


@dataclass(frozen=True, eq=False)
class SimulatedMotion(Motion):
    """A :class:`~animkit.skeleton.Motion` from :func:`simulate`, with the rates ṗ at every
    frame, ``velocities`` (F, P) per second."""

    velocities: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))


class _System:
    """The compiled pieces one step needs, for one figure."""

    def __init__(self, sk: Skeleton, gravity: FloatArray, damping: float) -> None:
        comp = compiled(sk)
        if comp.massless_params:
            names = ", ".join(repr(sk.param_names[i]) for i in comp.massless_params)
            raise InputError(f"simulate: parameter(s) {names} move no mass; give them bodies")
        self.sk = sk
        self.model = comp.model
        self.aba = comp.one_node_per_param
        self.gravity = gravity.reshape(1, 3).copy()
        self.no_gravity = np.zeros((1, 3))
        self.damping = damping
        self.total_mass = float(comp.mass)
        self.scale = self.total_mass * float(np.linalg.norm(gravity)) * sk.characteristic_length
        self._zero = np.zeros((1, sk.dof))
        self._out = np.empty((1, sk.dof))

    def gradient(self, p: FloatArray, pd: FloatArray) -> FloatArray:
        """∂L/∂p at (p, ṗ), (P,)."""
        out = np.empty((1, p.shape[0]))
        _GRADIENT(p[None], pd[None], self.gravity, self.model, out)
        return out[0]

    def momentum_derivative(self, p: FloatArray, pd: FloatArray) -> FloatArray:
        """D = ∂(M(p) ṗ)/∂p at fixed ṗ (P, P): both implicit halves' Jacobians come from it
        (∂(∂T/∂p)/∂ṗ = Dᵀ)."""
        n = p.shape[0]
        tau = np.empty((1, n))
        dp = np.empty((1, n, n))
        dpd = np.empty((1, n, n))
        _DERIVATIVES(p[None], self._zero, pd[None], self.no_gravity, self.model, tau, dp, dpd)
        return dp[0]

    def energy(self, p: FloatArray, momentum: FloatArray, pd: FloatArray) -> float:
        """The total energy ½ πᵀ ṗ - m g·c at a state (mass x length² / s²)."""
        com = center_of_mass(self.sk, p)
        return float(0.5 * momentum @ pd - self.total_mass * (com @ self.gravity[0]))

    def mass(self, p: FloatArray) -> FloatArray:
        out = np.empty((1, p.shape[0], p.shape[0]))
        _CRBA(p[None], self.model, out)
        return out[0]

    def velocity(self, p: FloatArray, momentum: FloatArray) -> FloatArray:
        """M(p)⁻¹ π (P,): the articulated-body algorithm at rest without gravity."""
        if self.aba:
            out = np.empty((1, p.shape[0]))
            _ABA(p[None], self._zero, momentum[None], self.no_gravity, self.model, out)
            return out[0]
        return np.asarray(np.linalg.solve(self.mass(p), momentum), dtype=np.float64)


class _Contacts:
    """The contact points of one ground, resolved to joints, and its frame."""

    def __init__(self, sk: Skeleton, ground: Ground | None, up: FloatArray) -> None:
        self.ground = ground
        if ground is not None and ground.up is not None:
            up = np.asarray(ground.up, dtype=np.float64)
            up = up / np.linalg.norm(up)
        self.up = up
        self.joints: list[int] = []
        self.points: list[FloatArray] = []
        self.bounds = None
        if ground is not None and ground.bounds is not None:
            self.bounds = tuple(np.asarray(b, dtype=np.float64) for b in ground.bounds)
        if ground is not None:
            if ground.points is None:
                movers = _moving_joints(sk)
                self.joints = [j for j in range(sk.num_joints) if movers[j]]
                self.points = [np.zeros(3)] * len(self.joints)
            else:
                for i, item in enumerate(ground.points):
                    name, point = (item, (0.0, 0.0, 0.0)) if isinstance(item, str) else item
                    pt = np.asarray(point, dtype=np.float64)
                    if pt.shape != (3,) or not np.isfinite(pt).all():
                        raise InputError(f"Ground.points[{i}]: expected 3 finite numbers")
                    self.joints.append(sk.joint_index(name))
                    self.points.append(pt)
        self.joint_array = np.array(self.joints, dtype=np.int64)
        self.point_array = np.array(self.points, dtype=np.float64).reshape(-1, 3)
        self.along_up = np.abs(self.up) >= 0.5
        self.tangents = tangent_pair(self.up)


class _Constraints:
    """The joint limits, the grounds and the sphere pairs of one simulation."""

    def __init__(
        self,
        sk: Skeleton,
        grounds: Sequence[Ground],
        up: FloatArray,
        spheres: Sequence[Spheres] = (),
    ) -> None:
        self.lower = sk.lower
        self.upper = sk.upper
        self.limited = np.flatnonzero(np.isfinite(sk.lower) | np.isfinite(sk.upper))
        self.grounds = [_Contacts(sk, g, up) for g in grounds]
        self.pairs = [SpherePairs(sk, s) for s in spheres]


def _moving_joints(sk: Skeleton) -> NDArray[np.bool_]:
    t = sk.tables
    moves = np.zeros(sk.num_joints, dtype=bool)
    for j in range(sk.num_joints):
        own = t.prim_start[j + 1] > t.prim_start[j]
        moves[j] = own or (t.parents[j] >= 0 and moves[t.parents[j]])
    return moves


@numba.njit(cache=True)
def _projected_gauss_seidel(delassus, velocity, targets, kinds, friction, lam, iterations):
    """Impulses lam (R,): one-sided rows (kind 0) with G ṗ + A lam >= target, friction
    pairs (kinds 1, 2) inside the disc of radius μ times the normal impulse before them."""
    n = lam.shape[0]
    for _ in range(iterations):
        for r in range(n):
            kind = kinds[r]
            if kind == 2:
                continue
            if kind == 0:
                v = velocity[r]
                for c in range(n):
                    v += delassus[r, c] * lam[c]
                d = max(delassus[r, r], 1e-300)
                lam[r] = max(0.0, lam[r] + (targets[r] - v) / d)
                continue
            bound = friction[r] * lam[r - 1]
            for s in (r, r + 1):
                v = velocity[s]
                for c in range(n):
                    v += delassus[s, c] * lam[c]
                lam[s] -= v / max(delassus[s, s], 1e-300)
            norm = math.hypot(lam[r], lam[r + 1])
            if norm > bound:
                scale = bound / norm if norm > 0 else 0.0
                lam[r] *= scale
                lam[r + 1] *= scale


_PGS: Any = _projected_gauss_seidel


def _ground_rows(
    sk: Skeleton,
    contacts: _Contacts,
    p: FloatArray,
    pd: FloatArray,
    h: float,
    out: ContactRows,
) -> None:
    """Append the normal and two friction rows of every contact point near one ground."""
    ground = contacts.ground
    if ground is None or not contacts.joints:
        return
    up = contacts.up
    world = sk.fk(p)[contacts.joint_array]
    x = np.einsum("cab,cb->ca", world[:, :3, :3], contacts.point_array) + world[:, :3, 3]
    gap = x @ up - ground.height
    reach = 10.0 * h * (np.abs(pd).sum() + 1.0) + 1e-9  # a cheap test before the Jacobians
    near = gap <= reach
    if contacts.bounds is not None:
        lo, hi = contacts.bounds
        inside = ((x >= lo) | contacts.along_up) & ((x <= hi) | contacts.along_up)
        near &= inside.all(axis=1)
    for c in np.flatnonzero(near):
        j, pt = contacts.joints[c], contacts.points[c]
        jac = sk.jacobian(p, j, pt)[:3]
        normal_row = up @ jac
        target = normal_target(float(gap[c]), float(normal_row @ pd), h, ground.restitution)
        if target is None:
            continue
        out.contact(jac, up, contacts.tangents, target, ground.friction)


def _impulses(
    sk: Skeleton,
    system: _System,
    contacts: _Constraints,
    p: FloatArray,
    pd: FloatArray,
    h: float,
) -> FloatArray | None:
    """Generalized impulse Gᵀ λ (P,) that makes ṗ respect limits and contact, or None."""
    out = ContactRows()
    for i in contacts.limited:
        for sign, gap in ((1.0, p[i] - contacts.lower[i]), (-1.0, contacts.upper[i] - p[i])):
            if math.isfinite(gap) and gap < h * abs(pd[i]) + 1e-9:
                row = np.zeros(sk.dof)
                row[i] = sign
                out.one_sided(row, -gap / h if gap > 0 else push_out(gap, h))
    for ground_contacts in contacts.grounds:
        _ground_rows(sk, ground_contacts, p, pd, h, out)
    for pairs in contacts.pairs:
        pairs.rows(sk, p, pd, h, out)
    if not out.rows:
        return None
    g = np.array(out.rows)
    m = system.mass(p)
    minv_gt = np.linalg.solve(m, g.T)
    delassus = g @ minv_gt
    velocity = g @ pd
    lam = np.zeros(len(out.rows))
    targets, kinds, friction = out.arrays()
    _PGS(delassus, velocity, targets, kinds, friction, lam, _PGS_ITERATIONS)
    impulse: FloatArray = g.T @ lam
    return impulse


def _position_correction(
    sk: Skeleton, system: _System, contacts: _Constraints, p_old: FloatArray, p: FloatArray
) -> FloatArray | None:
    """δp (P,) of least kinetic metric |δp|_M that lifts the contact points that the step
    from p_old took into the ground back onto it, and the parameters it took past their
    limits back to them (post-stabilization: the velocity-level impulses act on the
    linearized step, which at long steps leaves a small penetration); None when nothing
    is violated. What was already deep before the step (a point that came in from the side
    of a bounded ground) is left to the impulses' gentle push-out."""
    rows: list[FloatArray] = []
    targets: list[float] = []
    for i in contacts.limited:
        for sign, lim in ((1.0, contacts.lower[i]), (-1.0, contacts.upper[i])):
            gap, before = sign * (p[i] - lim), sign * (p_old[i] - lim)
            if gap < -_SLOP and before > -_DEEP:
                row = np.zeros(sk.dof)
                row[i] = sign
                rows.append(row)
                targets.append(-gap)
    deep = _DEEP * sk.characteristic_length
    for c in contacts.grounds:
        ground = c.ground
        if ground is None or not c.joints:
            continue
        both = np.stack([sk.fk(p_old)[c.joint_array], sk.fk(p)[c.joint_array]])
        x = np.einsum("tcab,cb->tca", both[..., :3, :3], c.point_array) + both[..., :3, 3]
        before, gap = x @ c.up - ground.height
        below = (gap < -_SLOP) & (before > -deep)
        if c.bounds is not None:
            lo, hi = c.bounds
            inside = ((x[1] >= lo) | c.along_up) & ((x[1] <= hi) | c.along_up)
            below &= inside.all(axis=1)
        for k in np.flatnonzero(below):
            rows.append(c.up @ sk.jacobian(p, c.joints[k], c.points[k])[:3])
            targets.append(-float(gap[k]))
    for pairs in contacts.pairs:
        pairs.corrections(sk, p_old, p, _SLOP, deep, rows, targets)
    if not rows:
        return None
    g = np.array(rows)
    minv_gt = np.linalg.solve(system.mass(p), g.T)
    delassus = g @ minv_gt
    n = len(rows)
    lam = np.zeros(n)
    kinds = np.where(np.diag(delassus) > 1e-12 * np.abs(delassus).max(), 0, 2)  # 2: skipped
    _PGS(delassus, np.zeros(n), np.array(targets), kinds, np.zeros(n), lam,
         _PGS_ITERATIONS)  # fmt: skip
    correction: FloatArray = minv_gt @ lam
    return correction


def _torque(tau: object, sk: Skeleton) -> Callable[[float, FloatArray, FloatArray], FloatArray]:
    dof = sk.dof
    if tau is None:
        zero = np.zeros(dof)
        return lambda t, p, pd: zero
    if hasattr(tau, "sample") and hasattr(tau, "targets"):  # a Clip or a layer stack
        return _clip_torque(tau, sk)
    if callable(tau):
        fn = tau

        def call(t: float, p: FloatArray, pd: FloatArray) -> FloatArray:
            out = np.asarray(fn(t, p.copy(), pd.copy()), dtype=np.float64)
            if out.shape != (dof,) or not np.isfinite(out).all():
                raise InputError(f"tau({t:g}, p, pd): expected {dof} finite numbers")
            return out

        return call
    try:
        const = np.asarray(tau, dtype=np.float64)
    except (TypeError, ValueError):
        const = np.zeros(0)
    if const.shape != (dof,) or not np.isfinite(const).all():
        raise InputError(
            f"tau: expected {dof} finite numbers, a callable(t, p, pd) or a Clip of "
            "skeletons/<name>/<parameter> channels"
        )
    return lambda t, p, pd: const


def _clip_torque(
    clip: Animation, sk: Skeleton
) -> Callable[[float, FloatArray, FloatArray], FloatArray]:
    """Torques from a clip's ``skeletons/<name>/<parameter>`` channels (others zero)."""
    names = {path.split("/")[1] for path in clip.targets if path.startswith("skeletons/")}
    if len(names) != 1:
        raise InputError(
            "tau: expected a Clip driving the parameters of one skeleton "
            f"(skeletons/<name>/<parameter>), found skeletons {sorted(names)}"
        )
    (name,) = names
    clip.sample(np.zeros(1)).skeleton_params(
        name, sk.param_names, None, sk.param_aliases
    )  # names checked here

    def call(t: float, p: FloatArray, pd: FloatArray) -> FloatArray:
        out = clip.sample(np.array([t])).skeleton_params(
            name, sk.param_names, None, sk.param_aliases
        )[0]
        return np.asarray(out, dtype=np.float64)

    return call


def simulate(
    sk: Skeleton,
    p0: ArrayLike,
    pd0: ArrayLike,
    duration: float,
    dt: float = 1 / 240,
    tau: ArrayLike | Callable[[float, FloatArray, FloatArray], ArrayLike] | Animation | None = None,
    contacts: Ground | Spheres | Sequence[Ground | Spheres] | None = None,
    damping: float = 0.0,
    substeps: int = 1,
    gravity: ArrayLike | None = None,
) -> SimulatedMotion:
    """Simulate a figure with bodies from (p0, ṗ0) for ``duration`` seconds.

    Args:
        sk: a skeleton with bodies; its joint limits are one-sided constraints.
        p0, pd0: (P,) the start state.
        duration: seconds (> 0).
        dt: seconds between output frames; each frame is ``substeps`` integration steps.
        tau: generalized forces (P,), ``tau(t, p, pd) -> (P,)``, or a
            :class:`~animkit.channels.Clip` whose ``skeletons/<name>/<parameter>`` channels
            give them over time (parameters it does not drive get none); None for a
            passive figure.
        contacts: a :class:`Ground` (or several: a floor and a ledge), a
            :class:`~animkit.dynamics.Spheres` contact among the figure's bodies (free
            bodies simulated together as the roots of one skeleton collide through it),
            a sequence of these, or None.
        damping: viscous joint damping c >= 0 (τ = -c ṗ).
        gravity: (3,); None for 9.81 against the figure's up axis.

    Returns:
        a :class:`SimulatedMotion` (a :class:`~animkit.skeleton.Motion` with
        ``velocities``), frames every ``dt`` from 0 to ``duration``
        (``round(duration / dt) + 1`` frames).
    """
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration: expected a positive number of seconds, found {duration!r}")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"dt: expected a positive number of seconds, found {dt!r}")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise InputError(f"substeps: expected an integer >= 1, found {substeps!r}")
    if not (math.isfinite(damping) and damping >= 0):
        raise InputError(f"damping: expected a number >= 0, found {damping!r}")
    p = np.array(p0, dtype=np.float64)
    pd = np.array(pd0, dtype=np.float64)
    for name, a in (("p0", p), ("pd0", pd)):
        if a.shape != (sk.dof,) or not np.isfinite(a).all():
            raise InputError(f"{name}: expected {sk.dof} finite numbers, found shape {a.shape}")
    g = np.asarray(gravity_vectors(sk, gravity), dtype=np.float64)
    if g.shape != (3,):
        raise InputError(f"gravity: expected 3 numbers, found shape {g.shape}")
    up = up_vector(sk)
    system = _System(sk, g, damping)
    items = [contacts] if isinstance(contacts, (Ground, Spheres)) else list(contacts or [])
    for i, g_ in enumerate(items):
        if not isinstance(g_, (Ground, Spheres)):
            raise InputError(f"contacts[{i}]: expected a Ground or Spheres, found {g_!r}")
    grounds = [g_ for g_ in items if isinstance(g_, Ground)]
    spheres = [g_ for g_ in items if isinstance(g_, Spheres)]
    limits = _Constraints(sk, grounds, up, spheres)
    force = _torque(tau, sk)
    frames = round(duration / dt)
    h = dt / substeps
    out = np.empty((frames + 1, sk.dof))
    rates = np.empty((frames + 1, sk.dof))
    out[0] = p
    rates[0] = pd
    momentum = system.mass(p) @ pd
    root = root_params(system.model) if damping == 0.0 else None
    flight = None if root is None else Flight(system.model, root, g)
    if flight is not None:
        flight.start(p, pd)
    t = 0.0
    lengths = translation_params(sk)

    def step(t: float, p: FloatArray, pd: FloatArray, momentum: FloatArray, h: float) -> Any:
        return _step(system, limits, force, t, p, pd, momentum, h, flight)

    def accept(t: float, p: FloatArray, pd: FloatArray, momentum: FloatArray, new: Any) -> bool:
        """Whether a step gained no more energy than the forces' work and its own error."""
        p1, pd1, m1 = new
        if not (np.isfinite(p1).all() and np.isfinite(m1).all()):
            return False
        gain = system.energy(p1, m1, pd1) - system.energy(p, momentum, pd)
        work = abs(float(force(t, p, pd) @ (p1 - p)))
        return bool(gain <= JUMP * (system.scale + 0.5 * float(momentum @ pd)) + work)

    for frame in range(1, frames + 1):
        for sub in range(substeps):
            p_new, pd, momentum = advance(step, accept, flight, t, p, pd, momentum, h)
            check_step(sk, lengths, p, p_new, (frame - 1) * substeps + sub + 1, t, h, substeps)
            p = p_new
            t += h
        if not (np.isfinite(p).all() and np.isfinite(pd).all()):
            raise InputError(
                f"simulate: the state left the finite numbers at t = {t:g} s (the step "
                f"dt / substeps = {h:g} s is too long for this figure, or a pose is singular)"
            )
        out[frame] = p
        rates[frame] = pd
    return SimulatedMotion(sk, out, dt, velocities=rates)


def _step(
    system: _System,
    contacts: _Constraints,
    force: Callable[[float, FloatArray, FloatArray], FloatArray],
    t: float,
    p: FloatArray,
    pd: FloatArray,
    momentum: FloatArray,
    h: float,
    flight: Flight | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    c = system.damping
    tau0 = force(t, p, pd)
    eye = np.eye(p.shape[0])
    # kick: solve K(π½) = π½ - π - h/2 (∂L/∂p(p, M⁻¹π½) + τ - c M⁻¹π½) = 0 by Newton
    half = momentum + 0.5 * h * (system.gradient(p, pd) + tau0 - c * pd)
    m_start = system.mass(p)
    for _ in range(_NEWTON):
        v = system.velocity(p, half)
        residual = half - momentum - 0.5 * h * (system.gradient(p, v) + tau0 - c * v)
        d = system.momentum_derivative(p, v)
        jac = eye - 0.5 * h * np.linalg.solve(m_start.T, d - c * eye).T
        half = half - np.linalg.solve(jac, residual)
    v_start = system.velocity(p, half)
    impulse = _impulses(system.sk, system, contacts, p, v_start, h)
    if impulse is not None:
        half = half + impulse
        v_start = system.velocity(p, half)
    # drift: solve p' = p + h/2 (M(p)⁻¹ + M(p')⁻¹) π½ by Newton (∂(M⁻¹π)/∂p = -M⁻¹ D)
    p_new = p + h * v_start
    for _ in range(_NEWTON):
        v_new = system.velocity(p_new, half)
        residual = p_new - p - 0.5 * h * (v_start + v_new)
        d = system.momentum_derivative(p_new, v_new)
        jac = eye + 0.5 * h * np.linalg.solve(system.mass(p_new), d)
        p_new = p_new - np.linalg.solve(jac, residual)
    for _ in range(_CORRECTIONS):  # lift what the step pushed in (linearized: twice)
        correction = _position_correction(system.sk, system, contacts, p, p_new)
        if correction is None:
            break
        p_new = p_new + correction
    v_end = system.velocity(p_new, half)
    tau1 = force(t + h, p_new, v_end)
    new_momentum = half + 0.5 * h * (system.gradient(p_new, v_end) + tau1 - c * v_end)
    if flight is not None:  # a floating figure: its centroidal momentum, exact in flight
        free = flight.unforced(tau0, impulse) and flight.unforced(tau1, None)
        new_momentum = flight.step(p_new, new_momentum, system.mass(p_new), h, free)
    return p_new, system.velocity(p_new, new_momentum), new_momentum
