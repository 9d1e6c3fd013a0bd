"""The block-tridiagonal solve and the normal-equation kernel against SciPy and numpy."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from animkit.mocap._banded import (
    HeldSystem,
    accumulate,
    factor_held,
    solve_block_tridiagonal,
    solve_block_tridiagonal_reference,
    solve_factored,
    solve_held,
    solve_held_reference,
)


def _system(rng, frames, p):
    m = rng.normal(size=(frames, p, p))
    a = m @ np.swapaxes(m, 1, 2) + p * np.eye(p)
    b = rng.normal(size=(frames - 1, p))
    return a, b, rng.normal(size=(frames, p))


def _banded(a, b):
    """The same matrix in SciPy's symmetric banded storage (upper form)."""
    frames, p, _ = a.shape
    n = frames * p
    dense = scipy.linalg.block_diag(*a)
    for f in range(frames - 1):
        i = np.arange(p)
        dense[f * p + i, (f + 1) * p + i] = b[f]
        dense[(f + 1) * p + i, f * p + i] = b[f]
    u = 2 * p - 1
    ab = np.zeros((u + 1, n))
    for k in range(u + 1):
        ab[u - k, k:] = np.diagonal(dense, k)
    return dense, ab, u


def test_solve_matches_scipy(rng):
    for frames, p in ((1, 5), (2, 3), (17, 6), (40, 11), (5, 30)):
        a, b, r = _system(rng, frames, p)
        x = solve_block_tridiagonal(a, b, r)
        dense, ab, _ = _banded(a, b) if frames > 1 else (a[0], None, 0)
        if ab is None:
            expected = np.linalg.solve(dense, r[0])[None]
        else:
            expected = scipy.linalg.solveh_banded(ab, r.reshape(-1)).reshape(frames, p)
        np.testing.assert_allclose(x, expected, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(solve_block_tridiagonal_reference(a, b, r), expected, atol=1e-12)
        np.testing.assert_allclose(dense @ x.reshape(-1), r.reshape(-1), atol=1e-9)


def test_accumulate_adds_the_terms_gram_matrix(rng):
    """J^T J and J^T r of the term's full Jacobian (zero outside its columns), frame by
    frame; a frame with zero rows gets nothing."""
    frames, p = 9, 12
    cols = np.array([0, 3, 4, 7, 11])
    jac = rng.normal(size=(frames, 6, len(cols)))
    jac[2] = 0.0
    r = rng.normal(size=(frames, 6))
    h, g = rng.normal(size=(frames, p, p)), rng.normal(size=(frames, p))
    h0, g0 = h.copy(), g.copy()
    accumulate(h, g, jac, r, cols)
    for f in range(frames):
        full = np.zeros((6, p))
        full[:, cols] = jac[f]
        np.testing.assert_allclose(h[f], h0[f] + full.T @ full, atol=1e-12)
        np.testing.assert_allclose(g[f], g0[f] + full.T @ r[f], atol=1e-12)
    np.testing.assert_array_equal(h[2], h0[2])


def test_rotation_vector_jacobian_by_finite_differences(rng):
    from scipy.spatial.transform import Rotation

    from animkit.mocap._solve import left_jacobian_inverse
    from tests.fd import central_difference

    for phi in (rng.normal(size=3) * 0.8, rng.normal(size=3) * 1e-6, np.array([0.0, 2.9, 0.4])):
        e = Rotation.from_rotvec(phi)

        def log_of_turned(w, e=e):
            return (Rotation.from_rotvec(w) * e).as_rotvec()

        numeric = central_difference(log_of_turned, np.zeros(3), h=1e-5)
        np.testing.assert_allclose(left_jacobian_inverse(phi), numeric, atol=1e-7)


def test_held_solve_matches_numpy_and_holds(rng):
    from animkit.mocap._compact import SMALL

    # blocks past the size where the triangular inverse goes in blocks, frames all held
    sizes = ((1, 4), (2, 3), (23, 7), (1, 40), (6, SMALL + 1), (9, 2 * SMALL + 7), (30, 78))
    for frames, p in sizes:
        a, b, g = _system(rng, frames, p)
        diag = rng.uniform(0, 1, size=(frames, p))
        held = rng.random((frames, p)) < 0.3
        if frames > 3:
            held[frames // 2] = True  # one frame with nothing free
        d = rng.normal(size=(frames, p))
        system = HeldSystem(a, diag, b, g, held, d)
        x = solve_held(system)
        np.testing.assert_allclose(x, solve_held_reference(system), atol=1e-10)
        # a kept buffer, larger than needed and full of NaN, gives the same step
        work = np.full((frames + 2, p * p + 5), np.nan)
        np.testing.assert_array_equal(solve_held(system, work), x)
        assert np.abs(x[~held]).max() > 1e-6  # the free unknowns moved
        np.testing.assert_array_equal(x[held], d[held])
        # the free unknowns solve the full system's rows with the held ones in place
        dense, _, _ = _banded(a, b) if frames > 1 else (a[0], None, 0)
        dense = dense + np.diag(diag.reshape(-1))
        free = ~held.reshape(-1)
        resid = dense @ x.reshape(-1) + g.reshape(-1)
        np.testing.assert_allclose(resid[free], 0.0, atol=1e-9)


def test_one_factorization_solves_any_gradient_and_held_values(rng):
    """factor_held once, solve_factored for two right-hand sides: each the held solve of
    its own system (numpy reference), the frame with nothing free and the last included."""
    for frames, p in ((1, 5), (4, 3), (12, 30)):
        a, b, _ = _system(rng, frames, p)
        diag = rng.uniform(0, 1, size=(frames, p))
        held = rng.random((frames, p)) < 0.3
        if frames > 3:
            held[1] = True
        factors = factor_held(a, diag, b, held)
        for _ in range(2):
            g, d = rng.normal(size=(frames, p)), rng.normal(size=(frames, p))
            x = solve_factored(factors, g, d)
            system = HeldSystem(a, diag, b, g, held, d)
            np.testing.assert_allclose(x, solve_held_reference(system), atol=1e-10)
            np.testing.assert_array_equal(x[held], d[held])
