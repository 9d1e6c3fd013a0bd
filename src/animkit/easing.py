"""Easing functions (Robert Penner's equations, in the variants Blender uses).

An easing function maps normalized time ``x`` in [0, 1] to normalized progress, with
``f(0) == 0`` and ``f(1) == 1`` exactly for every kind and mode. Values of ``x`` outside
[0, 1] are clamped. Every function is vectorized: ``x`` may have any shape and the result
has the same shape (float64).

Kinds (:data:`EASINGS`): ``sine``, ``quad``, ``cubic``, ``quart``, ``quint``, ``expo``,
``circ``, ``back``, ``bounce``, ``elastic``. Modes (:data:`MODES`): ``"in"`` (slow start),
``"out"`` (slow end), ``"in_out"`` (both; the first half is ``in`` squeezed into [0, 0.5],
the second ``out`` in [0.5, 1]).

Two kinds take parameters:

``back``     ``overshoot`` (default 1.70158, Penner's value: about 10 % overshoot).
             ``in_out`` scales it by 1.525, as Penner and Blender do.
``elastic``  ``amplitude`` (default 1.0) and ``period`` (default ``None`` or 0: 0.3 for
             ``in`` and ``out``, 0.45 for ``in_out``), both in normalized units (of the change and
             of the duration). With ``amplitude >= 1`` this is Penner's elastic; with
             ``amplitude < 1`` it is Blender's variant, which scales the oscillation down to
             ``amplitude`` and blends it into the plain value over the last quarter period
             before the end it settles at.

``expo`` is Blender's normalized variant ``(2**(10 (x - 1)) - 2**-10) / (1 - 2**-10)``, which
is continuous at both ends (Penner's original jumps by 2**-10 at x = 0). ``elastic`` keeps
Penner's (and Blender's) jump of about 2**-10 next to the end it starts from.

Besides :func:`ease` and :func:`derivative` there is one function per kind and mode, named
``<mode>_<kind>``: ``in_quad(x)``, ``out_bounce(x)``, ``in_out_elastic(x, amplitude=...)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError, UnknownNameError

__all__ = [
    "AUTO_MODES",
    "DEFAULT_OVERSHOOT",
    "EASINGS",
    "MODES",
    "derivative",
    "ease",
    "in_back",
    "in_bounce",
    "in_circ",
    "in_cubic",
    "in_elastic",
    "in_expo",
    "in_out_back",
    "in_out_bounce",
    "in_out_circ",
    "in_out_cubic",
    "in_out_elastic",
    "in_out_expo",
    "in_out_quad",
    "in_out_quart",
    "in_out_quint",
    "in_out_sine",
    "in_quad",
    "in_quart",
    "in_quint",
    "in_sine",
    "out_back",
    "out_bounce",
    "out_circ",
    "out_cubic",
    "out_elastic",
    "out_expo",
    "out_quad",
    "out_quart",
    "out_quint",
    "out_sine",
]

FloatArray: TypeAlias = NDArray[np.float64]
#: back's overshoot: one number, or one per sample (F-curve segments)
Overshoot: TypeAlias = float | NDArray[np.float64]

#: The easings (their kinds), in Blender's order.
EASINGS = ("sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back", "bounce", "elastic")

#: The easing modes.
MODES = ("in", "out", "in_out")

#: The mode that Blender's "automatic" easing means for each kind.
AUTO_MODES = {
    "sine": "in",
    "quad": "in",
    "cubic": "in",
    "quart": "in",
    "quint": "in",
    "expo": "in",
    "circ": "in",
    "back": "out",
    "bounce": "out",
    "elastic": "out",
}

#: Penner's overshoot for ``back`` (about 10 %).
DEFAULT_OVERSHOOT = 1.70158

_PARAMS = {"back": ("overshoot",), "elastic": ("amplitude", "period")}

_HALF_PI = 0.5 * math.pi
_LN2_10 = 10.0 * math.log(2.0)
_EXPO_MIN = 2.0**-10
_EXPO_SCALE = 1.0 / (1.0 - _EXPO_MIN)
_BOUNCE_K = 7.5625
_BOUNCE_D = 2.75


# --------------------------------------------------------------------------- "in" shapes
# Each returns the ``order``-th derivative (0, 1 or 2) of the ease-in curve at x in [0, 1].
def _in_sine(x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    a = _HALF_PI * x
    if order == 0:
        return 1.0 - np.cos(a)
    if order == 1:
        return _HALF_PI * np.sin(a)
    return _HALF_PI * _HALF_PI * np.cos(a)


def _power(n: int) -> Callable[[FloatArray, int, Overshoot], FloatArray]:
    def f(x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
        if order == 0:
            return x**n
        if order == 1:
            return n * x ** (n - 1)
        return float(n * (n - 1)) * x ** (n - 2)

    return f


def _in_expo(x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    p = np.exp2(10.0 * (x - 1.0))
    if order == 0:
        return (p - _EXPO_MIN) * _EXPO_SCALE
    return _EXPO_SCALE * _LN2_10**order * p


def _in_circ(x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    r = np.maximum(1.0 - x * x, 0.0)
    if order == 0:
        return 1.0 - np.sqrt(r)
    with np.errstate(divide="ignore", invalid="ignore"):
        if order == 1:
            return x / np.sqrt(r)
        return 1.0 / (r * np.sqrt(r))


def _in_back(x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    s = overshoot
    if order == 0:
        return x * x * ((s + 1.0) * x - s)
    if order == 1:
        return x * (3.0 * (s + 1.0) * x - 2.0 * s)
    return 6.0 * (s + 1.0) * x - 2.0 * s


def _out_bounce(x: FloatArray, order: int) -> FloatArray:
    """Penner's bounce (ease-out): four parabolas of curvature 2 * 7.5625."""
    d = _BOUNCE_D
    centre = np.select([x < 1.0 / d, x < 2.0 / d, x < 2.5 / d], [0.0, 1.5 / d, 2.25 / d], 2.625 / d)
    base = np.select([x < 1.0 / d, x < 2.0 / d, x < 2.5 / d], [0.0, 0.75, 0.9375], 0.984375)
    u = x - centre
    if order == 0:
        return _BOUNCE_K * u * u + base
    if order == 1:
        return 2.0 * _BOUNCE_K * u
    return np.full_like(x, 2.0 * _BOUNCE_K)


