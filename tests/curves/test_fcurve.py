"""Blender-style F-curves against Blender itself (tests/reference/blender_fcurve.py).

A session fixture sends a few hundred seeded random key sets to Blender, which builds the
F-curves the way a script does (``keyframe_points.insert`` with Blender's defaults, or
``keyframe_points.add`` with every field set and ``fcurve.update()``), and returns the
recalculated handles and ``fcurve.evaluate(t)`` at many times. Blender computes in single
precision: ``precision="blender"`` (the default) repeats its arithmetic and must agree to
1e-6 (relative above 1); ``precision="float64"`` is compared with a single-precision error
model: 1e-6 plus a few float32 rounding units of the values, plus the slope times a few
rounding units of the time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from animkit import easing
from animkit.curves.base import Curve
from animkit.curves.fcurve import (
    DEFAULT_SMOOTHING,
    HANDLE_TYPES,
    INTERPOLATIONS,
    PRECISIONS,
    FCurve,
    Key,
    fcurve,
)
from animkit.errors import CurveError
from tests.fd import assert_derivative
from tests.reference.blender import run_blender

EPS32 = float(np.finfo(np.float32).eps)
EXTRAPOLATIONS = [
    ("constant", "constant"),
    ("linear", "linear"),
    ("cycle", "cycle"),
    ("cycle_offset", "cycle_offset"),
    ("mirror", "mirror"),
    ("cycle_offset", "cycle"),
    ("linear", "cycle"),
    ("mirror", "cycle_offset"),
    ("constant", "mirror"),
]
EASING_MODES = ("auto", "in", "out", "in_out")


def f32(x: Any) -> Any:
    """Round to single precision (Blender's storage) and back, so both sides see one number."""
    a = np.asarray(x, dtype=np.float32).astype(np.float64)
    return a.tolist()


# ====================================================================== random key sets
@dataclass
class Case:
    """One scalar F-curve for Blender; ``group`` ties the components of a vector curve."""

    category: str
    keys: list[dict[str, Any]]
    extrapolation: tuple[str, str]
    smoothing: str | None
    times: list[float]
    insert: bool = False
    group: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def payload(self) -> dict[str, Any]:
        return {
            "keys": self.keys,
            "extrapolation": list(self.extrapolation),
            "smoothing": self.smoothing,
            "times": self.times,
            "insert": self.insert,
        }


def _key_times(rng: np.random.Generator, k: int, category: str) -> np.ndarray:
    if category == "insert" and rng.random() < 0.5:
        return np.cumsum(rng.integers(1, 12, k)).astype(float) + rng.choice([0.0, 20.0])
    low, high = (0.05, 0.6) if category == "irregular" else (0.3, 3.0)
    return np.cumsum(rng.uniform(low, high, k)) - rng.uniform(0.0, 3.0)


def _key_values(rng: np.random.Generator, k: int, category: str) -> np.ndarray:
    v = rng.normal(0.0, 2.0, k)
    if category == "flat":
        v = np.full(k, rng.normal()) if rng.random() < 0.4 else np.round(v / 2.0) * 2.0
    if category == "extreme":
        v = v * rng.choice([1e4, 1e-3])
    return v


def _handle(
    rng: np.random.Generator, t: float, v: float, side: float, gap: float, scale: float, kind: str
) -> list[float]:
    """A user handle: usually on its side of the key, sometimes crossing or very long.

    Aligned handles keep some length: one closer to its key than Blender's 0.001 makes
    Blender's single-precision realignment of its partner ill-conditioned.
    """
    r = rng.random()
    if kind == "aligned" and (r < 0.1 or 0.2 <= r < 0.25):
        r = 1.0
    if r < 0.1:
        dt = -rng.uniform(0.0, 0.3) * gap  # the wrong side of the key
    elif r < 0.2:
        dt = rng.uniform(1.0, 2.5) * gap  # beyond the neighbouring key
    elif r < 0.25:
        dt = rng.uniform(0.0, 0.0008)  # closer than Blender's 0.001
    else:
        dt = rng.uniform(0.05, 0.9) * gap
    return f32([t + side * dt, v + rng.normal(0.0, 1.5) * scale])


def _keys(rng: np.random.Generator, category: str, k: int) -> list[dict[str, Any]]:
    times = f32(_key_times(rng, k, category))
    values = f32(_key_values(rng, k, category))
    scale = max(1.0, float(np.abs(values).max())) if category == "extreme" else 1.0
    gaps = np.diff(times) if k > 1 else np.array([1.0])
    keys = []
    for i in range(k):
        if category in ("bezier", "flat", "extreme", "irregular", "short", "vector"):
            interpolation = "bezier" if rng.random() < 0.85 else str(rng.choice(INTERPOLATIONS))
        elif category == "cyclic":
            interpolation = "bezier"
        else:
            interpolation = str(rng.choice(INTERPOLATIONS))
        if category == "cyclic":
            left = right = str(rng.choice(["auto", "auto_clamped"]))
        elif category == "flat":
            left = right = str(rng.choice(["auto_clamped", "auto", "vector"]))
        else:
            left = str(rng.choice(HANDLE_TYPES))
            right = left if rng.random() < 0.7 else str(rng.choice(HANDLE_TYPES))
        gap_l = float(gaps[i - 1]) if i > 0 else float(gaps[0])
        gap_r = float(gaps[i]) if i < k - 1 else float(gaps[-1])
        keys.append(
            {
                "time": times[i],
                "value": values[i],
                "interpolation": interpolation,
                "easing": str(rng.choice(EASING_MODES)),
                "handle_left_type": left,
                "handle_right_type": right,
                "handle_left": _handle(rng, times[i], values[i], -1.0, gap_l, scale, left),
                "handle_right": _handle(rng, times[i], values[i], 1.0, gap_r, scale, right),
                "back": f32(rng.uniform(0.0, 3.0)),
                "amplitude": f32(rng.choice([0.0, rng.uniform(0.1, 1.0), rng.uniform(1.0, 4.0)])),
                "period": f32(rng.choice([0.0, rng.uniform(0.2, 5.0)])),
            }
        )
    return keys


def _sample_times(rng: np.random.Generator, keys: list[dict[str, Any]], ext: tuple[str, str]):
    t = np.array([key["time"] for key in keys])
    t0, t1 = t[0], t[-1]
    span = max(t1 - t0, 1.0)
    reach = [2.5 * span if mode not in ("constant", "linear") else span for mode in ext]
    inside = rng.uniform(t0, t1, 60)
    near = np.concatenate([t, t + 3e-5, t - 3e-5, t + 3e-4, t - 3e-4])
    before = rng.uniform(t0 - reach[0], t0, 15)
    after = rng.uniform(t1, t1 + reach[1], 15)
    return f32(np.concatenate([inside, near, before, after]))


def _make_cases() -> list[Case]:
    rng = np.random.default_rng(20261212)
    cases: list[Case] = []
    plan = [
        ("insert", 30),
        ("bezier", 70),
        ("mixed", 60),
        ("flat", 15),
        ("extreme", 15),
        ("irregular", 15),
        ("short", 16),
        ("cyclic", 24),
    ]
    for category, count in plan:
        for n in range(count):
            if category == "short":
                k = 1 + n % 2
            elif category == "cyclic":
                k = int(rng.integers(2, 8))
            else:
                k = int(rng.integers(3, 9))
            keys = _keys(rng, category, k)
            if category == "cyclic":
                ext = [("cycle", "cycle"), ("cycle_offset", "cycle_offset")][n % 2]
            else:
                ext = EXTRAPOLATIONS[n % len(EXTRAPOLATIONS)]
            smoothing = None if category == "insert" else ("none", "cont_accel")[n % 2]
            insert = category == "insert"
            if insert:
                keys = [{"time": key["time"], "value": key["value"]} for key in keys]
            cases.append(
                Case(category, keys, ext, smoothing, _sample_times(rng, keys, ext), insert)
            )
    # vector curves: D = 3 components sharing times, interpolation and easing
    for g in range(10):
        k = int(rng.integers(2, 7))
        base = _keys(rng, "vector", k)
        ext = EXTRAPOLATIONS[g % len(EXTRAPOLATIONS)]
        smoothing = ("none", "cont_accel")[g % 2]
        times = _sample_times(rng, base, ext)
        for _ in range(3):
            comp = _keys(rng, "vector", k)
            keys = [
                {
                    **c,
                    **{
                        n: b[n]
                        for n in ("time", "interpolation", "easing", "back", "amplitude", "period")
                    },
                }
                for b, c in zip(base, comp, strict=True)
            ]
            # handle times must stay near the shared key times
            for key, c in zip(keys, comp, strict=True):
                for side in ("handle_left", "handle_right"):
                    dt = c[side][0] - c["time"]
                    key[side] = f32([key["time"] + dt, c[side][1]])
            cases.append(Case("vector", keys, ext, smoothing, times, group=g))
    return cases


@dataclass
class Runs:
    cases: list[Case]
    answers: list[dict[str, Any]]
    version: str
    far_cases: list[Case]  # the same curves sampled at frames -400 ... 400
    far_answers: list[dict[str, Any]]


def _far_cases(cases: list[Case]) -> list[Case]:
    rng = np.random.default_rng(400)
    out = []
    for c in cases:
        times = np.concatenate([rng.uniform(-400.0, 400.0, 30), rng.integers(-400, 401, 10)])
        out.append(
            Case(c.category, c.keys, c.extrapolation, c.smoothing, f32(times), c.insert, c.group)
        )
    return out


@pytest.fixture(scope="session")
def blender_runs() -> Runs:
    cases = _make_cases()
    far = _far_cases(cases)
    answer = run_blender("blender_fcurve.py", {"curves": [c.payload() for c in cases + far]})
    curves = answer["curves"]
    return Runs(cases, curves[: len(cases)], answer["version"], far, curves[len(cases) :])


def _ours(case: Case, precision: str = "blender") -> FCurve:
    if case.insert:
        keys = [Key(k["time"], k["value"]) for k in case.keys]
        return fcurve(keys, extrapolation=case.extrapolation, precision=precision)
    assert case.smoothing is not None
    return fcurve(
        [Key(**k) for k in case.keys],
        case.extrapolation,
        smoothing=case.smoothing,
        precision=precision,
    )


def _blender_error(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """|ours - Blender|, relative where |Blender| > 1."""
    return np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))


