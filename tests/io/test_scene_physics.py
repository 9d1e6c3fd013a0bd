"""Scene files' physics section and secondary modifier: what plays is the simulated motion."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import animkit as ak
from animkit.cli import main
from tests.io.scene_text import problems_of, scene_of

G = 9.81


def test_a_dropped_ball_falls_by_half_g_t_squared() -> None:
    scene = scene_of(
        """
        fps: 24
        frame_range: [0, 24]
        objects:
          - {name: ball, shape: sphere, size: 0.5, transform: {position: [1, 10, -2]}}
        physics: {objects: [{name: ball, mass: 2}]}
        """
    )
    t = scene.times
    pos = scene.sample_frames()["objects/ball/position"]
    np.testing.assert_allclose(pos[:, 1], 10.0 - G * t**2 / 2, atol=1e-9)
    np.testing.assert_allclose(pos[:, [0, 2]], np.broadcast_to([1.0, -2.0], (len(t), 2)))
    # between frames too, and the keys of the file are gone from the graph editor's curves
    mid = scene.sample(np.array([0.51]))["objects/ball/position"][0, 1]
    assert abs(mid - (10.0 - G * 0.51**2 / 2)) < 2e-3
    assert "objects/ball/position" not in scene.curves


def test_a_thrown_ball_keeps_the_velocity_of_its_keys() -> None:
    scene = scene_of(
        """
        fps: 30
        frame_range: [0, 30]
        objects:
          - name: ball
            shape: sphere
            channels:
              position: {interpolation: linear, keys: [{time: 0, value: [0, 5, 0]},
                                                      {time: 1, value: [2, 5, 0]}]}
        physics: {gravity: [0, -4, 0], ground: false, objects: [{name: ball}]}
        """
    )
    t = scene.times
    pos = scene.sample_frames()["objects/ball/position"]
    np.testing.assert_allclose(pos[:, 0], 2.0 * t, atol=1e-6)
    np.testing.assert_allclose(pos[:, 1], 5.0 - 4.0 * t**2 / 2, atol=1e-6)


def test_dropped_shapes_come_to_rest_on_the_ground() -> None:
    scene = scene_of(
        """
        fps: 24
        frame_range: [0, 72]
        objects:
          - {name: ball, shape: sphere, size: 0.5, transform: {position: [0, 2, 0]}}
          - name: crate
            shape: box
            size: [1, 0.5, 1]
            transform: {position: [3, 2, 0], rotation: {euler: [20, 0, 10], degrees: true}}
        physics:
          ground: {height: 0.25, friction: 0.8}
          objects: [{name: ball}, {name: crate, mass: 3}]
        """
    )
    poses = scene.sample_frames()
    assert poses["objects/ball/position"][-1, 1] == pytest.approx(0.75, abs=1e-3)
    crate = scene.object_to_world("crate", poses)[-1]
    assert crate[1, 3] == pytest.approx(0.5, abs=2e-3)  # half its height above the ground
    assert abs(crate[1, 1]) == pytest.approx(1.0, abs=1e-3)  # lying on a face
    assert np.isfinite(poses["objects/crate/rotation"]).all()


PENDULUM = """
fps: 60
frame_range: [0, 120]
skeletons:
  - name: pendulum
    up_axis: z
    transform: {position: [0, 3, 0]}
    joints:
      - {name: pivot, type: revolute, axis: [1, 0, 0], rest: 1.2}
      - {name: bob, parent: pivot, offset: [0, 0, -1.5]}
physics:
  ground: false
  dt: 0.0005
  skeletons:
    - name: pendulum
      bodies: {pivot: {mass: 2, com: [0, 0, -1.5], inertia: [0, 0, 0]}}
