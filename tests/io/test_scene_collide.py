"""Scene files' simulated objects collide with each other; a single one moves as before."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animkit import dynamics as dyn
from animkit.skeleton import Free, SkeletonBuilder
from tests.io.scene_text import scene_of


def test_a_ball_dropped_on_a_resting_ball_bounces_off_it() -> None:
    scene = scene_of(
        """
        fps: 120
        frame_range: [0, 180]
        objects:
          - {name: low, shape: sphere, size: 0.5, transform: {position: [0, 0.5, 0]}}
          - {name: high, shape: sphere, size: 0.5, transform: {position: [0, 3, 0]}}
        physics:
          dt: 0.002
          ground: {height: 0, restitution: 0.8, friction: 0.3}
          objects: [{name: low}, {name: high}]
        """
    )
    poses = scene.sample_frames()
    low, high = poses["objects/low/position"], poses["objects/high/position"]
    gap = np.linalg.norm(high - low, axis=1) - 1.0
    assert gap.min() > -1e-3  # never through each other (it fell through before)
    assert gap.min() < 0.05  # they met
    assert high[:, 1].min() > 1.5 - 1e-3  # stopped on top of the lower ball ...
    hit = int(np.argmax(np.diff(high[:, 1]) > 0))  # the first frame going up again
    assert high[hit, 1] < 1.5 + 0.05
    assert high[hit:, 1].max() > 1.5 + 0.4  # ... and thrown back up
    assert low[:, 1].min() > 0.5 - 1e-2  # the lower ball held by the ground


def test_objects_far_apart_fall_as_each_would_alone() -> None:
    text = """
        fps: 24
        frame_range: [0, 24]
        objects:
          - {name: a, shape: sphere, size: 0.5, transform: {position: [0, 5, 0]}}
          - {name: b, shape: box, size: 0.4, transform: {position: [4, 8, 0]}}
        physics: {ground: false, objects: [{name: a}, {name: b, mass: 2}]}
        """
    t = scene_of(text).times
    poses = scene_of(text).sample_frames()
    np.testing.assert_allclose(poses["objects/a/position"][:, 1], 5 - 9.81 * t**2 / 2, atol=1e-9)
    np.testing.assert_allclose(poses["objects/b/position"][:, 1], 8 - 9.81 * t**2 / 2, atol=1e-9)


def test_a_single_tumbling_box_moves_as_the_one_body_simulation() -> None:
    """One simulated object is simulated alone, as before: the scene's frames are those of
    dyn.simulate on a one-joint free figure with the box's mass, inertia and corners."""
    scene = scene_of(
        """
        fps: 24
        frame_range: [0, 48]
        objects:
          - name: crate
            shape: box
            size: [1, 0.5, 1]
            transform: {position: [0, 2, 0], rotation: {euler: [20, 0, 10], degrees: true}}
        physics:
          ground: {height: 0.25, friction: 0.8}
          objects: [{name: crate, mass: 3}]
        """
    )
    poses = scene.sample_frames()
    frames = scene.object_to_world("crate", poses)
    size, mass = np.array([1.0, 0.5, 1.0]), 3.0
    a, b, c = size
    inertia = mass * np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
    sk = (
        SkeletonBuilder()
        .add("crate", Free("ZYX"))
        .build()
        .with_bodies(dyn.Bodies({"crate": dyn.Body(mass, (0, 0, 0), inertia)}))
    )
    p0 = np.zeros(6)
    p0[:3] = frames[0, :3, 3]
    p0[3:] = Rotation.from_matrix(frames[0, :3, :3]).as_euler("ZYX")
    np.testing.assert_allclose(sk.fk(p0)[0], frames[0], atol=1e-12)
    corners = [tuple(0.5 * size * (x, y, z)) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    ground = dyn.Ground(height=0.25, friction=0.8, points=[("crate", q) for q in corners],
                        up=(0.0, 1.0, 0.0))  # fmt: skip
    motion = dyn.simulate(sk, p0, np.zeros(6), 2.0, dt=1 / 24, substeps=scene_substeps(),
                          contacts=ground, gravity=(0.0, -9.81, 0.0))  # fmt: skip
    np.testing.assert_allclose(sk.fk(motion.params)[:, 0], frames, atol=1e-12)
    assert frames[-1, 1, 3] == pytest.approx(0.5, abs=2e-3)  # it landed


def scene_substeps() -> int:
    """The scene's default steps per frame at 24 frames/s (dt 1/240 s unless given)."""
    from animkit.io.scenefile.schema_physics import PhysicsSpec

    return int(np.ceil(1.0 / 24 / PhysicsSpec.model_validate({}).dt - 1e-9))


def test_a_ball_meets_the_shoulder_of_a_standing_capsule_not_its_bounding_sphere() -> None:
    """A capsule (radius 0.2, length 1) stands on the ground, its segment from y = 0.2 to
    1.2; a ball of radius 0.25 falls at x = 0.4 beside its axis. It falls freely until it
    touches the capsule's top half ball, at y = 1.2 + sqrt(0.45² - 0.4²) (its bounding
    sphere, radius 0.7 about y = 0.7, would stop it at 0.7 + sqrt(0.95² - 0.4²)), and never
    enters the capsule."""
    scene = scene_of(
        """
        fps: 240
        frame_range: [0, 120]
        objects:
          - {name: post, shape: capsule, size: [0.2, 1.0], transform: {position: [0, 0.7, 0]}}
          - {name: ball, shape: sphere, size: 0.25, transform: {position: [0.4, 2.5, 0]}}
        physics:
          dt: 0.001
          ground: {height: 0, restitution: 0.0, friction: 0.8}
          objects: [{name: post, mass: 20}, {name: ball, mass: 0.2}]
        """
    )
    poses = scene.sample_frames()
    ball = poses["objects/ball/position"]
    free = 2.5 - 9.81 * scene.times**2 / 2
    met = int(np.argmax(np.abs(ball[:, 1] - free) > 1e-6))
    touch = 1.2 + np.sqrt(0.45**2 - 0.4**2)
    assert met > 0 and touch - 1e-3 < ball[met - 1, 1] and ball[met, 1] < touch + 0.03
    post = scene.object_to_world("post", poses)
    axis = post[:, :3, 1] * 0.5
    for x, c, a in zip(ball, post[:, :3, 3], axis, strict=True):
        t = np.clip((x - c) @ a / (a @ a), -1.0, 1.0)
        assert np.linalg.norm(x - c - t * a) > 0.45 - 1e-3
