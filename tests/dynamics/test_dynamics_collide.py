"""Contact between simulated bodies: spheres on free roots of one skeleton, one contact law
with the ground's (restitution, friction, no penetration beyond the tolerance)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

import animkit as ak
from animkit import dynamics as dyn
from animkit.dynamics.collide import ContactRows, SpherePairs, closest_points
from animkit.errors import InputError
from animkit.skeleton import Free, SkeletonBuilder

RADIUS = 0.5


def two_balls(mass_b: float = 1.0) -> ak.Skeleton:
    """Two free solid balls of radius 0.5 as the roots of one skeleton (12 parameters:
    a.tx a.ty a.tz, its ZYX angles, then b's)."""
    sk = SkeletonBuilder().add("a", Free("ZYX")).add("b", Free("ZYX")).build()
    bodies = {
        name: dyn.Body(m, (0.0, 0.0, 0.0), np.eye(3) * 0.4 * m * RADIUS**2)
        for name, m in (("a", 1.0), ("b", mass_b))
    }
    return sk.with_bodies(dyn.Bodies(bodies))


def collide(e: float, dt: float, vb: float = 0.0, mass_b: float = 1.0, offset: float = 0.0,
            friction: float = 0.0) -> tuple[ak.Skeleton, dyn.SimulatedMotion]:  # fmt: skip
    """a at x = -1 moving +x at 1, b at x = 1 (and y = ``offset``) moving at ``vb``."""
    sk = two_balls(mass_b)
    p0, pd0 = np.zeros(12), np.zeros(12)
    p0[0], p0[6], p0[7] = -1.0, 1.0, offset
    pd0[0], pd0[6] = 1.0, vb
    contact = dyn.Spheres([("a", RADIUS), ("b", RADIUS)], friction=friction, restitution=e)
    motion = dyn.simulate(sk, p0, pd0, 2.0, dt=dt, gravity=np.zeros(3), contacts=contact)
    return sk, motion


def centres(sk: ak.Skeleton, motion: dyn.SimulatedMotion) -> np.ndarray:
    return sk.fk(motion.params)[:, :, :3, 3]  # (F, 2, 3)


def linear_momentum(motion: dyn.SimulatedMotion, mass_b: float = 1.0) -> np.ndarray:
    v = motion.velocities
    return v[:, 0:3] + mass_b * v[:, 6:9]  # the translations are world coordinates


@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_a_head_on_collision_conserves_linear_momentum(e: float) -> None:
    _, motion = collide(e, 1e-2, vb=-0.3, mass_b=2.0)
    p = linear_momentum(motion, 2.0)
    np.testing.assert_allclose(p, np.broadcast_to(p[0], p.shape), atol=1e-9)
    # and they did meet: a no longer moves at its start velocity
    assert abs(motion.velocities[-1, 0] - 1.0) > 0.1


@settings(max_examples=12)
@given(st.floats(0.0, 1.0), st.floats(0.2, 5.0), st.floats(-2.0, 0.4))
def test_a_head_on_collision_follows_newton_s_law_of_restitution(
    e: float, mass_b: float, vb: float
) -> None:
    """After the impact: m_a v_a' + m_b v_b' = m_a v_a + m_b v_b and
    v_b' - v_a' = e (v_a - v_b), with v_a = 1."""
    _, motion = collide(e, 1e-2, vb=vb, mass_b=mass_b)
    total = 1.0 + mass_b
    before = 1.0 + mass_b * vb
    expected = [(before - mass_b * e * (1.0 - vb)) / total, (before + e * (1.0 - vb)) / total]
    np.testing.assert_allclose(motion.velocities[-1, [0, 6]], expected, atol=1e-9)


def test_restitution_one_exchanges_the_velocities_of_equal_balls() -> None:
    for dt in (1e-2, 1e-3):
        _, motion = collide(1.0, dt, vb=-0.25)
        v = motion.velocities
        np.testing.assert_allclose(v[-1, [0, 6]], [-0.25, 1.0], atol=1e-9)
        ke = 0.5 * (v[:, :3] ** 2).sum(axis=1) + 0.5 * (v[:, 6:9] ** 2).sum(axis=1)
        assert abs(ke[-1] - ke[0]) <= 1e-6 * ke[0]


def test_restitution_zero_makes_them_move_together() -> None:
    _, motion = collide(0.0, 1e-2, vb=-0.5, mass_b=3.0)
    v = motion.velocities[-1]
    common = (1.0 - 0.5 * 3.0) / 4.0  # the velocity of their centre of mass
    np.testing.assert_allclose([v[0], v[6]], [common, common], atol=1e-9)


@pytest.mark.parametrize("e", [0.0, 1.0])
def test_no_interpenetration_beyond_the_tolerance_at_any_frame(e: float) -> None:
    sk, motion = collide(e, 1e-2, vb=-2.0)
    x = centres(sk, motion)
    gap = np.linalg.norm(x[:, 1] - x[:, 0], axis=1) - 2 * RADIUS
    assert gap.min() > -1e-6
    assert gap.min() < 0.1  # they came close: a collision happened


def test_a_glancing_impact_with_friction_spins_them_and_keeps_momentum() -> None:
    sk, motion = collide(0.5, 1e-2, offset=0.6, friction=0.5)
    p = linear_momentum(motion)
    np.testing.assert_allclose(p, np.broadcast_to(p[0], p.shape), atol=1e-9)
    v = motion.velocities[-1]
    assert v[7] > 0.05 and v[1] < -0.05  # deflected apart across the line of centres
    w = sk.jacobian(motion.params[-1], "a")[3:] @ v
    assert np.linalg.norm(w) > 0.01  # friction at the surface set a spinning
    x = centres(sk, motion)
    assert (np.linalg.norm(x[:, 1] - x[:, 0], axis=1) - 2 * RADIUS).min() > -1e-6


def test_a_ball_dropped_on_a_resting_ball_bounces_off_it() -> None:
    sk = two_balls()
    p0, pd0 = np.zeros(12), np.zeros(12)
    p0[1], p0[7] = 0.5, 2.5  # a rests on the ground, b drops onto it
    contacts = [
        dyn.Ground(height=0.5, friction=0.5, points=["a"]),
        dyn.Ground(height=0.5, friction=0.5, points=["b"]),
        dyn.Spheres([("a", RADIUS), ("b", RADIUS)], friction=0.5, restitution=0.8),
    ]
    motion = dyn.simulate(sk, p0, pd0, 1.5, dt=1 / 240, contacts=contacts)
    y = motion.params[:, 7]
    assert y.min() > 1.5 - 1e-3  # never through the lower ball
    low = int(np.argmin(y))
    assert y[low:].max() > 1.5 + 0.3  # up again after the impact
    assert abs(motion.params[:, 1] - 0.5).max() < 1e-3  # the lower ball held by the ground


def test_spheres_on_one_joint_do_not_touch_each_other() -> None:
    sk = two_balls()
    p0 = np.zeros(12)
    p0[6] = 3.0
    contact = dyn.Spheres([("a", 0.5), ("a", 0.5, (0.2, 0, 0)), ("b", 0.5)])
    motion = dyn.simulate(sk, p0, np.zeros(12), 0.1, dt=1e-2, gravity=np.zeros(3),
                          contacts=contact)  # fmt: skip
    np.testing.assert_array_equal(motion.params, np.broadcast_to(p0, motion.params.shape))


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({"spheres": [("a", -1.0)]}, "Spheres.spheres[0]"),
        ({"spheres": [("a", 1.0, (0, 0))]}, "Spheres.spheres[0]"),
        ({"spheres": [], "friction": -1.0}, "Spheres.friction"),
        ({"spheres": [], "restitution": 2.0}, "Spheres.restitution"),
    ],
)
def test_bad_spheres_are_refused(kwargs: dict, expected: str) -> None:
    with pytest.raises(InputError, match=expected.replace("[", r"\[").replace("]", r"\]")):
        dyn.Spheres(**kwargs)


