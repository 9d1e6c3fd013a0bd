"""The objective's integrand in the collocation rows' outputs Y, and its derivatives.

Per row, phi = effort |tau_act|^2 + power |tau_act * v|^2 (tau the first P entries of Y,
v the last P). Its Hessian in Y is sparse and keeps one pattern: it is returned as
values on fixed index pairs (:func:`hessian_pairs`), which also hold the obstacles'
(x, z) entries of the tracked points, so that the Gauss-Newton products visit only them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["hessian_pairs", "objective_terms"]

Array = NDArray[Any]


def hessian_pairs(tr: Any) -> tuple[Array, Array, Array]:
    """Index pairs (i, k) of Y where the integrand's or the obstacles' second derivatives
    may be non-zero, and for every obstacle entry (obs_row, obs_q) the pair of its x (its
    z is the next pair)."""
    P, nY = tr.P, tr.nY
    idx = np.flatnonzero(tr.model.actuated)
    ii, kk = [idx], [idx]
    if tr.prob.power > 0:
        iv = idx + nY - P
        ii += [iv, idx, iv]
        kk += [iv, iv, idx]
    n0 = sum(a.size for a in ii)
    uq = np.unique(tr.obs_q)
    base = P + 2 * uq
    ii += [np.stack([base, base + 1], -1).reshape(-1)]
    kk += [ii[-1]]
    obs_pair = n0 + 2 * np.searchsorted(uq, tr.obs_q)
    return np.concatenate(ii).astype(np.int64), np.concatenate(kk).astype(np.int64), obs_pair


def objective_terms(tr: Any, Y: Array, value_only: bool = False) -> tuple[Array, Array, Array]:
    """phi (R,), d phi / dY (R, nY) and d2 phi / dY2 on ``tr``'s Hessian pairs (R, pairs)
    of the integrand at rows Y (R, nY); with ``value_only``, phi alone (the others empty)."""
    P, prob = tr.P, tr.prob
    act = tr.model.actuated
    tau, v = Y[:, :P] * act, Y[:, -P:]
    phi = prob.effort * (tau * tau).sum(-1)
    pw = tau * v
    if prob.power > 0:
        phi = phi + prob.power * (pw * pw).sum(-1)
    if value_only:
        return phi, Y[:0], Y[:0]
    grad = np.zeros_like(Y)
    grad[:, :P] = 2.0 * prob.effort * tau
    idx = np.flatnonzero(act)
    hess = np.zeros((Y.shape[0], tr._hy_pairs[0].size))
    m = idx.size
    hess[:, :m] = 2.0 * prob.effort
    if prob.power > 0:
        grad[:, :P] += 2.0 * prob.power * pw * v
        grad[:, -P:] += 2.0 * prob.power * pw * tau
        hess[:, :m] += 2.0 * prob.power * (v * v)[:, idx]
        hess[:, m : 2 * m] = 2.0 * prob.power * (tau * tau)[:, idx]
        hess[:, 2 * m : 3 * m] = 4.0 * prob.power * pw[:, idx]
        hess[:, 3 * m : 4 * m] = 4.0 * prob.power * pw[:, idx]
    return phi, grad, hess