def _tolerance(c: Curve, t: np.ndarray) -> np.ndarray:
    """Single-precision error model of Blender's evaluation at times ``t``."""
    with np.errstate(all="ignore"):
        slope = np.abs(c.derivative(t))
    slope = np.nan_to_num(slope, nan=np.inf, posinf=np.inf)
    hl = np.asarray(c.handle_left) if isinstance(c, FCurve) else np.zeros((1, 2))
    hr = np.asarray(c.handle_right) if isinstance(c, FCurve) else np.zeros((1, 2))
    vmax = max(np.abs(c.values).max(), np.abs(hl[..., 1]).max(), np.abs(hr[..., 1]).max())
    tmax = float(np.abs(c.times).max()) + 1.0
    reach = np.maximum(c.times[0] - t, t - c.times[-1]).clip(0.0)  # distance outside
    gaps = np.diff(c.times)
    shortest = min(float(gaps.min()) if gaps.size else 1.0, 1.0)
    return (
        1e-6 + 8 * EPS32 * vmax * (1.0 + reach / shortest) + 8 * EPS32 * (np.abs(t) + tmax) * slope
    )


# ======================================================================= against Blender
def test_blender_is_5(blender_runs: Runs) -> None:
    assert blender_runs.version.startswith("5.")


def test_defaults_are_blenders(blender_runs: Runs) -> None:
    """A key inserted by a script: bezier, auto-clamped, auto easing, 1.70158 / 0.8 / 4.1;
    a new F-curve smooths with continuous acceleration."""
    key = Key(0.0, 0.0)
    assert DEFAULT_SMOOTHING == "cont_accel"
    inserted = [
        a for c, a in zip(blender_runs.cases, blender_runs.answers, strict=True) if c.insert
    ]
    assert len(inserted) == 30
    for answer in inserted:
        assert answer["auto_smoothing"] == "CONT_ACCEL"
        assert set(answer["interpolation"]) == {key.interpolation}
        assert set(answer["easing"]) == {"AUTO"} and key.easing == "auto"
        assert set(answer["handle_left_type"]) == {key.handle_left_type}
        assert set(answer["handle_right_type"]) == {key.handle_right_type}
        np.testing.assert_allclose(answer["back"], key.back, rtol=1e-7)
        np.testing.assert_allclose(answer["amplitude"], key.amplitude, rtol=1e-7)
        np.testing.assert_allclose(answer["period"], key.period, rtol=1e-7)


