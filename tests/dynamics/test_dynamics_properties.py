"""The dynamics on figures of every joint type: compiled kernels against the numpy
reference, derivatives against finite differences, batches, gravity, bodies refused."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.dynamics as dyn
from animkit.dynamics import _kernels_derivatives as KD
from animkit.dynamics import _reference as ref
from animkit.dynamics._model import compiled
from animkit.errors import InputError, UnknownNameError
from animkit.skeleton import (
    Ball,
    BallExp,
    BVHChannels,
    Fixed,
    Free,
    Mimic,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
    Universal,
)
from tests.fd import central_difference


def _body(rng: np.random.Generator) -> dyn.Body:
    a = rng.uniform(0.5, 1.5, 3)
    r, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return dyn.Body(rng.uniform(0.5, 3.0), rng.normal(scale=0.2, size=3), r @ np.diag(a) @ r.T)


def every_joint_figure():
    """A floating figure with every joint type the dynamics support, a mimic and a negative
    axis, bodies on all but one joint (a massless frame in the middle)."""
    rng = np.random.default_rng(7)
    sk = (
        SkeletonBuilder()
        .add("root", Free("XZY"), offset=(0.1, 0.2, 0.9))
        .add("spine", Ball("ZXY"), parent="root", offset=(0, 0.1, 0.3))
        .add("neck", Fixed(), parent="spine", offset=(0.0, 0.05, 0.3))
        .add("head", Universal((1, 0, 0), (0.6, 0, 0.8)), parent="neck", offset=(0.0, 0.0, 0.1))
        .add("arm", Revolute((0.3, -0.5, 0.8)), parent="spine", offset=(0.2, 0, 0.2))
        .add("slider", Prismatic((0, 0, -1)), parent="arm", offset=(0.3, 0, 0))
        .add("twin", Mimic(Revolute((0, 1, 0)), "arm.angle", -0.7, 0.2), parent="slider",
             offset=(0.1, 0.1, 0))
        .add("leg", BVHChannels(["Zrotation", "Xposition", "Yrotation"]), parent="root",
             offset=(0, -0.1, -0.4))
        .build()
    )  # fmt: skip
    bodies = {name: _body(rng) for name in sk.names if name != "neck"}
    return sk.with_bodies(dyn.Bodies(bodies))


FIGURE = every_joint_figure()


def _states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1, 1, (n, FIGURE.dof)), rng.normal(size=(n, FIGURE.dof)),
            rng.normal(size=(n, FIGURE.dof)))  # fmt: skip


def test_compiled_matches_the_numpy_reference() -> None:
    p, pd, pdd = _states(6, 1)
    g = np.array([0.3, -9.0, 1.0])
    tau = dyn.inverse_dynamics(FIGURE, p, pd, pdd, gravity=g)
    np.testing.assert_allclose(tau, ref.rnea_reference(FIGURE, p, pd, pdd, g), atol=1e-11)
    np.testing.assert_allclose(
        dyn.mass_matrix(FIGURE, p), ref.mass_matrix_reference(FIGURE, p), atol=1e-11
    )
    np.testing.assert_allclose(
        dyn.forward_dynamics(FIGURE, p, pd, tau, gravity=g),
        ref.forward_dynamics_reference(FIGURE, p, pd, tau, g),
        atol=1e-9,
    )
    np.testing.assert_allclose(dyn.forward_dynamics(FIGURE, p, pd, tau, gravity=g), pdd, atol=1e-9)


def test_derivatives_match_finite_differences() -> None:
    p, pd, pdd = _states(3, 2)
    dp, dpd = dyn.inverse_dynamics_derivatives(FIGURE, p, pd, pdd)
    fd_p = central_difference(lambda x: dyn.inverse_dynamics(FIGURE, x, pd, pdd), p, h=1e-5)
    fd_pd = central_difference(lambda x: dyn.inverse_dynamics(FIGURE, p, x, pdd), pd, h=1e-5)
    scale = np.abs(fd_p).max()
    np.testing.assert_allclose(dp, fd_p, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(dpd, fd_pd, rtol=0, atol=1e-7 * np.abs(fd_pd).max())
    fd_pdd = central_difference(lambda x: dyn.inverse_dynamics(FIGURE, p, pd, x), pdd, h=1e-3)
    np.testing.assert_allclose(dyn.mass_matrix(FIGURE, p), fd_pdd, atol=1e-9)


def test_the_two_derivative_kernels_agree() -> None:
    """The composite-inertia form (the library's) against forward-mode differentiation."""
    p, pd, pdd = _states(4, 5)
    g = np.tile([0.3, -9.0, 1.0], (4, 1))
    model = compiled(FIGURE).model
    outs = []
    for kernel in (KD.rnea_derivatives_kernel, KD.rnea_derivatives_composite_kernel):
        out = (np.empty_like(p), np.empty((4, FIGURE.dof, FIGURE.dof)),
               np.empty((4, FIGURE.dof, FIGURE.dof)))  # fmt: skip
        kernel(p, pd, pdd, g, model, *out)
        outs.append(out)
    for a, b in zip(outs[0], outs[1], strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(a).max())


def test_batches_broadcast_and_match_single_calls() -> None:
    p, pd, pdd = _states(6, 3)
    p, pd = p.reshape(2, 3, -1), pd.reshape(2, 3, -1)
    tau = dyn.inverse_dynamics(FIGURE, p, pd, pdd[0])  # pdd broadcasts over the batch
    assert tau.shape == (2, 3, FIGURE.dof)
    np.testing.assert_allclose(
        tau[1, 2], dyn.inverse_dynamics(FIGURE, p[1, 2], pd[1, 2], pdd[0]), atol=1e-13
    )
    assert dyn.mass_matrix(FIGURE, p).shape == (2, 3, FIGURE.dof, FIGURE.dof)
    dp, dpd = dyn.inverse_dynamics_derivatives(FIGURE, p, pd, pdd[0])
    assert dp.shape == dpd.shape == (2, 3, FIGURE.dof, FIGURE.dof)
    assert dyn.forward_dynamics(FIGURE, p, pd, tau).shape == (2, 3, FIGURE.dof)


def test_gravity_default_is_down_the_up_axis() -> None:
    p, _, _ = _states(1, 4)
    zero = np.zeros(FIGURE.dof)
    assert FIGURE.up_axis == "y"  # an inline figure is Y-up unless it says otherwise
    np.testing.assert_allclose(dyn.gravity_vector(FIGURE), (0.0, -9.81, 0.0))
    np.testing.assert_allclose(
        dyn.inverse_dynamics(FIGURE, p, zero, zero),
        dyn.inverse_dynamics(FIGURE, p, zero, zero, gravity=(0, -9.81, 0)),
    )
    # a free root held against gravity: the vertical force is the total weight
    ty = FIGURE.param_index("root.ty")
    tau = dyn.inverse_dynamics(FIGURE, p, zero, zero)
    total = dyn.Bodies(FIGURE.bodies).total_mass
    np.testing.assert_allclose(tau[0, ty], 9.81 * total, rtol=1e-12)


def test_gravity_of_a_figure_without_a_unit() -> None:
    """A figure without a unit is in metres only when it is sized like one; a BVH-sized
    figure (centimetres) needs its unit, and gravity then comes in that unit."""
    body = dyn.Body(1.0, (0, 0.3, 0), (0.1, 0.1, 0.1))
    bodies = dyn.Bodies({"Hips": body, "Spine": body})
    metres = (
        SkeletonBuilder()
        .add("Hips", Revolute((0, 0, 1)))
        .add("Spine", Revolute((0, 0, 1)), parent="Hips", offset=(0, 0.9, 0))
        .build()
    )
    np.testing.assert_allclose(dyn.gravity_vector(metres), (0.0, -9.81, 0.0))
    cm = (
        SkeletonBuilder()
        .add("Hips", Revolute((0, 0, 1)))
        .add("Spine", Revolute((0, 0, 1)), parent="Hips", offset=(0, 90.0, 0))
        .build()
    )
    cm = cm.with_bodies(bodies)
    with pytest.raises(InputError, match=r"rooted at 'Hips' \(2 joints\) has no length unit"):
        dyn.inverse_dynamics(cm, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InputError, match="measures 90 units"):
        dyn.simulate(cm, [0.0, 0.0], [0.0, 0.0], 0.1)
    # an explicit gravity needs no unit
    tau = dyn.inverse_dynamics(cm, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], gravity=(-981.0, 0, 0))
    assert np.isfinite(tau).all()
    in_cm = Skeleton(cm.names, cm.parents, cm.offsets, cm.joints, up_axis="y", unit="cm")
    np.testing.assert_allclose(dyn.gravity_vector(in_cm), (0.0, -981.0, 0.0))


