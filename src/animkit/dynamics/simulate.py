"""Simulation of a figure with bodies: a symplectic integrator with joint limits and ground
contact, returning a :class:`~animkit.skeleton.Motion`.

The state is the parameters p and the generalized momentum π = M(p) ṗ. Each step of length
h is the generalized leapfrog (Störmer-Verlet for a Lagrangian system, second order and
symplectic; its implicit halves are solved by a few fixed-point sweeps):

    π½ = π + h/2 (∂L/∂p (p, ṗ½) + τ - c ṗ½)         kick
    π½ += Gᵀ λ                                      constraint impulses (limits, contact)
    p' = p + h/2 (M(p)⁻¹ + M(p')⁻¹) π½              drift
    π' = π½ + h/2 (∂L/∂p (p', ṗ') + τ - c ṗ')       kick

A parameter that no coordinate couples to (a root translation) keeps its momentum exactly,
so the linear momentum of a free figure changes only by its weight; the energy of a passive
figure oscillates within O(h²) of its start and does not drift.

Constraints act on the velocity of the drift, as impulses λ from a projected Gauss-Seidel
solve of the contact problem (Delassus matrix G M⁻¹ Gᵀ): a joint limit is one-sided
(ṗ may not carry p past it within the step), a contact point may not move into the ground
(its gap closes at most to zero within the step; a penetration is pushed out over a few
steps), with restitution on impact and Coulomb friction inside the cone |λ_t| <= μ λ_n.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.dynamics import _kernels as K
from animkit.dynamics._model import compiled, gravity_vectors
from animkit.errors import InputError
from animkit.skeleton import Motion, Skeleton

__all__ = ["Ground", "SimulatedMotion", "simulate"]

FloatArray = NDArray[np.float64]

_GRADIENT: Any = K.lagrangian_gradient_kernel
_ABA: Any = K.aba_kernel
_CRBA: Any = K.crba_kernel
_SWEEPS = 3  # fixed-point sweeps of each implicit half step
_PGS_ITERATIONS = 60
_PUSH_OUT = 0.2  # fraction of a penetration removed per step
_BOUNCE_SPEED = 1e-3  # impacts slower than this (length unit / s) do not bounce


@dataclass(frozen=True)
class Ground:
    """A ground plane, normal to the figure's up axis, at ``height`` along it.

    Args:
        height: the plane's height (length unit).
        friction: Coulomb coefficient μ >= 0.
        restitution: in [0, 1]; the normal speed kept after an impact.
        points: the contact points: None for every joint's origin, or a sequence of joint
            names or (joint, (x, y, z)) pairs with points in the joint's frame.
    """

    height: float = 0.0
    friction: float = 0.8
    restitution: float = 0.0
    points: Sequence[str | tuple[str, Sequence[float]]] | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.height):
            raise InputError(f"Ground.height: expected a finite number, found {self.height!r}")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise InputError(f"Ground.friction: expected a number >= 0, found {self.friction!r}")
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
        self._zero = np.zeros((1, sk.dof))
        self._out = np.empty((1, sk.dof))

    def gradient(self, p: FloatArray, pd: FloatArray) -> FloatArray:
        """∂L/∂p at (p, ṗ), (P,)."""
        out = np.empty((1, p.shape[0]))
        _GRADIENT(p[None], pd[None], self.gravity, *self.model, out)
        return out[0]

    def mass(self, p: FloatArray) -> FloatArray:
        out = np.empty((1, p.shape[0], p.shape[0]))
        _CRBA(p[None], *self.model, out)
        return out[0]

    def velocity(self, p: FloatArray, momentum: FloatArray) -> FloatArray:
        """M(p)⁻¹ π (P,): the articulated-body algorithm at rest without gravity."""
        if self.aba:
            out = np.empty((1, p.shape[0]))
            _ABA(p[None], self._zero, momentum[None], self.no_gravity, *self.model, out)
            return out[0]
        return np.asarray(np.linalg.solve(self.mass(p), momentum), dtype=np.float64)


class _Contacts:
    """Contact points of a ground, resolved to joints, and joint-limit rows."""

    def __init__(self, sk: Skeleton, ground: Ground | None, up: FloatArray) -> None:
        self.ground = ground
        self.up = up
        self.joints: list[int] = []
        self.points: list[FloatArray] = []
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
        self.lower = sk.lower
        self.upper = sk.upper
        self.limited = np.flatnonzero(np.isfinite(sk.lower) | np.isfinite(sk.upper))


def _moving_joints(sk: Skeleton) -> NDArray[np.bool_]:
    t = sk.tables
    moves = np.zeros(sk.num_joints, dtype=bool)
    for j in range(sk.num_joints):
        own = t.prim_start[j + 1] > t.prim_start[j]
        moves[j] = own or (t.parents[j] >= 0 and moves[t.parents[j]])
    return moves


def _impulses(
    sk: Skeleton,
    system: _System,
    contacts: _Contacts,
    p: FloatArray,
    pd: FloatArray,
    h: float,
) -> FloatArray | None:
    """Generalized impulse Gᵀ λ (P,) that makes ṗ respect limits and contact, or None."""
    rows: list[FloatArray] = []
    targets: list[float] = []
    kinds: list[int] = []  # 0 one-sided, 1 and 2 the two friction directions of contact c
    friction: list[float] = []
    for i in contacts.limited:
        for sign, gap in ((1.0, p[i] - contacts.lower[i]), (-1.0, contacts.upper[i] - p[i])):
            if math.isfinite(gap) and gap < h * abs(pd[i]) + 1e-9:
                row = np.zeros(sk.dof)
                row[i] = sign
                rows.append(row)
                targets.append(-gap / h if gap > 0 else -_PUSH_OUT * gap / h)
                kinds.append(0)
                friction.append(0.0)
    ground = contacts.ground
    if ground is not None and contacts.joints:
        up = contacts.up
        tangent1 = np.cross(up, (1.0, 0.0, 0.0) if abs(up[0]) < 0.9 else (0.0, 1.0, 0.0))
        tangent1 /= np.linalg.norm(tangent1)
        tangent2 = np.cross(up, tangent1)
        world = sk.fk(p)
        for j, pt in zip(contacts.joints, contacts.points, strict=True):
            x = world[j, :3, :3] @ pt + world[j, :3, 3]
            gap = float(up @ x - ground.height)
            if gap > 0.5 * h * (np.abs(pd).sum() + 1.0) * 4.0 + 1e-9:
                continue  # far from the ground: cheap test before the Jacobian
            jac = sk.jacobian(p, j, pt)[:3]
            normal_row = up @ jac
            vn = float(normal_row @ pd)
            if gap > h * max(-vn, 0.0) + 1e-9:
                continue
            target = -gap / h if gap > 0 else -_PUSH_OUT * gap / h
            if vn < -_BOUNCE_SPEED and ground.restitution > 0:
                target = max(target, -ground.restitution * vn)
            rows += [normal_row, tangent1 @ jac, tangent2 @ jac]
            targets += [target, 0.0, 0.0]
            kinds += [0, 1, 2]
            friction += [ground.friction] * 3
    if not rows:
        return None
    g = np.array(rows)
    m = system.mass(p)
    minv_gt = np.linalg.solve(m, g.T)
    delassus = g @ minv_gt
    velocity = g @ pd
    lam = np.zeros(len(rows))
    diag = np.maximum(np.diag(delassus), 1e-300)
    for _ in range(_PGS_ITERATIONS):
        for r in range(len(rows)):
            if kinds[r] == 0:
                v = velocity[r] + delassus[r] @ lam
                lam[r] = max(0.0, lam[r] + (targets[r] - v) / diag[r])
            elif kinds[r] == 1:
                bound = friction[r] * lam[r - 1]
                for s in (r, r + 1):
                    v = velocity[s] + delassus[s] @ lam
                    lam[s] -= v / diag[s]
                norm = math.hypot(lam[r], lam[r + 1])
                if norm > bound:
                    scale = bound / norm if norm > 0 else 0.0
                    lam[r] *= scale
                    lam[r + 1] *= scale
    impulse: FloatArray = g.T @ lam
    return impulse


def _torque(
    tau: ArrayLike | Callable[[float, FloatArray, FloatArray], ArrayLike] | None, dof: int
) -> Callable[[float, FloatArray, FloatArray], FloatArray]:
    if tau is None:
        zero = np.zeros(dof)
        return lambda t, p, pd: zero
    if callable(tau):
        fn = tau

        def call(t: float, p: FloatArray, pd: FloatArray) -> FloatArray:
            out = np.asarray(fn(t, p.copy(), pd.copy()), dtype=np.float64)
            if out.shape != (dof,) or not np.isfinite(out).all():
                raise InputError(f"tau({t:g}, p, pd): expected {dof} finite numbers")
            return out

        return call
    const = np.asarray(tau, dtype=np.float64)
    if const.shape != (dof,) or not np.isfinite(const).all():
        raise InputError(f"tau: expected {dof} finite numbers or a callable(t, p, pd)")
    return lambda t, p, pd: const


def simulate(
    sk: Skeleton,
    p0: ArrayLike,
    pd0: ArrayLike,
    duration: float,
    dt: float = 1 / 240,
    tau: ArrayLike | Callable[[float, FloatArray, FloatArray], ArrayLike] | None = None,
    contacts: Ground | None = None,
    damping: float = 0.0,
    substeps: int = 1,
    gravity: ArrayLike | None = None,
) -> Motion:
    """Simulate a figure with bodies from (p0, ṗ0) for ``duration`` seconds.

    Args:
        sk: a skeleton with bodies; its joint limits are one-sided constraints.
        p0, pd0: (P,) the start state.
        duration: seconds (> 0).
        dt: seconds between output frames; each frame is ``substeps`` integration steps.
        tau: generalized forces (P,), or ``tau(t, p, pd) -> (P,)``; None for a passive
            figure.
        contacts: a :class:`Ground`, or None.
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
    up_g = gravity_vectors(sk, None)
    up = -up_g / np.linalg.norm(up_g)
    system = _System(sk, g, damping)
    limits = _Contacts(sk, contacts, up)
    force = _torque(tau, sk.dof)
    frames = round(duration / dt)
    h = dt / substeps
    out = np.empty((frames + 1, sk.dof))
    rates = np.empty((frames + 1, sk.dof))
    out[0] = p
    rates[0] = pd
    momentum = system.mass(p) @ pd
    t = 0.0
    for frame in range(1, frames + 1):
        for _ in range(substeps):
            p, pd, momentum = _step(system, limits, force, t, p, pd, momentum, h)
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
    contacts: _Contacts,
    force: Callable[[float, FloatArray, FloatArray], FloatArray],
    t: float,
    p: FloatArray,
    pd: FloatArray,
    momentum: FloatArray,
    h: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    c = system.damping
    tau0 = force(t, p, pd)
    half = momentum + 0.5 * h * (system.gradient(p, pd) + tau0 - c * pd)
    for _ in range(_SWEEPS):
        v = system.velocity(p, half)
        half = momentum + 0.5 * h * (system.gradient(p, v) + tau0 - c * v)
    v_start = system.velocity(p, half)
    impulse = _impulses(system.sk, system, contacts, p, v_start, h)
    if impulse is not None:
        half = half + impulse
        v_start = system.velocity(p, half)
    p_new = p + h * v_start
    for _ in range(_SWEEPS):
        p_new = p + 0.5 * h * (v_start + system.velocity(p_new, half))
    v_end = system.velocity(p_new, half)
    tau1 = force(t + h, p_new, v_end)
    new_momentum = half + 0.5 * h * (system.gradient(p_new, v_end) + tau1 - c * v_end)
    return p_new, system.velocity(p_new, new_momentum), new_momentum
