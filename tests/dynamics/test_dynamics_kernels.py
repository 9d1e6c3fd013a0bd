"""The compiled kernels' own pieces: the vectorizable sine and cosine of the node values, the
mass matrix of a figure whose nodes are its parameters, and ``mass_matrix(out=...)``."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.dynamics as dyn
from animkit.dynamics import _kernels_core as core
from animkit.dynamics import _reference as ref
from animkit.dynamics._model import compiled
from animkit.errors import InputError
from animkit.skeleton import Ball, Free, Prismatic, Revolute, SkeletonBuilder, Universal


def _figure():
    """A floating figure without mimic joints (node k is parameter k) that branches twice."""
    rng = np.random.default_rng(3)
    sk = (
        SkeletonBuilder()
        .add("root", Free("XZY"), offset=(0.1, 0.2, 0.9))
        .add("spine", Ball("ZXY"), parent="root", offset=(0, 0.1, 0.3))
        .add("head", Universal((1, 0, 0), (0.6, 0, 0.8)), parent="spine", offset=(0, 0, 0.3))
        .add("arm", Revolute((0.3, -0.5, 0.8)), parent="spine", offset=(0.2, 0, 0.2))
        .add("slider", Prismatic((0, 0, -1)), parent="arm", offset=(0.3, 0, 0))
        .add("leg", Revolute((0, 1, 0)), parent="root", offset=(0, -0.1, -0.4))
        .add("shin", Revolute((1, 0, 0)), parent="leg", offset=(0, 0, -0.4))
        .build()
    )
    bodies = {}
    for name in sk.names:
        r, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia = r @ np.diag(rng.uniform(0.5, 1.5, 3)) @ r.T
        bodies[name] = dyn.Body(rng.uniform(0.5, 3.0), rng.normal(scale=0.2, size=3), inertia)
    return sk.with_bodies(dyn.Bodies(bodies))


FIGURE = _figure()


def test_sine_and_cosine_of_the_nodes_match_numpy() -> None:
    x = np.concatenate([
        np.random.default_rng(0).uniform(-1e5, 1e5, 2000),
        np.random.default_rng(1).uniform(-7.0, 7.0, 2000),
        np.arange(-40, 41) * (np.pi / 4),  # quadrant boundaries, where the pair swaps
        [0.0, -0.0, 1e-300, 99999.9],
    ])  # fmt: skip
    pairs = np.array([core.sincos(float(v)) for v in x])
    np.testing.assert_allclose(pairs[:, 0], np.cos(x), rtol=0, atol=5e-16)
    np.testing.assert_allclose(pairs[:, 1], np.sin(x), rtol=0, atol=5e-16)


def test_the_figure_runs_the_node_entry_path() -> None:
    assert compiled(FIGURE).model.params_are_nodes


def test_mass_matrix_without_mimic_matches_the_reference() -> None:
    rng = np.random.default_rng(5)
    p = rng.uniform(-2, 2, (5, FIGURE.dof))
    m = dyn.mass_matrix(FIGURE, p)
    np.testing.assert_allclose(m, ref.mass_matrix_reference(FIGURE, p), atol=1e-11)
    np.testing.assert_array_equal(m, np.swapaxes(m, -1, -2))
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_large_angles_and_quadrant_boundaries_match_the_reference() -> None:
    """Angles past the reduced-argument limit (libm) and on multiples of π/4 (both
    branches of the quadrant pick) give what the numpy reference gives."""
    rng = np.random.default_rng(6)
    p = rng.uniform(-1, 1, (4, FIGURE.dof))
    p[0, 3:] = 2.5e5 + np.arange(FIGURE.dof - 3)
    p[1, 3:] = np.arange(FIGURE.dof - 3) * (np.pi / 4)
    p[2, 3:] = -99999.5
    pd, pdd = rng.normal(size=p.shape), rng.normal(size=p.shape)
    g = np.array([0.0, 0.0, -9.81])
    tau = dyn.inverse_dynamics(FIGURE, p, pd, pdd, gravity=g)
    np.testing.assert_allclose(tau, ref.rnea_reference(FIGURE, p, pd, pdd, g), atol=1e-9)
    np.testing.assert_allclose(
        dyn.mass_matrix(FIGURE, p), ref.mass_matrix_reference(FIGURE, p), atol=1e-10
    )


def test_mass_matrix_into_out_reuses_it() -> None:
    p = np.random.default_rng(8).uniform(-1, 1, (2, 3, FIGURE.dof))
    out = np.full((2, 3, FIGURE.dof, FIGURE.dof), np.nan)
    back = dyn.mass_matrix(FIGURE, p, out=out)
    assert back is out
    np.testing.assert_array_equal(out, dyn.mass_matrix(FIGURE, p))


D = FIGURE.dof


@pytest.mark.parametrize(
    "out",
    [
        np.empty((3, D, D)),  # wrong batch
        np.empty((2, D, D), dtype=np.float32),
        np.empty((2, D, 2 * D))[:, :, ::2],  # not contiguous
        [[0.0]],
    ],
)
def test_mass_matrix_refuses_a_bad_out(out) -> None:
    p = np.zeros((2, FIGURE.dof))
    with pytest.raises(InputError, match="mass_matrix out"):
        dyn.mass_matrix(FIGURE, p, out=out)
