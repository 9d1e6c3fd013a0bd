"""The compiled (numba) fast path of the differential solver.

It runs the algorithm of :func:`animkit.ik.differential.iterate` (and the restarts of
:class:`animkit.ik.Solver`) for one problem at a time with no Python in the loop: the
residuals of :mod:`animkit.ik._kernel_residuals`, the damped least-norm step of
:mod:`animkit.ik._kernel_step`, Levenberg-Marquardt control of the damping and restarts on
the schedule of :mod:`animkit.ik.schedule`. Batches run in parallel over problems, each
problem scheduling its own restarts in its lane. A pose on a serial chain of revolute
primitives evaluates the specialized residuals of :mod:`animkit.ik._kernel_revolute` (the
same iterations; the tests compare the two). The numpy path stays the reference: the tests
compare the two.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from animkit.ik._kernel_residuals import KernelChain, KernelProblem, evaluate, residuals
from animkit.ik._kernel_revolute import RevoluteChain, revolute_chain, revolute_residuals
from animkit.ik._kernel_step import damped_step, diagonal_gram
from animkit.ik._random import problem_key_one, uniform_one
from animkit.ik.schedule import (
    ATTEMPT_ITERATIONS,
    LAM_DOWN,
    LAM_MAX,
    LAM_MIN,
    LAM_UP,
    STALL_RATIO,
    STALL_WINDOW,
)
from animkit.skeleton.compiling import first_call
from animkit.skeleton.tables import ChainTables
from animkit.typing import FloatArray, IntArray

__all__ = ["SOLVE_PARALLEL", "SOLVE_SERIAL", "KernelProblem", "evaluate", "solve_batch"]


@numba.njit(cache=True, fastmath={"contract"})
def _energy(
    p: np.ndarray,
    target: np.ndarray,
    use_rc: bool,
    rc: RevoluteChain,
    cols: np.ndarray,
    chain: ChainTables | KernelChain,
    prob: KernelProblem,
    r: np.ndarray,
    jac: np.ndarray,
    errs: np.ndarray,
    world: np.ndarray,
    waxis: np.ndarray,
    worigin: np.ndarray,
    s33: np.ndarray,
    e3: np.ndarray,
    org: np.ndarray,
) -> float:
    """E at p, with r, jac and errs: the revolute chain's residuals when ``use_rc``, else
    the general ones (the rest is scratch)."""
    if use_rc:
        return revolute_residuals(
            p, rc, cols, prob.con_f[0, 3], prob.con_f[0, 4], target, r, jac, errs, s33[0],
            s33[1], e3, org,
        )  # fmt: skip
    return residuals(p, chain, prob, target, r, jac, True, world, waxis, worigin, errs, s33, e3)


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _general_step(
    jac: np.ndarray,
    r: np.ndarray,
    m_inv: np.ndarray,
    d_inv: np.ndarray,
    g_rows: np.ndarray,
    h_free: np.ndarray,
    p: np.ndarray,
    lam: float,
    energy: float,
    alpha: float,
    gain: float,
    min_damping: float,
    has_obj: bool,
    diag: bool,
    m: int,
    dz0: np.ndarray,
    z: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    dz: np.ndarray,
    rhs: np.ndarray,
    bmat: np.ndarray,
    amat: np.ndarray,
    a_keep: np.ndarray,
    yv: np.ndarray,
    mb: np.ndarray,
    locked: np.ndarray,
    d_lock: np.ndarray,
) -> None:
    """The step dz of any problem: the damping from tr(J M^-1 J^T), the objective's pull
    dz0 in the null space, then :func:`damped_step` (the rest is scratch)."""
    n = jac.shape[1]
    dof = p.shape[0]
    trace = 0.0
    for a in range(m):
        for j in range(n):
            if diag:
                v = d_inv[j] * jac[a, j]
            else:
                v = 0.0
                for t in range(n):
                    v += m_inv[j, t] * jac[a, t]
            trace += jac[a, j] * v
    mu = lam * np.sqrt(2.0 * energy) + min_damping * (1.0 + trace / m)
    if has_obj:
        for j in range(n):  # grad g / 2 on the free variables: G p - h
            v = -h_free[j]
            for t in range(dof):
                v += g_rows[j, t] * p[t]
            dz[j] = v
        for j in range(n):
            if diag:
                v = d_inv[j] * dz[j]
            else:
                v = 0.0
                for t in range(n):
                    v += m_inv[j, t] * dz[t]
            dz0[j] = -gain * v
    for a in range(m):
        v = -alpha * r[a]
        for j in range(n):
            v -= jac[a, j] * dz0[j]
        rhs[a] = v
    damped_step(
        jac, rhs, m_inv, d_inv, mu, dz0, z, lower, upper, dz, bmat, amat, a_keep, yv, mb,
        locked, d_lock, diag, m,
    )  # fmt: skip


@numba.njit(cache=True, fastmath={"contract"})
def _solve_one(
    i: int,
    start: np.ndarray,
    targets: np.ndarray,
    bits: np.ndarray,
    chain: ChainTables | KernelChain,
    prob: KernelProblem,
    rc: RevoluteChain,
    use_rc: bool,
    out_p: np.ndarray,
    out_f: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Solve problem i from the full pose ``start`` (P,), with restarts; write the results.
    ``use_rc``: evaluate the residuals on the revolute chain ``rc`` (a problem that
    :func:`revolute_chain` accepts).

    opt_f: alpha, nullspace gain, lam0, min_damping, position tol, orientation tol,
    restart spread.
    opt_i: max_iterations, restarts, has objective (0/1), seed, m_inv diagonal (0/1).
    out_f[i]: E, position error, orientation error; out_i[i]: iterations, attempts,
    converged (0/1). The algorithm is animkit.ik.differential.iterate's, attempt by attempt.
    """
    free, lower, upper, span = prob.free, prob.lower, prob.upper, prob.span
    m_inv, g_rows, h_free = prob.m_inv, prob.g_rows, prob.h_free
    opt_f, opt_i = prob.opt_f, prob.opt_i
    m = prob.rows
    alpha, gain, lam0, min_damping = opt_f[0], opt_f[1], opt_f[2], opt_f[3]
    tol_p, tol_o, spread = opt_f[4], opt_f[5], opt_f[6]
    max_iter = opt_i[0]
    restarts = opt_i[1]
    has_obj = opt_i[2] != 0 and gain != 0.0
    diag = opt_i[4] != 0
    n = free.shape[0]
    dof = start.shape[0]
    n_prims = max(chain.prim_i.shape[0], 1)
    key = np.uint64(0)
    if restarts > 0:
        key = problem_key_one(np.uint64(opt_i[3]), bits[i])
    target = targets[i]
    # scratch
    world = np.empty((chain.slot_parent.shape[0], 3, 4))
    waxis = np.empty((n_prims, 3, 3))
    worigin = np.empty((n_prims, 3))
    s33 = np.empty((2, 3, 3))
    e3 = np.empty(3)
    org = np.empty((n, 6))
    cols = np.empty(n, dtype=np.int64)
    if use_rc:
        for k in range(n):
            cols[k] = prob.colmap[rc[3][k]]
    p = start.copy()
    pt = start.copy()
    best_p = start.copy()
    z = np.empty(n)
    zt = np.empty(n)
    r = np.empty(m)
    rt = np.empty(m)
    jac = np.empty((m, n))
    jt = np.empty((m, n))
    errs = np.empty(2)
    errs_t = np.empty(2)
    dz = np.empty(n)
    dz0 = np.zeros(n)
    rhs = np.empty(m)
    bmat = np.empty((m + n, n))
    amat = np.empty((m + n, m + n))
    yv = np.empty(m + n)
    mb = np.empty((n, m + n))
    a_keep = np.empty((m, m))
    locked = np.zeros(n, dtype=np.int8)
    d_lock = np.zeros(n)
    d_inv = np.empty(n)
    for j in range(n):
        d_inv[j] = m_inv[j, j]
    best_e = np.inf
    best_pos = 0.0
    best_ori = 0.0
    best_conv = False
    total = 0
    attempts = 0
    for attempt in range(restarts + 1):
        attempts += 1
        for j in range(n):  # the start: p0, then seeded draws (animkit.ik._batch.Restarts)
            if attempt == 0:
                v = start[free[j]]
            else:
                u = uniform_one(key, attempt, j)
                if span[j] < 0.0:
                    v = 0.5 * (lower[j] + upper[j]) + (u - 0.5) * (upper[j] - lower[j]) * spread
                else:
                    v = start[free[j]] + (2.0 * u - 1.0) * span[j]
            z[j] = min(max(v, lower[j]), upper[j])
            p[free[j]] = z[j]
        energy = _energy(
            p, target, use_rc, rc, cols, chain, prob, r, jac, errs, world, waxis, worigin, s33,
            e3, org,
        )  # fmt: skip
        stall = attempt < restarts
        limit = min(max_iter, ATTEMPT_ITERATIONS) if stall else max_iter
        lam = lam0
        check = energy
        since = 0
        conv = errs[0] <= tol_p and errs[1] <= tol_o
        it = 0
        while not conv and it < limit:
            it += 1
            if use_rc:  # six rows, a diagonal metric, no objective: fixed trip counts
                trace = diagonal_gram(jac, d_inv, mb, a_keep, 6)
                mu = lam * np.sqrt(2.0 * energy) + min_damping * (1.0 + trace / 6.0)
                for a in range(6):
                    a_keep[a, a] += mu
                    rhs[a] = -alpha * r[a]
                damped_step(
                    jac, rhs, m_inv, d_inv, mu, dz0, z, lower, upper, dz, bmat, amat, a_keep,
                    yv, mb, locked, d_lock, True, 6, True,
                )  # fmt: skip
            else:
                _general_step(
                    jac, r, m_inv, d_inv, g_rows, h_free, p, lam, energy, alpha, gain,
                    min_damping, has_obj, diag, m, dz0, z, lower, upper, dz, rhs, bmat, amat,
                    a_keep, yv, mb, locked, d_lock,
                )  # fmt: skip
            for j in range(n):
                zt[j] = min(max(z[j] + dz[j], lower[j]), upper[j])
                pt[free[j]] = zt[j]
            e_t = _energy(
                pt, target, use_rc, rc, cols, chain, prob, rt, jt, errs_t, world, waxis,
                worigin, s33, e3, org,
            )  # fmt: skip
            if e_t < energy:  # accept: the trial's buffers become the current ones
                energy = e_t
                z, zt = zt, z
                p, pt = pt, p
                r, rt = rt, r
                jac, jt = jt, jac
                errs, errs_t = errs_t, errs
                lam = max(lam * LAM_DOWN, LAM_MIN)
            else:
                lam = min(lam * LAM_UP, LAM_MAX)
            conv = errs[0] <= tol_p and errs[1] <= tol_o
            since += 1
            if since >= STALL_WINDOW:
                if stall and energy > (1.0 - STALL_RATIO) * check:
                    break
                check = energy
                since = 0
        total += it
        if attempt == 0 or (conv and not best_conv) or (conv == best_conv and energy < best_e):
            best_e = energy
            best_pos = errs[0]
            best_ori = errs[1]
            best_conv = conv
            for j in range(dof):
                best_p[j] = p[j]
        if conv:
            break
    for j in range(dof):
        out_p[i, j] = best_p[j]
    out_f[i, 0] = best_e
    out_f[i, 1] = best_pos
    out_f[i, 2] = best_ori
    out_i[i, 0] = total
    out_i[i, 1] = attempts
    out_i[i, 2] = 1 if best_conv else 0


