"""Properties on random figures (hypothesis): the compiled RNEA and CRBA equal the numpy
reference, M is symmetric positive definite, ABA inverts the RNEA."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import animkit.dynamics as dyn
from animkit.dynamics import _reference as ref
from animkit.skeleton import (
    Ball,
    Fixed,
    Free,
    JointType,
    Prismatic,
    Revolute,
    SkeletonBuilder,
    Universal,
)

ORDERS = ["XYZ", "ZXY", "YZX", "ZYX"]


@st.composite
def figures(draw: st.DrawFn):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    count = draw(st.integers(1, 5))
    b = SkeletonBuilder()
    names = []
    for j in range(count):
        kinds = ["revolute", "prismatic", "ball", "universal", "fixed"]
        kind = draw(st.sampled_from(["free", *kinds] if j == 0 else kinds))
        axis = tuple(rng.normal(size=3))
        joint: JointType
        if kind == "free":
            joint = Free(draw(st.sampled_from(ORDERS)))
        elif kind == "revolute":
            joint = Revolute(axis)
        elif kind == "prismatic":
            joint = Prismatic(axis)
        elif kind == "ball":
            joint = Ball(draw(st.sampled_from(ORDERS)))
        elif kind == "universal":
            joint = Universal(axis, tuple(np.cross(axis, rng.normal(size=3))))
        else:
            joint = Fixed()
        parent = names[draw(st.integers(0, len(names) - 1))] if names else None
        b.add(f"j{j}", joint, parent=parent, offset=tuple(rng.uniform(-0.5, 0.5, 3)))
        names.append(f"j{j}")
    sk = b.build()
    bodies = {}
    for name in names:
        x, y, z = rng.uniform(0.1, 1.0, 3)  # a box's sides: a realizable inertia
        mass = rng.uniform(0.3, 3.0)
        moments = mass / 12 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
        r, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        bodies[name] = dyn.Body(mass, rng.uniform(-0.3, 0.3, 3), r @ np.diag(moments) @ r.T)
    sk = sk.with_bodies(dyn.Bodies(bodies))
    p = rng.uniform(-1.0, 1.0, (3, sk.dof))
    return sk, p, rng.normal(size=(3, sk.dof)), rng.normal(size=(3, sk.dof))


@given(figures())
def test_compiled_dynamics_agree_with_the_reference(figure) -> None:
    sk, p, pd, pdd = figure
    if sk.dof == 0:
        return
    g = np.array([0.0, -9.81, 0.0])
    tau = dyn.inverse_dynamics(sk, p, pd, pdd, gravity=g)
    scale = max(np.abs(tau).max(), 1.0)
    np.testing.assert_allclose(tau, ref.rnea_reference(sk, p, pd, pdd, g), atol=1e-11 * scale)
    m = dyn.mass_matrix(sk, p)
    np.testing.assert_allclose(m, ref.mass_matrix_reference(sk, p), atol=1e-11 * np.abs(m).max())
    np.testing.assert_array_equal(m, np.swapaxes(m, -1, -2))
    eig = np.linalg.eigvalsh(m)
    assert np.all(eig[:, 0] > 0)
    if eig[:, 0].min() > 1e-6 * eig[:, -1].max():  # away from gimbal lock
        back = dyn.forward_dynamics(sk, p, pd, tau, gravity=g)
        np.testing.assert_allclose(back, pdd, atol=1e-7 * max(np.abs(pdd).max(), 1.0))
