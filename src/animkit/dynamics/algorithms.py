"""Inverse and forward dynamics of a figure with bodies: RNEA, CRBA, ABA, RNEA derivatives.

Generalized coordinates are the skeleton's parameters p (..., P); ṗ and p̈ their rates; τ
the generalized forces conjugate to p (a revolute joint's torque, a prismatic joint's force,
in the mass, length and time units of the figure: N·m and N for URDF). A mimic joint's
effort goes to its master (τ_p = Gᵀ τ_primitive). For an exp-map ball (``BallExp``, R =
exp([r]x)) ṙ is the rate of the rotation vector, the child's angular velocity in the frame
before the joint is ω = J(r) ṙ (J the exp map's left Jacobian) and τ_r = J(r)ᵀ times the
joint's torque; J is invertible for |r| < 2π. Every function takes any leading batch
shape (the arguments broadcast) and runs compiled; ``gravity`` is the acceleration of free
fall, (3,) or (..., 3) in the figure's frame; None means 9.81 m/s² against the figure's up
axis in its unit (see :func:`gravity_vector`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.dynamics import _kernels as K
from animkit.dynamics import _kernels_derivatives as KD
from animkit.dynamics._model import batch_states, compiled, gravity_vectors
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = [
    "bias_forces",
    "forward_dynamics",
    "gravity_vector",
    "inverse_dynamics",
    "inverse_dynamics_derivatives",
    "mass_matrix",
]


_RNEA: Any = K.rnea_kernel
_CRBA: Any = K.crba_kernel
_ABA: Any = K.aba_kernel
_RNEA_DERIVATIVES: Any = KD.rnea_derivatives_composite_kernel


def gravity_vector(sk: Skeleton, gravity: ArrayLike | None = None) -> FloatArray:
    """The acceleration of free fall that the dynamics use, (3,) or (..., 3).

    None: 9.81 m/s² against the figure's up axis (``sk.up_axis``, "z" when the figure has
    none), in its length unit (``sk.unit``, metres when it has none).
    """
    return gravity_vectors(sk, gravity)


def inverse_dynamics(
    sk: Skeleton, p: ArrayLike, pd: ArrayLike, pdd: ArrayLike, gravity: ArrayLike | None = None
) -> FloatArray:
    """τ = M(p) p̈ + C(p, ṗ) ṗ + g(p) by the recursive Newton-Euler algorithm.

    Args:
        sk: a skeleton with bodies (:meth:`~animkit.skeleton.Skeleton.with_bodies`).
        p, pd, pdd: (..., P) parameters, rates (per second) and accelerations (per s²).
        gravity: (3,) or (..., 3); None for the figure's default.

    Returns:
        (..., P) generalized forces.
    """
    model = compiled(sk).model
    (p_, pd_, pdd_), g, batch = batch_states(
        sk, {"p": p, "pd": pd, "pdd": pdd}, gravity_vectors(sk, gravity)
    )
    tau = np.empty_like(p_)
    _RNEA(p_, pd_, pdd_, g, model, tau)
    return tau.reshape(*batch, sk.dof)


def bias_forces(
    sk: Skeleton, p: ArrayLike, pd: ArrayLike, gravity: ArrayLike | None = None
) -> FloatArray:
    """C(p, ṗ) ṗ + g(p) (..., P): the RNEA at zero acceleration."""
    return inverse_dynamics(sk, p, pd, np.zeros(sk.dof), gravity)


def mass_matrix(sk: Skeleton, p: ArrayLike, out: FloatArray | None = None) -> FloatArray:
    """The joint-space inertia matrix M(p) (..., P, P) by the composite-rigid-body algorithm
    (symmetric; positive definite when every parameter moves some mass).

    ``out``: a C-contiguous float64 array of shape (..., P, P) to write M into and return
    (a loop over batches then reuses its memory rather than touching fresh pages per call).
    """
    model = compiled(sk).model
    (p_,), _, batch = batch_states(sk, {"p": p}, None)
    shape = (*batch, sk.dof, sk.dof)
    if out is None:
        result = np.empty(shape)
    elif (
        not isinstance(out, np.ndarray)
        or out.shape != shape
        or out.dtype != np.float64
        or not out.flags.c_contiguous
        or not out.flags.writeable
    ):
        found = f"{out.dtype} {out.shape}" if isinstance(out, np.ndarray) else "no numpy array"
        raise InputError(
            f"mass_matrix out: expected a writeable C-contiguous float64 array of shape "
            f"{shape}, found {found}"
        )
    else:
        result = out
    _CRBA(p_, model, result.reshape(p_.shape[0], sk.dof, sk.dof))
    return result


def forward_dynamics(
    sk: Skeleton,
    p: ArrayLike,
    pd: ArrayLike,
    tau: ArrayLike,
    gravity: ArrayLike | None = None,
    method: str | None = None,
) -> FloatArray:
    """p̈ = M(p)⁻¹ (τ - C(p, ṗ) ṗ - g(p)).

    By the articulated-body algorithm when every parameter drives one primitive; otherwise
    (mimic joints) by the CRBA and a Cholesky solve. ``method``: "aba" or "crba" to choose.

    Args:
        p, pd, tau: (..., P); gravity as in :func:`inverse_dynamics`.

    Returns:
        (..., P) accelerations.

    Raises:
        InputError: when some parameter moves no mass (M is singular; the message names it),
            or for method="aba" on a figure with mimic joints.
    """
    comp = compiled(sk)
    if comp.massless_params:
        names = ", ".join(repr(sk.param_names[i]) for i in comp.massless_params)
        raise InputError(
            f"forward dynamics: parameter(s) {names} move no mass, so their acceleration is "
            "undetermined; give the bodies below them mass"
        )
    if method not in (None, "aba", "crba"):
        raise InputError(f"method: expected 'aba' or 'crba', found {method!r}")
    if method == "aba" and not comp.one_node_per_param:
        raise InputError(
            "method='aba': the figure has mimic joints (a parameter drives several "
            "primitives); use 'crba'"
        )
    g = gravity_vectors(sk, gravity)
    if method == "crba" or not comp.one_node_per_param:
        return _forward_by_crba(sk, p, pd, tau, g)
    (p_, pd_, tau_), g_, batch = batch_states(sk, {"p": p, "pd": pd, "tau": tau}, g)
    out = np.empty_like(p_)
    _ABA(p_, pd_, tau_, g_, comp.model, out)
    return out.reshape(*batch, sk.dof)


def _forward_by_crba(
    sk: Skeleton, p: ArrayLike, pd: ArrayLike, tau: ArrayLike, g: FloatArray
) -> FloatArray:
    rhs = np.asarray(tau, dtype=np.float64) - bias_forces(sk, p, pd, g)
    m = mass_matrix(sk, np.broadcast_to(np.asarray(p, dtype=np.float64), rhs.shape))
    try:
        chol = np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        raise InputError(
            "forward dynamics: the mass matrix is singular at this pose (a degenerate "
            "configuration, such as gimbal lock of a Ball joint)"
        ) from None
    y = np.linalg.solve(chol, rhs[..., None])
    return np.linalg.solve(np.swapaxes(chol, -1, -2), y)[..., 0]


def inverse_dynamics_derivatives(
    sk: Skeleton, p: ArrayLike, pd: ArrayLike, pdd: ArrayLike, gravity: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Analytic partial derivatives of the RNEA: (∂τ/∂p, ∂τ/∂ṗ), each (..., P, P) with entry
    [i, j] = ∂τ_i/∂p_j (∂τ/∂p̈ is :func:`mass_matrix`). Exact (forward-mode through the
    recursion), not finite differences."""
    model = compiled(sk).model
    (p_, pd_, pdd_), g, batch = batch_states(
        sk, {"p": p, "pd": pd, "pdd": pdd}, gravity_vectors(sk, gravity)
    )
    n, dof = p_.shape
    tau = np.empty_like(p_)
    dp = np.empty((n, dof, dof))
    dpd = np.empty((n, dof, dof))
    _RNEA_DERIVATIVES(p_, pd_, pdd_, g, model, tau, dp, dpd)
    return dp.reshape(*batch, dof, dof), dpd.reshape(*batch, dof, dof)
