"""Expressions whose derivatives would explode, and parameters named badly: bounded work,
errors that name the expression's place. Derivatives are checked against SymPy."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from animkit.channels import ChannelError, ExpressionError, expression
from animkit.channels.expression import MAX_DERIVATIVE_NODES, MAX_ORDER

NESTED = "sin(" * 5 + "t" + ")" * 5


def test_high_derivatives_of_a_deep_nesting_match_sympy() -> None:
    t = sympy.Symbol("t")
    expr = t
    for _ in range(5):
        expr = sympy.sin(expr)
    times = np.linspace(-2.0, 2.0, 9)
    e = expression(NESTED)
    for order in (1, 2, 4):
        ref = sympy.lambdify(t, sympy.diff(expr, t, order), "numpy")(times)
        np.testing.assert_allclose(e.derivative(times, order), ref, rtol=1e-9, atol=1e-9)


def test_a_derivative_too_large_to_compute_is_refused_naming_the_place() -> None:
    e = expression("*".join(f"sin({k}*t)" for k in range(1, 41)), name="objects[0].x")
    with pytest.raises(ExpressionError) as info:
        for order in range(1, MAX_ORDER + 1):
            e.derivative(np.zeros(3), order)
    message = str(info.value)
    assert message.startswith("objects[0].x '")
    assert f"at most {MAX_DERIVATIVE_NODES} operations" in message
    assert "the derivative of order" in message


def test_the_derivative_order_is_bounded() -> None:
    with pytest.raises(ChannelError, match=r"^bob.derivative: order: derivatives up to order 16"):
        expression("t*t", name="bob").derivative(0.0, MAX_ORDER + 1)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("pi", "where.params: 'pi' is the name of a built-in constant or function"),
        ("t", "where.params: 't' is the time"),
        ("1x", "where.params: '1x' is not a valid parameter name"),
        ("__x__", "where.params: '__x__': dunder names are not allowed"),
    ],
)
def test_bad_parameter_names_name_the_expression(name: str, message: str) -> None:
    with pytest.raises(ChannelError) as info:
        expression("t", {name: 1.0}, name="where")
    assert str(info.value).startswith(message)
