"""Orientation curves through quaternion keys: slerp (piecewise geodesic) and squad (C1).

``c = slerp(times, quaternions)`` or ``c = squad(times, quaternions)`` with times (K,)
seconds and quaternions (K, 4) ``(w, x, y, z)``. Then

- ``c(t)`` gives unit quaternions, ``t.shape + (4,)``;
- ``c.derivative(t, 1)`` the angular velocity in the world frame, rad/s, ``t.shape + (3,)``:
  the vector omega with ``dq/dt = 0.5 (0, omega) q``;
- ``c.derivative(t, 2)`` the angular acceleration d(omega)/dt in the world frame, rad/s²;
- ``c.angular_velocity(t, frame="world" | "body")`` and ``c.angular_acceleration(...)``
  in either frame (the body-frame vector is the world one seen from the rotating frame:
  ``q* omega q``).

Both are evaluated in closed form on each segment (no finite differences): slerp turns at
a constant angular velocity on each segment; squad's derivatives are carried through its
nested slerps exactly (value, first and second derivative together).

At a key time the derivatives are those of the segment that starts there (the last key
uses the last segment). Keys are normalized and their signs aligned once, when the curve is
built: the first key gets ``w >= 0`` and every next key the sign on the shorter arc from its
neighbour, so flipping the sign of any input key gives the same curve, value for value.
"""

from __future__ import annotations

from math import factorial
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.curves._validate import check_choice, check_times, check_values
from animkit.curves.base import Curve, Extrapolation, Overshoot
from animkit.errors import CurveError
from animkit.rotations import qcanonical, qconj, qexp, qlog, qmul, qrotate, squad_controls

__all__ = ["QUATERNION_INTERPOLATIONS", "QuaternionCurve", "slerp", "squad"]

FloatArray: TypeAlias = NDArray[np.float64]

#: The interpolation kinds of :class:`QuaternionCurve`.
QUATERNION_INTERPOLATIONS = ("slerp", "squad")
_FRAMES = ("world", "body")

# Series of S(z) = sin(sqrt z) / sqrt z and its first two derivatives in z, used for z < 1.
_NTERMS = 14
_S0 = np.array([(-1.0) ** n / factorial(2 * n + 1) for n in range(_NTERMS)])
_S1 = np.array([(-1.0) ** n * n / factorial(2 * n + 1) for n in range(1, _NTERMS)])
_S2 = np.array([(-1.0) ** n * n * (n - 1) / factorial(2 * n + 1) for n in range(2, _NTERMS)])


def _horner(coefs: FloatArray, z: FloatArray) -> FloatArray:
    out = np.full(z.shape, coefs[-1])
    for c in coefs[-2::-1]:
        out = out * z + c
    return out