def test_handle_types_kept(blender_runs: Runs) -> None:
    """Blender kept every handle type we set (so the comparison compares like with like)."""
    for case, answer in zip(blender_runs.cases, blender_runs.answers, strict=True):
        if case.insert:
            continue
        assert answer["handle_left_type"] == [k["handle_left_type"] for k in case.keys]
        assert answer["handle_right_type"] == [k["handle_right_type"] for k in case.keys]
        assert answer["time"] == [k["time"] for k in case.keys]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize(
    "category",
    ["insert", "bezier", "mixed", "flat", "extreme", "irregular", "short", "cyclic"],
)
def test_handles_match_blender(blender_runs: Runs, category: str, precision: str) -> None:
    for case, answer in zip(blender_runs.cases, blender_runs.answers, strict=True):
        if case.category != category:
            continue
        c = _ours(case, precision)
        theirs_l, theirs_r = np.array(answer["handle_left"]), np.array(answer["handle_right"])
        scale = max(np.abs(theirs_l).max(), np.abs(theirs_r).max(), 1.0)
        tol = 1e-6 + 64 * EPS32 * scale
        np.testing.assert_allclose(c.handle_left, theirs_l, rtol=0, atol=tol)
        np.testing.assert_allclose(c.handle_right, theirs_r, rtol=0, atol=tol)


