"""Whole-figure quantities: centre of mass, its Jacobian, centroidal momentum, energies.

Every body counts, including those fixed to the world (a fixed-base robot's base link).
Shapes: p, ṗ (..., P); positions in the length unit, momenta in mass x length / s (linear)
and mass x length² / s (angular).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.dynamics import _kernels as K
from animkit.dynamics._model import Compiled, batch_states, compiled, gravity_vectors
from animkit.dynamics.algorithms import mass_matrix
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = [
    "center_of_mass",
    "centroidal_momentum",
    "centroidal_momentum_matrix",
    "com_jacobian",
    "energy",
    "total_mass",
]


_MOMENTUM: Any = K.momentum_kernel


def total_mass(sk: Skeleton) -> float:
    """The sum of the figure's body masses."""
    return compiled(sk).mass


def _fixed_first_moment(sk: Skeleton, comp: Compiled) -> FloatArray:
    """Σ m c (3,) of the bodies that hang on the world (their frames never move)."""
    model = comp.model
    fixed = np.flatnonzero((model.attach < 0) & (model.body_mass > 0.0))
    if fixed.size == 0:
        return np.zeros(3)
    world = sk.fk(sk.rest)[fixed]
    c = world[:, :3, 3] + np.einsum("jab,jb->ja", world[:, :3, :3], model.body_com[fixed])
    return np.asarray((model.body_mass[fixed, None] * c).sum(axis=0), dtype=np.float64)


def _momentum(sk: Skeleton, p: ArrayLike) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
    comp = compiled(sk)
    if comp.mass <= 0.0:
        raise InputError("the figure's bodies have no mass")
    (p_,), _, batch = batch_states(sk, {"p": p}, None)
    matrix = np.empty((p_.shape[0], 6, sk.dof))
    first = np.empty((p_.shape[0], 3))
    _MOMENTUM(p_, comp.model, matrix, first)
    com = (first + _fixed_first_moment(sk, comp)) / comp.mass
    return matrix, com, batch


def center_of_mass(sk: Skeleton, p: ArrayLike) -> FloatArray:
    """The figure's centre of mass in the world, (..., 3)."""
    _, com, batch = _momentum(sk, p)
    return com.reshape(*batch, 3)


def com_jacobian(sk: Skeleton, p: ArrayLike) -> FloatArray:
    """d(centre of mass)/dp, (..., 3, P)."""
    matrix, _, batch = _momentum(sk, p)
    return (matrix[:, :3] / compiled(sk).mass).reshape(*batch, 3, sk.dof)


def centroidal_momentum_matrix(sk: Skeleton, p: ArrayLike) -> FloatArray:
    """A_G (..., 6, P) with h_G = A_G ṗ: rows 0-2 linear momentum, rows 3-5 angular
    momentum about the centre of mass (Pinocchio's ``ccrba`` order)."""
    matrix, com, batch = _momentum(sk, p)
    out = matrix.copy()
    out[:, 3:] -= np.cross(com[:, :, None], matrix[:, :3], axis=1)
    return out.reshape(*batch, 6, sk.dof)


def centroidal_momentum(sk: Skeleton, p: ArrayLike, pd: ArrayLike) -> FloatArray:
    """h_G (..., 6): linear momentum, then angular momentum about the centre of mass."""
    pd_a = np.asarray(pd, dtype=np.float64)
    a = centroidal_momentum_matrix(sk, np.broadcast_to(p, np.broadcast_shapes(
        np.shape(p), pd_a.shape)))  # fmt: skip
    return np.einsum("...ij,...j->...i", a, pd_a)


def energy(
    sk: Skeleton, p: ArrayLike, pd: ArrayLike, gravity: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """(kinetic, potential), each (...): ½ ṗᵀ M ṗ and -m g·c (zero with the centre of mass
    at the origin), in mass x length² / s²."""
    pd_a = np.asarray(pd, dtype=np.float64)
    shape = np.broadcast_shapes(np.shape(p), pd_a.shape)
    p_b = np.broadcast_to(np.asarray(p, dtype=np.float64), shape)
    m = mass_matrix(sk, p_b)
    kinetic = 0.5 * np.einsum("...i,...ij,...j->...", pd_a, m, pd_a)
    g = gravity_vectors(sk, gravity)
    potential = -compiled(sk).mass * np.einsum("...i,...i->...", center_of_mass(sk, p_b), g)
    return kinetic, potential
