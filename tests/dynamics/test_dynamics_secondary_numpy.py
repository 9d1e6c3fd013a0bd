"""The numpy RNEA and CRBA of secondary motion's cold path equal the compiled kernels, and
secondary motion integrated on either path is the same motion."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from hypothesis import given

import animkit.dynamics as dyn
from animkit.demos._cable import CABLE_JOINTS, cable_skeleton
from animkit.dynamics._model import compiled
from animkit.dynamics.secondary_numpy import SmallDynamics
from animkit.skeleton import Motion, compiling
from tests.dynamics.test_dynamics_hypothesis import figures
from tests.dynamics.test_dynamics_properties import every_joint_figure

SECONDARY = importlib.import_module("animkit.dynamics.secondary")
CABLE = cable_skeleton((-0.36, -0.08, 0.0))
STIFFNESS = (20.0, 10.0, 5.0, 2.5, 1.2)


def _assert_equal_to_the_kernels(sk, p, pd, pdd, g) -> None:
    small = SmallDynamics(compiled(sk).model, sk.dof)
    tau, m = small.rnea_and_mass(p, pd, pdd, g)
    want_tau = dyn.inverse_dynamics(sk, p, pd, pdd, g)
    want_m = dyn.mass_matrix(sk, p)
    np.testing.assert_allclose(tau, want_tau, rtol=0, atol=1e-10 * max(1.0, np.abs(want_tau).max()))
    np.testing.assert_allclose(m, want_m, rtol=0, atol=1e-10 * max(1.0, np.abs(want_m).max()))
    np.testing.assert_array_equal(small.rnea(p, pd, pdd, g), tau)


@pytest.mark.parametrize("sk", [CABLE, every_joint_figure()], ids=["cable", "every-joint"])
def test_numpy_dynamics_equal_the_kernels(sk) -> None:
    """Every joint type (a mimic, a negated prismatic axis, a massless frame) and the
    demo's cable, at random states, gravity per state."""
    rng = np.random.default_rng(3)
    p, pd, pdd = rng.uniform(-1.5, 1.5, (3, 6, sk.dof))
    g = rng.normal(scale=5.0, size=(6, 3))
    _assert_equal_to_the_kernels(sk, p, pd, pdd, g)
    _assert_equal_to_the_kernels(sk, p[:1], pd[:1], pdd[:1], g[0])  # one state, one gravity


@given(figures())
def test_numpy_dynamics_equal_the_kernels_on_random_figures(figure) -> None:
    sk, p, pd, pdd = figure
    if sk.dof == 0:
        return
    _assert_equal_to_the_kernels(sk, p, pd, pdd, np.array([0.0, -9.81, 0.0]))


def _force(monkeypatch: pytest.MonkeyPatch, compiled_path: bool) -> None:
    monkeypatch.setattr(SECONDARY, "use_compiled", lambda *args: compiled_path)


def _swung_cable() -> Motion:
    """The cable's root swung up and across in a second and a half, 24 frames a second."""
    t = np.arange(37) / 24.0
    u = np.clip(t / 1.2, 0.0, 1.0)
    smooth = u * u * (3 - 2 * u)
    params = np.broadcast_to(CABLE.rest, (t.size, CABLE.dof)).copy()
    params[:, 0] = 0.8 * smooth
    params[:, 1] = 0.3 * np.sin(np.pi * u)
    params[:, 3] = 0.6 * smooth  # the base turns about its z
    return Motion(CABLE, params, 1 / 24.0)


def test_secondary_motion_is_the_same_on_both_paths(monkeypatch: pytest.MonkeyPatch) -> None:
    primary = _swung_cable()

    def swing() -> Motion:
        return dyn.secondary(primary, list(CABLE_JOINTS), stiffness=np.array(STIFFNESS),
                             damping=0.05, gravity=(0.0, -9.81, 0.0), max_step=1 / 240)  # fmt: skip

    _force(monkeypatch, True)
    by_kernels = swing()
    _force(monkeypatch, False)
    by_numpy = swing()
    assert np.abs(by_kernels.params - primary.params).max() > 0.05  # the cable swings
    np.testing.assert_allclose(by_numpy.params, by_kernels.params, rtol=0, atol=1e-10)


def test_numpy_while_the_kernels_are_cold(monkeypatch: pytest.MonkeyPatch) -> None:
    """Cold kernels (not loaded, not in the cache): a short integration runs in numpy until
    such integrations have spent the budget; a long one compiles at once."""
    monkeypatch.setattr(compiling, "_warm", set())
    monkeypatch.setattr(compiling, "_on_disk", set())
    monkeypatch.setattr(compiling, "_small", {})
    monkeypatch.setattr(compiling, "_cached", lambda dispatcher: False)
    g = np.array([0.0, -9.81, 0.0])
    primitives = CABLE.tables.num_primitives
    short = SECONDARY.SMALL_STEPS // primitives
    assert isinstance(SECONDARY._chain_dynamics(CABLE, g, short), SECONDARY._Numpy)
    long = SECONDARY.SMALL_STEPS // primitives + 1
    assert isinstance(SECONDARY._chain_dynamics(CABLE, g, long), SECONDARY._Compiled)
    spent = short * primitives
    for _ in range(SECONDARY.STEP_BUDGET // spent - 1):
        assert isinstance(SECONDARY._chain_dynamics(CABLE, g, short), SECONDARY._Numpy)
    assert isinstance(SECONDARY._chain_dynamics(CABLE, g, short), SECONDARY._Compiled)