@pytest.mark.parametrize(
    "category",
    ["insert", "bezier", "mixed", "flat", "extreme", "irregular", "short", "cyclic"],
)
def test_values_match_blender_float64(blender_runs: Runs, category: str) -> None:
    """The exact curve agrees with Blender within Blender's own single-precision error."""
    checked = 0
    for case, answer in zip(blender_runs.cases, blender_runs.answers, strict=True):
        if case.category != category:
            continue
        c = _ours(case, "float64")
        t = np.array(case.times)
        ours, theirs = c(t), np.array(answer["values"])
        err = np.abs(ours - theirs)
        tol = _tolerance(c, t)
        bad = np.flatnonzero(~(err <= tol))
        assert bad.size == 0, (
            f"{category} curve with {len(case.keys)} keys, {case.extrapolation}, "
            f"{case.smoothing}: at t = {t[bad[0]]!r} ours {ours[bad[0]]!r}, "
            f"Blender {theirs[bad[0]]!r} (tolerance {tol[bad[0]]:.3g})"
        )
        checked += t.size
    assert checked > 0


def test_blender_precision_agrees_to_1e6(blender_runs: Runs) -> None:
    """precision="blender": every sample of every random set (each interpolation, easing,
    handle type, extrapolation, cycles, vector components), at the usual times and at
    frames -400 ... 400, within 1e-6 of Blender's ``fcurve.evaluate`` (relative where
    |value| > 1), and the handles likewise."""
    worst = 0.0
    checked = 0
    pairs = zip(
        blender_runs.cases + blender_runs.far_cases,
        blender_runs.answers + blender_runs.far_answers,
        strict=True,
    )
    for case, answer in pairs:
        c = _ours(case)
        assert c.precision == "blender"  # the default
        t = np.array(case.times)
        err = _blender_error(c(t), np.array(answer["values"]))
        bad = np.flatnonzero(~(err <= 1e-6))
        assert bad.size == 0, (
            f"{case.category} curve with {len(case.keys)} keys, {case.extrapolation}, "
            f"{case.smoothing}: at t = {t[bad[0]]!r} error {err[bad[0]]:.3g}"
        )
        for ours_h, key in ((c.handle_left, "handle_left"), (c.handle_right, "handle_right")):
            herr = _blender_error(np.asarray(ours_h), np.array(answer[key]))
            assert np.all(herr <= 1e-6), f"{case.category}: {key} off by {herr.max():.3g}"
        worst = max(worst, float(err.max()))
        checked += t.size
    assert checked > 40000
    assert worst <= 1e-6


def test_float64_differs_from_blender_precision(blender_runs: Runs) -> None:
    """The two modes are different computations: float64 is off Blender's float32 numbers by
    rounding-level amounts where "blender" reproduces them."""
    case, answer = blender_runs.cases[40], blender_runs.answers[40]
    t = np.array(case.times)
    theirs = np.array(answer["values"])
    exact, emulated = _ours(case, "float64")(t), _ours(case, "blender")(t)
    assert np.any(exact != theirs)
    assert np.abs(emulated - theirs).max() < np.abs(exact - theirs).max()


