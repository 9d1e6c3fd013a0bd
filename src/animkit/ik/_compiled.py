"""The bridge from :class:`animkit.ik.Solver` to the compiled differential solver
(:mod:`animkit.ik._kernel`): its :class:`~animkit.ik._kernel.KernelProblem`, built once per
solver, and the call, which also reads the skeleton's chain tables (``sk.chains``)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from animkit.ik import _kernel
from animkit.ik.result import Outcome
from animkit.skeleton.compiling import use_compiled
from animkit.typing import FloatArray

if TYPE_CHECKING:
    from animkit.ik.solver import Batch, Solver

__all__ = ["EVALUATIONS", "layout", "solve", "worth_compiling"]

EVALUATIONS = 8  # kinematic evaluations of a small problem in numpy (its work: that many poses)


def layout(solver: Solver) -> _kernel.KernelProblem:
    """The tables of the solver's chains and constraints."""
    sk = solver.sk
    tables = solver.chains
    n_cons = len(solver.constraints)
    con_i = np.empty((n_cons, 4), dtype=np.int64)
    con_f = np.empty((n_cons, 5))
    row = toff = 0
    for k, (c, j) in enumerate(zip(solver.constraints, solver.joints, strict=True)):
        assert c.kernel_kind is not None
        con_i[k] = (c.kernel_kind, tables.slot_of[j], row, toff)
        con_f[k, :3] = c.point
        con_f[k, 3] = math.sqrt(c.weight)
        con_f[k, 4] = math.sqrt(c.weight) / solver.length
        row += c.size
        toff += c.packed_size
    anc = np.ascontiguousarray(tables.on_chain[np.searchsorted(tables.joints, solver.joints)])
    colmap = np.full(sk.dof, -1, dtype=np.int64)
    colmap[solver.free] = np.arange(solver.free.size)
    quad = None if solver.objective is None else solver.objective.quadratic()
    if quad is None:
        g_rows, h_free = np.zeros((0, sk.dof)), np.zeros(solver.free.size)
    else:
        g_rows = np.ascontiguousarray(quad[0][solver.free])
        h_free = np.ascontiguousarray(quad[1][solver.free])
    o = solver.options
    tol_p, tol_o = o.tolerances
    opt_f = np.array(
        [o.alpha, o.nullspace_gain, o.damping_factor, o.min_damping, tol_p, tol_o, o.restart_spread]
    )
    opt_i = np.array(
        [
            o.max_iterations,
            solver.restarts,
            0 if g_rows.shape[0] == 0 else 1,
            solver.seed,
            int(solver.metric_is_diagonal),
        ],
        dtype=np.int64,
    )
    return _kernel.KernelProblem(
        con_i, con_f, anc, colmap, solver.free, solver.lower, solver.upper, solver.span,
        np.ascontiguousarray(solver.m_inv), g_rows, h_free, opt_f, opt_i, row,
    )  # fmt: skip


def worth_compiling(solver: Solver, n_problems: int) -> bool:
    """Whether backend "auto" runs n problems compiled, or in the numpy reference while the
    compiled solver is cold and the work is small (:func:`~animkit.skeleton.compiling.
    use_compiled`; a problem counts as ``EVALUATIONS`` poses of its chains' primitives)."""
    work = n_problems * EVALUATIONS * max(solver.chains.prim_i.shape[0], 1)
    return use_compiled(_kernel.SOLVE_SERIAL, work)


def solve(solver: Solver, batch: Batch, warm_start: bool) -> tuple[FloatArray, Outcome]:
    """Run the compiled solver on a batch: (params (N, P), outcome)."""
    lay = solver.compiled_layout
    free = solver.free
    targets = batch.targets[0] if len(batch.targets) == 1 else np.concatenate(batch.targets, axis=1)
    targets = np.ascontiguousarray(targets)
    if not targets.flags.writeable:
        targets = targets.copy()
    params, out_f, out_i = _kernel.solve_batch(solver.chains, lay, batch.base, targets, warm_start)
    outcome = Outcome(
        params[:, free] / solver.cols,
        out_f[:, 0],
        out_i[:, 2].astype(bool),
        out_i[:, 0],
        out_i[:, 1],
        out_f[:, 1],
        out_f[:, 2],
        {},
    )
    return params, outcome
