"""Bodies estimated for figures without inertial data: anthropometric tables and capsules.

:func:`anthropometric` gives a humanoid skeleton segment masses, centres of mass and
inertias from de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia
parameters", J. Biomech. 29(9) (the male table), matching joints by the naming
conventions of CMU, Mixamo and LAFAN-style skeletons. :func:`bodies_from_bones` puts a
capsule of uniform density along every bone, for any figure.

A joint's bone runs from the joint to its child (the mean of its children's offsets where
there are several; half its own offset, continued, for a leaf that moves).
"""

from __future__ import annotations

import math
import re

import numpy as np

from animkit.dynamics.bodies import Bodies, Body
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["DE_LEVA_MALE", "anthropometric", "bodies_from_bones", "segment_of"]


#: de Leva (1996), male: segment -> (mass fraction of the whole body, centre of mass as a
#: fraction of the segment's length from its proximal end (the end nearer the pelvis), radii
#: of gyration as fractions of the length: (sagittal, transverse, longitudinal)). "head" is
#: head and neck (its centre of mass 59.76 % from the vertex); "trunk" runs from the
#: cervicale to the mid-hip (44.86 % from the cervicale).
DE_LEVA_MALE: dict[str, tuple[float, float, tuple[float, float, float]]] = {
    "head": (0.0694, 1.0 - 0.5976, (0.362, 0.376, 0.312)),
    "trunk": (0.4346, 1.0 - 0.4486, (0.372, 0.347, 0.191)),
    "upper_arm": (0.0271, 0.5772, (0.285, 0.269, 0.158)),
    "forearm": (0.0162, 0.4574, (0.276, 0.265, 0.121)),
    "hand": (0.0061, 0.7900, (0.628, 0.513, 0.401)),
    "thigh": (0.1416, 0.4095, (0.329, 0.329, 0.149)),
    "shank": (0.0433, 0.4459, (0.255, 0.249, 0.103)),
    "foot": (0.0137, 0.4415, (0.257, 0.245, 0.124)),
}

_WORDS = [
    ("foot", ("toe", "foot", "ankle")),
    ("forearm", ("forearm", "lowerarm", "elbow")),
    ("hand", ("hand", "wrist", "finger", "thumb", "index", "middle", "ring", "pinky")),
    ("thigh", ("upleg", "thigh", "upperleg")),
    ("shank", ("leg", "knee", "shin", "calf")),
    ("trunk", ("collar", "clavicle", "hipjoint", "hips", "pelvis")),
]


def _key(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.rsplit(":", 1)[-1].lower())


def segment_of(sk: Skeleton) -> tuple[str | None, ...]:
    """The de Leva segment of every joint (a key of :data:`DE_LEVA_MALE`), None for an end
    site (a leaf without parameters)."""
    keys = [_key(n) for n in sk.names]
    has_collar = any("collar" in k or "clavicle" in k for k in keys)
    children = np.bincount(sk.parents[sk.parents >= 0], minlength=sk.num_joints)
    out: list[str | None] = []
    for j, key in enumerate(keys):
        if children[j] == 0 and sk.param_slice(j).stop == sk.param_slice(j).start:
            out.append(None)
            continue
        found = next((seg for seg, words in _WORDS if any(w in key for w in words)), None)
        if found is None and re.search(r"hip$", key):
            found = "thigh"  # LeftHip (CMU's older naming); Hips and LHipJoint are trunk
        if found is None and "shoulder" in key:
            found = "upper_arm" if has_collar else "trunk"
        if found is None and "arm" in key:
            found = "upper_arm"
        if found is None and ("neck" in key or "head" in key):
            found = "head"
        out.append(found or "trunk")
    return tuple(out)


def _bones(sk: Skeleton) -> FloatArray:
    """(J, 3) bone vector of every joint in its own frame (length unit)."""
    offsets = sk.offsets[:, :3, 3]
    bones = np.zeros((sk.num_joints, 3))
    counts = np.zeros(sk.num_joints)
    for c in range(sk.num_joints):
        par = int(sk.parents[c])
        if par >= 0:
            bones[par] += offsets[c]
            counts[par] += 1
    leaf = counts == 0
    bones[~leaf] /= counts[~leaf, None]
    bones[leaf] = 0.5 * offsets[leaf]
    return bones


def _slender_inertia(mass: float, bone: FloatArray, radii: tuple[float, float, float],
                     floor: float, segment_length: float) -> FloatArray:  # fmt: skip
    """Radii of gyration as fractions of the whole segment's length, about the bone."""
    length = float(np.linalg.norm(bone))
    size = max(segment_length, floor)
    if length < floor:
        return np.eye(3) * mass * (radii[2] * size) ** 2  # a ball
    d = bone / length
    r_perp = 0.5 * (radii[0] + radii[1])
    along = np.outer(d, d)
    return mass * size**2 * (radii[2] ** 2 * along + r_perp**2 * (np.eye(3) - along))