@pytest.mark.parametrize("precision", PRECISIONS)
def test_vector_curves_match_blender(blender_runs: Runs, precision: str) -> None:
    groups: dict[int, list[tuple[Case, dict[str, Any]]]] = {}
    for case, answer in zip(blender_runs.cases, blender_runs.answers, strict=True):
        if case.group is not None:
            groups.setdefault(case.group, []).append((case, answer))
    assert len(groups) == 10
    for members in groups.values():
        comps = [m[0] for m in members]
        keys = []
        for i, k0 in enumerate(comps[0].keys):
            keys.append(
                Key(
                    time=k0["time"],
                    value=[c.keys[i]["value"] for c in comps],
                    interpolation=k0["interpolation"],
                    easing=k0["easing"],
                    handle_left=[c.keys[i]["handle_left"] for c in comps],
                    handle_right=[c.keys[i]["handle_right"] for c in comps],
                    handle_left_type=[c.keys[i]["handle_left_type"] for c in comps],
                    handle_right_type=[c.keys[i]["handle_right_type"] for c in comps],
                    back=k0["back"],
                    amplitude=k0["amplitude"],
                    period=k0["period"],
                )
            )
        assert comps[0].smoothing is not None
        c = fcurve(keys, comps[0].extrapolation, smoothing=comps[0].smoothing, precision=precision)
        t = np.array(comps[0].times)
        ours = c(t)
        assert ours.shape == (t.size, 3)
        assert c.handle_left.shape == (len(keys), 3, 2)
        for j, (case, answer) in enumerate(members):
            scalar = _ours(case, precision)  # the component on its own, as Blender sees it
            np.testing.assert_array_equal(ours[:, j], scalar(t))
            np.testing.assert_allclose(c.handle_right[:, j], answer["handle_right"], atol=1e-5)
            err = np.abs(ours[:, j] - np.array(answer["values"]))
            assert np.all(err <= _tolerance(scalar, t))


# ======================================================================= properties
def _random_keys(draw: st.DrawFn, smooth_handles: bool = False) -> list[Key]:
    k = draw(st.integers(1, 7))
    steps = draw(st.lists(st.floats(0.2, 3.0), min_size=k, max_size=k))
    start = draw(st.floats(-5.0, 5.0))
    times = start + np.cumsum(steps)
    values = draw(st.lists(st.floats(-10.0, 10.0), min_size=k, max_size=k))
    keys = []
    for i in range(k):
        ipo = draw(st.sampled_from(INTERPOLATIONS))
        hl_t = draw(st.sampled_from(HANDLE_TYPES))
        hr_t = draw(st.sampled_from(HANDLE_TYPES))
        # smooth: handles shorter than half their interval keep the time strictly
        # increasing along each segment (no vertical tangents)
        lo, hi = (0.1, 0.5) if smooth_handles else (0.0, 1.0)
        dl = draw(st.floats(lo, hi)) * steps[i]
        dr = draw(st.floats(lo, hi)) * steps[min(i + 1, k - 1)]
        keys.append(
            Key(
                float(times[i]),
                values[i],
                interpolation=ipo,
                easing=draw(st.sampled_from(EASING_MODES)),
                handle_left=(times[i] - dl, values[i] + draw(st.floats(-5, 5))),
                handle_right=(times[i] + dr, values[i] + draw(st.floats(-5, 5))),
                handle_left_type=hl_t,
                handle_right_type=hr_t,
                back=draw(st.floats(0.0, 3.0)),
                amplitude=draw(st.floats(0.0, 3.0)),
                period=draw(st.floats(0.3, 4.0)),
            )
        )
    return keys


@st.composite
def key_sets(draw: st.DrawFn) -> list[Key]:
    return _random_keys(draw)


@st.composite
def smooth_key_sets(draw: st.DrawFn) -> list[Key]:
    return _random_keys(draw, smooth_handles=True)


@given(key_sets(), st.sampled_from(EXTRAPOLATIONS), st.sampled_from(["none", "cont_accel"]))
def test_passes_through_keys(keys: list[Key], ext: tuple[str, str], smoothing: str) -> None:
    times = np.array([k.time for k in keys])
    values = np.array([k.value for k in keys], dtype=float)
    c = fcurve(keys, ext, smoothing=smoothing)  # Blender's numbers: keys stored in float32
    np.testing.assert_array_equal(c(times), values.astype(np.float32).astype(float))
    c = fcurve(keys, ext, smoothing=smoothing, precision="float64")
    np.testing.assert_array_equal(c(times), values)  # Blender's snap makes this exact
    exact = fcurve(keys, ext, smoothing=smoothing, key_snap=0.0, precision="float64")
    np.testing.assert_allclose(exact(times), values, rtol=0, atol=1e-9)
    assert c(times.reshape(-1, 1)).shape == (len(keys), 1)


