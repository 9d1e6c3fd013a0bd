"""Foot contacts from height and speed; foot skate in millimetres per frame."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import InputError
from animkit.skeleton import Skeleton


def _gliding(sk: Skeleton, steps: np.ndarray, frame_time: float) -> ak.Motion:
    """The rest pose carried along x by the root's x position channel: x_f = steps[f]."""
    params = np.tile(sk.rest, (len(steps), 1))
    params[:, sk.param_index("Hips.tx")] += steps
    return ak.Motion(sk, params, frame_time)


def _scaled(sk: Skeleton, factor: float) -> Skeleton:
    offsets = sk.offsets.copy()
    offsets[:, :3, 3] *= factor
    return Skeleton(sk.names, sk.parents, offsets, sk.joints, param_names=sk.param_names)


def test_contacts_where_the_feet_stop(cmu):
    sk = cmu.skeleton
    f = np.arange(60)
    x = 0.5 * np.minimum(f, 20) + 0.5 * np.maximum(f - 39, 0)  # glides, stops 20..39, glides
    motion = _gliding(sk, x, cmu.frame_time)
    contacts = ak.mocap.foot_contacts(motion)
    assert ak.mocap.foot_joints(sk) == ["LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase"]
    expected = (f >= 21) & (f <= 38)
    assert (contacts == expected[:, None]).all()
    # skate: while planted nothing moves; planted throughout, each joint slides 0.5 units a
    # frame, and the CMU unit is 1/0.45 inch
    assert np.allclose(ak.mocap.foot_skate(motion, contacts), 0.0)
    every = np.ones_like(contacts)
    units_per_frame = 0.5 * (np.diff(x) != 0).mean()
    np.testing.assert_allclose(
        ak.mocap.foot_skate(motion, every), units_per_frame * 0.0254 / 0.45 * 1000
    )
    np.testing.assert_allclose(
        ak.mocap.foot_skate(motion, every, metres_per_unit=0.01), units_per_frame * 10
    )


def test_a_foot_that_creeps_off_its_place_is_not_planted(cmu):
    """Slower than the speed threshold all along, but 1.2 units (0.08 leg lengths) in all:
    a slide, not a plant, unless the radius allows that much."""
    sk = cmu.skeleton
    still = ak.mocap.foot_contacts(_gliding(sk, np.zeros(100), cmu.frame_time))
    assert still.all()
    creeping = _gliding(sk, 0.012 * np.arange(100), cmu.frame_time)
    assert not ak.mocap.foot_contacts(creeping).any()
    assert ak.mocap.foot_contacts(creeping, radius=0.1).all()


def test_contacts_do_not_depend_on_the_unit(lafan):
    sk = lafan.skeleton
    metres = _scaled(sk, 0.01)
    params = lafan.params.copy()
    for name in ("Hips.tx", "Hips.ty", "Hips.tz"):
        params[:, sk.param_index(name)] *= 0.01
    in_metres = ak.Motion(metres, params, lafan.frame_time)
    c_cm = ak.mocap.foot_contacts(lafan)
    c_m = ak.mocap.foot_contacts(in_metres)
    assert (c_cm == c_m).all()
    # a walk: each foot lands and lifts more than once in 4 s
    for col in (0, 2):
        runs = ak.mocap.contacts.contact_runs(c_cm[:, col])
        assert len(runs) >= 2
    # the same skate in millimetres, from centimetres and from metres
    np.testing.assert_allclose(
        ak.mocap.foot_skate(lafan, c_cm), ak.mocap.foot_skate(in_metres, c_m), rtol=1e-9
    )


def test_bad_contacts(lafan):
    with pytest.raises(InputError, match=r"contacts: expected shape \(120, 4\)"):
        ak.mocap.foot_skate(lafan, np.ones((120, 3), bool))
    with pytest.raises(InputError, match="motion: expected a Motion"):
        ak.mocap.foot_contacts(lafan.skeleton)  # type: ignore[arg-type]
