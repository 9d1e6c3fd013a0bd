"""Layers: override and additive blending with animated weights; rotations on the sphere."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

import animkit as ak
import animkit.io.scenefile.paths
from animkit.channels import ChannelError, Clip, Layer, LayerStack, expression


def rot(rotvec):
    return Rotation.from_rotvec(rotvec).as_quat(scalar_first=True)


T = np.linspace(0.0, 1.0, 11)


def test_one_full_override_layer_is_the_clip():
    clip = Clip(
        {
            "objects/a/position": ak.curves.linear([0, 1], [[0, 0, 0], [1, 2, 3]]),
            "objects/a/rotation": ak.curves.slerp([0, 1], [rot([0, 0, 0]), rot([0, 1, 0])]),
            "objects/a/visibility": ak.curves.step([0, 0.5], [1.0, 0.0]),
        }
    )
    stacked = LayerStack([Layer(clip)]).sample(T)
    plain = clip.sample(T)
    assert set(stacked) == set(plain)
    for path in plain:
        np.testing.assert_allclose(stacked[path], plain[path], rtol=0, atol=1e-15)


def test_override_position_blends_by_an_animated_weight():
    base = Clip({"objects/a/position": ak.curves.linear([0, 1], [[0, 0, 0], [2, 0, 0]])})
    top = Clip({"objects/a/position": [0.0, 5.0, 1.0]})
    weight = expression("t**2")
    poses = LayerStack([Layer(base), Layer(top, weight)]).sample(T)
    below = np.stack([2 * T, 0 * T, 0 * T], axis=-1)
    w = T[:, None] ** 2
    np.testing.assert_allclose(
        poses["objects/a/position"], (1 - w) * below + w * [0, 5, 1], rtol=1e-15, atol=1e-15
    )


def test_override_rotation_is_slerp_not_componentwise():
    a = rot([0.2, -0.4, 0.1])
    b = rot([1.5, 0.7, -2.0])
    base = Clip({"objects/a/rotation": a})
    top = Clip({"objects/a/rotation": b})
    weight = expression("t")
    q = LayerStack([Layer(base), Layer(top, weight)]).sample(T)["objects/a/rotation"]
    ref = Slerp([0.0, 1.0], Rotation.from_quat([a, b], scalar_first=True))(T)
    got = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose((got * ref.inv()).magnitude(), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=1e-14)
    # a component-wise blend would differ (and not even be a unit quaternion)
    lerp = (1 - T[:, None]) * a + T[:, None] * b
    assert np.abs(np.linalg.norm(lerp, axis=-1) - 1).max() > 0.05


@given(
    seed=st.integers(0, 2**32 - 1),
    w=st.floats(-1.0, 2.0),
)
def test_additive_rotation_is_a_quaternion_product(seed, w):
    rng = np.random.default_rng(seed)
    below_v, layer_v = rng.normal(size=(2, 3))
    base = Clip({"objects/a/rotation": rot(below_v)})
    add = Clip({"objects/a/rotation": rot(layer_v)})
    q = LayerStack([Layer(base), Layer(add, w, "additive")]).sample(T)["objects/a/rotation"]
    # SciPy: below then the layer's rotation raised to the weight, in the local frame
    layer = Rotation.from_rotvec(layer_v)
    partial = Rotation.from_rotvec(
        w * Rotation.from_quat(rot(layer_v), scalar_first=True).as_rotvec()
    )
    ref = Rotation.from_rotvec(below_v) * partial
    got = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose((got * ref.inv()).magnitude(), 0.0, atol=1e-9)
    if w == 1.0:
        np.testing.assert_allclose(
            ((Rotation.from_rotvec(below_v) * layer) * got.inv()).magnitude(), 0.0, atol=1e-9
        )


def test_additive_vectors_scales_and_matrices():
    base = Clip(
        {
            "objects/a/position": [1.0, 2.0, 3.0],
            "objects/a/scale": [2.0, 2.0, 2.0],
            "objects/a/stretch": np.diag([2.0, 0.5, 1.0]),
            "skeletons/s/Knee.x": 0.5,
        }
    )
    layer = Clip(
        {
            "objects/a/position": ak.curves.linear([0, 1], [[0, 0, 0], [1, 1, 1]]),
            "objects/a/scale": [1.5, 1.0, 0.5],
            "objects/a/stretch": np.diag([1.0, 4.0, 0.25]),
            "skeletons/s/Knee.x": expression("sin(t)"),
        }
    )
    w = 0.5
    poses = LayerStack([Layer(base), Layer(layer, w, "additive")]).sample(T)
    np.testing.assert_allclose(poses["objects/a/position"], [1, 2, 3] + w * T[:, None], rtol=1e-15)
    np.testing.assert_allclose(
        poses["objects/a/scale"], np.tile([2 * 1.25, 2.0, 2 * 0.75], (11, 1)), rtol=1e-15
    )
    np.testing.assert_allclose(
        poses["objects/a/stretch"][0], np.diag([2.0, 0.5 * 2.5, 0.625]), rtol=1e-15
    )
    np.testing.assert_allclose(poses["skeletons/s/Knee.x"], 0.5 + w * np.sin(T), rtol=1e-15)


def test_a_layer_binding_one_component_leaves_the_others():
    base = Clip({"objects/a/position": ak.curves.linear([0, 1], [[0, 0, 0], [3, 3, 3]])})
    bounce = Clip({"objects/a/position.y": expression("abs(sin(6*t))")})
    poses = LayerStack([Layer(base), Layer(bounce, 1.0)]).sample(T)
    pos = poses["objects/a/position"]
    np.testing.assert_allclose(pos[:, 0], 3 * T, rtol=1e-15)
    np.testing.assert_allclose(pos[:, 2], 3 * T, rtol=1e-15)
    np.testing.assert_allclose(pos[:, 1], np.abs(np.sin(6 * T)), rtol=1e-15)
    assert poses.bound["objects/a/position"].all()


def test_properties_only_in_upper_layers_blend_with_the_defaults():
    base = Clip({"objects/a/position": [1.0, 1.0, 1.0]})
    top = Clip({"objects/b/scale": [3.0, 3.0, 3.0], "objects/b/rotation": rot([0, 0, 1.0])})
    poses = LayerStack([Layer(base), Layer(top, 0.5)]).sample(np.zeros(2))
    np.testing.assert_allclose(poses["objects/b/scale"], np.full((2, 3), 2.0))
    angle = Rotation.from_quat(poses["objects/b/rotation"], scalar_first=True).magnitude()
    np.testing.assert_allclose(angle, 0.5)


def test_stacks_nest_as_layers():
    inner = LayerStack(
        [
            Layer(Clip({"objects/a/position": [2.0, 0.0, 0.0]})),
            Layer(Clip({"objects/a/position": [0.0, 2.0, 0.0]}), 0.5),
        ]
    )
    outer = LayerStack([Layer(inner), Layer(Clip({"objects/a/position.z": 4.0}), 0.25, "additive")])
    np.testing.assert_allclose(outer.sample(np.zeros(1))["objects/a/position"], [[1.0, 1.0, 1.0]])
    assert outer.sample_frames(0, 3, 24)["objects/a/position"].shape == (4, 3)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda c: Layer(c, 1.5), r"weight: an override weight must lie in \[0, 1\], found 1.5"),
        (lambda c: Layer(c, [0.5, 0.5]), r"weight: expected a scalar channel, found shape \(2,\)"),
        (
            lambda c: Layer(c, mode="multiply"),
            "mode: expected one of override, additive; found 'multiply'",
        ),
        (
            lambda c: Layer(Clip({"objects/a/visibility": 1.0}), mode="additive", name="fx"),
            "layer 'fx': objects/a/visibility: visibility cannot be blended additively",
        ),
        (lambda c: Layer({"objects/a/position": 1.0}), "source: expected a Clip or a LayerStack"),
        (lambda c: LayerStack([]), "expected a non-empty sequence of Layer"),
        (lambda c: LayerStack([c]), r"layers\[0\]: expected a Layer, found Clip"),
    ],
)
def test_bad_layers_are_refused(make, message):
    clip = Clip({"objects/a/position": [0.0, 0.0, 0.0]})
    with pytest.raises(ChannelError, match=message):
        make(clip)
    # an additive weight may exaggerate
    Layer(clip, 2.0, "additive")