def _kinks(c: FCurve) -> np.ndarray:
    """Times where a derivative may jump: keys, easing break points, their cycles."""
    t = c.times
    pts = [t]
    for i, key in enumerate(c.keys[:-1]):
        d = t[i + 1] - t[i]
        x = [0.5, 1 / 2.75, 2 / 2.75, 2.5 / 2.75, 1 - 1 / 2.75, 1 - 2 / 2.75, 1 - 2.5 / 2.75]
        x += [v / 2 for v in x] + [0.5 + v / 2 for v in x]
        if key.interpolation == "elastic":
            p = (key.period or 0.3 * d) / d
            x += [abs(p) / 4, 1 - abs(p) / 4, 0.5 - abs(p) / 8, 0.5 + abs(p) / 8]
            x += [abs(p) * 1.5 / 4 / 2 + 0.5, 0.5 - abs(p) * 1.5 / 8]
        pts.append(t[i] + d * np.array(x))
    base = np.concatenate(pts)
    period = t[-1] - t[0]
    reach = int(np.ceil(1.5 * max(period, 1.0) / period)) + 2 if period > 0 else 0
    shifts = np.arange(-reach, reach + 1) * period
    mirrored = 2 * t[0] - base
    return np.concatenate([(b + s) for b in (base, mirrored, 2 * t[-1] - base) for s in shifts])


@given(smooth_key_sets(), st.sampled_from(EXTRAPOLATIONS), st.sampled_from(["none", "cont_accel"]))
def test_derivatives_by_finite_differences(
    keys: list[Key], ext: tuple[str, str], smoothing: str
) -> None:
    c = fcurve(keys, ext, smoothing=smoothing, key_snap=0.0, precision="float64")
    t0, t1 = c.domain
    span = max(t1 - t0, 1.0)
    t = np.linspace(t0 - 1.3 * span, t1 + 1.3 * span, 97)
    kinks = _kinks(c)
    t = t[np.min(np.abs(t[:, None] - kinks[None, :]), axis=1) > 1e-3]
    if t.size == 0:
        return

    def f(order: int) -> Callable[[np.ndarray], np.ndarray]:
        return lambda x: c.derivative(x[..., 0], order)

    def df(order: int) -> Callable[[np.ndarray], np.ndarray]:
        return lambda x: c.derivative(x[..., 0], order)[..., None]

    d1 = np.abs(c.derivative(t, 1)).max()
    d2 = np.abs(c.derivative(t, 2)).max()
    d3 = np.abs(np.diff(c.derivative(t, 2))).max() if t.size > 1 else 0.0
    assert_derivative(f(0), df(1), t[:, None], h=1e-5, rtol=1e-5, atol=1e-6 * (1 + d1))
    assert_derivative(f(1), df(2), t[:, None], h=1e-5, rtol=1e-4, atol=1e-5 * (1 + d2 + d3))


def _component(keys: list[Key], j: int) -> list[Key]:
    """Component j of vector keys, as scalar keys."""
    out = []
    for k in keys:
        types_l = (
            k.handle_left_type if isinstance(k.handle_left_type, str) else k.handle_left_type[j]
        )
        types_r = (
            k.handle_right_type if isinstance(k.handle_right_type, str) else k.handle_right_type[j]
        )
        out.append(
            Key(
                k.time,
                float(np.asarray(k.value)[j]),
                k.interpolation,
                k.easing,
                np.asarray(k.handle_left)[j],
                np.asarray(k.handle_right)[j],
                types_l,
                types_r,
                k.back,
                k.amplitude,
                k.period,
            )
        )
    return out


@given(key_sets())
def test_vector_is_componentwise(keys: list[Key]) -> None:
    vec = []
    for k in keys:
        hl, hr = np.asarray(k.handle_left), np.asarray(k.handle_right)
        vec.append(
            Key(
                k.time,
                [float(np.asarray(k.value)), -2.0 * float(np.asarray(k.value))],
                k.interpolation,
                k.easing,
                handle_left=[hl, (hl[0], -2 * hl[1])],
                handle_right=[hr, (hr[0], 3 * hr[1])],
                handle_left_type=k.handle_left_type,
                handle_right_type=["auto", k.handle_right_type],  # type: ignore[list-item]
                back=k.back,
                amplitude=k.amplitude,
                period=k.period,
            )
        )
    t = np.linspace(keys[0].time - 3, keys[-1].time + 3, 41)
    b = fcurve(vec, "linear")
    for j in range(2):
        np.testing.assert_array_equal(b(t)[:, j], fcurve(_component(vec, j), "linear")(t))
    assert b(t.reshape(41, 1)).shape == (41, 1, 2)