# The entry points take the tables' arrays one by one (numba types a lone array far faster
# than a tuple of them) and pack them into the table objects the kernels read. The serial
# entry (problems in turn, or each from the previous answer: IK over time) and the parallel
# one are separate kernels: a parallel kernel costs several times the compile time of a
# serial one, and a small batch (an editor's drag, a demo's frames) never needs it.
# ``tables``: the five arrays of a KernelChain, then the fields of a KernelProblem.


@numba.njit(cache=True, fastmath={"contract"})
def _solve_serial(
    starts: np.ndarray,
    targets: np.ndarray,
    bits: np.ndarray,
    sequential: bool,
    fast: bool,
    out_p: np.ndarray,
    out_f: np.ndarray,
    out_i: np.ndarray,
    *tables: Any,
) -> None:
    """Every problem in turn; ``sequential``: problem i starts from problem i - 1's answer;
    ``fast``: a serial revolute chain under a pose evaluates the residuals of
    :mod:`animkit.ik._kernel_revolute`."""
    chain = KernelChain(*tables[:5])
    prob = KernelProblem(*tables[5:])
    rc = revolute_chain(chain, prob)
    use_rc = fast and rc[0]
    free = prob.free
    start = np.empty(starts.shape[1])
    for i in range(starts.shape[0]):
        for j in range(starts.shape[1]):
            start[j] = starts[i, j]
        if sequential and i > 0:
            for j in range(free.shape[0]):
                start[free[j]] = out_p[i - 1, free[j]]
        _solve_one(i, start, targets, bits, chain, prob, rc, use_rc, out_p, out_f, out_i)


