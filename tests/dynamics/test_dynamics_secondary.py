"""Secondary motion: a tail of three hinges on a cart that the primary motion moves."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.dynamics as dyn
from animkit.errors import InputError
from animkit.skeleton import Motion, Prismatic, Revolute, SkeletonBuilder


def _cart_with_tail():
    sk = (
        SkeletonBuilder()
        .add("cart", Prismatic((1, 0, 0)))
        .add("tail1", Revolute((0, 1, 0)), parent="cart", offset=(0, 0, 0.1))
        .add("tail2", Revolute((0, 1, 0)), parent="tail1", offset=(0, 0, 0.3))
        .add("tail3", Revolute((0, 1, 0)), parent="tail2", offset=(0, 0, 0.3))
        .build()
    )
    bodies = {"cart": dyn.Body(5.0, (0, 0, 0), (0.1, 0.1, 0.1))}
    for name in ("tail1", "tail2", "tail3"):
        bodies[name] = dyn.Body(0.2, (0, 0, 0.15), (2e-3, 2e-3, 2e-4))
    return sk.with_bodies(dyn.Bodies(bodies))


SK = _cart_with_tail()
TAIL = ["tail1", "tail2", "tail3"]


def _primary(fps: float, duration: float = 2.0, stop: float = 1.0) -> Motion:
    """The cart moves 1 m in `stop` seconds (smoothstep) and then holds; the tail's own
    animation bends it a little."""
    t = np.arange(round(duration * fps) + 1) / fps
    u = np.clip(t / stop, 0, 1)
    params = np.zeros((t.size, SK.dof))
    params[:, 0] = u * u * u * (10 - 15 * u + 6 * u * u)  # C2 smootherstep
    params[:, 1:] = 0.1
    return Motion(SK, params, 1.0 / fps)


def test_a_static_primary_gives_no_secondary_motion() -> None:
    still = Motion(SK, np.tile([0.3, 0.2, -0.1, 0.4], (60, 1)), 1 / 30)
    out = dyn.secondary(still, TAIL, stiffness=5.0, damping=0.1)
    np.testing.assert_allclose(out.params, still.params, atol=1e-12)


def test_the_tail_lags_and_frame_rates_agree() -> None:
    slow = dyn.secondary(_primary(30), TAIL, stiffness=3.0, damping=0.05, gravity=(0, 0, -9.81))
    fast = dyn.secondary(_primary(120), TAIL, stiffness=3.0, damping=0.05, gravity=(0, 0, -9.81))
    deflection = slow.params[:, 1:] - 0.1
    amplitude = np.abs(deflection).max()
    assert amplitude > 0.05  # the tail really swings
    np.testing.assert_array_equal(slow.params[:, 0], _primary(30).params[:, 0])
    common = fast.params[::4]
    assert np.abs(common[:, 1:] - slow.params[:, 1:]).max() < 0.02 * amplitude


def test_damping_drains_the_swing_once_the_primary_stops() -> None:
    out = dyn.secondary(_primary(60, duration=4.0), TAIL, stiffness=3.0, damping=0.2,
                        gravity=(0, 0, 0))  # fmt: skip
    after = out.times >= 1.0
    s = out.params[after, 1:] - 0.1
    sd = np.gradient(out.params[after, 1:], out.frame_time, axis=0)
    m = dyn.mass_matrix(SK, out.params[after])[:, 1:, 1:]
    energy = 0.5 * np.einsum("fi,fij,fj->f", sd, m, sd) + 0.5 * 3.0 * (s * s).sum(axis=1)
    assert energy[0] > 1e-3
    assert energy[-1] < 0.1 * energy[0]
    window = energy.size // 6  # decays over each stretch of time, swinging within it
    assert all(energy[i + window] < energy[i] for i in range(0, energy.size - window, window))


def test_bad_input_is_refused() -> None:
    with pytest.raises(InputError, match="joints"):
        dyn.secondary(_primary(30), [])
    with pytest.raises(InputError, match="stiffness"):
        dyn.secondary(_primary(30), TAIL, stiffness=-1.0)
    with pytest.raises(InputError, match="unknown joint"):
        dyn.secondary(_primary(30), ["tail9"])
