"""The compiled paths against their numpy references: the collocation rows and the sparse
LDL^T factorization (against a dense eigen-decomposition and solve)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import animkit.spacetime as st
from animkit.spacetime._ldl import SparseLDL
from animkit.spacetime.luxo import hop_sequence, luxo_jump
from animkit.spacetime.solver import _least_norm_step

#: a jump past an obstacle and two hops onto a step and down (contacts in three phases)
ROW_PROBLEMS = [
    luxo_jump(0.6, samples=8).obstacle((0.3, 0.1), 0.05),
    hop_sequence([0.0, 0.3, 0.7], heights=[0.0, 0.05, 0.0], samples=10),
]


def _rows_near_the_guess(prob, seed, spread):
    """The transcription, a generator, scaled x and rows Z off the standing guess."""
    tr = st.Transcription(prob)
    rng = np.random.default_rng(seed)
    x = st.initial_guess(prob, tr) + spread * rng.standard_normal(tr.n)
    return tr, rng, x, tr.unscale(x)[0]


@pytest.mark.parametrize("prob", ROW_PROBLEMS)
def test_rows_kernel_matches_the_numpy_model(prob):
    tr, rng, x, Z = _rows_near_the_guess(prob, 3, 0.3)
    Y, dY = tr.rows(Z)
    Yr, dYr = tr.rows_reference(Z)
    np.testing.assert_allclose(Y, Yr, atol=1e-12)
    np.testing.assert_allclose(dY, dYr, atol=1e-12)
    # complex rows (the Hessian's complex steps) and any leading shape
    Zc = np.stack([Z, Z]) + 1e-3j * rng.standard_normal(Z.shape)
    Yc, dYc = tr.rows(Zc)
    Ycr, dYcr = tr.rows_reference(Zc)
    np.testing.assert_allclose(Yc, Ycr, atol=1e-12)
    np.testing.assert_allclose(dYc, dYcr, atol=1e-12)
    # the line search's values-only evaluation: the same Y, bit for bit, and functions()
    # the same whether the full rows are cached or not
    fresh = st.Transcription(prob)
    f0, c0, g0 = fresh.functions(x)
    _, _, Yfull, _ = fresh._rows_at(x)
    np.testing.assert_array_equal(fresh._values_at(x)[1], Yfull)
    np.testing.assert_array_equal(Y, Yfull)
    f1, c1, g1 = fresh.functions(x)
    assert f0 == f1
    np.testing.assert_array_equal(c0, c1)
    np.testing.assert_array_equal(g0, g1)


def _kkt(rng, n, m, shift):
    H = sp.random(n, n, 0.08, random_state=rng) - shift * sp.eye(n)
    H = H + H.T
    A = sp.random(m, n, 0.15, random_state=rng) + sp.hstack([sp.eye(m), sp.csr_matrix((m, n - m))])
    return sp.csr_matrix(H), sp.csr_matrix(A)


@pytest.mark.parametrize("shift", [-3.0, 0.4])  # positive definite H; an indefinite one
def test_ldl_inertia_and_solve_match_dense_linear_algebra(shift):
    rng = np.random.default_rng(7)
    n, m = 50, 20
    H, A = _kkt(rng, n, m, shift)
    parts = [(H, 0, 0), (A, n, 0)]
    diag = np.r_[np.zeros(n), np.full(m, -1e-3)]
    K = (sp.bmat([[H, A.T], [A, None]]) + sp.diags(diag)).toarray()
    ldl = SparseLDL.from_parts(n + m, parts)
    assert ldl.factor_parts(parts, diag)
    assert ldl.negative == int((np.linalg.eigvalsh(K) < 0).sum())
    b = rng.standard_normal(n + m)
    np.testing.assert_allclose(ldl.solve(b), np.linalg.solve(K, b), rtol=1e-8, atol=1e-10)
    L, d = ldl.lower().toarray(), ldl.diagonal
    np.testing.assert_allclose((L * d) @ L.T, K[ldl.order][:, ldl.order], atol=1e-12)

    # the same factorization from the assembled matrix
    whole = SparseLDL(sp.csc_matrix(K))
    assert whole.factor(sp.csc_matrix(K))
    np.testing.assert_allclose(whole.solve(b), np.linalg.solve(K, b), rtol=1e-8, atol=1e-10)


def test_ldl_grows_its_pattern_and_refuses_a_zero_pivot():
    rng = np.random.default_rng(2)
    H, A = _kkt(rng, 30, 10, -3.0)
    ldl = SparseLDL.from_parts(40, [(sp.csr_matrix(sp.diags(H.diagonal())), 0, 0)])
    parts = [(H, 0, 0), (A, 30, 0)]
    diag = np.r_[np.zeros(30), np.full(10, -1e-2)]
    assert ldl.factor_parts(parts, diag)  # entries outside the first pattern: grown
    K = (sp.bmat([[H, A.T], [A, None]]) + sp.diags(diag)).toarray()
    b = rng.standard_normal(40)
    np.testing.assert_allclose(ldl.solve(b), np.linalg.solve(K, b), rtol=1e-8, atol=1e-10)
    singular = sp.csr_matrix(np.diag(np.r_[np.ones(39), 0.0]))
    assert not ldl.factor_parts([(singular, 0, 0)], np.zeros(40))


@pytest.mark.parametrize("prob", ROW_PROBLEMS)
def test_hessian_blocks_match_complex_steps_through_the_numpy_rows(prob):
    from animkit.spacetime._rows import hessian_kernel

    tr, rng, _, Z = _rows_near_the_guess(prob, 5, 0.2)
    omega = rng.standard_normal((tr.R, tr.nY))
    out = np.empty((tr.R, tr.nz, tr.nz))
    hessian_kernel(Z, omega, tr.P, *tr._kernel_model, out)
    # reference: d/dz_k of omega . dY/dz by complex steps in every coordinate
    ref = np.empty_like(out)
    for k in range(tr.nz):
        Zc = Z.astype(np.complex128)
        Zc[:, k] += 1e-30j
        _, dYc = tr.rows_reference(Zc)
        ref[:, k, :] = np.einsum("ri,rin->rn", omega, dYc.imag) / 1e-30
    np.testing.assert_allclose(out, 0.5 * (ref + np.swapaxes(ref, 1, 2)), atol=1e-9)
    np.testing.assert_allclose(ref, np.swapaxes(ref, 1, 2), atol=1e-9)


def test_least_norm_step_by_ldl_matches_the_pseudo_inverse():
    rng = np.random.default_rng(5)
    n, m = 50, 20
    H, A = _kkt(rng, n, m, -3.0)
    ldl = SparseLDL.from_parts(n + m, [(H, 0, 0), (A, n, 0)])
    c = rng.standard_normal(m)
    ref = -np.linalg.pinv(A.toarray()) @ c
    np.testing.assert_allclose(_least_norm_step(ldl, A, c), ref, atol=1e-10)
    np.testing.assert_allclose(_least_norm_step(None, A, c), ref, atol=1e-10)
