"""Expression channels: values vs closed forms, derivatives vs SymPy, and the whitelist."""

from __future__ import annotations

import builtins
import math
import os
import re
import subprocess

import numpy as np
import pytest
import sympy
from hypothesis import given
from hypothesis import strategies as st

import animkit as ak
from animkit.channels import ExpressionError, expression
from animkit.channels.expression import (
    FUNCTIONS,
    MAX_DEPTH,
    MAX_EXPONENT,
    MAX_LENGTH,
    MAX_RESULT,
)
from animkit.errors import InputError
from tests.fd import central_difference


def fd_derivative(channel, t, order, h=1e-5):
    """``derivative(t, order)`` by central differences of ``derivative(t, order - 1)``."""
    return central_difference(lambda x: channel.derivative(x[..., 0], order - 1), t[:, None], h=h)[
        ..., 0
    ]


T = np.linspace(0.05, 3.0, 301)


def test_bouncing_ball_formula_matches_closed_form():
    params = {"omega": 6.0, "theta0": 0.3, "k": 0.8}
    e = expression("abs(sin(omega*t + theta0)) * exp(-k*t)", params)
    expected = np.abs(np.sin(6.0 * T + 0.3)) * np.exp(-0.8 * T)
    np.testing.assert_allclose(e.sample(T), expected, rtol=1e-15, atol=0)


@given(
    omega=st.floats(0.1, 20.0),
    theta0=st.floats(-3.0, 3.0),
    k=st.floats(0.0, 3.0),
)
def test_expression_matches_numpy_for_any_parameters(omega, theta0, k):
    e = expression(
        "abs(sin(omega*t + theta0)) * exp(-k*t)", {"omega": omega, "theta0": theta0, "k": k}
    )
    expected = np.abs(np.sin(omega * T + theta0)) * np.exp(-k * T)
    np.testing.assert_allclose(e.sample(T), expected, rtol=1e-13, atol=1e-300)


@pytest.mark.parametrize("shape", [(), (7,), (3, 4), (2, 1, 5)])
def test_sample_shape_is_time_shape(shape):
    e = expression("2*t + 1")
    t = np.arange(int(np.prod(shape)), dtype=float).reshape(shape)
    out = e.sample(t)
    assert out.shape == shape
    np.testing.assert_array_equal(out, 2 * t + 1)
    # a constant expression still gives one value per time
    assert expression("pi").sample(t).shape == shape


# The numpy / math reference of every whitelisted function, on arguments in its domain.
REFERENCE = {
    "sin": ("sin(t)", np.sin),
    "cos": ("cos(t)", np.cos),
    "tan": ("tan(t)", np.tan),
    "asin": ("asin(t/4)", lambda t: np.arcsin(t / 4)),
    "acos": ("acos(t/4)", lambda t: np.arccos(t / 4)),
    "atan": ("atan(t)", np.arctan),
    "atan2": ("atan2(t - 1, 0.5 - t)", lambda t: np.arctan2(t - 1, 0.5 - t)),
    "sinh": ("sinh(t)", np.sinh),
    "cosh": ("cosh(t)", np.cosh),
    "tanh": ("tanh(t)", np.tanh),
    "exp": ("exp(t)", np.exp),
    "log": ("log(t)", np.log),
    "log10": ("log10(t)", np.log10),
    "sqrt": ("sqrt(t)", np.sqrt),
    "abs": ("abs(t - 1.5)", lambda t: np.abs(t - 1.5)),
    "min": ("min(t, 1, 3 - t)", lambda t: np.minimum(np.minimum(t, 1), 3 - t)),
    "max": ("max(t, 1)", lambda t: np.maximum(t, 1)),
    "clip": ("clip(t, 0.5, 2)", lambda t: np.clip(t, 0.5, 2)),
    "floor": ("floor(3*t)", lambda t: np.floor(3 * t)),
    "ceil": ("ceil(3*t)", lambda t: np.ceil(3 * t)),
    "round": ("round(3*t)", lambda t: np.array([round(x) for x in 3 * t], dtype=float)),
    "sign": ("sign(t - 1.5)", lambda t: np.sign(t - 1.5)),
    "mod": ("mod(3 - 4*t, 1.5)", lambda t: np.array([(3 - 4 * x) % 1.5 for x in t])),
    "fmod": ("fmod(3 - 4*t, 1.5)", lambda t: np.array([math.fmod(3 - 4 * x, 1.5) for x in t])),
    "hypot": ("hypot(t, 2)", lambda t: np.hypot(t, 2)),
    "smoothstep": (
        "smoothstep(0.5, 2.5, t)",
        lambda t: (lambda s: s * s * (3 - 2 * s))(np.clip((t - 0.5) / 2.0, 0, 1)),
    ),
}


