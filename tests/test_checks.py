"""The shared input checks: values through, bad input as InputError naming the place."""

from __future__ import annotations

import math

import numpy as np
import pytest

from animkit._checks import float_array, positive_number
from animkit.errors import InputError


def test_float_array_passes_numbers_of_any_shape() -> None:
    a = float_array([[1, 2, 3]], "offset", "3 numbers")
    assert a.dtype == np.float64 and a.shape == (1, 3)
    assert float_array(2, "x", "a number").shape == ()


@pytest.mark.parametrize("value", ["abc", [1, "b"], {"x": 1}, [[1, 2], [3]]])
def test_float_array_names_the_place_and_the_value(value: object) -> None:
    with pytest.raises(InputError, match=r"^target: expected 3 numbers, found "):
        float_array(value, "target", "3 numbers")  # type: ignore[arg-type]


@pytest.mark.parametrize("value", [0.5, 3, np.float32(2.0), "1.5"])
def test_positive_number_passes_positive_finite_numbers(value: object) -> None:
    assert positive_number(value, "stiffness") == float(value)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (None, "a number > 0"),
        ("soft", "a number > 0"),
        (0.0, "a finite number > 0"),
        (-1, "a finite number > 0"),
        (math.inf, "a finite number > 0"),
        (math.nan, "a finite number > 0"),
    ],
)
def test_positive_number_refuses(value: object, expected: str) -> None:
    with pytest.raises(InputError, match=rf"^stiffness: expected {expected}, found "):
        positive_number(value, "stiffness")
