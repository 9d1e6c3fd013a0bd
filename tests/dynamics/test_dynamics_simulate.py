"""Simulation: energy and momentum of passive figures, resting and sliding contact, joint
limits, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import animkit.dynamics as dyn
from animkit import channels as ch
from animkit.errors import InputError
from animkit.skeleton import Revolute, SkeletonBuilder
from tests.dynamics.simulate_figures import block, floating_figure, pendulum_chain

_pendulum_chain = pendulum_chain  # the report tests' figure


def _energy_error(sk, p0, pd0, dt, duration=1.0):
    motion = dyn.simulate(sk, p0, pd0, duration, dt=dt)
    kinetic, potential = dyn.energy(sk, motion.params, motion.velocities)
    total = kinetic + potential
    return float(np.abs(total - total[0]).max() / kinetic.max())


def test_passive_figure_keeps_its_energy() -> None:
    """Relative to the largest kinetic energy (the energy that changes hands)."""
    sk = pendulum_chain()
    p0, pd0 = np.array([1.0, 0.3, -0.2, 0.4, 0.5]), np.array([0.0, 1.0, 0.0, -0.5, 1.0])
    assert _energy_error(sk, p0, pd0, dt=1e-4) < 1e-6
    errors = [_energy_error(sk, p0, pd0, dt) for dt in (4e-3, 2e-3, 1e-3)]
    # no worse than linear in dt (second order in fact): halving dt at least halves it
    assert errors[1] < 0.5 * errors[0] and errors[2] < 0.5 * errors[1]


def test_momentum_of_a_free_figure_in_flight() -> None:
    """A tumbling figure in flight: linear momentum changes by its weight, angular momentum
    about the centre of mass stays, both to rounding over 500 steps."""
    sk = floating_figure()
    p0 = np.array([0, 0, 1.0, 0.1, 0.2, -0.1, 0.3, 0.2, -0.4, 0.1])
    pd0 = np.array([0.5, -0.2, 2.0, 3.0, -2.5, 4.0, 2.0, -1.0, 0.5, 1.5])
    mass = dyn.total_mass(sk)
    for dt, gravity in ((1e-3, (0, 0, -9.81)), (4e-3, (0, 0, 0)), (1e-3, (0.5, 1.0, -9.81))):
        motion = dyn.simulate(sk, p0, pd0, 0.5, dt=dt, gravity=gravity)
        h = dyn.centroidal_momentum(sk, motion.params, motion.velocities)
        linear, angular = h[:, :3], h[:, 3:]
        expected = linear[0] + np.outer(motion.times, mass * np.asarray(gravity))
        scale = np.abs(linear).max()
        np.testing.assert_allclose(linear, expected, rtol=0, atol=1e-10 * scale)
        spin = np.abs(angular[0]).max()
        np.testing.assert_allclose(angular, angular[0] + 0 * angular, rtol=0, atol=1e-10 * spin)
        assert np.abs(motion.params[-1, 3:6] - p0[3:6]).max() > 0.5  # it did tumble


def test_a_torque_on_the_root_changes_the_angular_momentum() -> None:
    """The correction leaves real outside torques alone: a constant generalized force τ on
    the root's first rotation (about the world z) is a moment from the world whose z part is
    τ, so it adds τ t to the z angular momentum about the centre of mass (to the step's
    second order)."""
    sk = floating_figure()
    p0 = np.array([0, 0, 1.0, 0.1, 0.2, -0.1, 0.3, 0.2, -0.4, 0.1])
    pd0 = np.array([0.5, -0.2, 2.0, 1.0, -0.5, 0.7, 2.0, -1.0, 0.5, 1.5])
    tau = np.zeros(sk.dof)
    tau[3] = 0.8
    motion = dyn.simulate(sk, p0, pd0, 0.5, dt=1e-3, tau=tau, gravity=(0, 0, -9.81))
    spin = dyn.centroidal_momentum(sk, motion.params, motion.velocities)[:, 5]
    np.testing.assert_allclose(spin, spin[0] + 0.8 * motion.times, rtol=0, atol=1e-5)


def test_a_point_mass_at_rest_on_the_ground_stays() -> None:
    sk = block()
    ground = dyn.Ground(height=0.0, friction=0.5, points=["block"])
    motion = dyn.simulate(sk, [0.3, -0.2, 0.0], [0, 0, 0], 1.0, contacts=ground)
    np.testing.assert_allclose(motion.params, [[0.3, -0.2, 0.0]] * motion.num_frames, atol=1e-9)


def test_a_falling_point_mass_lands_and_bounces() -> None:
    sk = block()
    ground = dyn.Ground(friction=0.5, restitution=0.5, points=["block"])
    motion = dyn.simulate(sk, [0, 0, 1.0], [0, 0, 0], 1.2, dt=1e-3, contacts=ground)
    z, vz = motion.params[:, 2], motion.velocities[:, 2]
    assert z.min() > -1e-3  # no penetration beyond a tolerance
    bounce = int(np.argmax(vz > 0))  # the first frame moving up again
    assert abs(motion.times[bounce] - math.sqrt(2 / 9.81)) < 2e-3
    assert z[bounce] < 5e-3
    assert vz[bounce] == pytest.approx(0.5 * math.sqrt(2 * 9.81), rel=0.02)


@pytest.mark.parametrize("degrees", [15.0, 25.0, 30.0, 40.0])
def test_a_block_on_a_slope_sticks_below_atan_mu_and_slides_above(degrees: float) -> None:
    """The slope is the ground under gravity tilted by the slope's angle; μ = 0.5 (the
    critical angle 26.57°). Sliding follows a = g (sin θ - μ cos θ)."""
    sk = block()
    mu, theta = 0.5, math.radians(degrees)
    gravity = 9.81 * np.array([math.sin(theta), 0.0, -math.cos(theta)])
    ground = dyn.Ground(friction=mu, points=["block"])
    motion = dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 1.0, contacts=ground, gravity=gravity)
    x = motion.params[:, 0]
    np.testing.assert_allclose(motion.params[:, 2], 0.0, atol=1e-9)
    if theta < math.atan(mu):
        np.testing.assert_allclose(x, 0.0, atol=1e-9)
    else:
        a = 9.81 * (math.sin(theta) - mu * math.cos(theta))
        np.testing.assert_allclose(x[-1], 0.5 * a * 1.0**2, rtol=0.02)


def test_joint_limits_hold_a_falling_pendulum() -> None:
    sk = SkeletonBuilder().add("arm", Revolute((1, 0, 0)), offset=(0, 0, 1)).build()
    limited = type(sk)(
        sk.names, sk.parents, sk.offsets, sk.joints, lower=[-0.5], upper=[0.5], up_axis="z"
    )
    limited = limited.with_bodies(dyn.Bodies({"arm": dyn.Body(1.0, (0, 0.3, 0), (0.01,) * 3)}))
    motion = dyn.simulate(limited, [0.0], [0.0], 1.0, dt=1e-3)
    angle = motion.params[:, 0]
    assert angle.min() >= -0.5 - 1e-9 and angle.max() <= 0.5 + 1e-9
    assert angle[-1] == pytest.approx(-0.5, abs=1e-6)  # it fell onto the limit and stays


def test_a_ragdoll_at_a_long_step_stays_out_of_the_ground_and_inside_its_limits() -> None:
    """The demo's figure at one step per 1/240 s (the step the demo uses): the impulses and
    the position correction after each step keep every joint above the ground and inside
    its limits while it tumbles onto it, and it comes to rest."""
    from animkit.demos.ragdoll import ragdoll_skeleton

    sk = ragdoll_skeleton()
    pd0 = np.zeros(sk.dof)
    pd0[sk.param_index("Hips.tx")] = 1.0
    pd0[sk.param_index("Hips.z")] = -2.0  # falling forward, spinning
    p0 = sk.rest.copy()
    p0[sk.param_index("Hips.ty")] = 1.2
    floor = dyn.Ground(height=0.0, friction=0.8, up=(0, 1, 0))
    motion = dyn.simulate(sk, p0, pd0, 2.0, dt=1 / 240, contacts=floor, damping=0.5,
                          gravity=(0, -9.81, 0))  # fmt: skip
    heights = motion.positions()[..., 1]
    assert heights.min() > -1e-3  # a millimetre
    p = motion.params
    assert (p >= sk.lower - 2e-3).all() and (p <= sk.upper + 2e-3).all()
    kinetic, _ = dyn.energy(sk, p, motion.velocities, gravity=(0, -9.81, 0))
    assert kinetic[-1] < 0.02 * kinetic.max()


def test_damping_drains_energy_and_tau_drives() -> None:
    sk = pendulum_chain()
    p0, pd0 = np.array([1.0, 0.3, -0.2, 0.4, 0.5]), np.zeros(5)
    motion = dyn.simulate(sk, p0, pd0, 2.0, dt=2e-3, damping=0.5)
    kinetic, potential = dyn.energy(sk, motion.params, motion.velocities)
    total = kinetic + potential
    assert np.all(np.diff(total) < 1e-9)
    # a constant torque equal to gravity's holds the figure still
    hold = dyn.inverse_dynamics(sk, p0, np.zeros(5), np.zeros(5))
    still = dyn.simulate(sk, p0, pd0, 0.5, dt=2e-3, tau=hold)
    np.testing.assert_allclose(still.params, np.tile(p0, (still.num_frames, 1)), atol=1e-10)
    called = dyn.simulate(sk, p0, pd0, 0.1, tau=lambda t, p, pd: hold)
    np.testing.assert_allclose(called.params[-1], p0, atol=1e-10)
    # a clip of torques over time, by parameter name (those not driven get none)
    clip = ch.Clip({"skeletons/arm/a.angle": ch.expression("2*sin(3*t)")})
    by_clip = dyn.simulate(sk, p0, pd0, 0.3, tau=clip)
    by_hand = dyn.simulate(sk, p0, pd0, 0.3, tau=lambda t, p, pd: [2 * np.sin(3 * t), 0, 0, 0, 0])
    np.testing.assert_allclose(by_clip.params, by_hand.params, atol=1e-12)


def test_bad_input_is_refused() -> None:
    sk = block()
    with pytest.raises(InputError, match="duration"):
        dyn.simulate(sk, [0, 0, 0], [0, 0, 0], -1.0)
    with pytest.raises(InputError, match="p0: expected 3"):
        dyn.simulate(sk, [0, 0], [0, 0, 0], 1.0)
    with pytest.raises(InputError, match="restitution"):
        dyn.Ground(restitution=2.0)
    with pytest.raises(InputError, match="substeps"):
        dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 1.0, substeps=0)
    with pytest.raises(InputError, match=r"tau\(0, p, pd\)"):
        dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 1.0, tau=lambda t, p, pd: [1.0])
