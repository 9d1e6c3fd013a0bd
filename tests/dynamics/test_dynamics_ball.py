"""The dynamics of figures with exp-map ball joints (BallExp): against Pinocchio's
spherical joint, the numpy reference, finite differences, and the simulation.

Pinocchio's spherical joint takes a unit quaternion and the child's angular velocity in
its own frame, ω = J_r(r) ṙ (J_r(r) = J(r)ᵀ, J the left Jacobian of the exp map), so with
G = diag(1, ..., J_r, ...): v_pin = G ṗ, a_pin = G p̈ + Ġ ṗ, τ = Gᵀ τ_pin, M = Gᵀ M_pin G.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import expm, expm_frechet

import animkit.dynamics as dyn
from animkit.dynamics import _reference as ref
from animkit.skeleton import BallExp, BVHChannels, Revolute, SkeletonBuilder
from animkit.skeleton.tables import EXP, ROT, ROTX, ROTY, ROTZ, TRANS, TX, TY, TZ
from tests.fd import central_difference

RTOL = 1e-10
G = np.array([0.0, 0.0, -9.81])  # Pinocchio's default gravity
_UNIT = {ROTX: (1.0, 0, 0), ROTY: (0, 1.0, 0), ROTZ: (0, 0, 1.0), TX: (1.0, 0, 0),
         TY: (0, 1.0, 0), TZ: (0, 0, 1.0)}  # fmt: skip


def _rel(got: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(got - expected).max() / max(np.abs(expected).max(), 1e-300))


def _body(rng: np.random.Generator) -> dyn.Body:
    a = rng.uniform(0.05, 0.1, 3)
    r, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return dyn.Body(rng.uniform(0.5, 8.0), rng.normal(scale=0.1, size=3), r @ np.diag(a) @ r.T)


def chain_figure():
    """A fixed-base arm: exp-map shoulder, revolute elbow, exp-map wrist, and a second exp
    ball on the shoulder."""
    rng = np.random.default_rng(11)
    sk = (
        SkeletonBuilder()
        .add("shoulder", BallExp(), offset=(0.1, 0.2, 0.9))
        .add("elbow", Revolute((0.3, -0.5, 0.8)), parent="shoulder", offset=(0.2, 0, -0.3))
        .add("wrist", BallExp(), parent="elbow", offset=(0.3, 0.1, 0))
        .add("other", BallExp(), parent="shoulder", offset=(0, -0.1, -0.4))
        .build()
    )
    return sk.with_bodies(dyn.Bodies({n: _body(rng) for n in sk.names}))


def capture_figure():
    """A capture-style floating figure: a translating root, exp-map balls at the pelvis,
    spine, neck, shoulders, hips and ankles, revolute elbows and knees."""
    rng = np.random.default_rng(5)
    b = SkeletonBuilder().add("Hips", BVHChannels(["Xposition", "Yposition", "Zposition"]),
                              offset=(0, 0, 0.95))  # fmt: skip
    b.add("Pelvis", BallExp(), parent="Hips")
    b.add("Spine", BallExp(), parent="Pelvis", offset=(0, 0, 0.1))
    b.add("Neck", BallExp(), parent="Spine", offset=(0, 0, 0.4))
    for side, y in (("Left", 0.2), ("Right", -0.2)):
        b.add(f"{side}Arm", BallExp(), parent="Spine", offset=(0, y, 0.35))
        b.add(f"{side}ForeArm", Revolute((0, 1, 0)), parent=f"{side}Arm", offset=(0, 0, -0.28))
        b.add(f"{side}UpLeg", BallExp(), parent="Pelvis", offset=(0, y / 2, -0.05))
        b.add(f"{side}Leg", Revolute((0, 1, 0)), parent=f"{side}UpLeg", offset=(0, 0, -0.42))
        b.add(f"{side}Foot", BallExp(), parent=f"{side}Leg", offset=(0, 0, -0.42))
    sk = b.build()
    bodies = {n: _body(rng) for n in sk.names if n != "Hips"}
    return sk.with_bodies(dyn.Bodies(bodies))


def _jl(r: np.ndarray) -> np.ndarray:
    a = np.zeros((6, 6))
    a[:3, :3] = [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]
    a[:3, 3:] = np.eye(3)
    return a


def _depth_first(parents: np.ndarray) -> list[int]:
    """The joints in depth-first order (Pinocchio's CRBA needs every subtree contiguous)."""
    children: dict[int, list[int]] = {}
    for j, par in enumerate(parents):
        children.setdefault(int(par), []).append(j)
    order, stack = [], list(reversed(children.get(-1, [])))
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children.get(j, [])))
    return order