# ======================================================================= behaviour
def test_linear_extrapolation_rules() -> None:
    """Blender: the outer handle's slope; the neighbour's line for linear end keys;
    constant for constant end keys."""
    keys = [
        Key(
            0.0,
            1.0,
            "bezier",
            handle_left=(-1.0, -1.0),
            handle_left_type="free",
            handle_right=(1.0, 1.0),
            handle_right_type="free",
        ),
        Key(2.0, 3.0, "linear"),
        Key(4.0, 0.0, "constant"),
    ]
    c = fcurve(keys, "linear")
    assert float(c(-2.0)) == pytest.approx(1.0 - 2.0 * 2.0)
    assert float(c(7.0)) == 0.0
    assert float(c.derivative(-2.0)) == pytest.approx(2.0)
    keys[2] = Key(4.0, 0.0, "linear")
    c = fcurve(keys, "linear")
    assert float(c(5.0)) == pytest.approx(-1.5)


def test_snap_and_exact_curve() -> None:
    keys = [Key(0.0, 0.0, "linear"), Key(1.0, 10.0, "linear"), Key(2.0, 0.0)]
    c = fcurve(keys)
    assert float(c(1.0 + 5e-5)) == 10.0  # within Blender's 1e-4 of the key
    assert float(c(1.0 - 2e-4)) == pytest.approx(10.0 - 2e-3)
    exact = fcurve(keys, key_snap=0.0)
    assert float(exact(5e-5)) == pytest.approx(5e-4)


def test_easing_segment_is_easing() -> None:
    keys = [Key(1.0, 2.0, "quad", "in_out"), Key(3.0, -4.0)]
    x = np.linspace(0, 1, 11)
    c = fcurve(keys, key_snap=0.0, precision="float64")
    np.testing.assert_allclose(c(1.0 + 2.0 * x), 2.0 - 6.0 * easing.in_out_quad(x), atol=1e-12)
    c = fcurve(keys, key_snap=0.0)  # Blender's single precision
    np.testing.assert_allclose(c(1.0 + 2.0 * x), 2.0 - 6.0 * easing.in_out_quad(x), atol=4e-6)
    keys = [Key(0.0, 0.0, "back"), Key(1.0, 1.0)]  # auto easing of back is "out"
    exact = fcurve(keys, key_snap=0, precision="float64")
    np.testing.assert_allclose(exact(x), easing.out_back(x), atol=1e-12)


def test_accessors_and_repr() -> None:
    c = fcurve([{"time": 0.0, "value": 1.0}, {"time": 1.0, "value": 2.0}], ("constant", "cycle"))
    assert isinstance(c, Curve)
    assert c.keys[0] == Key(0.0, 1.0)
    assert c.handle_left.shape == (2, 2)
    assert c.smoothing == "cont_accel"
    assert c.extrapolation == ("constant", "cycle")
    assert "FCurve(keys=2" in repr(c)
    np.testing.assert_allclose(c.handle_right[0], [1 / 3, 1.0])  # flat, a third of the gap


# ======================================================================= bad input
def _k(**kw: Any) -> Key:
    return Key(**{"time": 0.0, "value": 0.0, **kw})


