"""The momentum of a floating figure in flight, kept exact across the simulator's steps.

A figure whose root is a free chain (massless nodes from the world whose motion subspaces
span all six spatial directions, every body below them) takes a wrench from the world only
through the forces on those root parameters. While nothing else outside acts on it (no
contact impulse, no force or damping on the root parameters; joint torques, joint damping
away from the root and joint-limit impulses are internal), Newton and Euler give, with the
uniform weight m g acting at the centre of mass c:

    L(t + h) = L(t) + m g h        (linear momentum)
    K_c(t + h) = K_c(t)            (angular momentum about the centre of mass)

The leapfrog step keeps L exactly (the root translations are cyclic) but K_c only to
O(h²) (the rotation acts non-linearly on the root's angles). After such a step, the new
generalized momentum π is corrected by the smallest change in the kinetic metric that
restores both: π ← π + A_cᵀ λ with (A_c M⁻¹ A_cᵀ) λ = h_target - A_c M⁻¹ π, A_c (6, P)
the centroidal momentum matrix. A_cᵀ λ is a wrench λ at the centre of mass mapped to the
root parameters: the correction is the impulse that closes the integrator's momentum error,
of the size of that error (O(h³) per step), so the step keeps its order.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.dynamics import _kernels as K
from animkit.dynamics._model import Model
from animkit.typing import FloatArray

_MOMENTUM: Any = K.momentum_kernel
_RANK_TOLERANCE = 1e-9  # relative singular value below which the root chain is not free


def root_params(model: Model) -> NDArray[np.int64] | None:
    """The parameters of the figure's root chain, or None when it has no free root.

    The chain is the nodes 0, 1, ... r, each the only child of the one before, massless up
    to r, with every other node below r and no moving parameter of the chain shared with a
    node below it.
    """
    parent = model.node_parent
    n = parent.shape[0]
    if n == 0 or (model.body_mass[model.attach < 0] > 0.0).any():
        return None
    r = 0
    while r < n and model.node_mass[r] == 0.0:
        r += 1
    if r >= n or r < 5:
        return None
    chain = np.arange(r + 1)
    if parent[0] != -1 or (parent[1 : r + 1] != chain[:-1]).any():
        return None
    if r + 1 < n and (parent[r + 1 :] < r).any():
        return None
    params = model.params[: r + 1]
    if np.isin(params, model.params[r + 1 :]).any():
        return None
    return np.unique(params)


class Flight:
    """The centroidal momentum of a floating figure, carried from step to step."""

    def __init__(self, model: Model, root: NDArray[np.int64], gravity: FloatArray) -> None:
        self.model = model
        self.root = root
        self.mass = float(model.node_mass.sum())
        self.gravity = np.asarray(gravity, dtype=np.float64).reshape(3)
        self.momentum: FloatArray | None = None  # (6,) [L, K_c] after the last step

    def matrix(self, p: FloatArray) -> FloatArray | None:
        """A_c (6, P) at p, or None where the root chain does not span the six directions."""
        matrix = np.empty((1, 6, p.shape[0]))
        first = np.empty((1, 3))
        _MOMENTUM(p[None], self.model, matrix, first)
        a = matrix[0]
        com = first[0] / self.mass
        a[3:] -= np.cross(com[:, None], a[:3], axis=0)
        s = np.linalg.svd(a[:, self.root], compute_uv=False)
        if s.shape[0] < 6 or s[-1] <= _RANK_TOLERANCE * s[0]:
            return None
        return a

    def unforced(self, tau: FloatArray, impulse: FloatArray | None) -> bool:
        """Nothing from outside acts through the root parameters."""
        if tau[self.root].any():
            return False
        return impulse is None or not impulse[self.root].any()

    def start(self, p: FloatArray, pd: FloatArray) -> None:
        a = self.matrix(p)
        self.momentum = None if a is None else a @ pd

    def step(
        self, p: FloatArray, momentum: FloatArray, mass: FloatArray, h: float, free: bool
    ) -> FloatArray:
        """The generalized momentum π (P,) at the end of a step of length h; ``free``: the
        step was in flight (see :meth:`unforced`). ``mass`` is M(p) (P, P)."""
        a = self.matrix(p)
        if a is None:
            self.momentum = None
            return momentum
        rates = np.linalg.solve(mass, np.column_stack([momentum, a.T]))
        if free and self.momentum is not None:
            target = self.momentum.copy()
            target[:3] += self.mass * self.gravity * h
            mobility = a @ rates[:, 1:]
            lam = np.linalg.solve(mobility, target - a @ rates[:, 0])
            momentum = momentum + a.T @ lam
            self.momentum = target
        else:
            self.momentum = a @ rates[:, 0]
        return momentum