"""


def test_a_simulated_pendulum_follows_the_ode_solved_by_scipy() -> None:
    scene = scene_of(PENDULUM)
    motion = scene.motion("pendulum")
    assert motion.skeleton.bodies is not None
    length = 1.5
    ref = solve_ivp(
        lambda t, y: [y[1], -G / length * np.sin(y[0])],
        (0.0, 2.0),
        [1.2, 0.0],
        t_eval=scene.times,
        rtol=1e-11,
        atol=1e-12,
    )
    np.testing.assert_allclose(motion.params[:, 0], ref.y[0], atol=2e-3)
    # in the scene's frame (y up) the bob swings below the pivot at (0, 3, 0)
    bob = scene.joint_to_world("pendulum", motion.params)[:, 1, :3, 3]
    np.testing.assert_allclose(np.linalg.norm(bob - [0.0, 3.0, 0.0], axis=1), length)
    assert (bob[:, 1] < 3.0).all()


def test_a_free_root_of_a_z_up_figure_falls_along_the_scene_s_minus_y() -> None:
    scene = scene_of(
        """
        fps: 24
        frame_range: [0, 12]
        skeletons:
          - name: body
            up_axis: z
            transform: {position: [0, 4, 0]}
            joints:
              - {name: root, type: free}
              - {name: tip, parent: root, offset: [0, 0, 0.5]}
        physics:
          skeletons: [{name: body, bodies: {root: {mass: 1, inertia: [0.1, 0.1, 0.1]}}}]
        """
    )
    params = scene.motion("body").params
    root = scene.joint_to_world("body", params)[:, 0, :3, 3]
    np.testing.assert_allclose(root[:, 1], 4.0 - G * scene.times**2 / 2, atol=1e-9)
    np.testing.assert_allclose(root[:, [0, 2]], 0.0, atol=1e-12)


def test_anthropometric_and_bone_bodies_on_a_real_capture(data_dir: Path) -> None:
    bvh = data_dir / "bvh" / "cmu_05_20_mb.bvh"
    scene = scene_of(
        f"""
        frame_range: [0, 10]
        skeletons:
          - {{name: a, bvh: {json.dumps(str(bvh))}}}
          - {{name: b, bvh: {json.dumps(str(bvh))}}}
        physics:
          skeletons:
            - {{name: a, anthropometric: {{total_mass: 80}}, simulate: false}}
            - {{name: b, bodies_from_bones: {{density: 1.0}}, simulate: false}}
        """
    )
    a = scene.skeletons["a"].skeleton
    assert a.bodies.total_mass == pytest.approx(80.0)
    assert scene.skeletons["b"].skeleton.bodies.total_mass > 0
    # not simulated: the file's motion plays as before
    np.testing.assert_array_equal(scene.motion("a").params, scene.motion("b").params)


CHAIN = """
fps: 30
frame_range: [0, 60]
skeletons:
  - name: tail
    joints:
      - {{name: root, type: prismatic, axis: [1, 0, 0]}}
      - {{name: t1, type: revolute, axis: [0, 0, 1], parent: root, offset: [0, 0, 0]}}
      - {{name: t2, type: revolute, axis: [0, 0, 1], parent: t1, offset: [0, -0.3, 0]}}
      - {{name: end, parent: t2, offset: [0, -0.3, 0]}}
    channels:
      root.offset: {{keys: [{{time: 0, value: 0}}, {{time: {stop}, value: {move}}}]}}
    modifiers:
      - secondary: {{joints: [t1, t2], stiffness: 5, damping: 0.2}}
