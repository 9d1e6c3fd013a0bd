"""animkit.easing against Blender's easing (as F-curve segments) and pytweening."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import pytweening
from hypothesis import given
from hypothesis import strategies as st

from animkit import easing
from animkit.errors import InputError, UnknownNameError
from tests.fd import assert_derivative
from tests.reference.blender import run_blender

KIND_MODES = [(k, m) for k in easing.EASINGS for m in easing.MODES]
EPS32 = float(np.finfo(np.float32).eps)

# Parameter sets per kind: (params for animkit, the same for a Blender key over DURATION).
DURATION = 100.0
PARAMS: dict[str, list[dict[str, float]]] = {
    "back": [{"overshoot": 1.70158}, {"overshoot": 0.5}, {"overshoot": 3.0}],
    "elastic": [
        {"amplitude": 1.0},  # Penner's classic
        {"amplitude": 1.6, "period": 0.25},
        {"amplitude": 0.4, "period": 0.2},  # Blender's blended variant
        {"amplitude": 0.0, "period": 0.35},
    ],
}


def _cases() -> list[tuple[str, str, dict[str, float]]]:
    out = []
    for kind, mode in KIND_MODES:
        for params in PARAMS.get(kind, [{}]):
            out.append((kind, mode, params))
    return out


CASES = _cases()
X = np.concatenate([np.linspace(0.002, 0.998, 157), [0.25, 0.5, 0.75, 1 / 2.75, 2 / 2.75]])


@pytest.fixture(scope="module")
def blender_easing() -> list[list[float]]:
    """Blender's values: a two-key F-curve (0, 0) -> (DURATION, 1) with each easing."""
    curves = []
    for kind, mode, params in CASES:
        period = params.get("period", 0.45 if mode == "in_out" else 0.3)
        key = {
            "interpolation": kind,
            "easing": mode,
            "handle_left_type": "auto_clamped",
            "handle_right_type": "auto_clamped",
            "handle_left": None,
            "handle_right": None,
            "back": params.get("overshoot", 1.70158),
            "amplitude": params.get("amplitude", 1.0),
            "period": period * DURATION,
        }
        curves.append(
            {
                "keys": [
                    {**key, "time": 0.0, "value": 0.0},
                    {**key, "time": DURATION, "value": 1.0},
                ],
                "extrapolation": ["constant", "constant"],
                "times": (X * DURATION).tolist(),
            }
        )
    answer = run_blender("blender_fcurve.py", {"curves": curves})
    return [c["values"] for c in answer["curves"]]


@pytest.mark.parametrize("index", range(len(CASES)), ids=[f"{k}-{m}-{p}" for k, m, p in CASES])
def test_matches_blender(index: int, blender_easing: list[list[float]]) -> None:
    kind, mode, params = CASES[index]
    ours = easing.ease(X, kind, mode, **params)
    theirs = np.asarray(blender_easing[index])
    # Blender evaluates in single precision: value rounding plus the rounding of the time
    # (frames up to 100) times the slope
    slope = np.abs(easing.derivative(X, kind, mode, **params))
    tol = 1e-6 + 8 * EPS32 * (DURATION * slope + np.abs(ours))
    np.testing.assert_array_less(np.abs(ours - theirs), tol)


PYTWEENING = {
    "sine": ("easeInSine", "easeOutSine", "easeInOutSine"),
    "quad": ("easeInQuad", "easeOutQuad", "easeInOutQuad"),
    "cubic": ("easeInCubic", "easeOutCubic", "easeInOutCubic"),
    "quart": ("easeInQuart", "easeOutQuart", "easeInOutQuart"),
    "quint": ("easeInQuint", "easeOutQuint", "easeInOutQuint"),
    "circ": ("easeInCirc", "easeOutCirc", "easeInOutCirc"),
    "back": ("easeInBack", "easeOutBack", "easeInOutBack"),
    "elastic": ("easeInElastic", "easeOutElastic", "easeInOutElastic"),
}


@pytest.mark.parametrize("kind", sorted(PYTWEENING))
@pytest.mark.parametrize("mode", easing.MODES)
def test_matches_pytweening(kind: str, mode: str) -> None:
    """Penner's equations as pytweening writes them (where Blender's variant agrees)."""
    fn = getattr(pytweening, PYTWEENING[kind][easing.MODES.index(mode)])
    kwargs: dict[str, Any] = {}
    ours_kw: dict[str, Any] = {}
    if kind == "back":
        kwargs = {"s": 2.2}
        ours_kw = {"overshoot": 2.2}
    if kind == "elastic":  # pytweening's in_out period is per half; Blender's default 0.45
        kwargs = {"amplitude": 1, "period": 0.45 if mode == "in_out" else 0.3}
    x = np.linspace(0.0, 1.0, 201)
    if kind == "elastic":  # pytweening does not pin the ends (Penner's elastic jumps there)
        x = x[1:-1]
    expected = np.array([fn(float(v), **kwargs) for v in x])
    np.testing.assert_allclose(easing.ease(x, kind, mode, **ours_kw), expected, atol=1e-12)


def test_bounce_and_peer_bug() -> None:
    """out_bounce(1) is exactly 1 (pytweening 1.2 returns 0.994375: 2.65 for 2.625)."""
    assert easing.out_bounce(1.0) == 1.0
    assert pytweening.easeOutBounce(1.0) == pytest.approx(0.994375)
    # Penner's four parabolas: the bounces touch 1 at 1/2.75, 2/2.75, 2.5/2.75
    np.testing.assert_allclose(easing.out_bounce([1 / 2.75, 2 / 2.75, 2.5 / 2.75]), 1.0, atol=1e-15)
    np.testing.assert_allclose(easing.out_bounce(1.5 / 2.75), 0.75, atol=1e-15)


