"""Contact between the bodies of one simulation: spheres attached to joints, touching in
pairs.

A :class:`Spheres` contact given to :func:`animkit.dynamics.simulate` (beside or instead of
grounds) makes every two of its spheres on different joints a contact pair. The pair obeys
the one contact law of the simulator, the one a :class:`~animkit.dynamics.Ground` obeys: a
normal row n · (v_b - v_a) that may not close the gap ``|c_b - c_a| - r_a - r_b`` below
zero within the step (a penetration is pushed out over a few steps), with restitution on
impact and Coulomb friction inside the cone |λ_t| <= μ λ_n on the relative velocity of the
two surface points, solved in the same projected Gauss-Seidel problem as the grounds and
the joint limits, and lifted back after the drift by the same post-stabilization. The
impulses are equal and opposite at the contact point, so the linear momentum of two free
bodies is conserved through the collision.

Free bodies simulated together are the roots of one skeleton (one joint each, a
:class:`~animkit.skeleton.Free` joint): its mass matrix is block diagonal, and only the
contact rows couple them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = [
    "ContactRows",
    "SpherePairs",
    "Spheres",
    "closest_points",
    "normal_target",
    "push_out",
    "tangent_pair",
]

_PUSH_OUT = 0.2  # fraction of a penetration removed per step ...
_PUSH_TIME = 0.05  # ... but taking at least this long (seconds), whatever the step
_BOUNCE_SPEED = 1e-3  # impacts slower than this (length unit / s) do not bounce


def push_out(gap: float, h: float) -> float:
    """The speed that removes a penetration ``-gap`` (> 0) gently over a step ``h``."""
    return -gap / max(h / _PUSH_OUT, _PUSH_TIME)


def normal_target(gap: float, vn: float, h: float, restitution: float) -> float | None:
    """The least normal speed of a contact row at gap ``gap`` closing at speed ``vn`` (< 0
    approaching) over a step ``h``: the gap may close to zero within the step, a
    penetration is pushed out, an impact keeps ``restitution`` of its speed; None when the
    contact stays open over the step."""
    if gap > h * max(-vn, 0.0) + 1e-9:
        return None
    target = -gap / h if gap > 0 else push_out(gap, h)
    if vn < -_BOUNCE_SPEED and restitution > 0:
        target = max(target, -restitution * vn)
    return target


def tangent_pair(normal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit tangents (3,) that make a right-handed frame with the unit ``normal``."""
    helper = (1.0, 0.0, 0.0) if abs(normal[0]) < 0.9 else (0.0, 1.0, 0.0)
    t1 = np.cross(normal, helper)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(normal, t1)


@dataclass
class ContactRows:
    """The rows of one contact solve: constraint rows (P,) of G, the least speeds they may
    have after the impulses, their kinds (0 one-sided, 1 and 2 the two friction directions
    of the contact whose normal row is just before) and friction coefficients."""

    rows: list[FloatArray] = field(default_factory=list)
    targets: list[float] = field(default_factory=list)
    kinds: list[int] = field(default_factory=list)
    friction: list[float] = field(default_factory=list)

    def one_sided(self, row: FloatArray, target: float) -> None:
        """A frictionless one-sided row (a joint limit)."""
        self.rows.append(row)
        self.targets.append(float(target))
        self.kinds.append(0)
        self.friction.append(0.0)

    def contact(
        self,
        jac: FloatArray,
        normal: FloatArray,
        tangents: tuple[FloatArray, FloatArray],
        target: float,
        friction: float,
    ) -> None:
        """A contact: its normal row and two friction rows, from the Jacobian (3, P) of
        the (relative) velocity at the contact point, the unit normal (3,) and tangents."""
        self.rows += [normal @ jac, tangents[0] @ jac, tangents[1] @ jac]
        self.targets += [float(target), 0.0, 0.0]
        self.kinds += [0, 1, 2]
        self.friction += [friction] * 3

    def arrays(self) -> tuple[FloatArray, NDArray[np.int64], FloatArray]:
        """(targets, kinds, friction) as arrays (R,) for the solve."""
        kinds = np.array(self.kinds, dtype=np.int64)
        return np.array(self.targets), kinds, np.array(self.friction, dtype=np.float64)