"""


def test_secondary_chain_is_still_under_a_static_primary() -> None:
    scene = scene_of(CHAIN.format(stop=1, move=0))
    params = scene.motion("tail").params
    np.testing.assert_allclose(params[:, 1:], 0.0, atol=1e-9)


def test_secondary_chain_lags_behind_a_moving_primary_and_follows_through() -> None:
    scene = scene_of(CHAIN.format(stop=1, move=1.0))
    params = scene.motion("tail").params
    sk = scene.skeletons["tail"].skeleton
    assert sk.bodies is not None  # capsules along the bones, none being given
    # the keyed root still moves as keyed; the chain swings off its rest (0)
    np.testing.assert_allclose(params[30:, 0], 1.0)
    swing = np.abs(params[:, 1])
    assert swing[1:30].max() > 1e-2
    assert swing[31:].max() > 1e-2  # follow-through after the primary stops
    assert "skeletons/tail/t1.rz" in scene.skeletons["tail"].paths.values()


def test_bad_physics_sections_are_refused_with_located_problems() -> None:
    problems = problems_of(
        """
        fps: 24
        frame_range: [0, 24]
        objects:
          - {name: ball, shape: sphere, size: 0.5}
          - {name: floor, shape: plane}
        skeletons:
          - name: arm
            joints:
              - {name: pivot, type: revolute, axis: [0, 0, 1]}
              - {name: hand, parent: pivot, offset: [0, -1, 0]}
        physics:
          objects: [{name: bal}, {name: floor}]
          skeletons:
            - name: arm
              bodies: {pivot: {mass: 1, inertia: [1, 0.1, 0.1]}, hnd: {mass: 1}}
            - name: leg
        """
    )
    assert any(p.startswith("<scene>:13: physics.objects[0].name: unknown object 'bal'") and
               "did you mean 'ball'" in p for p in problems)  # fmt: skip
    assert any(":13: physics.objects[1].name: object 'floor' is a plane" in p for p in problems)
    assert any(":16: physics.skeletons[0].bodies.pivot: inertia:" in p and "triangle" in p
               for p in problems)  # fmt: skip
    assert any(":16: physics.skeletons[0].bodies.hnd: unknown joint 'hnd'" in p for p in problems)
    assert any(":17: physics.skeletons[1].name: unknown skeleton 'leg'" in p for p in problems)


@pytest.mark.parametrize(
    ("section", "where", "expected"),
    [
        ("physics: {ground: {friction: -1}}", "physics.ground.friction", "at least 0"),
        ("physics: {gravity: [0, -9.81]}", "physics.gravity", "3"),
        ("physics: {skeletons: [{name: arm, anthropometric: {total_mass: 0}}]}",
         "physics.skeletons[0].anthropometric.total_mass", "greater than 0"),
        ("physics: {skeletons: [{name: arm}]}", "physics.skeletons[0]", "no bodies"),
        ("physics: {skeletons: [{name: arm, bodies: {pivot: {mass: 1}}, contacts: [hnd]}]}",
         "physics.skeletons[0].contacts[0]", "unknown joint 'hnd'"),
        ("physics: {dt: 0}", "physics.dt", "greater than 0"),
        ("physics: {objects: [{name: ball, mass: -2}]}", "physics.objects[0].mass", "greater"),
        ("physics: {objects: [{name: ball}, {name: ball}]}", "physics.objects[1].name",
         "object 'ball' appears twice (also physics.objects[0])"),
        ("physics: {skeletons: [{name: arm, bodies: {pivot: {mass: 1}}}, {name: arm}]}",
         "physics.skeletons[1].name", "skeleton 'arm' appears twice (also physics.skeletons[0])"),
    ],
)  # fmt: skip
def test_each_bad_field_is_named(section: str, where: str, expected: str) -> None:
    text = f"""
