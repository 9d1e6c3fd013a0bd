"""The figure side of :func:`animkit.dynamics.simulate`: the compiled pieces one step needs
(the Lagrangian's gradient, the mass matrix and its solves, the RNEA derivatives), joint
damping and armature per parameter, and the generalized forces.

Armature (as MuJoCo's ``armature``, the rotor inertia of a geared motor) is an inertia
``a_i`` added to the diagonal of the mass matrix, M(p) + diag(a): the kinetic energy gains
½ Σ a_i ṗ_i², a term that does not depend on the pose, so the Lagrangian's gradient and
the RNEA derivatives are unchanged, and the velocities are solved from the regularized
matrix (CRBA and a Cholesky factorization, kept for the pose it was made at). It bounds the
speed a momentum can give a light segment (the Euler-angle wrists and fingers of a capture
figure, mass-matrix diagonals of 1e-4 kg m² and less) and keeps the matrix definite where
a joint's Euler angles reach gimbal lock.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels.clip import Animation
from animkit.dynamics import _kernels as K
from animkit.dynamics import _kernels_derivatives as KD
from animkit.dynamics._flight import root_params
from animkit.dynamics._model import compiled
from animkit.dynamics.quantities import center_of_mass
from animkit.dynamics.simulate_linalg import cho_solve, cholesky, delassus
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["Force", "System", "joint_armature", "per_param", "torque", "torque_function"]

Force = Callable[[float, FloatArray, FloatArray], FloatArray]

_GRADIENT: Any = K.lagrangian_gradient_kernel
_DERIVATIVES: Any = KD.rnea_derivatives_composite_kernel
_ABA: Any = K.aba_kernel
_CRBA: Any = K.crba_kernel


def per_param(sk: Skeleton, value: ArrayLike, name: str, root_too: bool) -> FloatArray:
    """A number >= 0 per parameter (P,) from one number or P of them. One number applies
    to every parameter (``root_too``) or to those outside the free root's chain."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = np.full(1, np.nan)
    if arr.ndim == 0:
        out = np.full(sk.dof, float(arr))
        if not root_too:
            root = root_params(compiled(sk).model)
            if root is not None:
                out[root] = 0.0
        arr = out
    if arr.shape != (sk.dof,) or not (np.isfinite(arr).all() and (arr >= 0).all()):
        raise InputError(
            f"{name}: expected a number >= 0 or {sk.dof} of them (one per parameter), "
            f"found {value!r}"
        )
    return arr


def joint_armature(
    sk: Skeleton, fraction: float = 0.1, pose: ArrayLike | None = None
) -> FloatArray:
    """Armature per parameter (P,) scaled to the segments: ``fraction`` of the inertia each
    parameter turns at ``pose`` (P,), default the rest pose (the mass matrix's diagonal
    there: the composite body
    below the parameter about its axis, mass x length² for an angle, mass for a length),
    none on a free root's chain. For :func:`animkit.dynamics.simulate`'s ``armature``:
    a ragdoll of a capture figure (Euler-angle wrists and fingers, diagonals of 1e-4 kg m²)
    then falls, lands and comes to rest at one step per 1/240 s."""
    if not (math.isfinite(fraction) and fraction >= 0):
        raise InputError(f"joint_armature: fraction: expected a number >= 0, found {fraction!r}")
    p = np.array(sk.rest if pose is None else pose, dtype=np.float64)
    if p.shape != (sk.dof,) or not np.isfinite(p).all():
        raise InputError(f"joint_armature: pose: expected {sk.dof} finite numbers")
    out = np.empty((1, sk.dof, sk.dof))
    _CRBA(p[None], compiled(sk).model, out)
    arm = fraction * np.diagonal(out[0]).copy()
    root = root_params(compiled(sk).model)
    if root is not None:
        arm[root] = 0.0
    return arm