def _sinc_jets(z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """S(z) = sin(sqrt z)/sqrt z and dS/dz, d²S/dz² for z >= 0 (z = angle²)."""
    small = z < 1.0
    zs = np.where(small, z, 0.0)
    zl = np.where(small, 1.0, z)
    theta = np.sqrt(zl)
    s_l = np.sin(theta) / theta
    s1_l = (np.cos(theta) - s_l) / (2.0 * zl)
    s2_l = (-0.5 * s_l - 3.0 * s1_l) / (2.0 * zl)
    s = np.where(small, _horner(_S0, zs), s_l)
    s1 = np.where(small, _horner(_S1, zs), s1_l)
    s2 = np.where(small, _horner(_S2, zs), s2_l)
    return s, s1, s2


def _pure(v: FloatArray) -> FloatArray:
    return np.concatenate((np.zeros((*v.shape[:-1], 1)), v), axis=-1)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.einsum("...i,...i->...", a, b)


def _exp_jets(z0: FloatArray, z1: FloatArray, z2: FloatArray) -> list[FloatArray]:
    """exp of the pure quaternion Z(h) = (0, z0) with its first two h-derivatives."""
    zz = _dot(z0, z0)
    dz = 2.0 * _dot(z0, z1)
    ddz = 2.0 * (_dot(z1, z1) + _dot(z0, z2))
    s, s1, s2 = _sinc_jets(zz)
    c = np.cos(np.sqrt(zz))
    c1 = -0.5 * s  # d cos(sqrt z) / dz
    c2 = -0.5 * s1
    p0 = np.concatenate((c[:, None], s[:, None] * z0), -1)
    p1 = np.concatenate(((c1 * dz)[:, None], (s1 * dz)[:, None] * z0 + s[:, None] * z1), -1)
    w2 = c2 * dz * dz + c1 * ddz
    v2 = (s2 * dz * dz + s1 * ddz)[:, None] * z0 + (2.0 * s1 * dz)[:, None] * z1 + s[:, None] * z2
    p2 = np.concatenate((w2[:, None], v2), -1)
    return [p0, p1, p2]


def _log_jets(x0: FloatArray, x1: FloatArray, x2: FloatArray) -> list[FloatArray]:
    """log of the unit quaternion X(h) (a 3-vector phi * axis) with two h-derivatives.

    log X = F(w) u with F = phi / sin(phi), w = cos(phi); F and its w-derivatives come from
    S(phi²) = sin(phi)/phi: F = 1/S, F' = 2 S'/S³, F'' = 12 S'²/S⁵ - 4 S''/S⁴.
    """
    w, u = x0[:, 0], x0[:, 1:]
    phi = np.arctan2(np.sqrt(_dot(u, u)), w)
    s, s1, s2 = _sinc_jets(phi * phi)
    f = 1.0 / s
    fp = 2.0 * s1 / s**3
    fpp = 12.0 * s1 * s1 / s**5 - 4.0 * s2 / s**4
    w1, u1 = x1[:, 0], x1[:, 1:]
    w2, u2 = x2[:, 0], x2[:, 1:]
    y0 = f[:, None] * u
    y1 = (fp * w1)[:, None] * u + f[:, None] * u1
    y2 = (fpp * w1 * w1 + fp * w2)[:, None] * u + (2.0 * fp * w1)[:, None] * u1 + f[:, None] * u2
    return [y0, y1, y2]


class QuaternionCurve(Curve):
    """An orientation as a function of time through quaternion keys (slerp or squad).

    Build it with :func:`slerp` or :func:`squad`. ``c(t)`` returns unit quaternions
    ``t.shape + (4,)``; ``c.derivative(t, 1)`` the world-frame angular velocity (rad/s) and
    ``c.derivative(t, 2)`` the world-frame angular acceleration (rad/s²), both
    ``t.shape + (3,)``. Orders above 2 are refused.

    Extrapolation (before the first key, after the last):

    ``"constant"``      hold the end orientation (zero angular velocity).
    ``"linear"``        keep turning at the end angular velocity (world frame):
                        ``q(t) = exp(omega_end (t - t_end)) q_end``.
    ``"cycle"``         repeat the keyed range.
    ``"cycle_offset"``  repeat it, repetition n composed (on the left, in the world frame)
                        with ``D**n``, where ``D = q_last q_first*`` turns the first key
                        into the last: a turn that keeps turning, like a walk cycle that
                        changes heading. Continuous at the joins.
    ``"mirror"``        play forwards, then backwards (angular velocity reversed).

    Attributes:
        times: key times (K,), seconds.
        values: the normalized, sign-aligned keys (K, 4).
        kind: ``"slerp"`` or ``"squad"``.
    """

    def __init__(
        self,
        times: ArrayLike,
        quaternions: ArrayLike,
        kind: str = "slerp",
        extrapolation: Extrapolation = "constant",
    ) -> None:
        kind = check_choice("kind", kind, QUATERNION_INTERPOLATIONS)
        t = check_times(times, minimum=1, kind=f"{kind} curve")
        k = t.shape[0]
        try:
            raw = np.array(quaternions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise CurveError(
                f"quaternions: expected numbers, shape ({k}, 4), could not convert: {exc}"
            ) from None
        if raw.shape != (k, 4):
            raise CurveError(
                f"quaternions: expected shape ({k}, 4), one (w, x, y, z) per key time, "
                f"found shape {raw.shape}"
            )
        q = check_values(raw, k, name="quaternions")
        scale = np.abs(q).max(axis=1)
        zero = np.flatnonzero(scale == 0.0)
        if zero.size:
            i = int(zero[0])
            raise CurveError(
                f"quaternions[{i}]: expected a non-zero quaternion (w, x, y, z), "
                f"found {q[i].tolist()}, which is no rotation"
            )
        q = q / scale[:, None]
        q = q / np.linalg.norm(q, axis=1)[:, None]
        # Signs: the first key canonical, then each on the shorter arc from the previous.
        q[0] = qcanonical(q[0])
        flips = np.where(np.einsum("ki,ki->k", q[1:], q[:-1]) < 0, -1.0, 1.0)
        q[1:] *= np.cumprod(flips)[:, None]
        q.setflags(write=False)
        super().__init__(t, q, scalar=False, extrapolation=extrapolation)
        self._kind = kind
        self._prepare()

    # --------------------------------------------------------------------- set-up
    def _prepare(self) -> None:
        q = self._keys
        t = self._times
        if t.shape[0] < 2:
            return
        dt = np.diff(t)
        self._dt = dt
        self._log = qlog(qmul(qconj(q[:-1]), q[1:]))  # (K-1, 3), half-angle vectors
        # Slerp's constant world angular velocity on each segment.
        self._omega_seg = qrotate(q[:-1], 2.0 * self._log) / dt[:, None]
        if self._kind == "squad":
            after, before = squad_controls(q, t)
            self._after = after[:-1]
            self._inner_log = qlog(qmul(qconj(after[:-1]), before[1:]))  # (K-1, 3)
        t0, t1 = np.array([t[0]]), np.array([t[-1]])
        self._omega_end = (self._eval(t0, 1)[0], self._eval(t1, 1)[0])
        # D = q_last q_first*, the world-frame turn from the first key to the last, kept as
        # half its rotation vector so that D**n = exp(n log D) for whole n.
        self._turn_log = qlog(qcanonical(qmul(q[-1], qconj(q[0]))))

    @property
    def kind(self) -> str:
        """``"slerp"`` or ``"squad"``."""
        return self._kind

    # ----------------------------------------------------------------- evaluation
    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Orientation (order 0) or its time derivatives at ``t`` (any shape, seconds).

        ``order=0``: unit quaternions ``t.shape + (4,)``. ``order=1``: the angular
        velocity omega in the world frame, rad/s, ``t.shape + (3,)``, defined by
        ``dq/dt = 0.5 (0, omega) q``. ``order=2``: the angular acceleration
        ``d omega / dt`` in the world frame, rad/s², ``t.shape + (3,)``.
        """
        if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 0:
            raise CurveError(f"order: expected a non-negative integer, found {order!r}")
        if order > 2:
            raise CurveError(
                "order: a quaternion curve has the orientation (0), the angular velocity (1) "
                f"and the angular acceleration (2); found order {order}"
            )
        tt = np.asarray(t, dtype=np.float64)
        flat = np.ascontiguousarray(tt.reshape(-1))
        out = self._sample(flat, int(order))
        return out.reshape((*tt.shape, 4 if order == 0 else 3))

    def angular_velocity(self, t: ArrayLike, frame: str = "world") -> FloatArray:
        """Angular velocity at ``t`` (any shape), rad/s, ``t.shape + (3,)``.

        ``frame="world"``: omega with ``dq/dt = 0.5 (0, omega) q``; ``frame="body"``: the
        same vector in the rotating frame, ``q* omega q`` (``dq/dt = 0.5 q (0, omega_b)``).
        """
        return self._framed(t, 1, frame)

    def angular_acceleration(self, t: ArrayLike, frame: str = "world") -> FloatArray:
        """Angular acceleration at ``t`` (any shape), rad/s², ``t.shape + (3,)``.

        The time derivative of :meth:`angular_velocity` in the same frame (the two agree
        up to the rotation ``q* . q``, since ``omega x omega = 0``).
        """
        return self._framed(t, 2, frame)

    def _framed(self, t: ArrayLike, order: int, frame: str) -> FloatArray:
        frame = check_choice("frame", frame, _FRAMES)
        world = self.derivative(t, order)
        if frame == "world":
            return world
        q = self.derivative(t, 0)
        return qrotate(qconj(q), world)

    # --------------------------------------------------------- inside the key range
    def _eval(self, u: FloatArray, order: int) -> FloatArray:
        """Inside [t0, t1]: quaternions (N, 4) for order 0, world vectors (N, 3) else."""
        n = u.shape[0]
        q = self._keys
        if q.shape[0] == 1:
            return np.repeat(q, n, axis=0) if order == 0 else np.zeros((n, 3))
        seg = np.clip(np.searchsorted(self._times, u, side="right") - 1, 0, q.shape[0] - 2)
        dt = self._dt[seg]
        h = (u - self._times[seg]) / dt
        if self._kind == "slerp":
            if order == 0:
                return qmul(q[seg], qexp(h[:, None] * self._log[seg]))
            return self._omega_seg[seg] if order == 1 else np.zeros((n, 3))
        return self._squad_eval(seg, h, dt, order)

    def _squad_eval(
        self, seg: NDArray[np.intp], h: FloatArray, dt: FloatArray, order: int
    ) -> FloatArray:
        """Squad on segments ``seg`` at fractions ``h``: value, or world omega / alpha."""
        a = self._log[seg]
        b = self._inner_log[seg]
        outer = qmul(self._keys[seg], qexp(h[:, None] * a))  # A(h)
        inner = qmul(self._after[seg], qexp(h[:, None] * b))  # B(h)
        x0 = qmul(qconj(outer), inner)
        g = 2.0 * h * (1.0 - h)
        if order == 0:
            return qmul(outer, qexp(g[:, None] * qlog(x0)))
        a4, b4 = _pure(a), _pure(b)
        aa = _dot(a, a)[:, None]
        bb = _dot(b, b)[:, None]
        # X = A* B with A' = A a, B' = B b (a, b pure): X' = -a X + X b.
        x1 = qmul(x0, b4) - qmul(a4, x0)
        x2 = -(aa + bb) * x0 - 2.0 * qmul(a4, qmul(x0, b4))
        y0, y1, y2 = _log_jets(x0, x1, x2)
        g1 = (2.0 - 4.0 * h)[:, None]
        gg = g[:, None]
        z0 = gg * y0
        z1 = g1 * y0 + gg * y1
        z2 = -4.0 * y0 + 2.0 * g1 * y1 + gg * y2
        p0, p1, p2 = _exp_jets(z0, z1, z2)
        outer1 = qmul(outer, a4)
        q0 = qmul(outer, p0)
        qc = qconj(q0)
        if order == 1:
            q1 = qmul(outer1, p0) + qmul(outer, p1)
            return 2.0 * qmul(q1, qc)[:, 1:] / dt[:, None]
        q2 = -aa * q0 + 2.0 * qmul(outer1, p1) + qmul(outer, p2)
        return 2.0 * qmul(q2, qc)[:, 1:] / (dt * dt)[:, None]

    def _end_slopes(self) -> tuple[FloatArray, FloatArray]:
        """World angular velocities (3,) at the first and the last key (rad/s)."""
        if self._times.shape[0] < 2:
            return np.zeros(3), np.zeros(3)
        return self._omega_end

    # -------------------------------------------------------------- extrapolation
    def _sample(self, t: FloatArray, order: int) -> FloatArray:
        """Evaluate at flat times ``t`` (N,) with extrapolation: (N, 4) or (N, 3)."""
        m = self._map_times(t)
        if m is None:
            return self._eval(t, order)
        out = self._eval(m.u, order)
        lin = m.linear
        cyc = m.cycles != 0.0
        s0, s1 = self._end_slopes()
        if order == 0:
            if lin.any():
                omega = np.where(m.below[lin, None], s0[None, :], s1[None, :])
                out[lin] = qmul(qexp(0.5 * omega * m.linear_dt[lin, None]), out[lin])
            if cyc.any():
                turn = qexp(m.cycles[cyc, None] * self._turn_log[None, :])
                out[cyc] = qmul(turn, out[cyc])
            return out
        # Derivatives: zero where held, the end velocity where linear, rotated by D**n
        # where cycled with offset, reversed (velocity only) on a backward mirror pass.
        out[m.hold] = 0.0
        if order == 1 and lin.any():
            out[lin] = np.where(m.below[lin, None], s0[None, :], s1[None, :])
        if cyc.any():
            turn = qexp(m.cycles[cyc, None] * self._turn_log[None, :])
            out[cyc] = qrotate(turn, out[cyc])
        if order == 1:
            out[m.backward] *= -1.0
        return out

    # ------------------------------------------------------------------- overshoot
    def overshoot(self, tolerance: float = 1e-9) -> list[Overshoot]:
        """Not defined for rotations: always raises :class:`~animkit.errors.CurveError`.

        Overshoot compares each component with the range of the two bounding keys; the
        components of a unit quaternion are not independent values with a meaningful
        range (and q, -q are the same rotation), so there is no such report for an
        orientation curve. To see how far a squad strays from the slerp path between two
        keys, compare the two curves with :func:`animkit.rotations.angular_distance`.
        """
        raise CurveError(
            f"overshoot: not meaningful for a {self._kind} rotation curve: quaternion "
            "components have no per-key value range; compare orientations with "
            "animkit.rotations.angular_distance instead"
        )


def slerp(
    times: ArrayLike, quaternions: ArrayLike, extrapolation: Extrapolation = "constant"
) -> QuaternionCurve:
    """Piecewise slerp through keys: times (K,) seconds, quaternions (K, 4) ``(w, x, y, z)``.

    Between keys the orientation turns about a fixed axis at a constant rate along the
    shorter arc; the angular velocity is constant on each segment and jumps at the keys.
    Values match ``scipy.spatial.transform.Slerp``. See :class:`QuaternionCurve`.
    """
    return QuaternionCurve(times, quaternions, kind="slerp", extrapolation=extrapolation)


def squad(
    times: ArrayLike, quaternions: ArrayLike, extrapolation: Extrapolation = "constant"
) -> QuaternionCurve:
    """Shoemake's squad through keys: times (K,) seconds, quaternions (K, 4) ``(w, x, y, z)``.

    A C1 orientation curve (continuous angular velocity) through every key. The inner
    control points come from the neighbouring keys (:func:`animkit.rotations.squad_controls`):
    the angular velocity at an inner key is the log displacement over its two segments
    divided by their total time (Shoemake's choice for uniform times, time-adjusted for
    non-uniform ones: the slope rule of :func:`animkit.curves.catmull_rom`, to which squad
    reduces for keys about one fixed axis), and at the end keys it is the end segment's
    slerp velocity. With two
    keys, squad is slerp. See :class:`QuaternionCurve`.
    """
    return QuaternionCurve(times, quaternions, kind="squad", extrapolation=extrapolation)
