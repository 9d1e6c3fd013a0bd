"""The lamp's springy cable: still while the lamp stands, swung by the hop, settling after
it, and drawn in the frames."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.demos._cable import CABLE_JOINTS, Cable
from animkit.demos.luxo import EVENTS, LuxoHop, _camera, _frame_meshes, luxo_hop
from animkit.render import render_frames
from animkit.skeleton import Motion

FPS = 24.0


@pytest.fixture(scope="module")
def hop() -> LuxoHop:
    return luxo_hop(FPS)


def test_cable_root_follows_the_base_exactly(hop: LuxoHop) -> None:
    base = hop.joint_to_world[:, 3]
    np.testing.assert_allclose(hop.cable.joint_to_world[:, 0], base, atol=1e-12)


def test_cable_is_still_while_the_lamp_stands_still(hop: LuxoHop) -> None:
    still = hop.times < EVENTS["wind_up"] - 0.05
    assert still.sum() >= 8
    np.testing.assert_allclose(hop.cable.bend[still], 0.0, atol=1e-6)  # the IK's own noise


def test_cable_swings_with_the_hop_and_settles_after_it(hop: LuxoHop) -> None:
    bend = np.abs(hop.cable.bend)
    flight = (hop.times > EVENTS["take_off"]) & (hop.times < EVENTS["landing"])
    after = (hop.times > EVENTS["landing"]) & (hop.times < EVENTS["landing"] + 0.6)
    end = hop.times > hop.times[-1] - 0.3
    assert bend[flight].max() > 0.1  # overlapping action: it lags and whips
    assert bend[after].max() > 0.1  # follow-through after the landing
    assert bend[end].max() < bend[after].max() / 3  # damped: it settles


def test_the_same_cable_at_twice_the_frame_rate(hop: LuxoHop) -> None:
    fine = luxo_hop(2 * FPS)
    assert np.abs(fine.cable.bend[::2] - hop.cable.bend).max() < 0.05


def test_cable_never_sinks_into_the_ground(hop: LuxoHop) -> None:
    lowest = min(
        float(m.world_vertices()[:, 1].min())
        for i in range(hop.times.size)
        for m in hop.cable.meshes(i)
    )
    assert lowest > 0.0


def test_the_cable_is_drawn_and_moves_in_the_frames(hop: LuxoHop) -> None:
    i = int(np.argmax(np.abs(hop.cable.bend).max(axis=1)))
    lamp = _frame_meshes(hop._rig, hop.joint_to_world[i], hop.stretch[i], [])
    with_cable, without = render_frames(
        [lamp + hop.cable.meshes(i), lamp], _camera(), (320, 240), supersample=1
    )
    assert (np.abs(with_cable.astype(int) - without.astype(int)).sum(-1) > 60).sum() > 100
    # the cable drawn in its rest curve is elsewhere: it swung
    motion = hop.cable.motion
    sk = motion.skeleton
    chain = [sk.param_index(f"{n}.angle") for n in CABLE_JOINTS]
    params = motion.params.copy()
    params[:, chain] = sk.rest[chain]
    rest = Cable(Motion(sk, params, motion.frame_time))
    (at_rest,) = render_frames([lamp + rest.meshes(i)], _camera(), (320, 240), supersample=1)
    assert (np.abs(with_cable.astype(int) - at_rest.astype(int)).sum(-1) > 60).sum() > 50
