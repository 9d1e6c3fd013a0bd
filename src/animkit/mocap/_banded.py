"""The whole-clip normal equations and their block-tridiagonal solve, compiled and in numpy.

The clip's Gauss-Newton system couples frame f only with frames f - 1 and f + 1 (through the
first-difference smoothness term), so it is block tridiagonal: diagonal blocks A_f (P, P),
and off-diagonal blocks diag(b_f) (P,) between frames f and f + 1. One compiled elimination
(:func:`animkit.mocap._compact.held_kernel`) solves it, with or without held unknowns; the
numpy references beside it compute the same numbers, and the tests compare both with SciPy's
banded solver. :func:`accumulate` adds a term's normal equations (numpy: it serves the numpy
evaluator, the compiled one's reference).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from animkit.mocap._compact import held_factor, held_kernel, held_solve
from animkit.typing import FloatArray, IntArray

__all__ = [
    "HeldFactors",
    "HeldSystem",
    "accumulate",
    "factor_held",
    "solve_block_tridiagonal",
    "solve_block_tridiagonal_reference",
    "solve_factored",
    "solve_held",
    "solve_held_reference",
    "workspace",
]


def accumulate(
    h: FloatArray, g: FloatArray, jac: FloatArray, r: FloatArray, cols: IntArray
) -> None:
    """Add one term's J^T J and J^T r to every frame's block, in place.

    Args:
        h: (F, P, P) normal-matrix blocks; g: (F, P) gradients.
        jac: (F, R, C) the term's Jacobian rows, for the C parameters ``cols`` only (the
            other columns are zero; a frame the term is not active in has zero rows).
        r: (F, R) its residuals.
        cols: (C,) distinct parameter indices.
    """
    h[:, cols[:, None], cols[None, :]] += np.einsum("fka,fkb->fab", jac, jac)
    g[:, cols] += np.einsum("fka,fk->fa", jac, r)


class HeldSystem(NamedTuple):
    """The block-tridiagonal system of a step with some unknowns held:
    ``(A_f + diag(diag_f)) x_f + b_{f-1} x_{f-1} + b_f x_{f+1} = -g_f`` (off-diagonal
    products elementwise) for the free unknowns, and ``x = d`` where ``held`` (F, P).

    Attributes:
        a: (F, P, P) diagonal blocks; diag: (F, P) added to their diagonals; b: (F - 1, P)
        the off-diagonal diagonals; g: (F, P) the gradient; held: (F, P) bool; d: (F, P) the
        held unknowns' values (read where held). The blocks with their held rows and columns
        taken out must be positive definite.
    """

    a: FloatArray
    diag: FloatArray
    b: FloatArray
    g: FloatArray
    held: NDArray[np.bool_]
    d: FloatArray


def solve_held(system: HeldSystem, work: FloatArray | None = None) -> FloatArray:
    """The step x (F, P) of a :class:`HeldSystem` (compiled): each frame factored on its free
    unknowns only (:func:`animkit.mocap._compact.held_kernel`). ``work``: room for the
    frames' inverses, at least (F, P * P) (a buffer kept between calls saves mapping in
    fresh memory each time); None: allocated here."""
    a, diag, b, g, held, d = system
    out = np.empty_like(g)
    bb = b if len(b) else np.zeros((1, a.shape[1]))
    held_kernel(
        np.ascontiguousarray(a),
        np.ascontiguousarray(diag),
        np.ascontiguousarray(bb),
        np.ascontiguousarray(g),
        np.ascontiguousarray(held),
        np.ascontiguousarray(d),
        out,
        workspace(work, a.shape[0], a.shape[1]),
    )
    return out


class HeldFactors(NamedTuple):
    """The factorization of a :class:`HeldSystem`'s matrix (:func:`factor_held`), that
    :func:`solve_factored` solves for any gradient and held values: the blocks a (F, P, P),
    the off-diagonals b (F - 1, P, at least one row) and held (F, P) it was made with, and
    each frame's inverse on its free unknowns (inv), free unknowns (free, where, sizes)."""

    a: FloatArray
    b: FloatArray
    held: NDArray[np.bool_]
    inv: FloatArray
    free: IntArray
    where: IntArray
    sizes: IntArray


