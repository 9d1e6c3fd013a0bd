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

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["ContactRows", "SpherePairs", "Spheres", "normal_target", "push_out", "tangent_pair"]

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
    """Collision spheres attached to joints; every two on different joints touch.

    Args:
        spheres: (joint, radius) or (joint, radius, (x, y, z)) items: a sphere of that
            radius (length unit, > 0) centred at the point in the joint's frame (default its
            origin).
        friction: Coulomb coefficient μ >= 0 between two spheres.
        restitution: in [0, 1]; the normal relative speed kept after an impact.
    """

    spheres: Sequence[tuple[str, float] | tuple[str, float, Sequence[float]]]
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
            ok = isinstance(item, tuple) and len(item) in (2, 3) and isinstance(item[0], str)
            if ok:
                r = item[1]
                ok = isinstance(r, (int, float)) and math.isfinite(r) and r > 0
            if ok and len(item) == 3:
                c = np.asarray(item[2], dtype=np.float64)
                ok = c.shape == (3,) and bool(np.isfinite(c).all())
            if not ok:
                raise InputError(
                    f"Spheres.spheres[{i}]: expected (joint, radius > 0) or "
                    f"(joint, radius, (x, y, z)), found {item!r}"
                )


class SpherePairs:
    """A :class:`Spheres` contact resolved to the joints of one skeleton."""

    def __init__(self, sk: Skeleton, spheres: Spheres) -> None:
        self.spheres = spheres
        self.joints = np.array([sk.joint_index(s[0]) for s in spheres.spheres], dtype=np.int64)
        self.radii = np.array([float(s[1]) for s in spheres.spheres])
        self.centres = np.array(
            [s[2] if len(s) == 3 else (0.0, 0.0, 0.0) for s in spheres.spheres],
            dtype=np.float64,
        ).reshape(-1, 3)
        n = len(spheres.spheres)
        pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
        self.pairs = [(a, b) for a, b in pairs if self.joints[a] != self.joints[b]]

    def world(self, sk: Skeleton, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(rotations (S, 3, 3), centres (S, 3)) of the spheres in the world at pose p."""
        frames = sk.fk(p)[self.joints]
        rot = frames[:, :3, :3]
        return rot, np.einsum("sab,sb->sa", rot, self.centres) + frames[:, :3, 3]

    def gap(self, x: FloatArray, a: int, b: int) -> tuple[float, FloatArray]:
        """(gap, unit normal from sphere a to sphere b (3,)) of one pair at centres x."""
        d = x[b] - x[a]
        dist = float(np.linalg.norm(d))
        normal = d / dist if dist > 1e-12 else np.array([0.0, 1.0, 0.0])
        return dist - self.radii[a] - self.radii[b], normal

    def jacobian(
        self, sk: Skeleton, p: FloatArray, rot: FloatArray, x: FloatArray, a: int, b: int
    ) -> tuple[FloatArray, FloatArray]:
        """(d(v_b - v_a)/dṗ at the two surface points (3, P), unit normal (3,))."""
        _, normal = self.gap(x, a, b)
        out = []
        for s, sign in ((a, 1.0), (b, -1.0)):
            surface = x[s] + sign * self.radii[s] * normal  # world point of s facing the other
            local = rot[s].T @ (surface - sk.fk(p)[self.joints[s], :3, 3])
            out.append(sk.jacobian(p, int(self.joints[s]), local)[:3])
        return out[1] - out[0], normal

    def rows(
        self,
        sk: Skeleton,
        p: FloatArray,
        pd: FloatArray,
        h: float,
        out: ContactRows,
    ) -> None:
        """Append the normal and two friction rows of every pair that may touch within
        the step (the rows of :func:`animkit.dynamics.simulate`'s contact solve)."""
        if not self.pairs:
            return
        rot, x = self.world(sk, p)
        reach = 10.0 * h * (np.abs(pd).sum() + 1.0) + 1e-9  # a cheap test before the Jacobians
        for a, b in self.pairs:
            gap, _ = self.gap(x, a, b)
            if gap > reach:
                continue
            jac, normal = self.jacobian(sk, p, rot, x, a, b)
            normal_row = normal @ jac
            target = normal_target(gap, float(normal_row @ pd), h, self.spheres.restitution)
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
        rot, x = self.world(sk, p)
        for a, b in self.pairs:
            gap, _ = self.gap(x, a, b)
            if gap < -slop and self.gap(x_old, a, b)[0] > -deep:
                jac, normal = self.jacobian(sk, p, rot, x, a, b)
                rows.append(normal @ jac)
                targets.append(-gap)