def test_an_unknown_contact_is_refused() -> None:
    sk = two_balls()
    with pytest.raises(InputError, match="expected a Ground or Spheres"):
        dyn.simulate(sk, np.zeros(12), np.zeros(12), 0.1, contacts=[3])  # type: ignore[list-item]


def point_segment_distance(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    length2 = (b - a) @ (b - a)
    t = np.clip((x - a) @ (b - a) / length2, 0.0, 1.0) if length2 > 1e-24 else 0.0
    return float(np.linalg.norm(x - (a + t * (b - a))))


@settings(max_examples=60)
@given(
    st.lists(st.floats(-2, 2, allow_nan=False), min_size=12, max_size=12),
    st.sampled_from(["segments", "point_a", "point_b"]),
)
def test_closest_points_of_two_segments_match_a_bounded_minimization(
    xs: list[float], case: str
) -> None:
    a0, a1, b0, b1 = np.array(xs).reshape(4, 3)
    if case == "point_a":
        a1 = a0.copy()
    if case == "point_b":
        b1 = b0.copy()
    ca, cb = closest_points(a0, a1, b0, b1)

    def dist2(st_: np.ndarray) -> float:
        d = a0 + st_[0] * (a1 - a0) - b0 - st_[1] * (b1 - b0)
        return float(d @ d)

    best = min(
        minimize(dist2, x0, bounds=[(0, 1), (0, 1)], method="L-BFGS-B", tol=1e-14).fun
        for x0 in ([0.5, 0.5], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0])
    )
    got = float(np.linalg.norm(cb - ca))
    assert got <= np.sqrt(best) + 1e-7
    assert got >= np.sqrt(best) - 1e-7 or np.sqrt(best) < 1e-6  # the minimum, not below it
    # the points lie on their segments
    assert point_segment_distance(ca, a0, a1) < 1e-9
    assert point_segment_distance(cb, b0, b1) < 1e-9