def test_every_function_is_covered_by_the_reference_table():
    assert set(REFERENCE) == set(FUNCTIONS)


@pytest.mark.parametrize("fname", sorted(REFERENCE))
def test_function_matches_reference(fname):
    text, ref = REFERENCE[fname]
    np.testing.assert_allclose(expression(text).sample(T), ref(T), rtol=1e-14, atol=1e-15)


def test_operators_follow_python_semantics():
    t = np.array([-2.5, -1.0, 0.0, 1.0, 2.5])
    cases = {
        "t % 2": [x % 2 for x in t],
        "t // 2": [x // 2 for x in t],
        "-t**2": [-(x**2) for x in t],
        "2**-1 * t": [0.5 * x for x in t],
        "(t > 0) + (t <= -1)*10": [float(x > 0) + 10 * float(x <= -1) for x in t],
        "0 < t < 2": [float(0 < x < 2) for x in t],
        "(t == 1) + (t != 1)*2": [float(x == 1) + 2 * float(x != 1) for x in t],
        "tau - 2*pi + e": [math.e] * 5,
        "+t - -t": [2 * x for x in t],
    }
    for text, expected in cases.items():
        np.testing.assert_allclose(expression(text).sample(t), expected, rtol=1e-15, err_msg=text)


# ------------------------------------------------------------------ derivatives
DIFFERENTIABLE = [
    "abs(sin(omega*t + theta0)) * exp(-k*t)",
    "t**3 - 2*t**2 + t/7",
    "sqrt(1 + t**2) * cos(3*t)",
    "log(1 + t) / (2 + sin(t))",
    "atan2(sin(t), 2 + cos(t)) + hypot(t, 1)",
    "tan(t/3) + asin(t/4) - acos(t/5) + atan(t)",
    "sinh(t/2) * cosh(t/3) - tanh(t)",
    "t**t + 2**t + log10(t + 1)",
    "exp(-k*t) * (omega*t)**1.5",
    "min(t, 2 - t) + max(sin(t), 0.5) + clip(t, 1, 1.5)",
    "smoothstep(0.5, 2, t) * 3",
]
PARAMS = {"omega": 6.0, "theta0": 0.3, "k": 0.8}


def _params_for(text):
    return {k: v for k, v in PARAMS.items() if k in text}


@pytest.mark.parametrize("text", DIFFERENTIABLE)
def test_derivatives_match_sympy(text):
    e = expression(text, _params_for(text))
    syms = {name: sympy.Symbol(name, positive=True) for name in ("t", *PARAMS)}
    sym_text = re.sub(r"\blog10\(", "_log10(", text)
    local = {
        **syms,
        "abs": sympy.Abs,
        "_log10": lambda x: sympy.log(x, 10),
        "hypot": lambda a, b: sympy.sqrt(a**2 + b**2),
        "min": sympy.Min,
        "max": sympy.Max,
        "clip": lambda x, lo, hi: sympy.Min(sympy.Max(x, lo), hi),
        "smoothstep": lambda e0, e1, x: (
            lambda s: sympy.Piecewise((0, s < 0), (1, s > 1), (s * s * (3 - 2 * s), True))
        )((x - e0) / (e1 - e0)),
    }
    expr = sympy.sympify(sym_text, locals=local)
    expr = expr.subs({syms[k]: v for k, v in PARAMS.items()})
    t = np.linspace(0.13, 2.9, 97)
    # keep away from the kinks of abs / mod where one-sided derivatives differ
    for order in (0, 1, 2):
        dexpr = sympy.diff(expr, syms["t"], order).replace(sympy.DiracDelta, lambda *a: 0)
        heaviside = {"Heaviside": lambda x, h=0.5: np.heaviside(x, h)}
        ref = sympy.lambdify(syms["t"], dexpr, [heaviside, "numpy"])
        expected = np.broadcast_to(np.asarray(ref(t), dtype=float), t.shape)
        np.testing.assert_allclose(e.derivative(t, order), expected, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "text",
    [
        "abs(sin(omega*t + theta0)) * exp(-k*t)",
        "mod(omega*t, 2) + fmod(t, 0.7) + t % 0.3 + 5 * (t // 0.5)",
        "floor(t) + ceil(t) + round(t) + sign(t - 1) + (t > 1)",
    ],
)
def test_derivative_matches_finite_differences(text):
    e = expression(text, _params_for(text))
    # times away from the jumps of mod / floor and the kinks of abs
    t = np.linspace(0.11, 2.03, 37)[:, None]
    fd = central_difference(lambda x: e.sample(x[..., 0]), t, h=1e-7)[..., 0]
    np.testing.assert_allclose(e.derivative(t[:, 0]), fd, rtol=1e-6, atol=1e-6)


def test_animated_parameters_are_sampled_and_differentiated():
    k_curve = ak.curves.cubic_spline([0.0, 1.0, 2.0, 3.0], [0.2, 0.9, 0.4, 1.1])
    omega = expression("6 + t/2")
    e = expression(
        "abs(sin(omega*t + theta0)) * exp(-k*t)", {"omega": omega, "theta0": 0.3, "k": k_curve}
    )
    t = np.linspace(0.05, 2.95, 59)
    kv, om = k_curve(t), 6 + t / 2
    np.testing.assert_allclose(
        e.sample(t), np.abs(np.sin(om * t + 0.3)) * np.exp(-kv * t), rtol=1e-14
    )
    for order in (1, 2):
        fd = fd_derivative(e, t, order)
        np.testing.assert_allclose(e.derivative(t, order), fd, rtol=1e-6, atol=1e-5)


def test_parameter_channel_without_derivative_is_reported_when_differentiating():
    class Plain:
        shape = ()

        def sample(self, t):
            return np.asarray(t) * 0 + 2.0

    e = expression("k*t", {"k": Plain()})
    np.testing.assert_array_equal(e.sample(T), 2 * T)
    with pytest.raises(ak.channels.ChannelError, match=r"params\.k.*no time derivative"):
        e.derivative(T)


def test_with_params_replaces_values():
    e = expression("a*t + b", {"a": 1.0, "b": 2.0})
    f = e.with_params(b=-1.0)
    np.testing.assert_array_equal(f.sample(T), T - 1)
    np.testing.assert_array_equal(e.sample(T), T + 2)


# ----------------------------------------------------------------- safety
INJECTIONS = [
    ("__import__('os').system('touch {marker}')", "attribute access"),
    ("__import__('os')", "dunder names"),
    ("().__class__.__bases__[0].__subclasses__()", "attribute access"),
    ("open('{marker}', 'w')", "unknown function 'open'"),
    ("eval('1')", "unknown function 'eval'"),
    ("exec('import os')", "unknown function 'exec'"),
    ("globals()", "unknown function 'globals'"),
    ("(lambda: 1)()", "only the listed functions"),
    ("lambda: 1", "lambda"),
    ("[x for x in (1, 2)]", "comprehensions"),
    ("sum(x for x in (1, 2))", "unknown function 'sum'"),
    ("{x: 1 for x in (1,)}", "comprehensions"),
    ("(1).real", "attribute access"),
    ("t.__class__", "attribute access"),
    ("sin.__globals__", "attribute access"),
    ("__builtins__", "dunder names"),
    ("f'{t}'", "f-strings"),
    ("(x := 3) * t", "assignment expressions"),
    ("sin(*t)", "starred"),
    ("max(**{'a': 1})", "keyword arguments"),
    ("sin(t, k=1)", "keyword arguments"),
    ("9**9**9**9", "exponent too large"),
    ("t**1000", "exponent too large"),
    ("10**400", "exponent too large"),
    ("'a' * 10**8", "strings"),
    ("b'x'", "strings"),
    ("1e300 * t", "number too large"),
    ("12345678901234567890123 * t", "number too large"),
    ("[1, 2][0]", "subscripts"),
    ("(t, t)", "lists, tuples"),
    ("t[0]", "subscripts"),
    ("t if t else 1", "conditional expressions"),
    ("t and 1", "'and' / 'or'"),
    ("not t", "operator not"),
    ("~1", "operator ~"),
    ("t @ t", "operator @"),
    ("1 << 64", "operator <<"),
    ("t in t", "comparison 'in'"),
    ("import os", "not a valid expression"),
    ("x = 1", "not a valid expression"),
    ("1;2", "not a valid expression"),
    ("sin(t)\nimport os", "one-line expression"),
    ("pi()", "constant, not a function"),
    ("True * t", "constant True"),
    ("None", "constant None"),
    ("1j * t", "complex"),
    ("...", "Ellipsis"),
    ("sin", "is a function"),
    ("x" * (MAX_LENGTH + 1), "too long"),
    ("t" + "+t" * 400, "too large"),
    ("-" * 200 + "t", "nested too deeply"),
    ("(" * 300 + "t" + ")" * 300, "not a valid expression"),
    ("", "empty"),
]


@pytest.mark.parametrize(("text", "reason"), INJECTIONS)
def test_injection_is_refused_and_nothing_runs(text, reason, tmp_path, monkeypatch):
    marker = tmp_path / "ran"
    text = text.replace("{marker}", str(marker))
    calls = []

    def trap(*args, **kwargs):
        calls.append(args)
        raise AssertionError("executed")

    monkeypatch.setattr(builtins, "eval", trap)
    monkeypatch.setattr(builtins, "exec", trap)
    monkeypatch.setattr(os, "system", trap)
    monkeypatch.setattr(subprocess, "Popen", trap)
    with pytest.raises(ExpressionError) as info:
        expression(text).sample(T)
    err = info.value
    assert isinstance(err, InputError)
    assert isinstance(err, ValueError)
    assert reason.lower() in str(err).lower()
    # the message shows the expression (or its start, for a huge one)
    assert repr(text[:40])[1:-1] in str(err)
    assert calls == []
    assert not marker.exists()


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("sin(t) + foo", 10, "foo"),
        ("sin(t) + t.real", 10, "t.real"),
        ("2 * open('x')", 5, "open"),
        ("t**2 + 9**9**9", 11, "9**9"),
        ("abs(t, t)", 1, "abs(t, t)"),
        ("clip(t, lo=0, hi=1)", 9, "lo=0"),
        ("t + __class__", 5, "__class__"),
        ("t +* 2", 4, None),
    ],
)
def test_error_points_at_the_offending_column(text, column, fragment):
    with pytest.raises(ExpressionError) as info:
        expression(text)
    err = info.value
    assert err.column == column
    assert err.expression == text
    assert f"column {column}" in str(err)
    if fragment is not None:
        assert repr(fragment) in str(err)
    line, caret = err.caret.split("\n")
    assert line == text and caret.index("^") == column - 1