def test_bad_bodies_are_refused_naming_the_joint() -> None:
    with pytest.raises(InputError, match="mass: expected a finite number > 0"):
        dyn.Body(0.0, (0, 0, 0), (1, 1, 1))
    with pytest.raises(InputError, match=r"bodies\['arm'\]\.inertia: .*positive definite"):
        dyn.Bodies({"arm": {"mass": 1.0, "com": (0, 0, 0), "inertia": (1, 1, -1)}})
    with pytest.raises(InputError, match=r"bodies\['arm'\]\.inertia: .*triangle inequality"):
        dyn.Bodies({"arm": {"mass": 1.0, "com": (0, 0, 0), "inertia": (1, 1, 3)}})
    with pytest.raises(InputError, match=r"bodies\['arm'\]\.inertia: .*symmetric"):
        dyn.Bodies({"arm": {"mass": 1.0, "com": (0, 0, 0), "inertia": [[1, 0.1, 0], [0, 1, 0],
                                                                        [0, 0, 1]]}})  # fmt: skip
    with pytest.raises(InputError, match=r"bodies\['arm'\]\.mass"):
        dyn.Bodies({"arm": {"mass": -2.0, "com": (0, 0, 0), "inertia": (1, 1, 1)}})
    with pytest.raises(UnknownNameError, match="unknown joint 'elbow'; known: root, spine"):
        FIGURE.with_bodies(dyn.Bodies({"elbow": dyn.Body(1.0, (0, 0, 0), (1, 1, 1))}))
    bare = SkeletonBuilder().add("a", Revolute((0, 0, 1))).build()
    with pytest.raises(InputError, match="no bodies"):
        dyn.mass_matrix(bare, [0.0])


