"""The curves' numpy paths (what a first run takes while the kernels are cold) equal the
compiled kernels bit for bit: evaluation of every order, Hermite coefficients, spline
slopes of every end condition."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.curves import _ppoly, _tridiag


def _keys(rng, k, d):
    x = np.cumsum(rng.uniform(0.05, 1.0, k))
    return x, rng.normal(size=(k, d))


@pytest.mark.parametrize("bc", ["natural", "clamped", "not-a-knot"])
def test_spline_slopes_numpy_equals_the_kernel(bc):
    rng = np.random.default_rng(3)
    for k, d in [(4, 1), (9, 3), (40, 2)]:
        x, y = _keys(rng, k, d)
        want = _tridiag._spline_slopes(x, y, _tridiag._BC_CODES[bc])
        np.testing.assert_array_equal(_tridiag.spline_slopes_reference(x, y, bc), want)


def test_hermite_and_evaluation_numpy_equal_the_kernels():
    rng = np.random.default_rng(4)
    x, y = _keys(rng, 12, 3)
    m_out, m_in = rng.normal(size=(2, 12, 3))
    c = np.empty((11, 4, 3))
    _ppoly._hermite_kernel(x, y, m_out, m_in, c)
    np.testing.assert_array_equal(_ppoly.hermite_reference(x, y, m_out, m_in), c)
    t = np.concatenate([rng.uniform(x[0] - 1.0, x[-1] + 1.0, 500), x, [np.nan]])
    for order in range(5):
        out = np.empty((t.shape[0], 3))
        _ppoly._eval_block(x, c, t, order, out, 0, t.shape[0])
        np.testing.assert_array_equal(_ppoly.evaluate_reference(x, c, t, order), out)
    c1 = np.ascontiguousarray(c[:, :, 0])
    out1 = np.empty(t.shape[0])
    _ppoly._scalar_block(x, c1, t, out1, 0, t.shape[0])
    np.testing.assert_array_equal(_ppoly.evaluate_reference(x, c1[:, :, None], t)[:, 0], out1)