@pytest.mark.parametrize(("kind", "mode", "params"), CASES)
def test_exact_ends_and_clamping(kind: str, mode: str, params: dict[str, float]) -> None:
    y = easing.ease(np.array([-3.0, 0.0, 1.0, 7.0]), kind, mode, **params)
    assert y.tolist() == [0.0, 0.0, 1.0, 1.0]
    fn = getattr(easing, f"{mode}_{kind}")
    assert fn(0.0) == 0.0
    assert fn(1.0) == 1.0
    assert fn(np.float64(1.0)) == 1.0


@given(
    st.sampled_from(CASES),
    st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20),
)
def test_named_functions_are_ease(case: tuple[str, str, dict[str, float]], xs: list[float]) -> None:
    kind, mode, params = case
    fn = getattr(easing, f"{mode}_{kind}")
    x = np.array(xs)
    np.testing.assert_array_equal(fn(x, **params), easing.ease(x, kind, mode, **params))


def test_shapes() -> None:
    x = np.linspace(0, 1, 24).reshape(2, 3, 4)
    assert easing.ease(x, "quad", "in").shape == (2, 3, 4)
    assert easing.derivative(x, "elastic", "out").shape == (2, 3, 4)
    assert easing.in_out_sine(0.5).shape == ()
    assert easing.in_out_sine(0.5) == pytest.approx(0.5)


def _kinks(kind: str, mode: str, params: dict[str, float]) -> list[float]:
    """Where the derivative jumps (finite differences must stay away)."""
    k = [0.0, 1.0]
    if mode == "in_out":
        k.append(0.5)
    if kind == "bounce":
        base = [1 / 2.75, 2 / 2.75, 2.5 / 2.75]
        pts = base if mode == "out" else [1 - b for b in base]
        if mode == "in_out":
            pts = [b / 2 for b in [1 - b for b in base]] + [0.5 + b / 2 for b in base]
        k.extend(pts)
    if kind == "elastic":
        period = params.get("period", 0.45 if mode == "in_out" else 0.3)
        k.extend([period / 4, 1 - period / 4, 0.5 - period / 8, 0.5 + period / 8])
    return k


@pytest.mark.parametrize(("kind", "mode", "params"), CASES)
def test_derivatives_by_finite_differences(
    kind: str, mode: str, params: dict[str, float], rng: np.random.Generator
) -> None:
    x = rng.uniform(0.01, 0.99, 64)
    kinks = np.array(_kinks(kind, mode, params))
    x = x[np.min(np.abs(x[:, None] - kinks[None, :]), axis=1) > 1e-3]

    def f(v: np.ndarray) -> np.ndarray:
        return easing.ease(v[..., 0], kind, mode, **params)

    def df(v: np.ndarray) -> np.ndarray:
        return easing.derivative(v[..., 0], kind, mode, **params)[..., None]

    def d1(v: np.ndarray) -> np.ndarray:
        return easing.derivative(v[..., 0], kind, mode, **params)

    def ddf(v: np.ndarray) -> np.ndarray:
        return easing.derivative(v[..., 0], kind, mode, order=2, **params)[..., None]

    scale = 1.0 + np.abs(df(x[:, None])).max()
    assert_derivative(f, df, x[:, None], h=1e-5, rtol=1e-6, atol=1e-7 * scale)
    scale2 = 1.0 + np.abs(ddf(x[:, None])).max()
    assert_derivative(d1, ddf, x[:, None], h=1e-5, rtol=1e-5, atol=1e-6 * scale2)


def test_derivative_outside_is_zero() -> None:
    d = easing.derivative(np.array([-1.0, 2.0]), "back", "in_out")
    assert d.tolist() == [0.0, 0.0]
    assert easing.derivative(0.0, "quad", "out") == pytest.approx(2.0)
    assert math.isinf(float(easing.derivative(1.0, "circ", "in")))


def test_auto_modes_are_blenders() -> None:
    assert {k for k, m in easing.AUTO_MODES.items() if m == "out"} == {"back", "bounce", "elastic"}
    assert set(easing.AUTO_MODES) == set(easing.EASINGS)


def test_bad_names_and_parameters() -> None:
    with pytest.raises(
        UnknownNameError,
        match=r"easing kind: expected one of sine, quad, .*elastic; found 'quadratic'",
    ):
        easing.ease(0.5, "quadratic")
    with pytest.raises(
        UnknownNameError, match=r"easing mode: expected one of in, out, in_out; found 'inout'"
    ):
        easing.ease(0.5, "quad", "inout")
    with pytest.raises(InputError, match=r"easing 'quad' takes no parameters; found overshoot=2"):
        easing.ease(0.5, "quad", overshoot=2)
    with pytest.raises(InputError, match=r"easing 'back' takes overshoot; found period=1"):
        easing.ease(0.5, "back", period=1)
    with pytest.raises(
        InputError, match=r"easing 'elastic' amplitude: expected a finite number >= 0, found -1"
    ):
        easing.ease(0.5, "elastic", amplitude=-1)
    with pytest.raises(
        InputError, match=r"easing 'back' overshoot: expected a finite number, found nan"
    ):
        easing.ease(0.5, "back", overshoot=float("nan"))
    with pytest.raises(InputError, match=r"order: expected 1 or 2, found 3"):
        easing.derivative(0.5, "quad", "in", order=3)
