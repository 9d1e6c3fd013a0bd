"""Objectives g(p): what makes a configuration natural, with gradient and Hessian.

- :class:`NaturalPose` ``(p - p_bar)^T M (p - p_bar)``, with M the identity, a diagonal of
  per-parameter stiffnesses (P,) or a full symmetric positive semi-definite (P, P) matrix.
- Sums and non-negative multiples: ``NaturalPose(a) + 0.1 * NaturalPose(b, M)``.
- :class:`FunctionObjective`: any g given by three callables (a generic problem, such as
  Nocedal & Wright's Example 12.1, Numerical Optimization, 2006, for the SQP solver).

Every method takes p of shape (..., P) and returns (...,), (..., P) or (..., P, P).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["FunctionObjective", "NaturalPose", "Objective", "Sum"]


class Objective:
    """Base of the objectives: ``value``, ``gradient``, ``hessian`` on p (..., P)."""

    def value(self, p: FloatArray) -> FloatArray:
        """g(p), shape (...,)."""
        raise NotImplementedError

    def gradient(self, p: FloatArray) -> FloatArray:
        """dg/dp, shape (..., P)."""
        raise NotImplementedError

    def hessian(self, p: FloatArray) -> FloatArray:
        """d2g/dp2, shape (..., P, P)."""
        raise NotImplementedError

    def bind(self, sk: Skeleton) -> Objective:
        """The objective made concrete for a skeleton (defaults resolved, sizes checked)."""
        return self

    def quadratic(self) -> tuple[FloatArray, FloatArray, float] | None:
        """(G, h, k) with g(p) = p^T G p - 2 h^T p + k when g is quadratic, else None.

        The compiled solver uses it: every sum of :class:`NaturalPose` terms has one.
        """
        return None

    def __add__(self, other: object) -> Objective:
        if isinstance(other, Objective):
            return Sum([(1.0, self), (1.0, other)])
        if isinstance(other, int | float) and other == 0:
            return self
        return NotImplemented

    def __radd__(self, other: object) -> Objective:  # so that sum([...]) works
        return self.__add__(other)

    def __mul__(self, scale: object) -> Objective:
        if isinstance(scale, int | float | np.floating) and not isinstance(scale, bool):
            s = float(scale)
            if not (np.isfinite(s) and s >= 0.0):
                raise InputError(f"objective scale: expected a finite number >= 0, found {scale!r}")
            return Sum([(s, self)])
        return NotImplemented

    __rmul__ = __mul__


class NaturalPose(Objective):
    """g(p) = weight * (p - p_bar)^T M (p - p_bar): stay close to a natural pose.

    Args:
        p_bar: (P,) the natural pose; None: the skeleton's rest pose (at :meth:`bind`).
        M: None (identity), (P,) per-parameter stiffness (a diagonal, >= 0) or (P, P)
            symmetric positive semi-definite. For length parameters it applies to the
            length divided by the figure's characteristic length (see :meth:`bind`), as
            the solvers see it.
        weight: >= 0.

    Raises:
        InputError: on a shape that does not match the skeleton, NaN, a negative
            stiffness, or a full M that is not symmetric positive semi-definite.
    """

    def __init__(
        self, p_bar: ArrayLike | None = None, M: ArrayLike | None = None, *, weight: float = 1.0
    ) -> None:
        self.p_bar = None if p_bar is None else _finite(p_bar, "NaturalPose.p_bar", ndim=1)
        self.M = None if M is None else _metric(M, "NaturalPose.M", allow_zero=True)
        w = float(weight)
        if not (np.isfinite(w) and w >= 0.0):
            raise InputError(f"NaturalPose.weight: expected a finite number >= 0, found {weight!r}")
        self.weight = w
        self._bound = False
        sizes = {a.shape[0] for a in (self.p_bar, self.M) if a is not None}
        if len(sizes) > 1:
            raise InputError(
                f"NaturalPose: p_bar has {self.p_bar.shape[0]} entries but M is "  # type: ignore[union-attr]
                f"{self.M.shape} (expected one size P)"  # type: ignore[union-attr]
            )

    def __repr__(self) -> str:
        kind = "identity" if self.M is None else ("diagonal" if self.M.ndim == 1 else "full")
        return f"NaturalPose(M={kind}, weight={self.weight:g})"

    def bind(self, sk: Skeleton) -> NaturalPose:
        """The objective in the skeleton's units: p_bar resolved, and M (given for lengths
        in characteristic lengths) divided by L^2 on length parameters (L the figure's
        :attr:`~animkit.Skeleton.characteristic_length`), so that the balance of
        translations against rotations does not depend on the unit of length."""
        if self._bound:
            return self
        p_bar = sk.rest if self.p_bar is None else self.p_bar
        if p_bar.shape != (sk.dof,):
            raise InputError(
                f"NaturalPose.p_bar: expected {sk.dof} values (one per parameter), found "
                f"{p_bar.shape[0]}"
            )
        if self.M is not None and self.M.shape[0] != sk.dof:
            raise InputError(
                f"NaturalPose.M: expected shape ({sk.dof},) or ({sk.dof}, {sk.dof}), "
                f"found {self.M.shape}"
            )
        m = self.M
        if sk.length_params.any():
            inv = np.where(sk.length_params, 1.0 / sk.characteristic_length, 1.0)
            if m is None:
                m = inv * inv
            elif m.ndim == 1:
                m = m * inv * inv
            else:
                m = m * inv[:, None] * inv
        out = NaturalPose(p_bar, m, weight=self.weight)
        out._bound = True
        return out

    def _matrix(self, n: int) -> FloatArray:
        if self.M is None:
            return self.weight * np.eye(n)
        if self.M.ndim == 1:
            return self.weight * np.diag(self.M)
        return self.weight * self.M

    def _bar(self, p: FloatArray) -> FloatArray:
        return np.zeros(p.shape[-1]) if self.p_bar is None else self.p_bar

    def _times_m(self, d: FloatArray) -> FloatArray:
        if self.M is None:
            return d
        if self.M.ndim == 1:
            return d * self.M
        return d @ self.M.T

    def value(self, p: FloatArray) -> FloatArray:
        d = np.asarray(p) - self._bar(p)
        return self.weight * np.einsum("...i,...i->...", d, self._times_m(d))

    def gradient(self, p: FloatArray) -> FloatArray:
        d = np.asarray(p) - self._bar(p)
        return 2.0 * self.weight * self._times_m(d)

    def hessian(self, p: FloatArray) -> FloatArray:
        p = np.asarray(p)
        h = 2.0 * self._matrix(p.shape[-1])
        return np.broadcast_to(h, (*p.shape[:-1], *h.shape)).copy()

    def quadratic(self) -> tuple[FloatArray, FloatArray, float] | None:
        if self.p_bar is None:
            return None  # not bound yet: P unknown
        g = self._matrix(self.p_bar.shape[0])
        h = g @ self.p_bar
        return g, h, float(self.p_bar @ h)


class Sum(Objective):
    """sum_k s_k g_k(p) of ``(scale, objective)`` pairs (scales >= 0)."""

    def __init__(self, terms: Sequence[tuple[float, Objective]]) -> None:
        flat: list[tuple[float, Objective]] = []
        for s, term in terms:
            if isinstance(term, Sum):
                flat.extend((s * s2, t2) for s2, t2 in term.terms)
            else:
                flat.append((float(s), term))
        self.terms: tuple[tuple[float, Objective], ...] = tuple(flat)

    def __repr__(self) -> str:
        return " + ".join(f"{s:g} * {t!r}" for s, t in self.terms)

    def bind(self, sk: Skeleton) -> Sum:
        return Sum([(s, t.bind(sk)) for s, t in self.terms])

    def value(self, p: FloatArray) -> FloatArray:
        return sum((s * t.value(p) for s, t in self.terms), np.zeros(np.shape(p)[:-1]))

    def gradient(self, p: FloatArray) -> FloatArray:
        return sum((s * t.gradient(p) for s, t in self.terms), np.zeros(np.shape(p)))

    def hessian(self, p: FloatArray) -> FloatArray:
        n = np.shape(p)[-1]
        return sum((s * t.hessian(p) for s, t in self.terms), np.zeros((*np.shape(p)[:-1], n, n)))

    def quadratic(self) -> tuple[FloatArray, FloatArray, float] | None:
        g: FloatArray | None = None
        h: FloatArray | None = None
        k = 0.0
        for s, term in self.terms:
            q = term.quadratic()
            if q is None:
                return None
            g = s * q[0] if g is None else g + s * q[0]
            h = s * q[1] if h is None else h + s * q[1]
            k += s * q[2]
        if g is None or h is None:
            return None
        return np.asarray(g), np.asarray(h), float(k)


class FunctionObjective(Objective):
    """An objective given by callables on p (..., n): value (...,), gradient (..., n),
    hessian (..., n, n). For generic problems (:class:`animkit.ik.problem.Problem`)."""

    def __init__(
        self,
        value: Callable[[FloatArray], FloatArray],
        gradient: Callable[[FloatArray], FloatArray],
        hessian: Callable[[FloatArray], FloatArray],
    ) -> None:
        self._value, self._gradient, self._hessian = value, gradient, hessian

    def value(self, p: FloatArray) -> FloatArray:
        return np.asarray(self._value(p), dtype=np.float64)

    def gradient(self, p: FloatArray) -> FloatArray:
        return np.asarray(self._gradient(p), dtype=np.float64)

    def hessian(self, p: FloatArray) -> FloatArray:
        return np.asarray(self._hessian(p), dtype=np.float64)


def _finite(value: ArrayLike, what: str, ndim: int) -> FloatArray:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected numbers, found {value!r}") from None
    if a.ndim != ndim:
        raise InputError(f"{what}: expected {ndim} dimension(s), found shape {a.shape}")
    if not np.isfinite(a).all():
        raise InputError(
            f"{what}: expected finite numbers, found {a[~np.isfinite(a)][0]} at index "
            f"{np.argwhere(~np.isfinite(a))[0].tolist()}"
        )
    a.flags.writeable = False
    return a


def _metric(value: ArrayLike, what: str, *, allow_zero: bool) -> FloatArray:
    """A validated stiffness: (P,) diagonal > 0 (>= 0 if allow_zero) or (P, P) symmetric
    positive definite (semi-definite if allow_zero)."""
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected numbers, found {value!r}") from None
    if a.ndim not in (1, 2) or (a.ndim == 2 and a.shape[0] != a.shape[1]):
        raise InputError(f"{what}: expected shape (P,) or (P, P), found {a.shape}")
    a = _finite(a, what, a.ndim)
    low = 0.0 if allow_zero else None
    if a.ndim == 1:
        bad = a < 0.0 if allow_zero else a <= 0.0
        if bad.any():
            i = int(bad.argmax())
            op = ">= 0" if allow_zero else "> 0"
            raise InputError(f"{what}[{i}]: expected a stiffness {op}, found {a[i]}")
        return a
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise InputError(f"{what}: expected a symmetric matrix, found M != M^T")
    smallest = float(np.linalg.eigvalsh(a)[0])
    scale = max(1.0, float(np.abs(a).max()))
    if (low is not None and smallest < -1e-12 * scale) or (
        low is None and smallest <= 1e-14 * scale
    ):
        kind = "semi-definite" if allow_zero else "definite"
        raise InputError(
            f"{what}: expected a positive {kind} matrix, found smallest eigenvalue {smallest:.6g}"
        )
    return a
