"""Whole-clip retargeting as one least-squares problem, solved by projected Levenberg-Marquardt.

Unknowns: the target's parameters at every frame, q (F, P). Residuals, all dimensionless
(lengths divided by the target's leg length L, so that the same problem in centimetres or
metres behaves the same):

- position targets, ``w_k (x_k(q_f) - t_fk) / L`` for each mapped joint k;
- orientation targets, ``w_m log(R_m(q_f) T_fm^T)`` (a rotation vector, radians);
- temporal smoothness, ``w_s S (d_{f+1} - d_f)`` with d = q - reference (the first guess:
  the root carried along the pelvis's path, or the source's own curves on a skeleton of the
  same layout) and S = 1 for angles, 1/L for lengths;
- contacts: in the frames where a foot is planted, ``x_c(q_f) = c`` is a hard constraint,
  met by the method of multipliers (shifted penalties, updated between stages) so that the
  planted point ends at its place, not near it.

Joint limits are hard: each step is the damped Gauss-Newton step inside the box of the limits
(an active set: parameters on a bound that the gradient pushes out are held, and those the
step would carry past a bound are held there), so every iterate lies inside the limits. The
Gauss-Newton matrix couples only neighbouring frames, so each step is one compiled
block-tridiagonal elimination with the held parameters taken out in place
(:func:`animkit.mocap._banded.solve_held`); the residuals, Jacobians and normal equations of
every frame come from one compiled kernel (:mod:`animkit.mocap._kernel`, whose numpy
reference is :class:`NumpyEvaluator` here, on ``sk.fk`` and ``sk.jacobian``). Only the parameters
that move some term are solved. Each frame has its own Levenberg-Marquardt damping and takes
the step only where its own cost (with its share of the smoothness) falls; the steps start
from :func:`warm_start`, key frames solved in turn as per-frame IK would.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from animkit.mocap._banded import (
    accumulate,
    factor_held,
    solve_factored,
    workspace,
)
from animkit.mocap._kernel import Compiled, param_scale
from animkit.mocap._warm import solve_keys
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["Problem", "Solution", "solve"]


@dataclass
class Problem:
    """A retargeting problem on ``skeleton`` over F frames (see the module docstring).

    Attributes:
        skeleton: the skeleton solved (its root free).
        length: L, the length that makes positions dimensionless (target unit).
        pos_joint, pos_weight, pos_target: K joints, (K,) weights, (F, K, 3) positions.
        ori_joint, ori_weight, ori_target: M joints, (M,) weights, (F, M, 3, 3) rotations.
        con_joint, con_mask, con_target: C joints, (F, C) planted frames, (F, C, 3) places.
        smooth: w_s.
        smooth_reference: (F, P) the curves whose velocity the smoothness keeps (it
            penalizes the velocity of q - reference); None: zeros.
        prior, prior_weight: (P,) a pose that every frame is pulled toward (a weak
            regularization that keeps the target's own bone rolls), and its weight (a
            number or one per parameter).
    """

    skeleton: Skeleton
    length: float
    pos_joint: list[int]
    pos_weight: FloatArray
    pos_target: FloatArray
    ori_joint: list[int] = field(default_factory=list)
    ori_weight: FloatArray = field(default_factory=lambda: np.zeros(0))
    ori_target: FloatArray | None = None
    con_joint: list[int] = field(default_factory=list)
    con_mask: NDArray[np.bool_] | None = None
    con_target: FloatArray | None = None
    smooth: float = 0.0
    con_weight: float = 30.0
    smooth_reference: FloatArray | None = None
    prior: FloatArray | None = None
    prior_weight: float | FloatArray = 0.0

    @property
    def num_frames(self) -> int:
        return int(self.pos_target.shape[0])


@dataclass
class Solution:
    """What :func:`solve` found.

    Attributes:
        params: (F, P) inside the joint limits, finite.
        cost: the final objective (dimensionless).
        iterations: Gauss-Newton steps taken (accepted or not).
        converged: the last stage stopped on its tolerance, not on the iteration limit.
        contact_error: the largest distance of a planted point from its place, length unit.
    """

    params: FloatArray
    cost: float
    iterations: int
    converged: bool
    contact_error: float


def left_jacobian_inverse(phi: FloatArray) -> FloatArray:
    """(..., 3, 3) the derivative of log(exp(w) E) in w at w = 0, for rotation vectors
    phi = log(E) (..., 3): I - [phi]/2 + (1/t^2 - (1 + cos t) / (2 t sin t)) [phi]^2."""
    t = np.linalg.norm(phi, axis=-1)
    k = np.zeros((*phi.shape[:-1], 3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -phi[..., 2], phi[..., 1], -phi[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = phi[..., 2], -phi[..., 1], phi[..., 0]
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    c = np.where(small, 1.0 / 12.0, 1.0 / ts**2 - (1.0 + np.cos(ts)) / (2.0 * ts * np.sin(ts)))
    out: FloatArray = np.eye(3) - 0.5 * k + c[..., None, None] * (k @ k)
    return out


def _columns(sk: Skeleton, j: int) -> NDArray[np.int64]:
    """The parameters that can move joint j: its chain's own, and their Mimic masters'."""
    cols: set[int] = set()
    for a in sk.ancestors(j):
        sl = sk.param_slice(a)
        cols.update(range(sl.start, sl.stop))
        jt = sk.joints[a]
        for name in getattr(jt, "master", ()):
            cols.add(sk.param_index(name))
    return np.array(sorted(cols), dtype=np.int64)


class NumpyEvaluator:
    def __init__(self, prob: Problem) -> None:
        self.prob = prob
        sk = prob.skeleton
        self.lower, self.upper = sk.lower, sk.upper
        self.scale = param_scale(sk, prob.length)
        self.joints = sorted(set(prob.pos_joint) | set(prob.ori_joint) | set(prob.con_joint))
        f = prob.num_frames
        c = len(prob.con_joint)
        self.shift = np.zeros((f, c, 3))
        self.con_mask = prob.con_mask if prob.con_mask is not None else np.zeros((f, c), bool)
        self.columns = {j: _columns(sk, j) for j in self.joints}

    def relative(self, q: FloatArray) -> FloatArray:
        ref = self.prob.smooth_reference
        return q if ref is None else q - ref

    def residuals(self, q: FloatArray) -> tuple[FloatArray, dict[str, FloatArray]]:
        """Each frame's cost (F,) (the smoothness term is left out) and the residuals."""
        p = self.prob
        x = p.skeleton.fk(q)
        inv_l = 1.0 / p.length
        out: dict[str, FloatArray] = {}
        pos = x[:, p.pos_joint][..., :3, 3]
        out["pos"] = (pos - p.pos_target) * (p.pos_weight[None, :, None] * inv_l)
        cost = np.sum(out["pos"] ** 2, axis=(1, 2))
        if p.ori_joint:
            assert p.ori_target is not None
            rot = x[:, p.ori_joint][..., :3, :3]
            err = rot @ np.swapaxes(p.ori_target, -1, -2)
            rv = Rotation.from_matrix(err.reshape(-1, 3, 3)).as_rotvec().reshape(err.shape[:-1])
            out["ori"] = rv * p.ori_weight[None, :, None]
            cost += np.sum(out["ori"] ** 2, axis=(1, 2))
        if p.con_joint:
            assert p.con_target is not None
            c = (x[:, p.con_joint][..., :3, 3] - p.con_target) * inv_l
            out["con_raw"] = np.where(self.con_mask[..., None], c, 0.0)
            out["con"] = np.where(self.con_mask[..., None], (c + self.shift) * p.con_weight, 0.0)
            cost += np.sum(out["con"] ** 2, axis=(1, 2))
        if p.prior is not None:
            d = (q - p.prior) * (self.scale * p.prior_weight)
            cost += np.sum(d**2, axis=1)
        return 0.5 * cost, out

    def smooth_cost(self, q: FloatArray) -> float:
        p = self.prob
        if not (p.smooth > 0 and q.shape[0] > 1):
            return 0.0
        d = np.diff(self.relative(q), axis=0) * (self.scale * p.smooth)
        return 0.5 * float(np.sum(d**2))

    def normal(
        self, q: FloatArray, res: dict[str, FloatArray]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """H (F, P, P), g (F, P) and the off-diagonal b (F - 1, P) at q."""
        p = self.prob
        f, n = q.shape
        h = np.zeros((f, n, n))
        g = np.zeros((f, n))
        inv_l = 1.0 / p.length
        for j in self.joints:
            cols = self.columns[j]
            jac = p.skeleton.jacobian(q, j)[:, :, cols]
            rows: list[FloatArray] = []
            resid: list[FloatArray] = []
            for k, jk in enumerate(p.pos_joint):
                if jk == j:
                    rows.append(jac[:, :3] * (p.pos_weight[k] * inv_l))
                    resid.append(res["pos"][:, k])
            for m, jm in enumerate(p.ori_joint):
                if jm == j:
                    w = p.ori_weight[m]
                    phi = res["ori"][:, m] / w if w > 0 else np.zeros_like(res["ori"][:, m])
                    rows.append(left_jacobian_inverse(phi) @ jac[:, 3:] * w)
                    resid.append(res["ori"][:, m])
            if rows:
                accumulate(h, g, np.concatenate(rows, axis=1), np.concatenate(resid, axis=1), cols)
            for c, jc in enumerate(p.con_joint):
                if jc == j:
                    w = np.where(self.con_mask[:, c, None, None], p.con_weight * inv_l, 0.0)
                    accumulate(h, g, jac[:, :3] * w, res["con"][:, c], cols)
        if p.prior is not None:
            s2 = (self.scale * p.prior_weight) ** 2
            g += (q - p.prior) * s2
            h[:, np.arange(n), np.arange(n)] += s2
        b = np.zeros((max(f - 1, 0), n))
        if p.smooth > 0 and f > 1:
            s2 = (self.scale * p.smooth) ** 2
            d = np.diff(self.relative(q), axis=0) * s2  # (F - 1, P)
            g[:-1] -= d
            g[1:] += d
            idx = np.arange(n)
            h[:-1, idx, idx] += s2
            h[1:, idx, idx] += s2
            b[:] = -s2
        return h, g, b


def _box_step(
    h: FloatArray,
    diag: FloatArray,
    b: FloatArray,
    g: FloatArray,
    q: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    frozen: NDArray[np.bool_] | None = None,
    work: FloatArray | None = None,
) -> FloatArray:
    """The damped Gauss-Newton step within the joint limits (a box), of the system with
    blocks h (F, n, n) + diag(diag) (F, n), off-diagonals b and gradient g: parameters on a
    bound that the gradient pushes out are held, then any the step carries past a bound are
    held there and the rest solved again (an active set that only grows,
    :data:`BOX_ROUNDS` rounds; the step is then clipped into the box by the caller). The
    frames ``frozen`` (F,) do not move (all their parameters held where they are); ``work``:
    the solve's buffer (:func:`animkit.mocap._banded.solve_held`)."""
    held = ((q <= lo) & (g > 0)) | ((q >= hi) & (g < 0))
    if frozen is not None:
        held |= frozen[:, None]
    d = np.zeros_like(q)
    step = q
    for _round in range(BOX_ROUNDS):
        step = solve_factored(factor_held(h, diag, b, held, work), g, d)
        target = q + step
        past = ((target < lo) | (target > hi)) & ~held
        if not past.any():
            break
        held = held | past
        d = np.where(past, np.clip(target, lo, hi) - q, d)
    return step


def _smoothness(
    q: FloatArray, ref: FloatArray | None, s2: FloatArray, diag: FloatArray, g: FloatArray
) -> FloatArray:
    """Add the smoothness term's normal equations (weights s2 (n,), squared) to the blocks'
    diagonals diag (F, n) and to g (F, n) in place; return the off-diagonal b (F - 1, n)."""
    f, n = q.shape
    b = np.zeros((max(f - 1, 0), n))
    if f > 1 and s2.any():
        d = np.diff(q if ref is None else q - ref, axis=0) * s2
        g[:-1] -= d
        g[1:] += d
        diag[:-1] += s2
        diag[1:] += s2
        b[:] = -s2
    return b


#: Rounds of the active set in each box-constrained step (:func:`_box_step`).
BOX_ROUNDS = 2
#: Frames whose cost has settled stop moving for the rest of the stage (their blocks then
#: cost no factorization; the others still see them through the smoothness).
FREEZE = True
#: Stages of the method of multipliers when there are contacts (each after the first
#: shifts the contact residuals by what is left of them).
STAGES = 2
#: A frame has settled when a step lowers its cost by less than this fraction.
TOLERANCE = 1e-3
#: Steps of the first stage of :func:`solve`.
ITERATIONS = 4
#: Steps of each key frame of the warm start after the first (from the one before).
WARM_ITERATIONS = 12


class _Steps:
    """Projected Levenberg-Marquardt on the solved parameters of a problem (see
    :func:`solve`), with the compiled evaluator (:class:`animkit.mocap._kernel.Compiled`)."""

    def __init__(self, prob: Problem) -> None:
        self.ev = Compiled(prob)
        sel = self.ev.solved
        sk = prob.skeleton
        self.lo, self.hi = sk.lower[sel], sk.upper[sel]
        self.scale_full = param_scale(sk, prob.length)
        self.scale = self.scale_full[sel]
        self.s2 = (self.scale * prob.smooth) ** 2 if prob.smooth > 0 else np.zeros(len(sel))
        ref = prob.smooth_reference
        self.ref = None if ref is None else np.ascontiguousarray(ref[:, sel])
        self._buffers: dict[tuple[int, int], tuple[FloatArray, FloatArray]] = {}

    def buffers(self, frames: int, n: int) -> tuple[FloatArray, FloatArray]:
        """The (F, n, n) normal matrices and the solve's room, kept between steps and stages
        (mapping in fresh memory for a whole clip costs as much as a step's kinematics)."""
        key = (frames, n)
        if key not in self._buffers:
            self._buffers = {key: (np.empty((frames, n, n)), workspace(None, frames, n))}
        return self._buffers[key]

    def _shares(self, q: FloatArray, ref: FloatArray | None) -> FloatArray:
        """(F,) each frame's share of the smoothness cost: half of each difference it is in."""
        out = np.zeros(len(q))
        if len(q) > 1 and self.s2.any():
            d = np.diff(q if ref is None else q - ref, axis=0)
            e = 0.25 * np.sum(d * d * self.s2, axis=1)
            out[:-1] += e
            out[1:] += e
        return out

    def run(
        self,
        q: FloatArray,
        mu: FloatArray,
        iterations: int,
        tolerance: float,
        first: int = 0,
    ) -> tuple[FloatArray, FloatArray, FloatArray, int, bool]:
        """Steps from q (F, n) (frames ``first:``) with per-frame damping mu (F,):
        (q, cost (F,), con_raw (F, C, 3), steps taken, converged)."""
        ev = self.ev
        ref = None if self.ref is None else self.ref[first : first + len(q)]
        h, work = self.buffers(*q.shape)
        cost, raw, h0, g = ev(q, True, first, into=h)
        assert h0 is not None and g is not None
        state = (cost, raw, h, g)
        local = cost + self._shares(q, ref)
        converged = False
        taken = 0
        frozen = np.zeros(len(q), dtype=bool)  # settled frames: held where they are
        for _it in range(iterations):
            taken += 1
            rhs = g.copy()
            diag = mu[:, None] * (np.einsum("fii->fi", h) + 1e-9 * self.scale**2)
            b = _smoothness(q, ref, self.s2, diag, rhs)
            step = _box_step(h, diag, b, rhs, q, self.lo, self.hi, frozen, work)
            q_new = np.clip(q + step, self.lo, self.hi)
            shares = self._shares(q_new, ref)
            # a frame takes its step where its own cost, with its new share of the
            # smoothness, falls; those that do not keep their blocks (and form no Jacobian)
            kept = ev.step(q_new, np.where(frozen, np.nan, local - shares), state, first)
            better = kept | frozen
            local_new = cost + shares
            decrease = np.where(better, local - local_new, 0.0)
            q[kept] = q_new[kept]
            local[better] = local_new[better]
            mu[:] = np.where(frozen, mu, np.where(better, np.maximum(mu / 3.0, 1e-12), mu * 4.0))
            settled = better & (decrease <= tolerance * np.maximum(local, 1e-30))
            if FREEZE:
                frozen |= settled
            stuck = ~better & (mu > 1e2)
            if np.mean(settled | stuck | frozen | (local < 1e-30)) >= 0.99:
                converged = True
                break
        return q, cost, raw, taken, converged


def warm_start(
    prob: Problem, q0: FloatArray, stride: int = 8, *, compiled: bool = True
) -> FloatArray:
    """A first guess (F, P) that follows the clip: every ``stride``-th frame solved alone,
    each from the answer of the one before (as per-frame IK does), and linear in between.
    It puts every frame in the basin that a pose reached continuously from frame 0 is in.
    ``compiled``: the key frames in one compiled loop (:func:`animkit.mocap._warm.solve_keys`),
    else key by key from Python (its reference)."""
    f = prob.num_frames
    keys = np.unique(np.append(np.arange(0, f, stride), f - 1)).astype(np.int64)
    alone = Problem(
        prob.skeleton,
        prob.length,
        prob.pos_joint,
        prob.pos_weight,
        prob.pos_target,
        prob.ori_joint,
        prob.ori_weight,
        prob.ori_target,
        prior=prob.prior,
        prior_weight=prob.prior_weight,
    )
    steps = _Steps(alone)
    ev = steps.ev
    sel = ev.solved
    solved = np.empty((len(keys), len(sel)))
    iterations = np.full(len(keys), WARM_ITERATIONS, dtype=np.int64)
    iterations[0] = 12
    if compiled:
        box = (TOLERANCE, BOX_ROUNDS, steps.lo, steps.hi, steps.scale)
        solve_keys(np.ascontiguousarray(q0[0, sel]), keys, iterations, box, ev.problem, solved)
    else:
        q = np.clip(q0[:1, sel], steps.lo, steps.hi)
        for i, k in enumerate(keys):
            q = steps.run(q, np.full(1, 1e-4), int(iterations[i]), TOLERANCE, first=int(k))[0]
            solved[i] = q[0]
    out = np.array(q0, dtype=np.float64)
    t = np.arange(f)
    for i, c in enumerate(sel):
        out[:, c] = np.interp(t, keys, solved[:, i])
    return out


def solve(prob: Problem, q0: FloatArray, *, max_iterations: int | None = None) -> Solution:
    """Minimize the problem's objective from q0 (F, P); see the module docstring.

    Only the parameters that move a term are solved (the others keep q0's values). The first
    stage takes at most ``max_iterations`` steps (None: :data:`ITERATIONS`); with contacts,
    :data:`STAGES` - 1 more stages (the multipliers updated before each) take a third as
    many (at least one).
    """
    if max_iterations is None:
        max_iterations = ITERATIONS
    f = prob.num_frames
    sk = prob.skeleton
    out = np.clip(np.asarray(q0, dtype=np.float64), sk.lower, sk.upper)
    steps = _Steps(prob)
    sel = steps.ev.solved
    q = np.ascontiguousarray(out[:, sel])
    iterations = 0
    converged = False
    n_stages = STAGES if prob.con_joint else 1
    mu = np.full(f, 1e-4)  # damping per frame: frames converge at their own pace
    cost = np.zeros(f)
    raw = np.zeros((f, len(prob.con_joint), 3))
    for stage in range(n_stages):
        limit = max_iterations if stage == 0 else max(max_iterations // 3, 1)
        q, cost, raw, taken, converged = steps.run(q, mu, limit, TOLERANCE)
        iterations += taken
        if prob.con_joint:
            steps.ev.shift += raw
            mu = np.maximum(mu, 1e-4)
    out[:, sel] = q
    total = float(np.sum(cost))
    if prob.smooth > 0 and f > 1:
        ref = prob.smooth_reference
        d = np.diff(out if ref is None else out - ref, axis=0) * (steps.scale_full * prob.smooth)
        total += 0.5 * float(np.sum(d**2))
    contact_error = float(np.abs(raw).max(initial=0.0)) * prob.length
    return Solution(out, total, iterations, converged, contact_error)