def factor_held(
    a: FloatArray,
    diag: FloatArray,
    b: FloatArray,
    held: NDArray[np.bool_],
    work: FloatArray | None = None,
) -> HeldFactors:
    """The factorization of the matrix of ``HeldSystem(a, diag, b, ., held, .)`` (compiled,
    :func:`animkit.mocap._compact.held_factor`); ``work`` as :func:`solve_held` takes it
    (the factors live in it until it is used again)."""
    f, p = a.shape[0], a.shape[1]
    bb = np.ascontiguousarray(b if len(b) else np.zeros((1, p)))
    a = np.ascontiguousarray(a)
    held = np.ascontiguousarray(held)
    inv = workspace(work, f, p)
    free = np.empty((f, p), dtype=np.int64)
    where = np.empty((f, p), dtype=np.int64)
    count = np.zeros(f, dtype=np.int64)
    held_factor(a, np.ascontiguousarray(diag), bb, held, inv, free, where, count)
    return HeldFactors(a, bb, held, inv, free, where, count)


def solve_factored(factors: HeldFactors, g: FloatArray, d: FloatArray) -> FloatArray:
    """The step x (F, P) of the factored system for the gradient g (F, P) and the held
    unknowns' values d (F, P): :func:`solve_held` without its factorization."""
    out = np.empty_like(g)
    a, b, held, inv, free, where, count = factors
    held_solve(a, b, np.ascontiguousarray(g), held, np.ascontiguousarray(d), inv, free,
               where, count, out)  # fmt: skip
    return out


def workspace(work: FloatArray | None, frames: int, p: int) -> FloatArray:
    """``work`` if it has room for the inverses of a solve of ``frames`` frames of p unknowns
    (:func:`solve_held`), else a new array that has."""
    rows, size = max(frames, 1), p * p
    if work is not None and work.shape[0] >= rows and work.shape[1] >= size:
        return work
    return np.empty((rows, size))


def solve_held_reference(system: HeldSystem) -> FloatArray:
    """numpy reference of :func:`solve_held`: the held unknowns moved to the right-hand
    side, their rows and columns replaced by the identity, then the plain solve."""
    a, diag, b, g, held, d = system
    n = a.shape[1]
    h = a.copy()
    h[:, np.arange(n), np.arange(n)] += diag
    dd = np.where(held, d, 0.0)
    rhs = -g - np.einsum("fij,fj->fi", h, dd)
    if len(b):
        rhs[1:] -= b * dd[:-1]
        rhs[:-1] -= b * dd[1:]
    fr, pr = np.nonzero(held)
    h[fr, pr, :] = 0.0
    h[fr, :, pr] = 0.0
    h[fr, pr, pr] = 1.0
    rhs[fr, pr] = d[fr, pr]
    b = np.where(held[:-1] | held[1:], 0.0, b) if len(b) else b
    return solve_block_tridiagonal_reference(h, b, rhs)


def solve_block_tridiagonal(a: FloatArray, b: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve the symmetric positive definite block-tridiagonal system (compiled).

    ``A_f x_f + diag(b_{f-1}) x_{f-1} + diag(b_f) x_{f+1} = rhs_f`` for every frame f: the
    held solve (:func:`solve_held`) with nothing held.

    Args:
        a: (F, P, P) diagonal blocks; b: (F - 1, P) off-diagonal diagonals; rhs: (F, P).

    Returns:
        (F, P) the solution.
    """
    zero = np.zeros_like(rhs)
    return solve_held(HeldSystem(a, zero, b, -rhs, np.zeros(rhs.shape, dtype=bool), zero))


def solve_block_tridiagonal_reference(a: FloatArray, b: FloatArray, rhs: FloatArray) -> FloatArray:
    """numpy reference of :func:`solve_block_tridiagonal` (the same elimination)."""
    n = a.shape[0]
    inv = np.empty_like(a)
    y = np.empty_like(rhs)
    for f in range(n):
        blk = a[f].copy()
        r = rhs[f].copy()
        if f > 0:
            blk -= b[f - 1][:, None] * inv[f - 1] * b[f - 1][None, :]
            r -= b[f - 1] * y[f - 1]
        inv[f] = np.linalg.inv(blk)
        y[f] = inv[f] @ r
    x = np.empty_like(rhs)
    x[-1] = y[-1]
    for f in range(n - 2, -1, -1):
        x[f] = y[f] - inv[f] @ (b[f] * x[f + 1])
    return x
