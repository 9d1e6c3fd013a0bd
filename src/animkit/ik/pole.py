"""The pole of a two-bone chain: a constraint that puts the middle joint (elbow, knee) in
the half-plane of the chain's root, its effector and a pole target, on the pole's side.

One residual row (length unit): the middle joint's swing about the root–effector line,
measured from the pole's half-plane, times its distance from that line::

    C(p) = ρ · atan2(k · (c × b), c·b − (c·k)(b·k)),   ρ = |c − (c·k) k|

with ``k`` the unit root→effector direction, ``c = m − r`` and ``b = q − r`` (root ``r``,
middle ``m``, pole ``q``). It is zero exactly when the middle joint lies in the plane of
root, effector and pole on the pole's side (near there it is the signed distance from
that plane), and its Jacobian is exact, from the three joints' position Jacobians. The
compiled solver does not evaluate it; the solvers' numpy path does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit.errors import InputError
from animkit.ik.constraints import Constraint
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["PolePlane"]


class PolePlane(Constraint):
    """The middle joint of the chain ``root`` → ``joint`` → ``effector`` lies in the
    half-plane of root, effector and the pole target (the elbow or knee points at it).

    Args:
        joint: the middle joint (name or index): the elbow or knee.
        root: the chain's first joint (the shoulder or hip).
        effector: the chain's end joint (the wrist or ankle).
        target: (..., 3) pole position(s) in the skeleton's frame, or a time-varying
            target (``sample(t)`` giving t.shape + (3,)).
        weight: > 0.
    """

    size = 1
    has_position = True
    has_orientation = False
    packed_size = 3
    kernel_kind = None

    def __init__(
        self,
        joint: str | int,
        root: str | int,
        effector: str | int,
        target: Any,
        *,
        weight: float = 1.0,
    ) -> None:
        for what, j in (("root", root), ("effector", effector)):
            if not isinstance(j, str | int) or isinstance(j, bool):
                raise InputError(f"PolePlane.{what}: expected a joint name or index, found {j!r}")
        self.root: str | int = root
        self.effector: str | int = effector
        self._init(joint, target, (0.0, 0.0, 0.0), weight)
        if len({self.root, self.joint, self.effector}) != 3:
            raise InputError(
                f"PolePlane: expected three different joints, found root {self.root!r}, "
                f"joint {self.joint!r}, effector {self.effector!r}"
            )

    def __repr__(self) -> str:
        return f"PolePlane({self.root!r} -> {self.joint!r} -> {self.effector!r})"

    def _pack(self, target: object, what: str) -> FloatArray:
        t = np.asarray(target, dtype=np.float64)
        if t.ndim == 0 or t.shape[-1] != 3 or not np.all(np.isfinite(t)):
            raise InputError(f"{what}: expected finite (..., 3) pole positions, found {t.shape}")
        return t.copy()

    def _with_target(self, target: object) -> Constraint:
        return PolePlane(self.joint, self.root, self.effector, target, weight=self.weight)

    def evaluate(
        self, sk: Skeleton, p: FloatArray, packed: FloatArray, jacobian: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        if not jacobian:
            r = sk.points(p, self.root)
            e = sk.points(p, self.effector)
            m = sk.points(p, self.joint)
            jr = je = jm = None
        else:
            r, jr6 = sk.points_and_jacobian(p, self.root)
            e, je6 = sk.points_and_jacobian(p, self.effector)
            m, jm6 = sk.points_and_jacobian(p, self.joint)
            jr, je, jm = jr6[:, :3], je6[:, :3], jm6[:, :3]
        a, b, c = e - r, packed - r, m - r
        la = np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-300)
        k = a / la
        ck = np.sum(c * k, axis=-1, keepdims=True)
        bk = np.sum(b * k, axis=-1, keepdims=True)
        x = np.sum(c * b, axis=-1, keepdims=True) - ck * bk
        cb = np.cross(c, b)
        y = np.sum(k * cb, axis=-1, keepdims=True)
        c_perp = c - ck * k
        rho = np.sqrt(np.maximum(np.sum(c_perp * c_perp, axis=-1, keepdims=True), 0.0))
        phi = np.arctan2(y, x)
        f = rho * phi
        if not jacobian:
            return f, None
        assert jr is not None and je is not None and jm is not None
        # gradients of f with respect to c, b and k, then k's dependence on a = e − r
        r2 = np.maximum(x * x + y * y, 1e-300)
        safe_rho = np.maximum(rho, 1e-300)
        dx_c, dx_b, dx_k = b - bk * k, c_perp, -bk * c - ck * b
        dy_c, dy_b, dy_k = np.cross(b, k), np.cross(k, c), cb
        g_c = phi * c_perp / safe_rho + rho * (x * dy_c - y * dx_c) / r2
        g_b = rho * (x * dy_b - y * dx_b) / r2
        g_k = phi * (-ck * c) / safe_rho + rho * (x * dy_k - y * dx_k) / r2
        g_a = (g_k - np.sum(g_k * k, axis=-1, keepdims=True) * k) / la
        jac = (
            np.einsum("ni,nip->np", g_c, jm - jr)
            - np.einsum("ni,nip->np", g_b, jr)
            + np.einsum("ni,nip->np", g_a, je - jr)
        )
        return f, jac[:, None, :]
