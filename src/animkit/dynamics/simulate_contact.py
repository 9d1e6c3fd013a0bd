"""The contact side of :func:`animkit.dynamics.simulate`: grounds, joint limits and sphere
pairs as the rows of one projected Gauss-Seidel solve, for the velocity impulses of a step
and the position correction after its drift.

Constraints act on the velocity of the drift, as impulses λ from a projected Gauss-Seidel
solve of the contact problem (Delassus matrix G M⁻¹ Gᵀ): a joint limit is one-sided
(ṗ may not carry p past it within the step), a contact point may not move into the ground
(its gap closes at most to zero within the step; a penetration is pushed out over a few
steps), with restitution on impact and Coulomb friction inside the cone |λ_t| <= μ λ_n. The
impulses act on the linearized step, so after the drift what it still pushed into the
ground or past a limit is lifted back by the smallest correction δp in the kinetic metric
(post-stabilization, from the same solve on the position rows).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from animkit.dynamics.collide import (
    ContactRows,
    SpherePairs,
    Spheres,
    normal_target,
    push_out,
    tangent_pair,
)
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["Constraints", "Ground", "impulses", "position_correction"]

#: (G M(p)⁻¹ Gᵀ (R, R), M(p)⁻¹ Gᵀ (P, R)) of rows G (R, P) at a pose p (P,)
MassSolve = Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]

_PGS_ITERATIONS = 60
_SLOP = 1e-6  # penetrations and limit violations below this are left to the impulses
_DEEP = 1e-2  # ... and so are those deeper than this before the step (x the figure's size)


@dataclass(frozen=True)
class Ground:
    """A ground plane, normal to ``up`` (default the figure's up axis), at ``height`` along
    it.

    Args:
        height: the plane's height (length unit).
        friction: Coulomb coefficient μ >= 0.
        restitution: in [0, 1]; the normal speed kept after an impact.
        points: the contact points: None for every joint's origin, or a sequence of joint
            names or (joint, (x, y, z)) pairs with points in the joint's frame.
        bounds: None for an endless plane, or ((x0, y0, z0), (x1, y1, z1)): the plane holds
            only points inside this box's extent across the up axis (a ledge, a table top).
        up: the plane's normal (3,), or None for the figure's up axis.
    """

    height: float = 0.0
    friction: float = 0.8
    restitution: float = 0.0
    points: Sequence[str | tuple[str, Sequence[float]]] | None = None
    bounds: tuple[Sequence[float], Sequence[float]] | None = None
    up: Sequence[float] | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.height):
            raise InputError(f"Ground.height: expected a finite number, found {self.height!r}")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise InputError(f"Ground.friction: expected a number >= 0, found {self.friction!r}")
        if self.bounds is not None:
            lo, hi = (np.asarray(b, dtype=np.float64) for b in self.bounds)
            if lo.shape != (3,) or hi.shape != (3,) or np.isnan(lo).any() or (lo > hi).any():
                raise InputError("Ground.bounds: expected ((x0, y0, z0), (x1, y1, z1)), x0 <= x1")
        if self.up is not None:
            u = np.asarray(self.up, dtype=np.float64)
            if u.shape != (3,) or not np.isfinite(u).all() or np.linalg.norm(u) == 0:
                raise InputError(f"Ground.up: expected a non-zero 3-vector, found {self.up!r}")
        if not (0.0 <= self.restitution <= 1.0):
            raise InputError(
                f"Ground.restitution: expected a number in [0, 1], found {self.restitution!r}"
            )


class GroundContacts:
    """The contact points of one ground, resolved to joints, and its frame."""

    def __init__(self, sk: Skeleton, ground: Ground | None, up: FloatArray) -> None:
        self.ground = ground
        if ground is not None and ground.up is not None:
            up = np.asarray(ground.up, dtype=np.float64)
            up = up / np.linalg.norm(up)
        self.up = up
        self.joints: list[int] = []
        self.points: list[FloatArray] = []
        self.bounds = None
        if ground is not None and ground.bounds is not None:
            self.bounds = tuple(np.asarray(b, dtype=np.float64) for b in ground.bounds)
        if ground is not None:
            if ground.points is None:
                movers = _moving_joints(sk)
                self.joints = [j for j in range(sk.num_joints) if movers[j]]
                self.points = [np.zeros(3)] * len(self.joints)
            else:
                for i, item in enumerate(ground.points):
                    name, point = (item, (0.0, 0.0, 0.0)) if isinstance(item, str) else item
                    pt = np.asarray(point, dtype=np.float64)
                    if pt.shape != (3,) or not np.isfinite(pt).all():
                        raise InputError(f"Ground.points[{i}]: expected 3 finite numbers")
                    self.joints.append(sk.joint_index(name))
                    self.points.append(pt)
        self.joint_array = np.array(self.joints, dtype=np.int64)
        self.point_array = np.array(self.points, dtype=np.float64).reshape(-1, 3)
        self.along_up = np.abs(self.up) >= 0.5
        self.tangents = tangent_pair(self.up)


class Constraints:
    """The joint limits, the grounds and the sphere pairs of one simulation."""

    def __init__(
        self,
        sk: Skeleton,
        grounds: Sequence[Ground],
        up: FloatArray,
        spheres: Sequence[Spheres] = (),
    ) -> None:
        self.lower = sk.lower
        self.upper = sk.upper
        self.limited = np.flatnonzero(np.isfinite(sk.lower) | np.isfinite(sk.upper))
        self.grounds = [GroundContacts(sk, g, up) for g in grounds]
        self.pairs = [SpherePairs(sk, s) for s in spheres]


def _moving_joints(sk: Skeleton) -> NDArray[np.bool_]:
    t = sk.tables
    moves = np.zeros(sk.num_joints, dtype=bool)
    for j in range(sk.num_joints):
        own = t.prim_start[j + 1] > t.prim_start[j]
        moves[j] = own or (t.parents[j] >= 0 and moves[t.parents[j]])
    return moves


@numba.njit(cache=True)
def _projected_gauss_seidel(delassus, velocity, targets, kinds, friction, lam, iterations):
    """Impulses lam (R,): one-sided rows (kind 0) with G ṗ + A lam >= target, friction
    pairs (kinds 1, 2) inside the disc of radius μ times the normal impulse before them."""
    n = lam.shape[0]
    for _ in range(iterations):
        for r in range(n):
            kind = kinds[r]
            if kind == 2:
                continue
            if kind == 0:
                v = velocity[r]
                for c in range(n):
                    v += delassus[r, c] * lam[c]
                d = max(delassus[r, r], 1e-300)
                lam[r] = max(0.0, lam[r] + (targets[r] - v) / d)
                continue
            bound = friction[r] * lam[r - 1]
            for s in (r, r + 1):
                v = velocity[s]
                for c in range(n):
                    v += delassus[s, c] * lam[c]
                lam[s] -= v / max(delassus[s, s], 1e-300)
            norm = math.hypot(lam[r], lam[r + 1])
            if norm > bound:
                scale = bound / norm if norm > 0 else 0.0
                lam[r] *= scale
                lam[r + 1] *= scale


_PGS: Any = _projected_gauss_seidel


def _ground_rows(
    sk: Skeleton,
    contacts: GroundContacts,
    p: FloatArray,
    pd: FloatArray,
    h: float,
    out: ContactRows,
) -> None:
    """Append the normal and two friction rows of every contact point near one ground."""
    ground = contacts.ground
    if ground is None or not contacts.joints:
        return
    up = contacts.up
    world = sk.fk(p)[contacts.joint_array]
    x = np.einsum("cab,cb->ca", world[:, :3, :3], contacts.point_array) + world[:, :3, 3]
    gap = x @ up - ground.height
    reach = 10.0 * h * (np.abs(pd).sum() + 1.0) + 1e-9  # a cheap test before the Jacobians
    near = gap <= reach
    if contacts.bounds is not None:
        lo, hi = contacts.bounds
        inside = ((x >= lo) | contacts.along_up) & ((x <= hi) | contacts.along_up)
        near &= inside.all(axis=1)
    for c in np.flatnonzero(near):
        j, pt = contacts.joints[c], contacts.points[c]
        jac = sk.jacobian(p, j, pt)[:3]
        normal_row = up @ jac
        target = normal_target(float(gap[c]), float(normal_row @ pd), h, ground.restitution)
        if target is None:
            continue
        out.contact(jac, up, contacts.tangents, target, ground.friction)


def impulses(
    sk: Skeleton,
    solve: MassSolve,
    contacts: Constraints,
    p: FloatArray,
    pd: FloatArray,
    h: float,
) -> FloatArray | None:
    """Generalized impulse Gᵀ λ (P,) that makes ṗ respect limits and contact, or None."""
    out = ContactRows()
    for i in contacts.limited:
        for sign, gap in ((1.0, p[i] - contacts.lower[i]), (-1.0, contacts.upper[i] - p[i])):
            if math.isfinite(gap) and gap < h * abs(pd[i]) + 1e-9:
                row = np.zeros(sk.dof)
                row[i] = sign
                out.one_sided(row, -gap / h if gap > 0 else push_out(gap, h))
    for ground_contacts in contacts.grounds:
        _ground_rows(sk, ground_contacts, p, pd, h, out)
    for pairs in contacts.pairs:
        pairs.rows(sk, p, pd, h, out)
    if not out.rows:
        return None
    g = np.array(out.rows)
    delassus, _ = solve(p, g)
    velocity = g @ pd
    lam = np.zeros(len(out.rows))
    targets, kinds, friction = out.arrays()
    _PGS(delassus, velocity, targets, kinds, friction, lam, _PGS_ITERATIONS)
    impulse: FloatArray = g.T @ lam
    return impulse


def position_correction(
    sk: Skeleton, solve: MassSolve, contacts: Constraints, p_old: FloatArray, p: FloatArray
) -> FloatArray | None:
    """δp (P,) of least kinetic metric |δp|_M that lifts the contact points that the step
    from p_old took into the ground back onto it, and the parameters it took past their
    limits back to them (post-stabilization: the velocity-level impulses act on the
    linearized step, which at long steps leaves a small penetration); None when nothing
    is violated. What was already deep before the step (a point that came in from the side
    of a bounded ground) is left to the impulses' gentle push-out."""
    rows: list[FloatArray] = []
    targets: list[float] = []
    for i in contacts.limited:
        for sign, lim in ((1.0, contacts.lower[i]), (-1.0, contacts.upper[i])):
            gap, before = sign * (p[i] - lim), sign * (p_old[i] - lim)
            if gap < -_SLOP and before > -_DEEP:
                row = np.zeros(sk.dof)
                row[i] = sign
                rows.append(row)
                targets.append(-gap)
    deep = _DEEP * sk.characteristic_length
    for c in contacts.grounds:
        ground = c.ground
        if ground is None or not c.joints:
            continue
        both = np.stack([sk.fk(p_old)[c.joint_array], sk.fk(p)[c.joint_array]])
        x = np.einsum("tcab,cb->tca", both[..., :3, :3], c.point_array) + both[..., :3, 3]
        before, gap = x @ c.up - ground.height
        below = (gap < -_SLOP) & (before > -deep)
        if c.bounds is not None:
            lo, hi = c.bounds
            inside = ((x[1] >= lo) | c.along_up) & ((x[1] <= hi) | c.along_up)
            below &= inside.all(axis=1)
        for k in np.flatnonzero(below):
            rows.append(c.up @ sk.jacobian(p, c.joints[k], c.points[k])[:3])
            targets.append(-float(gap[k]))
    for pairs in contacts.pairs:
        pairs.corrections(sk, p_old, p, _SLOP, deep, rows, targets)
    if not rows:
        return None
    g = np.array(rows)
    delassus, minv_gt = solve(p, g)
    n = len(rows)
    lam = np.zeros(n)
    kinds = np.where(np.diag(delassus) > 1e-12 * np.abs(delassus).max(), 0, 2)  # 2: skipped
    _PGS(delassus, np.zeros(n), np.array(targets), kinds, np.zeros(n), lam,
         _PGS_ITERATIONS)  # fmt: skip
    correction: FloatArray = minv_gt @ lam
    return correction
