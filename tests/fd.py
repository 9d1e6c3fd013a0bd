"""One finite-difference helper for every derivative in the test suite."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray


def central_difference(
    f: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    x: NDArray[np.float64],
    h: float = 1e-6,
) -> NDArray[np.float64]:
    """Numerical Jacobian of ``f`` at ``x`` by central differences (4th order).

    ``x`` has shape (..., N) and ``f(x)`` shape (..., *S); returns (..., *S, N): the
    derivative of every output with respect to every last-axis input, batched over the
    leading axes. For a function of time, pass ``x`` of shape (T, 1).
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    cols = []
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        d = (-f(x + 2 * e) + 8 * f(x + e) - 8 * f(x - e) + f(x - 2 * e)) / (12 * h)
        cols.append(d)
    return np.stack(cols, axis=-1)


def assert_derivative(
    f: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    df: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    x: NDArray[np.float64],
    h: float = 1e-6,
    rtol: float = 1e-6,
    atol: float = 1e-6,
) -> None:
    """Assert that ``df(x)`` (shape (..., *S, N)) matches finite differences of ``f``."""
    np.testing.assert_allclose(df(x), central_difference(f, x, h), rtol=rtol, atol=atol)