@pytest.mark.parametrize(
    ("keys", "message"),
    [
        ([], r"keys: an F-curve needs at least 1 key, found 0"),
        ("abc", r"keys: expected a sequence of Key"),
        ([_k(), 3], r"keys\[1\]: expected a Key or a mapping of its fields, found int"),
        (
            [{"time": 0, "value": 1, "handle": 2}],
            r"keys\[0\]: unknown field 'handle'; expected time, value",
        ),
        ([{"time": 0}], r"keys\[0\]: missing field 'value'"),
        (
            [_k(), _k(time=1.0, interpolation="cubicc")],
            r"keys\[1\]\.interpolation: expected one of constant, linear, bezier, sine, .*elastic; "
            r"found 'cubicc'",
        ),
        (
            [_k(), _k(time=1, easing="inout")],
            r"keys\[1\]\.easing: expected one of auto, in, out, in_out; found 'inout'",
        ),
        (
            [_k(handle_left_type="smooth")],
            r"keys\[0\]\.handle_left_type: expected one of free, aligned, vector, auto, "
            r"auto_clamped; found 'smooth'",
        ),
        (
            [_k(), _k(time=1, value=[1, 2], handle_right_type=["auto", "spline"])],
            r"keys\[1\]\.value: expected a number like keys\[0\]",
        ),
        (
            [_k(value=[0, 0]), _k(time=1, value=[1, 2], handle_right_type=["auto", "spline"])],
            r"keys\[1\]\.handle_right_type\[1\]: expected one of free",
        ),
        (
            [_k(value=[0, 0]), _k(time=1, value=[1, 2, 3])],
            r"keys\[1\]\.value: expected 2 components like keys\[0\], found shape \(3,\)",
        ),
        (
            [_k(), _k(time=1.0), _k(time=0.5)],
            r"keys\[2\]\.time = 0\.5 is out of order: key times must be strictly increasing, "
            r"expected a value greater than keys\[1\]\.time = 1",
        ),
        ([_k(), _k(time=0.0)], r"keys\[1\]\.time = 0 is repeated"),
        (  # a gap no slope survives (found by the fuzzer: 1e-320 s)
            [_k(), _k(time=1e-320, value=2.0)],
            r"keys\[1\]\.time = 9\.99989e-321 is closer than 1e-12 \(relative\) to the previous "
            r"one: key times must be strictly increasing, expected a value at least 1e-12 x "
            r"max\(1, \|t\|\) above keys\[0\]\.time = 0",
        ),
        (
            [_k(), _k(time=1.0, value=float("nan"))],
            r"keys\[1\]\.value: expected a finite number, found nan",
        ),
        (
            [_k(value=[0, 0]), _k(time=1, value=[1, float("inf")])],
            r"keys\[1\]\.value\[1\]: expected a finite number, found inf",
        ),
        ([_k(time=float("inf"))], r"keys\[0\]\.time: expected a finite number, found inf"),
        ([_k(time="soon")], r"keys\[0\]\.time: expected a number, found 'soon'"),
        (
            [_k(handle_right_type="free")],
            r"keys\[0\]\.handle_right: a 'free' handle needs its \(time, value\); found None",
        ),
        (
            [_k(handle_left_type="aligned", handle_left=(1, 2, 3))],
            r"keys\[0\]\.handle_left: expected shape \(2,\): \(time, value\), found shape \(3,\)",
        ),
        (
            [_k(value=[0, 0], handle_left_type="free", handle_left=(1, 2))],
            r"keys\[0\]\.handle_left: expected shape \(2, 2\): one \(time, value\) per component",
        ),
        (
            [_k(handle_left_type="free", handle_left=(-1, float("nan")))],
            r"keys\[0\]\.handle_left\[1\]: expected a finite number, found nan",
        ),
        ([_k(amplitude=-1.0)], r"keys\[0\]\.amplitude: expected a number >= 0, found -1"),
        ([_k(period=float("nan"))], r"keys\[0\]\.period: expected a finite number, found nan"),
    ],
)
def test_bad_keys(keys: Any, message: str) -> None:
    with pytest.raises(CurveError, match=message):
        fcurve(keys)


def test_bad_options() -> None:
    keys = [_k(), _k(time=1.0)]
    with pytest.raises(
        CurveError, match=r"smoothing: expected one of none, cont_accel; found 'cubic'"
    ):
        fcurve(keys, smoothing="cubic")
    with pytest.raises(CurveError, match=r"extrapolation: expected one of constant, linear"):
        fcurve(keys, extrapolation="repeat")
    with pytest.raises(CurveError, match=r"key_snap: expected a number >= 0, found -1"):
        fcurve(keys, key_snap=-1.0)
    with pytest.raises(
        CurveError, match=r"precision: expected one of blender, float64; found 'float32'"
    ):
        fcurve(keys, precision="float32")
    with pytest.raises(
        CurveError, match=r"order: an FCurve has derivatives of order 0, 1 and 2; found 3"
    ):
        fcurve(keys).derivative(0.5, order=3)
    with pytest.raises(ValueError, match=r"keys\[0\]\.easing"):  # CurveError is a ValueError
        fcurve([_k(easing="IN")])
