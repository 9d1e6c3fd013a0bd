"""The lamp hop: IK keeps the base planted, the principles of animation do what they say,
and the video is real."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animkit.demos import luxo
from animkit.demos.luxo import DURATION, EVENTS, luxo_hop, write_luxo

FPS = 24.0


@pytest.fixture(scope="module")
def hop() -> luxo.LuxoHop:
    return luxo_hop(FPS)


def frames_between(hop: luxo.LuxoHop, a: float, b: float) -> np.ndarray:
    return np.nonzero((hop.times >= a - 1e-9) & (hop.times <= b + 1e-9))[0]


def test_ik_meets_both_targets_at_every_frame(hop, reference_fk):
    assert hop.times.shape == (int(DURATION * FPS) + 1,)
    assert hop.ik.converged.all()
    assert hop.ik.position_error.max() < 1e-6
    assert hop.ik.orientation_error.max() < 1e-6
    # checked again with an FK composed independently (SciPy rotations)
    x = reference_fk(hop.skeleton, hop.motion.params)
    head, foot = hop.skeleton.joint_index("head"), hop.skeleton.joint_index("foot")
    np.testing.assert_allclose(x[:, head], hop.head_target, atol=1e-6)
    np.testing.assert_allclose(x[:, foot], hop.foot_target, atol=1e-6)
    sk = hop.skeleton
    assert (hop.motion.params >= sk.lower - 1e-12).all()
    assert (hop.motion.params <= sk.upper + 1e-12).all()


def test_base_stays_planted_flat_while_the_body_moves(hop, reference_fk):
    x = reference_fk(hop.skeleton, hop.motion.params)
    foot = x[:, hop.skeleton.joint_index("foot")]
    head = x[:, hop.skeleton.joint_index("head")]
    for a, b, where in ((0.0, EVENTS["take_off"], 0.0), (EVENTS["landing"], DURATION, 1.7)):
        idx = frames_between(hop, a, b)
        assert idx.size > 10
        # on the ground, not sliding, flat
        np.testing.assert_allclose(
            foot[idx, :3, 3], np.tile([where, 0.0, 0.0], (idx.size, 1)), atol=1e-6
        )
        np.testing.assert_allclose(
            foot[idx, :3, :3], np.tile(np.eye(3), (idx.size, 1, 1)), atol=1e-6
        )
        # ... while the head travels: it crouches and springs up by more than half a unit
        assert np.ptp(head[idx, 1, 3]) > 0.5
    flight = frames_between(hop, EVENTS["take_off"] + 0.05, EVENTS["landing"] - 0.05)
    assert (foot[flight, 1, 3] > 0.1).all()  # it really jumps


def test_lamp_never_sinks_into_the_ground(hop):
    lowest = min(
        float(m.world_vertices()[:, 1].min())
        for i in range(0, hop.times.size, 3)
        for m in hop.meshes(i)
    )
    assert lowest > -1e-6


def test_squash_and_stretch_keeps_the_shade_volume(hop, volume):
    np.testing.assert_allclose(np.linalg.det(hop.stretch), 1.0, atol=1e-12)
    rest = volume(hop.bulb(0))
    for i in range(hop.times.size):
        assert volume(hop.bulb(i)) == pytest.approx(rest, rel=1e-9)
    along = hop.clip["objects/shade/stretch"].scales(hop.times)[:, 0]
    np.testing.assert_allclose(
        along * hop.clip["objects/shade/stretch"].scales(hop.times)[:, 1] ** 2, 1.0
    )
    take_off = frames_between(hop, EVENTS["push_off"], EVENTS["take_off"] + 0.2)
    landing = frames_between(hop, EVENTS["landing"], EVENTS["squash"])
    assert along[take_off].max() > 1.15  # stretched as it springs
    assert along[landing].min() < 0.92  # squashed as it drops into the landing crouch
    # and the stretch really reaches the bulb: its extent along the stretch axis changes
    i = take_off[np.argmax(along[take_off])]
    stretched = hop.bulb(i).world_vertices()
    axis = hop.clip["objects/shade/stretch"].axis(hop.times[i])
    assert np.ptp(stretched @ axis) > 1.15 * 0.2


def test_anticipation_moves_against_the_jump_first(hop):
    head = hop.head_target[:, :3, 3]
    t = hop.times
    action = (
        head[np.argmin(np.abs(t - EVENTS["take_off"]))]
        - head[np.argmin(np.abs(t - EVENTS["push_off"]))]
    )
    assert action[0] > 0 and action[1] > 0  # the jump goes up and forward
    start = head[np.argmin(np.abs(t - EVENTS["wind_up"]))]
    wind_up = frames_between(hop, EVENTS["wind_up"] + 0.05, EVENTS["crouch"])
    assert ((head[wind_up] - start) @ action < 0).all()  # down and back first
    crouch = head[wind_up, 1].min()
    assert start[1] - crouch > 0.5  # a real crouch


def test_timing_holds_the_crouch_then_eases_the_turn(hop):
    held = frames_between(hop, EVENTS["crouch"], EVENTS["push_off"])
    assert held.size >= 2
    np.testing.assert_allclose(
        hop.head_target[held],
        np.broadcast_to(hop.head_target[held[0]], (held.size, 4, 4)),
        atol=1e-12,
    )
    # the swivel (about the world y) starts and stops slowly: ease in and out
    swivel = Rotation.from_matrix(hop.head_target[:, :3, :3]).as_euler("YZX")[:, 0]
    turn = frames_between(hop, EVENTS["turn"], EVENTS["turned"])
    steps = np.abs(np.diff(swivel[turn]))
    assert steps.max() > 4 * max(steps[0], steps[-1])
    assert abs(swivel[-1]) > 0.8


def test_video_frame_count_size_and_content(tmp_path, read_video):
    out = write_luxo(tmp_path / "luxo.mp4", size=(64, 48), fps=8, supersample=1)
    assert out == tmp_path / "luxo.mp4"
    frames, count = read_video(out)
    assert count == len(frames) == int(DURATION * 8) + 1
    assert frames[0].shape == (48, 64, 3)
    first, middle = (f.astype(np.float64) for f in (frames[0], frames[len(frames) // 2]))
    assert first.std() > 15  # a picture, not a blank
    assert np.abs(first - middle).mean() > 1.0  # the lamp moved
    assert [p.name for p in tmp_path.iterdir()] == ["luxo.mp4"]


def test_frames_caps_the_render(tmp_path, read_video):
    frames, count = read_video(write_luxo(tmp_path / "a.mp4", size=(32, 24), fps=6, frames=3))
    assert count == len(frames) == 3