@numba.njit(cache=True, fastmath={"contract"}, parallel=True)
def _solve_parallel(starts: np.ndarray, targets: np.ndarray, bits: np.ndarray, *rest: Any) -> None:
    """Every problem, in parallel; ``rest``: the serial entry's arguments after ``bits``
    (``sequential`` is False)."""
    out_p, out_f, out_i = rest[2], rest[3], rest[4]
    chain = KernelChain(*rest[5:10])
    prob = KernelProblem(*rest[10:])
    rc = revolute_chain(chain, prob)
    use_rc = rest[1] and rc[0]
    for i in numba.prange(starts.shape[0]):
        _solve_one(i, starts[i].copy(), targets, bits, chain, prob, rc, use_rc, out_p, out_f, out_i)


SOLVE_SERIAL: Any = _solve_serial
SOLVE_PARALLEL: Any = _solve_parallel
PARALLEL_FROM = 64  # batches at least this large run in parallel


def solve_batch(
    chain: ChainTables,
    prob: KernelProblem,
    starts: FloatArray,
    targets: FloatArray,
    sequential: bool = False,
    fast: bool = True,
) -> tuple[FloatArray, FloatArray, IntArray]:
    """Run the compiled solver on N problems: starts (N, P), packed targets (N, T);
    ``fast``: problems of the revolute-chain shape take its path (False: the general one).

    Returns (params (N, P), floats (N, 3) = E, position error, orientation error,
    ints (N, 3) = iterations, attempts, converged)."""
    n_batch, dof = starts.shape
    out_p = np.empty((n_batch, dof))
    out_f = np.empty((n_batch, 3))
    out_i = np.empty((n_batch, 3), dtype=np.int64)
    bits = targets.view(np.uint64)
    tables = (chain.slot_parent, chain.slot_offset, chain.prim_start, chain.prim_i, chain.prim_f)
    kernel = SOLVE_SERIAL if sequential or n_batch < PARALLEL_FROM else SOLVE_PARALLEL
    first_call(kernel, starts, targets, bits, sequential, fast, out_p, out_f, out_i, *tables, *prob)
    return out_p, out_f, out_i