fps: 24
frame_range: [0, 24]
objects: [{{name: ball, shape: sphere}}]
skeletons:
  - name: arm
    joints:
      - {{name: pivot, type: revolute, axis: [0, 0, 1]}}
      - {{name: hand, parent: pivot, offset: [0, -1, 0]}}
{section}
"""
    problems = problems_of(text)
    assert any(f":10: {where}" in p and expected in p for p in problems), problems


def test_bad_secondary_modifiers_are_located() -> None:
    problems = problems_of(CHAIN.format(stop=1, move=1).replace("[t1, t2]", "[t1, t3]"))
    assert any(":14: skeletons[0].modifiers[0].secondary.joints[1]: unknown joint 't3'" in p
               for p in problems), problems  # fmt: skip
    problems = problems_of(CHAIN.format(stop=1, move=1).replace("stiffness: 5", "stiffness: -5"))
    assert any("skeletons[0].modifiers[0].secondary.stiffness" in p for p in problems), problems


def test_the_cli_shows_the_simulated_motion_and_the_schema(tmp_path: Path, capsys) -> None:
    scene = tmp_path / "pendulum.yaml"
    scene.write_text(PENDULUM)
    out = tmp_path / "pendulum.glb"
    assert main(["convert", str(scene), str(out)]) == 0
    back = ak.io.load_gltf(out)
    expected = scene_of(PENDULUM).motion("pendulum")
    drawn = scene_of(PENDULUM).joint_to_world("pendulum", expected.params)[:, 1, :3, 3]
    assert np.ptp(drawn[:, 2]) > 1.0  # the bob swings: the simulated motion was exported
    assert back is not None and out.stat().st_size > 0
    capsys.readouterr()
    assert main(["info", str(scene)]) == 0
    info = capsys.readouterr().out
    assert (
        "simulated (physics): pendulum" in info and "bodies of pendulum: 1, total mass 2 kg" in info
    )
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"physics", "spacetime"} <= set(schema["properties"])
    text = json.dumps(schema)
    assert "bodies_from_bones" in text and "secondary" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(PENDULUM.replace("mass: 2", "mass: -2"))
    assert main(["render", str(bad), "-o", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.yaml:16: physics.skeletons[0].bodies.pivot.mass" in err
    assert "Traceback" not in err and not (tmp_path / "x.gif").exists()


@settings(max_examples=12, deadline=None)
@given(
    height=st.floats(2.0, 50.0),
    gravity=st.floats(0.5, 30.0),
    fps=st.sampled_from([12, 24, 30, 60]),
    mass=st.floats(0.01, 100.0),
)
def test_free_fall_is_exact_for_any_height_gravity_rate_and_mass(
    height: float, gravity: float, fps: int, mass: float
) -> None:
    scene = scene_of(
        f"""
        fps: {fps}
        frame_range: [0, {fps // 2}]
        objects: [{{name: box, shape: box, size: 0.2, transform: {{position: [0, {height!r}, 0]}}}}]
        physics: {{gravity: {gravity!r}, objects: [{{name: box, mass: {mass!r}}}]}}
        """
    )
    t = scene.times
    expected = height - gravity * t**2 / 2
    y = scene.sample_frames()["objects/box/position"][:, 1]
    landed = expected < 0.1 + 0.05  # within reach of the ground
    np.testing.assert_allclose(y[~landed], expected[~landed], atol=1e-9 * max(1.0, height))
    assert (y > 0.1 - 1e-3).all()  # never through the ground


def test_the_rendered_ball_falls(tmp_path: Path) -> None:
    from animkit.render import render_frames
    from animkit.render.scene import scene_frames

    scene = scene_of(
        """
        fps: 24
        frame_range: [0, 12]
        camera: {position: [0, 5, 14], look_at: [0, 5, 0], fov: 40}
        render: {size: [96, 128], ground: false, background: "#000000"}
        objects:
          - {name: ball, shape: sphere, size: 0.6, color: white, transform: {position: [0, 9, 0]}}
        physics: {ground: false, objects: [{name: ball}]}
        """
    )
    drawables, camera, options = scene_frames(scene, np.array([0.0, 0.5]))
    rows = []
    for image in render_frames(list(drawables), camera, (96, 128), **options):
        lit = np.asarray(image).astype(int).sum(-1) > 300
        rows.append(np.nonzero(lit)[0].mean())
    assert rows[1] > rows[0] + 10  # 0.5 s later it is g/8 = 1.2 lower in the picture


def test_restitution_returns_e_squared_of_the_drop_height() -> None:
    scene = scene_of(
        """
        fps: 120
        frame_range: [0, 160]
        objects: [{name: ball, shape: sphere, size: 0.5, transform: {position: [0, 2.5, 0]}}]
        physics:
          dt: 0.001
          ground: {height: 0, restitution: 0.5, friction: 0}
          objects: [{name: ball}]
        """
    )
    y = scene.sample_frames()["objects/ball/position"][:, 1]
    bounced = np.argmax(np.diff(y) > 0)  # the first frame going up again
    rebound = y[bounced:].max() - 0.5
    assert rebound == pytest.approx(0.25 * 2.0, rel=0.03)  # h' = e^2 h
    assert y.min() > 0.5 - 0.01  # hardly into the ground
