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
solve of the limits, grounds and sphere pairs, and what the linearized step still pushed
into the ground or past a limit is lifted back after the drift
(:mod:`animkit.dynamics.simulate_contact`): steps of 1/240 s hold a tumbling figure on the
ground and in its limits to a millimetre. Damping and armature (rotor inertia on the mass
matrix's diagonal, :mod:`animkit.dynamics.simulate_system`) are given per parameter.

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

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels.clip import Animation
from animkit.dynamics._flight import Flight, root_params
from animkit.dynamics._guard import JUMP, advance, check_step
from animkit.dynamics._model import gravity_vectors, up_vector
from animkit.dynamics.collide import Spheres
from animkit.dynamics.simulate_contact import (
    Constraints,
    Ground,
    impulses,
    position_correction,
)
from animkit.dynamics.simulate_linalg import lu_solve
from animkit.dynamics.simulate_system import Force, System, per_param, torque
from animkit.errors import InputError
from animkit.skeleton import Motion, Skeleton
from animkit.skeleton.frames import translation_params
from animkit.typing import FloatArray

__all__ = ["Ground", "SimulatedMotion", "simulate"]

_NEWTON = 2  # Newton iterations of each implicit half step
_CORRECTIONS = 3  # position corrections after a step, at most


@dataclass(frozen=True, eq=False)
class SimulatedMotion(Motion):
    """A :class:`~animkit.skeleton.Motion` from :func:`simulate`, with the rates ṗ at every
    frame, ``velocities`` (F, P) per second."""

    velocities: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))


def simulate(
    sk: Skeleton,
    p0: ArrayLike,
    pd0: ArrayLike,
    duration: float,
    dt: float = 1 / 240,
    tau: ArrayLike | Callable[[float, FloatArray, FloatArray], ArrayLike] | Animation | None = None,
    contacts: Ground | Spheres | Sequence[Ground | Spheres] | None = None,
    damping: ArrayLike = 0.0,
    substeps: int = 1,
    gravity: ArrayLike | None = None,
    armature: ArrayLike = 0.0,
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
        damping: viscous joint damping c >= 0 (τ = -c ṗ): one number for every
            parameter, or (P,) one per parameter.
        gravity: (3,); None for 9.81 against the figure's up axis.
        armature: inertia added to the mass matrix's diagonal (mass x length² for an
            angle, mass for a length; see :mod:`animkit.dynamics.simulate_system`): one
            number for every parameter outside a free root's chain, or (P,) one per
            parameter; :func:`~animkit.dynamics.joint_armature` gives one scaled to the
            segments. 0 for none.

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
    p = np.array(p0, dtype=np.float64)
    pd = np.array(pd0, dtype=np.float64)
    for name, a in (("p0", p), ("pd0", pd)):
        if a.shape != (sk.dof,) or not np.isfinite(a).all():
            raise InputError(f"{name}: expected {sk.dof} finite numbers, found shape {a.shape}")
    g = np.asarray(gravity_vectors(sk, gravity), dtype=np.float64)
    if g.shape != (3,):
        raise InputError(f"gravity: expected 3 numbers, found shape {g.shape}")
    up = up_vector(sk)
    c = per_param(sk, damping, "damping", root_too=True)
    system = System(sk, g, c, per_param(sk, armature, "armature", root_too=False))
    items = [contacts] if isinstance(contacts, (Ground, Spheres)) else list(contacts or [])
    for i, g_ in enumerate(items):
        if not isinstance(g_, (Ground, Spheres)):
            raise InputError(f"contacts[{i}]: expected a Ground or Spheres, found {g_!r}")
    grounds = [g_ for g_ in items if isinstance(g_, Ground)]
    spheres = [g_ for g_ in items if isinstance(g_, Spheres)]
    limits = Constraints(sk, grounds, up, spheres)
    force = torque(tau, sk)
    frames = round(duration / dt)
    h = dt / substeps
    out = np.empty((frames + 1, sk.dof))
    rates = np.empty((frames + 1, sk.dof))
    out[0] = p
    rates[0] = pd
    momentum = system.mass(p) @ pd
    root = root_params(system.model)
    if root is not None and c[root].any():  # damped against the world: not in flight
        root = None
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
        start = system.energy(p, momentum, pd)  # the end of the step before: kept
        gain = system.energy(p1, m1, pd1) - start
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
    system: System,
    contacts: Constraints,
    force: Force,
    t: float,
    p: FloatArray,
    pd: FloatArray,
    momentum: FloatArray,
    h: float,
    flight: Flight | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    c = system.damping
    tau0 = force(t, p, pd)
    # kick: solve K(π½) = π½ - π - h/2 (∂L/∂p(p, M⁻¹π½) + τ - c M⁻¹π½) = 0 by Newton
    half = momentum + 0.5 * h * (system.gradient(p, pd) + tau0 - c * pd)
    for _ in range(_NEWTON):
        v = system.velocity(p, half)
        residual = half - momentum - 0.5 * h * (system.gradient(p, v) + tau0 - c * v)
        # the Jacobian I - h/2 (M⁻¹ (D - C))ᵀ is (M - h/2 (D - C))ᵀ M⁻¹: one solve
        d = system.momentum_derivative(p, v)
        d[np.diag_indices_from(d)] -= c
        step = lu_solve((system.mass(p) - 0.5 * h * d).T, residual)
        half = half - system.mass(p) @ step
    v_start = system.velocity(p, half)
    impulse = impulses(system.sk, system.delassus, contacts, p, v_start, h)
    if impulse is not None:
        half = half + impulse
        v_start = system.velocity(p, half)
    # drift: solve p' = p + h/2 (M(p)⁻¹ + M(p')⁻¹) π½ by Newton (∂(M⁻¹π)/∂p = -M⁻¹ D)
    p_new = p + h * v_start
    for _ in range(_NEWTON):
        v_new = system.velocity(p_new, half)
        residual = p_new - p - 0.5 * h * (v_start + v_new)
        # the Jacobian I + h/2 M⁻¹ D is M⁻¹ (M + h/2 D): one solve
        d = system.momentum_derivative(p_new, v_new)
        m_new = system.mass(p_new)
        p_new = p_new - lu_solve(m_new + 0.5 * h * d, m_new @ residual)
    for _ in range(_CORRECTIONS):  # lift what the step pushed in (linearized: twice)
        correction = position_correction(system.sk, system.delassus, contacts, p, p_new)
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