class System:
    """The compiled pieces one step needs, for one figure.

    Args:
        sk: the figure (with bodies).
        gravity: (3,) length unit / s².
        damping: (P,) viscous damping per parameter.
        armature: (P,) inertia added to the mass matrix's diagonal per parameter.
    """

    def __init__(
        self, sk: Skeleton, gravity: FloatArray, damping: FloatArray, armature: FloatArray
    ) -> None:
        comp = compiled(sk)
        massless = [i for i in comp.massless_params if armature[i] == 0.0]
        if massless:
            names = ", ".join(repr(sk.param_names[i]) for i in massless)
            raise InputError(f"simulate: parameter(s) {names} move no mass; give them bodies")
        self.sk = sk
        self.model = comp.model
        self.armature = armature
        self.aba = comp.one_node_per_param and not armature.any()
        self.gravity = gravity.reshape(1, 3).copy()
        self.no_gravity = np.zeros((1, 3))
        self.damping = damping
        self.total_mass = float(comp.mass)
        self.scale = self.total_mass * float(np.linalg.norm(gravity)) * sk.characteristic_length
        self._zero = np.zeros((1, sk.dof))
        self._key = b""
        self._mass = np.zeros((sk.dof, sk.dof))
        self._factor: Any = None
        self._energies: list[tuple[bytes, float]] = []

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
        """The total energy ½ πᵀ ṗ - m g·c at a state (mass x length² / s²): the kinetic
        part from the step's own momentum, and kept for the last two states, so that the
        guard's test of a step reuses its start's energy (the end of the step before)."""
        key = p.tobytes() + momentum.tobytes()
        for k, e in self._energies:
            if k == key:
                return e
        com = center_of_mass(self.sk, p)
        e = float(0.5 * momentum @ pd - self.total_mass * (com @ self.gravity[0]))
        self._energies = [(key, e), *self._energies[:1]]
        return e

    def _at(self, p: FloatArray) -> None:
        key = p.tobytes()
        if key == self._key:
            return
        out = np.empty((1, p.shape[0], p.shape[0]))
        _CRBA(p[None], self.model, out)
        m = out[0]
        m[np.diag_indices_from(m)] += self.armature
        self._mass, self._factor, self._key = m, None, key

    def mass(self, p: FloatArray) -> FloatArray:
        """M(p) + diag(armature) (P, P) (the one array until the pose changes: read it)."""
        self._at(p)
        return self._mass

    def _low(self, p: FloatArray) -> FloatArray:
        self._at(p)
        if self._factor is None:
            self._factor = cholesky(self._mass)
        low: FloatArray = self._factor
        return low

    def solve(self, p: FloatArray, rhs: FloatArray) -> FloatArray:
        """(M(p) + diag(armature))⁻¹ rhs, rhs (P,) or (P, K)."""
        return cho_solve(self._low(p), rhs)

    def delassus(self, p: FloatArray, rows: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(G M⁻¹ Gᵀ (R, R), M⁻¹ Gᵀ (P, R)) for constraint rows G (R, P) at p, M the mass
        matrix with the armature."""
        return delassus(self._low(p), rows)

    def velocity(self, p: FloatArray, momentum: FloatArray) -> FloatArray:
        """ṗ = (M(p) + diag(armature))⁻¹ π (P,): the articulated-body algorithm at rest
        without gravity where the figure has no armature and one node per parameter."""
        if self.aba:
            out = np.empty((1, p.shape[0]))
            _ABA(p[None], self._zero, momentum[None], self.no_gravity, self.model, out)
            return out[0]
        return self.solve(p, momentum)


def torque(tau: object, sk: Skeleton) -> Force:
    """The generalized forces ``tau`` of :func:`animkit.dynamics.simulate` as a function
    (t, p, ṗ) -> (P,), remembering its last two calls (the guard asks again for the force
    at a step's start: a callable or a clip is not evaluated twice)."""
    force = torque_function(tau, sk)
    recent: list[tuple[bytes, FloatArray]] = []

    def remembered(t: float, p: FloatArray, pd: FloatArray) -> FloatArray:
        nonlocal recent
        key = np.float64(t).tobytes() + p.tobytes() + pd.tobytes()
        for k, value in recent:
            if k == key:
                return value
        value = force(t, p, pd)
        recent = [(key, value), *recent[:1]]
        return value

    return remembered


def torque_function(tau: object, sk: Skeleton) -> Force:
    """As :func:`torque`, evaluated anew at every call."""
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


def _clip_torque(clip: Animation, sk: Skeleton) -> Force:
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