class BallTwin:
    """Pinocchio's model of a figure, one Pinocchio joint per primitive (a spherical joint
    per exp-map ball), and the maps between the two sets of coordinates."""

    def __init__(self, sk) -> None:
        t = sk.tables
        model = pin.Model()
        self.joints: list[tuple[int, int]] = []  # (kind, first parameter) per Pinocchio joint
        last = {}  # our joint -> its last Pinocchio joint
        for j in _depth_first(t.parents):
            par = int(t.parents[j])
            parent = last[par] if par >= 0 else 0
            placement = pin.SE3(t.offsets[j][:3, :3].copy(), t.offsets[j][:3, 3].copy())
            for k in range(int(t.prim_start[j]), int(t.prim_start[j + 1])):
                kind = int(t.kinds[k])
                axis = np.array(_UNIT.get(kind, t.axes[k]), dtype=float)
                if kind == EXP:
                    jm = pin.JointModelSpherical()
                elif kind in (ROT, ROTX, ROTY, ROTZ):
                    jm = pin.JointModelRevoluteUnaligned(axis)
                else:
                    assert kind in (TRANS, TX, TY, TZ)
                    jm = pin.JointModelPrismaticUnaligned(axis)
                parent = model.addJoint(parent, jm, placement, f"{sk.names[j]}_{k}")
                placement = pin.SE3.Identity()
                self.joints.append((kind, int(t.params[k])))
            last[j] = parent
            body = sk.bodies.get(sk.names[j]) if sk.names[j] in sk.bodies else None
            if body is not None:
                inertia = pin.Inertia(body.mass, np.asarray(body.com), np.asarray(body.inertia))
                model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        self.model, self.data, self.dof = model, model.createData(), sk.dof

    def q(self, p):
        q = np.zeros(self.model.nq)
        for jid, (kind, first) in enumerate(self.joints, start=1):
            iq = self.model.joints[jid].idx_q
            if kind == EXP:
                q[iq : iq + 4] = pin.Quaternion(expm(_jl(p[first : first + 3])[:3, :3])).coeffs()
            else:
                q[iq] = p[first]
        return q

    def g(self, p, pd=None):
        """G (nv, P), or with ṗ its rate Ġ."""
        g = np.zeros((self.model.nv, self.dof))
        for jid, (kind, first) in enumerate(self.joints, start=1):
            iv = self.model.joints[jid].idx_v
            if kind != EXP:
                g[iv, first] = 0.0 if pd is not None else 1.0
                continue
            r = p[first : first + 3]
            if pd is None:
                g[iv : iv + 3, first : first + 3] = expm(_jl(r))[:3, 3:].T
            else:
                e = np.zeros((6, 6))
                e[:3, :3] = _jl(pd[first : first + 3])[:3, :3]
                g[iv : iv + 3, first : first + 3] = expm_frechet(_jl(r), e)[1][:3, 3:].T
        return g

    def rnea(self, p, pd, pdd):
        g, gd = self.g(p), self.g(p, pd)
        return g.T @ pin.rnea(self.model, self.data, self.q(p), g @ pd, g @ pdd + gd @ pd)

    def crba(self, p):
        m = pin.crba(self.model, self.data, self.q(p))
        m = np.triu(m) + np.triu(m, 1).T
        return self.g(p).T @ m @ self.g(p)

    def aba(self, p, pd, tau):
        g, gd = self.g(p), self.g(p, pd)
        a = pin.aba(self.model, self.data, self.q(p), g @ pd, np.linalg.solve(g.T, tau))
        return np.linalg.solve(g, a - gd @ pd)


FIGURES = {"chain": chain_figure(), "capture": capture_figure()}


@pytest.fixture(scope="module", params=sorted(FIGURES))
def figure(request: pytest.FixtureRequest):
    sk = FIGURES[request.param]
    return request.param, sk, BallTwin(sk)


