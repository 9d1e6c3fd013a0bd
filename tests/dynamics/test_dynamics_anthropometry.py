"""Anthropometric bodies (de Leva 1996) on the real BVH files, and capsule bodies checked
against a numerical integration of the capsule."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import animkit as ak
import animkit.dynamics as dyn
from animkit.dynamics.anthropometry import DE_LEVA_MALE, _capsule, segment_of
from animkit.errors import InputError

FILES = ["cmu_05_20_mb.bvh", "cmu_94_01.bvh", "freemocap_lafan1skel_bvhtools_test.bvh"]


@pytest.fixture(scope="module", params=FILES)
def motion(request: pytest.FixtureRequest, data_dir: Path) -> ak.Motion:
    return ak.io.load_bvh(data_dir / "bvh" / request.param)


def test_de_leva_fractions_sum_to_one() -> None:
    paired = {"head", "trunk"}
    total = sum(f * (1 if s in paired else 2) for s, (f, _, _) in DE_LEVA_MALE.items())
    assert total == pytest.approx(1.0, abs=1e-12)


def test_anthropometric_masses_follow_the_table(motion: ak.Motion) -> None:
    sk = motion.skeleton
    bodies = dyn.anthropometric(sk, total_mass=70.0)
    assert bodies.total_mass == pytest.approx(70.0, rel=1e-12)
    segments = segment_of(sk)
    for seg, (fraction, _, _) in DE_LEVA_MALE.items():
        got = sum(b.mass for name, b in bodies.items() if segments[sk.names.index(name)] == seg)
        sides = 1 if seg in ("head", "trunk") else 2
        assert got == pytest.approx(sides * fraction * 70.0, rel=1e-12), seg
    # every thigh, shank and upper arm is found (two of each) and every moving joint has mass
    for seg in ("thigh", "shank", "upper_arm", "forearm"):
        assert segments.count(seg) == 2, seg
    moving = {
        sk.names[j]
        for j in range(sk.num_joints)
        if sk.param_slice(j).stop > sk.param_slice(j).start
    }
    assert moving <= set(bodies)


def test_anthropometric_centre_of_mass_sits_above_the_hips(motion: ak.Motion) -> None:
    """In the captured standing figure (frame 0), along the line from the toes to the head
    joint, the centre of mass lies at about 0.6 (0.55 to 0.57 of stature, the head joint
    being about nine tenths of it up)."""
    sk = motion.skeleton.with_bodies(dyn.anthropometric(motion.skeleton))
    p = motion.params[0]
    points = sk.fk(p)[:, :3, 3]
    names = [n.lower() for n in sk.names]
    feet = [i for i, n in enumerate(names) if "toe" in n and not n.endswith("_end")]
    base = points[feet].mean(axis=0)
    axis = points[names.index("head")] - base
    t = (dyn.center_of_mass(sk, p) - base) @ axis / (axis @ axis)
    assert 0.58 < t < 0.7


def test_anthropometric_figure_has_a_positive_definite_mass_matrix(motion: ak.Motion) -> None:
    sk = motion.skeleton.with_bodies(dyn.anthropometric(motion.skeleton, total_mass=80.0))
    m = dyn.mass_matrix(sk, motion.params[::200][:6])
    assert np.all(np.linalg.eigvalsh(m)[..., 0] > 0)


def test_anthropometric_refuses_what_it_cannot_match() -> None:
    sk = ak.skeleton.SkeletonBuilder().add("a", ak.skeleton.Revolute((0, 0, 1))).build()
    with pytest.raises(InputError, match="no joint of the figure matches segment"):
        dyn.anthropometric(sk)
    with pytest.raises(InputError, match="total_mass"):
        dyn.anthropometric(sk, total_mass=-1.0)


def test_capsule_inertia_matches_numerical_integration() -> None:
    density, length, radius = 2.0, 1.3, 0.4
    mass, axial, perp = _capsule(density, length, radius)
    # midpoint rule on a fine grid over the capsule (axis z, centred at the origin)
    n = 160
    half = length / 2 + radius
    xs = (np.arange(n) + 0.5) / n * 2 * radius - radius
    zs = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * half - half
    x, y, z = np.meshgrid(xs, xs, zs, indexing="ij")
    dz = np.clip(np.abs(z) - length / 2, 0, None)
    inside = x**2 + y**2 + dz**2 <= radius**2
    cell = (2 * radius / n) ** 2 * (2 * half / (2 * n)) * density
    assert mass == pytest.approx(inside.sum() * cell, rel=2e-3)
    assert mass == pytest.approx(
        density * (math.pi * radius**2 * length + 4 / 3 * math.pi * radius**3)
    )
    assert axial == pytest.approx(((x**2 + y**2) * inside).sum() * cell, rel=5e-3)
    assert perp == pytest.approx(((x**2 + z**2) * inside).sum() * cell, rel=5e-3)


def test_bodies_from_bones(motion: ak.Motion) -> None:
    sk = motion.skeleton
    bodies = dyn.bodies_from_bones(sk, density=1e-3)
    with_bodies = sk.with_bodies(bodies)
    assert np.all(np.linalg.eigvalsh(dyn.mass_matrix(with_bodies, motion.params[:2]))[..., 0] > 0)
    doubled = dyn.bodies_from_bones(sk, density=2e-3)
    assert doubled.total_mass == pytest.approx(2 * bodies.total_mass, rel=1e-12)
    with pytest.raises(InputError, match="density"):
        dyn.bodies_from_bones(sk, density=0.0)
