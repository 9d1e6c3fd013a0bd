"""The compiled step's Gram products against numpy: ``gram`` is B M^-1 B^T for any metric,
``diagonal_gram`` the same product (and its trace) for a diagonal one, through ``gram``."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.ik._kernel_step import diagonal_gram, gram


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_diagonal_gram_is_j_d_jt(seed: int) -> None:
    rng = np.random.default_rng(seed)
    m, n = 6, 7
    jac = rng.normal(size=(m, n))
    d_inv = rng.uniform(0.1, 3.0, n)
    mb = np.full((n, m + n), np.nan)
    a_keep = np.full((m, m), np.nan)
    trace = diagonal_gram(jac, d_inv, mb, a_keep, m)
    want = jac @ np.diag(d_inv) @ jac.T
    np.testing.assert_allclose(mb[:, :m], np.diag(d_inv) @ jac.T, rtol=1e-14)
    np.testing.assert_allclose(a_keep, want, rtol=1e-12, atol=1e-14)
    assert trace == pytest.approx(np.trace(want), rel=1e-12)


@pytest.mark.parametrize("k", [1, 4, 9])
def test_gram_is_b_m_bt_for_a_full_metric(k: int) -> None:
    rng = np.random.default_rng(k)
    n = 7
    b = rng.normal(size=(k + 2, n))  # rows beyond k are not read
    root = rng.normal(size=(n, n))
    m_inv = root @ root.T + np.eye(n)
    mb = np.ascontiguousarray(m_inv @ b.T)
    amat = np.full((k + 3, k + 3), np.nan)
    gram(b, mb, amat, k)
    want = b[:k] @ m_inv @ b[:k].T
    np.testing.assert_allclose(amat[:k, :k], want, rtol=1e-12, atol=1e-12)
    assert np.isnan(amat[k:, :]).all() and np.isnan(amat[:, k:]).all()


def test_the_diagonal_and_general_products_agree() -> None:
    rng = np.random.default_rng(5)
    m, n = 6, 7
    jac = rng.normal(size=(m, n))
    d_inv = rng.uniform(0.5, 2.0, n)
    mb_d, a_d = np.empty((n, m)), np.empty((m, m))
    diagonal_gram(jac, d_inv, mb_d, a_d, m)
    mb_g, a_g = np.ascontiguousarray(np.diag(d_inv) @ jac.T), np.empty((m, m))
    gram(jac, mb_g, a_g, m)
    np.testing.assert_array_equal(a_d, a_g)