def _states(sk, n: int, seed: int, big: float = 2.5):
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1.0, 1.0, (n, sk.dof))
    for j in range(sk.num_joints):  # ball angles from 0 to `big`, random axes
        k = int(sk.tables.prim_start[j])
        if k < int(sk.tables.prim_start[j + 1]) and sk.tables.kinds[k] == EXP:
            first = int(sk.tables.params[k])
            axis = rng.normal(size=(n, 3))
            axis /= np.linalg.norm(axis, axis=1, keepdims=True)
            p[:, first : first + 3] = axis * rng.uniform(0.0, big, (n, 1))
    return p, rng.normal(size=(n, sk.dof)), rng.normal(size=(n, sk.dof))


def test_ball_dynamics_agree_with_pinocchio_spherical_joints(figure) -> None:
    name, sk, twin = figure
    p, pd, pdd = _states(sk, 8, seed=len(name))
    tau = dyn.inverse_dynamics(sk, p, pd, pdd, gravity=G)
    assert _rel(tau, np.array([twin.rnea(*s) for s in zip(p, pd, pdd, strict=True)])) < RTOL
    m = dyn.mass_matrix(sk, p)
    assert _rel(m, np.array([twin.crba(q) for q in p])) < RTOL
    np.testing.assert_array_equal(m, np.swapaxes(m, -1, -2))
    assert np.linalg.eigvalsh(m).min() > 0.0
    got = dyn.forward_dynamics(sk, p, pd, tau, gravity=G)
    assert _rel(got, pdd) < RTOL
    assert _rel(got, np.array([twin.aba(*s) for s in zip(p, pd, tau, strict=True)])) < RTOL
    np.testing.assert_allclose(dyn.forward_dynamics(sk, p, pd, tau, gravity=G, method="crba"), got,
                               rtol=0, atol=1e-9 * np.abs(got).max())  # fmt: skip
    com = dyn.center_of_mass(sk, p)
    for n in range(p.shape[0]):
        np.testing.assert_allclose(
            com[n], pin.centerOfMass(twin.model, twin.data, twin.q(p[n])), atol=1e-12
        )


def test_ball_dynamics_near_zero_and_half_turn(figure) -> None:
    """Rotation vectors of length 0, 1e-9, 1e-4, near π and π: the series and the closed
    forms of the exp map's Jacobian meet."""
    name, sk, twin = figure
    p, pd, pdd = _states(sk, 5, seed=len(name) + 1)
    for i, length in enumerate((0.0, 1e-9, 1e-4, np.pi - 1e-7, np.pi)):
        for j in range(sk.num_joints):
            k = int(sk.tables.prim_start[j])
            if k < int(sk.tables.prim_start[j + 1]) and sk.tables.kinds[k] == EXP:
                first = int(sk.tables.params[k])
                r = p[i, first : first + 3]
                p[i, first : first + 3] = length * r / max(np.linalg.norm(r), 1e-300)
    tau = dyn.inverse_dynamics(sk, p, pd, pdd, gravity=G)
    assert _rel(tau, np.array([twin.rnea(*s) for s in zip(p, pd, pdd, strict=True)])) < RTOL
    assert _rel(dyn.forward_dynamics(sk, p, pd, tau, gravity=G), pdd) < RTOL


def test_ball_kernels_match_the_numpy_reference(figure) -> None:
    name, sk, _ = figure
    p, pd, pdd = _states(sk, 3, seed=len(name) + 2)
    g = np.array([0.3, -9.0, 1.0])
    tau = dyn.inverse_dynamics(sk, p, pd, pdd, gravity=g)
    assert _rel(tau, ref.rnea_reference(sk, p, pd, pdd, g)) < RTOL
    assert _rel(dyn.mass_matrix(sk, p), ref.mass_matrix_reference(sk, p)) < RTOL
    assert _rel(dyn.forward_dynamics(sk, p, pd, tau, gravity=g),
                ref.forward_dynamics_reference(sk, p, pd, tau, g)) < 1e-9  # fmt: skip