def _in_bounce(x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    if order == 0:
        return 1.0 - _out_bounce(1.0 - x, 0)
    return -((-1.0) ** order) * _out_bounce(1.0 - x, order)


_IN: dict[str, Callable[[FloatArray, int, Overshoot], FloatArray]] = {
    "sine": _in_sine,
    "quad": _power(2),
    "cubic": _power(3),
    "quart": _power(4),
    "quint": _power(5),
    "expo": _in_expo,
    "circ": _in_circ,
    "back": _in_back,
    "bounce": _in_bounce,
}


def _out(kind: str, x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    """Ease-out as the point reflection of ease-in: ``out(x) = 1 - in(1 - x)``."""
    if kind == "bounce":
        return _out_bounce(x, order)
    f = _IN[kind]
    if order == 0:
        return 1.0 - f(1.0 - x, 0, overshoot)
    return -((-1.0) ** order) * f(1.0 - x, order, overshoot)


def unit_shape(kind: str, mode: str, x: FloatArray, order: int, overshoot: Overshoot) -> FloatArray:
    """Normalized easing (not elastic) or its x-derivative; ``x`` already in [0, 1]."""
    if mode == "in":
        return _IN[kind](x, order, overshoot)
    if mode == "out":
        return _out(kind, x, order, overshoot)
    s = overshoot * 1.525 if kind == "back" else overshoot
    # Blender switches halves at x < 0.5 (expo: x <= 0.5); the value is continuous there.
    first = x <= 0.5 if kind == "expo" else x < 0.5
    x2 = 2.0 * x
    scale = 0.5 * 2.0**order
    lo = scale * _IN[kind](np.minimum(x2, 1.0), order, s)
    hi = scale * _out(kind, np.maximum(x2 - 1.0, 0.0), order, s)
    if order == 0:
        hi = hi + 0.5
    return np.where(first, lo, hi)


# ------------------------------------------------------------------------------- elastic
def elastic_offset(
    x: FloatArray,
    mode: str,
    order: int,
    change: FloatArray | float,
    duration: FloatArray | float,
    amplitude: FloatArray | float,
    period: FloatArray | float,
) -> FloatArray:
    """Blender's elastic easing: offset from the start value, or its x-derivative.

    ``x`` in [0, 1] is normalized time; ``change`` (value units), ``duration`` (time
    units), ``amplitude`` (value units) and ``period`` (time units; 0 means Blender's
    default 0.3 * duration, 0.45 * duration for ``in_out``) broadcast against ``x``.
    Returns ``order``-th derivative with respect to ``x`` (0, 1 or 2).
    """
    c = np.asarray(change, dtype=np.float64)
    d = np.asarray(duration, dtype=np.float64)
    amp = np.asarray(amplitude, dtype=np.float64)
    per = np.asarray(period, dtype=np.float64)
    x, c, d, amp, per = np.broadcast_arrays(x, c, d, amp, per)
    per = np.where(per == 0.0, d * (0.45 if mode == "in_out" else 0.3), per)
    abs_c = np.abs(c)
    blend = (amp == 0.0) | (amp < abs_c)
    with np.errstate(all="ignore"):  # the branches not taken may overflow
        ratio = np.where(blend, 0.0, c / np.where(amp == 0.0, 1.0, amp))
        s = np.where(blend, per / 4.0, per / (2.0 * np.pi) * np.arcsin(np.clip(ratio, -1, 1)))
        a_eff = np.where(blend, c, amp)
        # the shifted time tau <= 0 and its rate d tau / d x
        rate: FloatArray | float
        sign: FloatArray | float
        add: FloatArray | float
        if mode == "in":
            tau, rate, sign, add = x - 1.0, 1.0, -1.0, 0.0
        elif mode == "out":
            tau, rate, sign, add = -x, -1.0, 1.0, 1.0
        else:
            t2 = 2.0 * x - 1.0
            first = t2 < 0.0
            tau = np.where(first, t2, -t2)
            rate = np.where(first, 2.0, -2.0)
            sign = np.where(first, -0.5, 0.5)
            add = np.where(first, 0.0, 1.0)
        # Blender's blend factor f(tau): amplitude / |change| away from the end it settles
        # at, rising linearly to 1 over the last |s| time units.
        f0 = np.where(
            c != 0.0, np.where(amp != 0.0, amp / np.where(abs_c == 0, 1, abs_c), 0.0), 1.0
        )
        abs_s = np.abs(s)
        near = blend & (c != 0.0) & (np.abs(tau * d) < abs_s)
        lam = np.where(near, np.abs(tau * d) / np.where(abs_s == 0, 1, abs_s), 0.0)
        f = np.where(blend & (c != 0.0), np.where(near, f0 * lam + (1.0 - lam), f0), 1.0)
        df = np.where(near, (f0 - 1.0) * (-d / np.where(abs_s == 0, 1, abs_s)), 0.0)
        omega = 2.0 * np.pi / per
        phase = (tau * d - s) * omega
        e = a_eff * np.exp2(10.0 * tau)
        sn = np.sin(phase)
        if order == 0:
            g = f * e * sn
            out = sign * g + add * c
        else:
            cs = np.cos(phase)
            de = _LN2_10 * e
            ds = d * omega * cs
            if order == 1:
                g1 = df * e * sn + f * de * sn + f * e * ds
                out = sign * rate * g1
            else:
                dde = _LN2_10 * de
                dds = -((d * omega) ** 2) * sn
                g2 = (
                    2.0 * df * de * sn
                    + 2.0 * df * e * ds
                    + f * dde * sn
                    + 2.0 * f * de * ds
                    + f * e * dds
                )
                out = sign * rate * rate * g2
    if order == 0:
        out = np.where(x <= 0.0, 0.0, np.where(x >= 1.0, c, out))
    return np.asarray(out, dtype=np.float64)


# ---------------------------------------------------------------------------- public API
def _check(kind: object, mode: object) -> tuple[str, str]:
    if not isinstance(kind, str) or kind not in EASINGS:
        raise UnknownNameError(f"easing kind: expected one of {', '.join(EASINGS)}; found {kind!r}")
    if not isinstance(mode, str) or mode not in MODES:
        raise UnknownNameError(f"easing mode: expected one of {', '.join(MODES)}; found {mode!r}")
    return kind, mode


def _params(kind: str, mode: str, params: Mapping[str, object]) -> tuple[float, float, float]:
    """Validate the keyword parameters; returns (overshoot, amplitude, period)."""
    allowed = _PARAMS.get(kind, ())
    for name in params:
        if name not in allowed:
            takes = f"takes {', '.join(allowed)}" if allowed else "takes no parameters"
            raise InputError(f"easing {kind!r} {takes}; found {name}={params[name]!r}")

    def number(name: str, default: float, minimum: float | None = None) -> float:
        value = params.get(name)
        if value is None:
            return default
        try:
            v = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise InputError(
                f"easing {kind!r} {name}: expected a number, found {value!r}"
            ) from None
        if not math.isfinite(v) or (minimum is not None and v < minimum):
            bound = f" >= {minimum:g}" if minimum is not None else ""
            raise InputError(f"easing {kind!r} {name}: expected a finite number{bound}, found {v}")
        return v

    overshoot = number("overshoot", DEFAULT_OVERSHOOT)
    amplitude = number("amplitude", 1.0, 0.0)
    period = number("period", 0.45 if mode == "in_out" else 0.3)
    return overshoot, amplitude, period


def ease(x: ArrayLike, kind: str, mode: str = "in_out", **params: float | None) -> FloatArray:
    """Eased progress at normalized times ``x`` (any shape; clamped to [0, 1]).

    ``kind`` is one of :data:`EASINGS`, ``mode`` one of :data:`MODES`; ``params`` are
    ``overshoot`` for ``back`` and ``amplitude`` / ``period`` for ``elastic`` (see the
    module docstring for defaults). Returns float64 of ``x``'s shape with ``f(0) == 0``
    and ``f(1) == 1`` exactly. NaN inputs give NaN.
    """
    kind, mode = _check(kind, mode)
    overshoot, amplitude, period = _params(kind, mode, params)
    xx = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    if kind == "elastic":
        y = elastic_offset(xx, mode, 0, 1.0, 1.0, amplitude, period)
    else:
        y = unit_shape(kind, mode, xx, 0, overshoot)
    return np.where(xx <= 0.0, 0.0, np.where(xx >= 1.0, 1.0, y))


def derivative(
    x: ArrayLike, kind: str, mode: str = "in_out", order: int = 1, **params: float | None
) -> FloatArray:
    """Analytic derivative ``d^order f / dx^order`` (order 1 or 2) at ``x`` (any shape).

    Outside [0, 1], where :func:`ease` is clamped, the derivative is 0; at the ends it is
    the one-sided derivative from inside. Kinks (``bounce``, the halves of ``in_out``,
    elastic's blend) take the branch that :func:`ease` uses there. ``circ`` is vertical at
    its steep end (inf).
    """
    kind, mode = _check(kind, mode)
    if order not in (1, 2) or isinstance(order, bool):
        raise InputError(f"easing derivative order: expected 1 or 2, found {order!r}")
    overshoot, amplitude, period = _params(kind, mode, params)
    raw = np.asarray(x, dtype=np.float64)
    xx = np.clip(raw, 0.0, 1.0)
    if kind == "elastic":
        y = elastic_offset(xx, mode, order, 1.0, 1.0, amplitude, period)
    else:
        y = unit_shape(kind, mode, xx, order, overshoot)
    return np.where((raw < 0.0) | (raw > 1.0), 0.0, y)


# ------------------------------------------------------------------ one function per name
def in_sine(x: ArrayLike) -> FloatArray:
    """Sine ease-in, ``1 - cos(pi x / 2)``."""
    return ease(x, "sine", "in")


def out_sine(x: ArrayLike) -> FloatArray:
    """Sine ease-out, ``sin(pi x / 2)``."""
    return ease(x, "sine", "out")


def in_out_sine(x: ArrayLike) -> FloatArray:
    """Sine ease-in-out, ``(1 - cos(pi x)) / 2``."""
    return ease(x, "sine", "in_out")


def in_quad(x: ArrayLike) -> FloatArray:
    """Quadratic ease-in, ``x**2``."""
    return ease(x, "quad", "in")


def out_quad(x: ArrayLike) -> FloatArray:
    """Quadratic ease-out, ``1 - (1 - x)**2``."""
    return ease(x, "quad", "out")


def in_out_quad(x: ArrayLike) -> FloatArray:
    """Quadratic ease-in-out."""
    return ease(x, "quad", "in_out")


def in_cubic(x: ArrayLike) -> FloatArray:
    """Cubic ease-in, ``x**3``."""
    return ease(x, "cubic", "in")


def out_cubic(x: ArrayLike) -> FloatArray:
    """Cubic ease-out, ``1 - (1 - x)**3``."""
    return ease(x, "cubic", "out")


def in_out_cubic(x: ArrayLike) -> FloatArray:
    """Cubic ease-in-out."""
    return ease(x, "cubic", "in_out")


def in_quart(x: ArrayLike) -> FloatArray:
    """Quartic ease-in, ``x**4``."""
    return ease(x, "quart", "in")


def out_quart(x: ArrayLike) -> FloatArray:
    """Quartic ease-out, ``1 - (1 - x)**4``."""
    return ease(x, "quart", "out")


def in_out_quart(x: ArrayLike) -> FloatArray:
    """Quartic ease-in-out."""
    return ease(x, "quart", "in_out")


def in_quint(x: ArrayLike) -> FloatArray:
    """Quintic ease-in, ``x**5``."""
    return ease(x, "quint", "in")


def out_quint(x: ArrayLike) -> FloatArray:
    """Quintic ease-out, ``1 - (1 - x)**5``."""
    return ease(x, "quint", "out")


def in_out_quint(x: ArrayLike) -> FloatArray:
    """Quintic ease-in-out."""
    return ease(x, "quint", "in_out")


def in_expo(x: ArrayLike) -> FloatArray:
    """Exponential ease-in, ``(2**(10 (x - 1)) - 2**-10) / (1 - 2**-10)``."""
    return ease(x, "expo", "in")


def out_expo(x: ArrayLike) -> FloatArray:
    """Exponential ease-out, ``1 - in_expo(1 - x)``."""
    return ease(x, "expo", "out")


def in_out_expo(x: ArrayLike) -> FloatArray:
    """Exponential ease-in-out."""
    return ease(x, "expo", "in_out")


def in_circ(x: ArrayLike) -> FloatArray:
    """Circular ease-in, ``1 - sqrt(1 - x**2)``."""
    return ease(x, "circ", "in")


def out_circ(x: ArrayLike) -> FloatArray:
    """Circular ease-out, ``sqrt(1 - (1 - x)**2)``."""
    return ease(x, "circ", "out")


def in_out_circ(x: ArrayLike) -> FloatArray:
    """Circular ease-in-out."""
    return ease(x, "circ", "in_out")


def in_back(x: ArrayLike, overshoot: float = DEFAULT_OVERSHOOT) -> FloatArray:
    """Back ease-in (pulls back below 0 first), ``x**2 ((s + 1) x - s)``."""
    return ease(x, "back", "in", overshoot=overshoot)


def out_back(x: ArrayLike, overshoot: float = DEFAULT_OVERSHOOT) -> FloatArray:
    """Back ease-out (overshoots 1, then settles)."""
    return ease(x, "back", "out", overshoot=overshoot)


def in_out_back(x: ArrayLike, overshoot: float = DEFAULT_OVERSHOOT) -> FloatArray:
    """Back ease-in-out (overshoot scaled by 1.525)."""
    return ease(x, "back", "in_out", overshoot=overshoot)


def in_bounce(x: ArrayLike) -> FloatArray:
    """Bounce ease-in, ``1 - out_bounce(1 - x)``."""
    return ease(x, "bounce", "in")


def out_bounce(x: ArrayLike) -> FloatArray:
    """Bounce ease-out: Penner's four parabolas (7.5625, 2.75); ``out_bounce(1) == 1``."""
    return ease(x, "bounce", "out")


def in_out_bounce(x: ArrayLike) -> FloatArray:
    """Bounce ease-in-out."""
    return ease(x, "bounce", "in_out")


def in_elastic(x: ArrayLike, amplitude: float = 1.0, period: float | None = None) -> FloatArray:
    """Elastic ease-in (growing oscillation); period default 0.3."""
    return ease(x, "elastic", "in", amplitude=amplitude, period=period)


def out_elastic(x: ArrayLike, amplitude: float = 1.0, period: float | None = None) -> FloatArray:
    """Elastic ease-out (decaying oscillation around 1); period default 0.3."""
    return ease(x, "elastic", "out", amplitude=amplitude, period=period)


def in_out_elastic(x: ArrayLike, amplitude: float = 1.0, period: float | None = None) -> FloatArray:
    """Elastic ease-in-out; period default 0.45."""
    return ease(x, "elastic", "in_out", amplitude=amplitude, period=period)