def test_a_ball_striking_the_end_of_a_capsule_spins_it_and_never_enters_it() -> None:
    """A capsule (half length 1, radius 0.2) lies along x; a ball (radius 0.3) comes down
    at x = 0.8, inside the capsule's bounding sphere but off its centre: it touches the
    capsule's surface, not the bounding sphere, and sets the capsule turning about z."""
    sk = SkeletonBuilder().add("rod", Free("ZYX")).add("ball", Free("ZYX")).build()
    rod_inertia = np.diag([0.01, 0.35, 0.35])
    sk = sk.with_bodies(dyn.Bodies({
        "rod": dyn.Body(1.0, (0, 0, 0), rod_inertia),
        "ball": dyn.Body(0.5, (0, 0, 0), np.eye(3) * 0.4 * 0.5 * 0.09),
    }))  # fmt: skip
    p0, pd0 = np.zeros(12), np.zeros(12)
    p0[6], p0[7] = 0.8, 1.0
    pd0[7] = -2.0
    contact = dyn.Spheres(
        [("rod", 0.2, (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0)), ("ball", 0.3)], friction=0.0,
        restitution=1.0,
    )  # fmt: skip
    motion = dyn.simulate(sk, p0, pd0, 1.0, dt=1e-3, gravity=np.zeros(3), contacts=contact)
    frames = sk.fk(motion.params)
    ends = np.einsum("fab,eb->fea", frames[:, 0, :3, :3], [[-1.0, 0, 0], [1.0, 0, 0]])
    ends += frames[:, 0, None, :3, 3]
    gap = [point_segment_distance(x, a, b) - 0.5
           for x, (a, b) in zip(frames[:, 1, :3, 3], ends, strict=True)]  # fmt: skip
    assert min(gap) > -1e-6 and min(gap) < 1e-2  # touched, never entered
    v = motion.velocities
    momentum = v[:, 0:3] + 0.5 * v[:, 6:9]
    np.testing.assert_allclose(momentum, np.broadcast_to(momentum[0], momentum.shape), atol=1e-9)
    spin = sk.jacobian(motion.params[-1], "rod")[3:] @ v[-1]
    assert spin[2] < -0.5  # struck down at +x: the rod turns clockwise about z
    assert v[-1, 7] > -2.0 + 0.5  # the ball was slowed or thrown back