def test_massless_parameter_and_exp_joints_are_refused() -> None:
    sk = (
        SkeletonBuilder()
        .add("a", Revolute((0, 0, 1)))
        .add("b", Revolute((1, 0, 0)), parent="a", offset=(1, 0, 0))
        .build()
    )
    one = sk.with_bodies(dyn.Bodies({"a": dyn.Body(1.0, (0.5, 0, 0), (0.1, 0.1, 0.1))}))
    with pytest.raises(InputError, match=r"'b\.rx' move no mass"):
        dyn.forward_dynamics(one, [0, 0], [0, 0], [0, 0])
    exp = SkeletonBuilder().add("a", BallExp()).build()
    exp = exp.with_bodies(dyn.Bodies({"a": dyn.Body(1.0, (0, 0, 1), (1, 1, 1))}))
    # an exp-map ball at r = 0 (J = 1): M is the inertia about the joint, I + m (c² 1 - c cᵀ)
    np.testing.assert_allclose(dyn.mass_matrix(exp, [0.0, 0.0, 0.0]), np.diag([2.0, 2.0, 1.0]))


def test_a_pendulum_by_hand() -> None:
    """A point-like bob of mass m on a massless rod of length l about z: τ = m l² θ̈ +
    m g l cos θ (gravity along -y)."""
    sk = SkeletonBuilder().add("pivot", Revolute((0, 0, 1))).build()
    m, length, small = 2.0, 0.7, 1e-4
    sk = sk.with_bodies(dyn.Bodies({"pivot": dyn.Body(m, (length, 0, 0), (small,) * 3)}))
    theta, thetadd = 0.3, -1.2
    tau = dyn.inverse_dynamics(sk, [theta], [5.0], [thetadd], gravity=(0, -9.81, 0))
    expected = (m * length**2 + small) * thetadd + m * 9.81 * length * np.cos(theta)
    np.testing.assert_allclose(tau, [expected], rtol=1e-13)