@dataclass(frozen=True)
class Spheres:
    """Collision spheres and capsules attached to joints; every two on different joints
    touch.

    Args:
        spheres: (joint, radius), (joint, radius, (x, y, z)) or
            (joint, radius, (x0, y0, z0), (x1, y1, z1)) items: a sphere of that radius
            (length unit, > 0) centred at the point in the joint's frame (default its
            origin), or a capsule: the sphere swept along the segment between two points.
        friction: Coulomb coefficient μ >= 0 between two shapes.
        restitution: in [0, 1]; the normal relative speed kept after an impact.
    """

    spheres: Sequence[
        tuple[str, float]
        | tuple[str, float, Sequence[float]]
        | tuple[str, float, Sequence[float], Sequence[float]]
    ]
    friction: float = 0.8
    restitution: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise InputError(f"Spheres.friction: expected a number >= 0, found {self.friction!r}")
        if not (0.0 <= self.restitution <= 1.0):
            raise InputError(
                f"Spheres.restitution: expected a number in [0, 1], found {self.restitution!r}"
            )
        for i, item in enumerate(self.spheres):
            ok = isinstance(item, tuple) and len(item) in (2, 3, 4) and isinstance(item[0], str)
            if ok:
                r = item[1]
                ok = isinstance(r, (int, float)) and math.isfinite(r) and r > 0
            for point in item[2:] if ok else ():
                c = np.asarray(point, dtype=np.float64)
                ok = ok and c.shape == (3,) and bool(np.isfinite(c).all())
            if not ok:
                raise InputError(
                    f"Spheres.spheres[{i}]: expected (joint, radius > 0), "
                    f"(joint, radius, (x, y, z)) or (joint, radius, (x, y, z), (x, y, z)), "
                    f"found {item!r}"
                )