def test_ball_rnea_derivatives_match_finite_differences(figure) -> None:
    name, sk, _ = figure
    p, pd, pdd = _states(sk, 2, seed=len(name) + 3)
    p[1, :3] = (1e-3, -2e-3, 5e-4)  # near zero: series branch (chain: the shoulder)
    g = np.array([0.3, -9.0, 1.0])
    dp, dpd = dyn.inverse_dynamics_derivatives(sk, p, pd, pdd, gravity=g)
    scale = np.abs(dp).max() + np.abs(dpd).max()
    fp = central_difference(lambda x: dyn.inverse_dynamics(sk, x, pd, pdd, gravity=g), p, 1e-4)
    fv = central_difference(lambda x: dyn.inverse_dynamics(sk, p, x, pdd, gravity=g), pd, 1e-3)
    np.testing.assert_allclose(dp, fp, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(dpd, fv, rtol=0, atol=1e-7 * scale)
    # the batch has any leading shape, and ∂τ/∂p̈ is M
    dp2, _ = dyn.inverse_dynamics_derivatives(
        sk, p.reshape(2, 1, -1), pd.reshape(2, 1, -1), pdd.reshape(2, 1, -1), gravity=g
    )
    np.testing.assert_allclose(dp2.reshape(dp.shape), dp, rtol=0, atol=1e-12 * scale)


def test_ball_energy_and_momentum_are_consistent(figure) -> None:
    """A passive figure: dE/dt = τ·ṗ = 0 along p̈ = ABA(p, ṗ, 0); the COM Jacobian is the
    derivative of the COM; the linear momentum is m ċ."""
    name, sk, _ = figure
    p, pd, _ = _states(sk, 3, seed=len(name) + 4)
    g = np.array([0.0, 0.0, -9.81])
    tau = np.zeros_like(p)
    pdd = dyn.forward_dynamics(sk, p, pd, tau, gravity=g)

    def total(t: np.ndarray) -> np.ndarray:  # E along the tangent (p + t ṗ + t²/2 p̈)
        x = p + t * pd + 0.5 * t * t * pdd
        kinetic, potential = dyn.energy(sk, x, pd + t * pdd, gravity=g)
        return (kinetic + potential)[..., None]

    rate = central_difference(total, np.zeros((1, 1)), 1e-4)[0, :, 0]
    kinetic, _ = dyn.energy(sk, p, pd, gravity=g)
    assert np.abs(rate).max() < 1e-8 * kinetic.max()
    jc = dyn.com_jacobian(sk, p)
    np.testing.assert_allclose(jc, central_difference(lambda x: dyn.center_of_mass(sk, x), p),
                               rtol=0, atol=1e-8)  # fmt: skip
    h = dyn.centroidal_momentum(sk, p, pd)
    m = dyn.total_mass(sk)
    np.testing.assert_allclose(h[:, :3], m * np.einsum("nij,nj->ni", jc, pd), atol=1e-10)


def test_ball_lagrangian_gradient_matches_finite_differences(figure) -> None:
    """The kernel the simulation's implicit steps use: ∂(T - V)/∂p at fixed ṗ."""
    from animkit.dynamics import _kernels as K
    from animkit.dynamics._model import compiled

    name, sk, _ = figure
    p, pd, _ = _states(sk, 3, seed=len(name) + 5)
    g = np.array([0.0, 0.0, -9.81])
    out = np.empty_like(p)
    K.lagrangian_gradient_kernel(p, pd, np.tile(g, (3, 1)), compiled(sk).model, out)

    def lagrangian(x: np.ndarray) -> np.ndarray:
        kinetic, potential = dyn.energy(sk, x, pd, gravity=g)
        return kinetic - potential

    np.testing.assert_allclose(out, central_difference(lagrangian, p, 1e-4), rtol=0,
                               atol=1e-7 * np.abs(out).max())  # fmt: skip


def test_a_ball_figure_simulates_and_keeps_its_energy() -> None:
    """The simulation runs a figure with exp-map balls: a passive arm swings without losing
    or gaining energy beyond the integrator's error."""
    sk = FIGURES["chain"]
    p0 = np.array([0.4, -0.2, 0.3, 0.5, 0.1, 0.2, -0.3, 0.2, 0.6, -0.1])
    g = np.array([0.0, 0.0, -9.81])
    motion = dyn.simulate(sk, p0, np.zeros(sk.dof), 0.25, dt=1e-3, gravity=g)
    p = np.asarray(motion.params)
    pd = np.asarray(motion.velocities)
    assert np.isfinite(p).all() and np.abs(p[-1] - p0).max() > 1e-2  # it moved
    kinetic, potential = dyn.energy(sk, p, pd, gravity=g)
    energy = kinetic + potential
    assert np.abs(energy - energy[0]).max() < 1e-3 * np.abs(potential).max()