def test_unknown_name_lists_the_known_names():
    with pytest.raises(ExpressionError) as info:
        expression("omgea * t + omega", {"omega": 1.0})
    msg = str(info.value)
    assert "unknown name 'omgea'" in msg
    assert "known names: t, omega, pi, e, tau" in msg


def test_unknown_function_lists_the_functions():
    with pytest.raises(ExpressionError, match="known functions: sin, cos") as info:
        expression("sine(t)")
    assert info.value.column == 1


def test_exponent_limit_applies_to_constant_exponents_only():
    assert expression(f"t**{int(MAX_EXPONENT)}").sample(np.array([1.0])) == 1.0
    with pytest.raises(ExpressionError, match="exponent too large"):
        expression(f"t**{int(MAX_EXPONENT) + 1}")
    with pytest.raises(ExpressionError, match="exponent too large"):
        expression("t**(2**7)")
    # a variable exponent is allowed; a huge result is caught when evaluated
    e = expression("2**t")
    np.testing.assert_allclose(e.sample(np.array([0.0, 10.0])), [1.0, 1024.0])
    with pytest.raises(ExpressionError, match=r"not finite \(inf\) at t = 2000") as info:
        e.sample(np.array([1.0, 2000.0]))
    assert info.value.column == 1


def test_huge_finite_results_are_refused():
    with pytest.raises(ExpressionError, match=re.escape(f"at t = 1 (at most {MAX_RESULT:g})")):
        expression("exp(40*t)").sample(np.array([0.0, 1.0]))