def closest_points(
    a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The closest points (3,) of the segments a0-a1 and b0-b1 (either may be a point);
    of parallel segments, one pair of them."""
    da, db, r = a1 - a0, b1 - b0, a0 - b0
    aa, bb, ab = float(da @ da), float(db @ db), float(da @ db)
    ra, rb = float(da @ r), float(db @ r)
    tiny = 1e-24
    if aa <= tiny and bb <= tiny:
        return a0, b0
    if aa <= tiny:
        return a0, b0 + min(max(rb / bb, 0.0), 1.0) * db
    if bb <= tiny:
        return a0 + min(max(-ra / aa, 0.0), 1.0) * da, b0
    denom = aa * bb - ab * ab
    s = min(max((ab * rb - ra * bb) / denom, 0.0), 1.0) if denom > tiny * aa * bb else 0.0
    t = (ab * s + rb) / bb
    if t < 0.0 or t > 1.0:
        t = min(max(t, 0.0), 1.0)
        s = min(max((ab * t - ra) / aa, 0.0), 1.0)
    return a0 + s * da, b0 + t * db


class SpherePairs:
    """A :class:`Spheres` contact resolved to the joints of one skeleton."""

    def __init__(self, sk: Skeleton, spheres: Spheres) -> None:
        self.spheres = spheres
        items = spheres.spheres
        self.joints = np.array([sk.joint_index(s[0]) for s in items], dtype=np.int64)
        self.radii = np.array([float(s[1]) for s in items])
        starts = [s[2] if len(s) >= 3 else (0.0, 0.0, 0.0) for s in items]
        ends = [s[3] if len(s) == 4 else a for s, a in zip(items, starts, strict=True)]
        self.ends = np.array([starts, ends], dtype=np.float64).reshape(2, -1, 3)
        n = len(items)
        pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
        self.pairs = [(a, b) for a, b in pairs if self.joints[a] != self.joints[b]]
        half = 0.5 * np.linalg.norm(self.ends[1] - self.ends[0], axis=1)
        self.bound = self.radii + half  # the bounding spheres about the segments' middles

    def world(self, sk: Skeleton, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(joint frames (S, 4, 4), segment ends (2, S, 3)) of the shapes in the world."""
        frames = sk.fk(p)[self.joints]
        ends = np.einsum("sab,esb->esa", frames[:, :3, :3], self.ends) + frames[:, :3, 3]
        return frames, ends

    def near(self, x: FloatArray, margin: float) -> list[tuple[int, int]]:
        """The pairs (a < b, on different joints, in the order of ``pairs``) whose bounding
        spheres come within ``margin`` of each other, for segment ends x (2, S, 3): the
        broad phase (a k-d tree's pairs within the largest reach, then each pair's own);
        every other pair's gap is larger than ``margin``."""
        if not self.pairs:
            return []
        centres = 0.5 * (x[0] + x[1])
        reach = 2.0 * float(self.bound.max()) + margin
        found = cKDTree(centres).query_pairs(reach * (1 + 1e-9) + 1e-9, output_type="ndarray")
        if found.shape[0] == 0:
            return []
        a, b = found.min(axis=1), found.max(axis=1)
        dist = np.linalg.norm(centres[b] - centres[a], axis=1)
        slack = 1e-9 * (reach + 1.0)  # rounding: a pair at the margin is kept
        keep = dist <= self.bound[a] + self.bound[b] + margin + slack
        keep &= self.joints[a] != self.joints[b]
        order = np.lexsort((b[keep], a[keep]))
        return list(zip(a[keep][order].tolist(), b[keep][order].tolist(), strict=True))

    def gap(self, x: FloatArray, a: int, b: int) -> tuple[float, FloatArray, FloatArray]:
        """(gap, unit normal from shape a to shape b (3,), the surface points (2, 3) that
        face each other) of one pair with segment ends x (2, S, 3)."""
        ca, cb = closest_points(x[0, a], x[1, a], x[0, b], x[1, b])
        d = cb - ca
        dist = float(np.linalg.norm(d))
        normal = d / dist if dist > 1e-12 else np.array([0.0, 1.0, 0.0])
        ra, rb = self.radii[a], self.radii[b]
        return dist - ra - rb, normal, np.stack([ca + ra * normal, cb - rb * normal])

    def jacobian(
        self, sk: Skeleton, p: FloatArray, frames: FloatArray, x: FloatArray, a: int, b: int
    ) -> tuple[FloatArray, FloatArray]:
        """(d(v_b - v_a)/dṗ at the two facing surface points (3, P), unit normal (3,))."""
        _, normal, surface = self.gap(x, a, b)
        out = []
        for k, s in enumerate((a, b)):
            local = frames[s, :3, :3].T @ (surface[k] - frames[s, :3, 3])
            out.append(sk.jacobian(p, int(self.joints[s]), local)[:3])
        return out[1] - out[0], normal

    def rows(self, sk: Skeleton, p: FloatArray, pd: FloatArray, h: float, out: ContactRows) -> None:
        """Append the normal and two friction rows of every pair that may touch within
        the step (the rows of :func:`animkit.dynamics.simulate`'s contact solve)."""
        if not self.pairs:
            return
        frames, x = self.world(sk, p)
        reach = 10.0 * h * (np.abs(pd).sum() + 1.0) + 1e-9  # a cheap test before the Jacobians
        for a, b in self.near(x, reach):
            gap = self.gap(x, a, b)[0]
            if gap > reach:
                continue
            jac, normal = self.jacobian(sk, p, frames, x, a, b)
            target = normal_target(gap, float(normal @ jac @ pd), h, self.spheres.restitution)
            if target is None:
                continue
            out.contact(jac, normal, tangent_pair(normal), target, self.spheres.friction)

    def corrections(
        self,
        sk: Skeleton,
        p_old: FloatArray,
        p: FloatArray,
        slop: float,
        deep: float,
        rows: list[FloatArray],
        targets: list[float],
    ) -> None:
        """Append the normal rows and depths of the pairs that the step from p_old took
        more than ``slop`` into each other (not those deeper than ``deep`` before it)."""
        if not self.pairs:
            return
        _, x_old = self.world(sk, p_old)
        frames, x = self.world(sk, p)
        for a, b in self.near(x, 0.0):
            gap = self.gap(x, a, b)[0]
            if gap < -slop and self.gap(x_old, a, b)[0] > -deep:
                jac, normal = self.jacobian(sk, p, frames, x, a, b)
                rows.append(normal @ jac)
                targets.append(-gap)