def _pile(n_joints: int, rng: np.random.Generator) -> tuple[ak.Skeleton, dyn.Spheres, np.ndarray]:
    """Free bodies in a 2 m box, three shapes each (spheres and capsules)."""
    b = SkeletonBuilder()
    for i in range(n_joints):
        b.add(f"j{i}", Free("ZYX"))
    sk = b.build()
    shapes: list = []
    for i in range(n_joints):
        shapes.append((f"j{i}", 0.1))
        shapes.append((f"j{i}", 0.05, (0.1, 0.0, 0.0)))
        shapes.append((f"j{i}", 0.04, (0.0, -0.1, 0.0), (0.0, 0.1, 0.05)))
    p = np.zeros(sk.dof)
    for i in range(n_joints):
        p[6 * i : 6 * i + 3] = rng.uniform(0.0, 2.0, 3)
        p[6 * i + 3 : 6 * i + 6] = rng.uniform(-3.0, 3.0, 3)
    return sk, dyn.Spheres(shapes, friction=0.4), p


def test_the_broad_phase_finds_every_pair_within_the_margin(rng: np.random.Generator) -> None:
    """120 shapes on 40 bodies: the k-d tree's pairs are, in order, those of all pairs
    (on different joints) whose gap is within the margin, and perhaps some more."""
    sk, spheres, p = _pile(40, rng)
    pairs = SpherePairs(sk, spheres)
    _, x = pairs.world(sk, p)
    for margin in (0.0, 0.05, 0.3):
        near = pairs.near(x, margin)
        assert near == sorted(near) and set(near) <= set(pairs.pairs)
        within = {(a, b) for a, b in pairs.pairs if pairs.gap(x, a, b)[0] <= margin}
        assert within <= set(near) and len(within) > 5
        assert len(near) < 0.5 * len(pairs.pairs)  # and it is a broad phase


def test_the_broad_phase_gives_the_rows_of_all_pairs(rng: np.random.Generator) -> None:
    sk, spheres, p = _pile(40, rng)
    pd = rng.normal(size=sk.dof)
    broad, every = SpherePairs(sk, spheres), SpherePairs(sk, spheres)
    every.near = lambda x, margin: every.pairs  # type: ignore[method-assign]
    rows = []
    for pairs in (broad, every):
        out = ContactRows()
        pairs.rows(sk, p, pd, 1 / 240, out)
        rows.append((np.array(out.rows), *out.arrays()))
        assert len(out.rows) > 0
    for a, b in zip(*rows, strict=True):
        np.testing.assert_array_equal(a, b)
    corrections = []
    for pairs in (broad, every):
        found: tuple[list, list] = ([], [])
        pairs.corrections(sk, p + 0.01 * pd, p, 1e-6, 1e-2, *found)
        corrections.append(found)
    assert corrections[0][1] and corrections[0][1] == corrections[1][1]
    np.testing.assert_array_equal(np.array(corrections[0][0]), np.array(corrections[1][0]))


def test_a_falling_pile_is_the_same_with_all_pairs(monkeypatch, rng) -> None:
    sk, spheres, p = _pile(6, rng)
    p[1::6] += 1.0  # above the ground
    sk = sk.with_bodies(dyn.Bodies({
        f"j{i}": dyn.Body(1.0, (0, 0, 0), np.eye(3) * 0.01) for i in range(6)
    }))  # fmt: skip
    floor = dyn.Ground(friction=0.5)
    run = lambda: dyn.simulate(sk, p, np.zeros(sk.dof), 0.5, contacts=[floor, spheres])  # noqa: E731
    broad = run().params
    monkeypatch.setattr(SpherePairs, "near", lambda self, x, margin: self.pairs)
    every = run().params
    np.testing.assert_array_equal(broad, every)