@pytest.mark.parametrize(
    ("text", "t", "column", "what"),
    [
        ("1 + log(t)", 0.0, 5, "-inf"),
        ("sqrt(t - 1) * 2", 0.5, 1, "nan"),
        ("t / (t - 1)", 1.0, 1, "inf"),
        ("sin(t) + acos(t)", 2.0, 10, "nan"),
    ],
)
def test_non_finite_values_name_the_time_and_the_subexpression(text, t, column, what):
    good = {0.0: 1.0, 0.5: 3.0, 1.0: 2.0, 2.0: 0.5}[t]
    with pytest.raises(ExpressionError) as info:
        expression(text).sample(np.array([[good, good], [good, t]]))
    err = info.value
    assert err.column == column
    assert f"not finite ({what}) at t = {t:g}" in str(err)


def test_derivative_that_is_not_finite_is_reported():
    e = expression("sqrt(t)")
    with pytest.raises(ExpressionError, match=r"derivative is not finite \(inf\) at t = 0"):
        e.derivative(np.array([0.0, 1.0]))


def test_depth_limit():
    ok = "(" * 10 + "t" + ")" * 10
    expression(ok)
    nested = "sin(" * (MAX_DEPTH + 1) + "t" + ")" * (MAX_DEPTH + 1)
    with pytest.raises(ExpressionError, match="nested too deeply"):
        expression(nested)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"t": 1.0}, "'t' is the time"),
        ({"sin": 1.0}, "built-in constant or function"),
        ({"pi": 3.0}, "built-in constant or function"),
        ({"__x__": 1.0}, "dunder"),
        ({"2x": 1.0}, "not a valid parameter name"),
        ({"lambda": 1.0}, "not a valid parameter name"),
        ({"a": float("nan")}, r"expression\.params\.a: expected a finite number"),
        ({"a": "1 + t"}, r"params\.a: expected a channel.*string"),
        (
            {"a": ak.curves.linear([0, 1], [[0, 0], [1, 1]])},
            r"params\.a: expected a number or a scalar",
        ),
        ({"a": 1.0, "b": 2.0}, "parameter 'b' not used by the expression"),
    ],
)
def test_bad_parameters_are_refused(params, message):
    with pytest.raises(ak.channels.ChannelError, match=message):
        expression("a * t" if "a" in params else "t", params)


def test_name_appears_in_errors():
    with pytest.raises(ExpressionError, match=r"^objects\[0\]\.channels\.position\.y 'foo\(t\)'"):
        expression("foo(t)", name="objects[0].channels.position.y")


def test_non_string_source_is_refused():
    with pytest.raises(ExpressionError, match="expected the expression as a string"):
        expression(3.0)  # type: ignore[arg-type]