def _stature(sk: Skeleton) -> float:
    points = sk.fk(sk.rest)[:, :3, 3]
    return float((points.max(axis=0) - points.min(axis=0)).max())


def anthropometric(sk: Skeleton, total_mass: float = 70.0) -> Bodies:
    """Bodies for a humanoid from de Leva's (1996) segment table (male).

    Joints are matched to segments by name (:func:`segment_of`; CMU, Mixamo and LAFAN
    conventions: ``LeftUpLeg``/``LeftHip`` thigh, ``LeftLeg``/``LeftKnee`` shank,
    ``LeftArm`` upper arm, ``LeftShoulder`` clavicle unless there is a collar joint ...).
    Where one segment spans several joints (the trunk over the spine and clavicles, the head
    over the neck, the hand over the fingers, the foot over the toes), its mass is shared in
    proportion to bone length, each piece a body about its bone with the segment's radii of
    gyration (fractions of the whole segment's length); a single-joint segment gets its
    tabulated centre of mass.

    Args:
        sk: a humanoid skeleton (any length unit; inertias come out in kg x unit²).
        total_mass: kilograms, > 0.

    Returns:
        :class:`Bodies` whose masses sum to ``total_mass``.

    Raises:
        InputError: for a non-positive mass, or a figure in which some segment kind of the
            table (thighs, feet, ...) has no joint.
    """
    if not (math.isfinite(total_mass) and total_mass > 0):
        raise InputError(f"total_mass: expected a positive number, found {total_mass!r}")
    segments = segment_of(sk)
    missing = [s for s in DE_LEVA_MALE if s not in segments]
    if missing:
        raise InputError(
            f"anthropometric: no joint of the figure matches segment(s) {missing} (joint "
            "names as in CMU, Mixamo or LAFAN skeletons are expected)"
        )
    bones = _bones(sk)
    lengths = np.linalg.norm(bones, axis=1)
    floor = 0.01 * _stature(sk)
    weight = np.maximum(lengths, floor)
    out: dict[str, Body] = {}
    for seg, (fraction, com_fraction, radii) in DE_LEVA_MALE.items():
        members = [j for j, s in enumerate(segments) if s == seg]
        # paired segments (two thighs ...) each get the fraction; shared by bone length
        sides = 2 if seg not in ("head", "trunk") else 1
        share = weight[members] / weight[members].sum() * sides
        segment_length = float(weight[members].sum()) / sides
        for j, part in zip(members, share, strict=True):
            mass = fraction * total_mass * part
            along = com_fraction if len(members) == sides else 0.5
            inertia = _slender_inertia(mass, bones[j], radii, floor, segment_length)
            out[sk.names[j]] = Body(mass, along * bones[j], inertia)
    return Bodies(out)


def _capsule(density: float, length: float, radius: float) -> tuple[float, float, float]:
    """(mass, moment about the axis, moment about a perpendicular axis through the centre)."""
    m_cyl = density * math.pi * radius**2 * length
    m_sph = density * 4.0 / 3.0 * math.pi * radius**3
    axial = m_cyl * radius**2 / 2.0 + m_sph * 2.0 * radius**2 / 5.0
    perp = m_cyl * (length**2 / 12.0 + radius**2 / 4.0) + m_sph * (
        2.0 * radius**2 / 5.0 + length**2 / 4.0 + 3.0 * length * radius / 8.0
    )
    return m_cyl + m_sph, axial, perp


def bodies_from_bones(sk: Skeleton, density: float = 1000.0, radius: float = 0.15) -> Bodies:
    """A capsule of uniform ``density`` along every bone (end sites stay massless).

    Args:
        density: mass per cubic length unit (1000 is water in kg/m³; 0.001 for a figure
            in centimetres).
        radius: the capsule's radius as a fraction of its bone's length (a bone shorter
            than 1 % of the figure's size is a ball of that size).

    Returns:
        :class:`Bodies`, each capsule centred on its bone.
    """
    if not (math.isfinite(density) and density > 0):
        raise InputError(f"density: expected a positive number, found {density!r}")
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"radius: expected a positive fraction, found {radius!r}")
    segments = segment_of(sk)
    bones = _bones(sk)
    floor = 0.01 * max(_stature(sk), 1e-12)
    out: dict[str, Body] = {}
    for j in range(sk.num_joints):
        if segments[j] is None:
            continue
        length = float(np.linalg.norm(bones[j]))
        if length < floor:
            r = floor
            mass = density * 4.0 / 3.0 * math.pi * r**3
            out[sk.names[j]] = Body(mass, (0.0, 0.0, 0.0), np.eye(3) * 0.4 * mass * r**2)
            continue
        mass, axial, perp = _capsule(density, length, radius * length)
        d = bones[j] / length
        along = np.outer(d, d)
        out[sk.names[j]] = Body(mass, 0.5 * bones[j], axial * along + perp * (np.eye(3) - along))
    return Bodies(out)
