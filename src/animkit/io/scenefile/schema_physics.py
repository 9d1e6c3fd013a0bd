"""The scene file schema of the ``physics:`` and ``spacetime:`` sections (pydantic models).

``physics:`` gives the figures bodies (explicit, ``anthropometric`` or
``bodies_from_bones``), the gravity and the ground, and names the skeletons and objects
that :func:`animkit.dynamics.simulate` moves instead of their keys;
``spacetime:`` states a Spacetime Constraints problem that ``animkit solve`` optimizes
(:mod:`animkit.spacetime`). Built by :mod:`.physics` and :mod:`.spacetime`.

Units: seconds, kilograms (the mass unit), the scene's length unit; gravity and ground
heights are given in the scene's frame (+y up).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Discriminator, Field, Tag

from animkit.io.scenefile.schema_channels import (
    Fraction,
    Name,
    NonNegative,
    Number,
    Positive,
    StrictModel,
    Vec3,
    is_number,
)

__all__ = [
    "AnthropometricSpec",
    "BodySpec",
    "BonesSpec",
    "PhysicsGroundSpec",
    "PhysicsObjectSpec",
    "PhysicsSkeletonSpec",
    "PhysicsSpec",
    "SpacetimeSpec",
]

Matrix3 = Annotated[list[Vec3], Field(min_length=3, max_length=3)]


def _number_form(v: object) -> str:
    return "<number>" if is_number(v) else "<list>"


class BodySpec(StrictModel):
    """One rigid body on a joint: mass, centre of mass and inertia in the joint's frame."""

    mass: Positive
    com: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="length unit")
    inertia: Annotated[
        Union[Annotated[Vec3, Tag("<moments>")], Annotated[Matrix3, Tag("<matrix>")]],  # noqa: UP007
        Discriminator(lambda v: "<matrix>" if v and isinstance(v[0], list) else "<moments>"),
        Field(description="about the centre of mass: 3 principal moments or a 3x3 matrix"),
    ] = Field(default_factory=lambda: [0.0, 0.0, 0.0])


class AnthropometricSpec(StrictModel):
    """De Leva's (1996) segment masses for a humanoid (joint names as in CMU, Mixamo, LAFAN)."""

    total_mass: Positive = Field(70.0, description="kilograms")


class BonesSpec(StrictModel):
    """A capsule of uniform density along every bone."""

    density: Positive = Field(1000.0, description="mass per cubic length unit")
    radius: Positive = Field(0.15, description="capsule radius as a fraction of its bone")


class PhysicsSkeletonSpec(StrictModel):
    """The bodies of one scene skeleton, and whether the simulation moves it."""

    name: str = Field(description="a skeleton of the scene")
    bodies: dict[str, BodySpec] | None = Field(None, description="joint name -> body")
    anthropometric: AnthropometricSpec | None = None
    bodies_from_bones: BonesSpec | None = None
    simulate: bool = Field(
        True, description="moved by the simulation from its keyed pose at the first frame"
    )
    contacts: list[str] | None = Field(
        None, description="joints whose origins touch the ground (default every joint)"
    )
    damping: NonNegative = Field(0.0, description="viscous joint damping (torque s / rad)")


class PhysicsObjectSpec(StrictModel):
    """A scene object moved by the simulation as one rigid body (sphere, box, cylinder or
    capsule), from its keyed position and rotation at the first frame."""

    name: str = Field(description="an object of the scene")
    mass: Positive | None = Field(None, description="default: density x the shape's volume")
    density: Positive = Field(1000.0, description="mass per cubic length unit")


class PhysicsGroundSpec(StrictModel):
    """A ground plane normal to +y (a ledge with ``bounds``)."""

    height: Number = 0.0
    friction: NonNegative = 0.8
    restitution: Fraction = 0.0
    bounds: Annotated[list[Vec3], Field(min_length=2, max_length=2)] | None = Field(
        None, description="[[x0, y0, z0], [x1, y1, z1]]: holds only inside this box's x, z"
    )


def _ground_form(v: object) -> str:
    if isinstance(v, bool):
        return "<switch>"
    return "<list>" if isinstance(v, list) else "<settings>"


class PhysicsSpec(StrictModel):
    """Gravity, grounds, bodies and what is simulated over the frame range."""

    gravity: Annotated[
        Union[Annotated[Number, Tag("<number>")], Annotated[Vec3, Tag("<list>")]],  # noqa: UP007
        Discriminator(_number_form),
        Field(description="m/s^2 down (-y), or a vector in the scene's frame"),
    ] = 9.81
    ground: Annotated[
        Union[  # noqa: UP007
            Annotated[bool, Tag("<switch>")],
            Annotated[PhysicsGroundSpec, Tag("<settings>")],
            Annotated[list[PhysicsGroundSpec], Tag("<list>")],
        ],
        Discriminator(_ground_form),
        Field(description="true (a ground at height 0), false, a ground, or a list of them"),
    ] = True
    dt: Positive = Field(1 / 240, description="longest integration step, seconds")
    substeps: Annotated[int, Field(ge=1, le=10000)] | None = Field(
        None, description="integration steps per frame (default: enough for dt)"
    )
    skeletons: list[PhysicsSkeletonSpec] = Field(default_factory=list)
    objects: list[PhysicsObjectSpec] = Field(default_factory=list)


# ---------------------------------------------------------------------------- spacetime
PoseValues = Annotated[
    Union[  # noqa: UP007
        Annotated[dict[str, Number], Tag("<named>")],
        Annotated[list[Number], Tag("<list>")],
    ],
    Discriminator(lambda v: "<named>" if isinstance(v, dict) else "<list>"),
    Field(description="parameter name -> value, or one value per parameter"),
]


class PositionTarget(StrictModel):
    """A point of a joint at a place (the plane's x and z; y is its normal)."""

    joint: str
    at: Vec3
    point: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    axes: Literal["x", "z", "xz"] = "xz"


class EndSpec(StrictModel):
    """Where the motion starts (time 0) or lands (its duration)."""

    pose: PoseValues | None = None
    velocity: Number | None = Field(None, description="the pose's rate, e.g. 0 to stand still")
    position: PositionTarget | None = None


class PoseTarget(StrictModel):
    time: NonNegative
    pose: PoseValues
    velocity: Number | None = None


class TimedPosition(PositionTarget):
    time: NonNegative


class ContactPhase(StrictModel):
    """A stance phase: points of a joint's body held on the ground."""

    joint: str
    points: list[Vec3] = Field(min_length=1, description="in the joint's frame")
    during: Annotated[list[NonNegative], Field(min_length=2, max_length=2)]
    friction: NonNegative = 0.8
    height: Number = 0.0


class ObjectiveSpec(StrictModel):
    effort: NonNegative = Field(1.0, description="weight of the integral of |tau|^2")
    power: NonNegative = Field(0.0, description="weight of the integral of (tau . pd)^2")
    smoothness: NonNegative | None = Field(None, description="weight of mean squared pdd")


class ObstacleSpec(StrictModel):
    """A bar seen end-on: a disc in the plane (x, z) the figure keeps out of."""

    center: Annotated[list[Number], Field(min_length=2, max_length=2)]
    radius: Positive


class JumpSpec(StrictModel):
    """The Luxo jump's own phases and marks (:func:`animkit.spacetime.luxo_jump`)."""

    distance: Number = 0.6
    height: Number = 0.0
    friction: NonNegative = 0.8


class SpacetimeSpec(StrictModel):
    """A Spacetime Constraints problem: ``animkit solve`` finds the motion."""

    character: Name = Field(
        description="luxo (the built-in lamp) or a planar scene skeleton with physics bodies"
    )
    duration: Positive = 1.0
    samples: Annotated[int, Field(ge=3, le=2000)] = 50
    base_mass_scale: Positive = Field(1.0, description="luxo: the base's mass factor")
    jump: JumpSpec | None = Field(None, description="luxo: the classic jump's phases")
    gravity: Positive | None = Field(None, description="m/s^2 (default 9.81)")
    free_timing: bool = Field(False, description="optimize the times phases change")
    start: EndSpec | None = None
    land: EndSpec | None = None
    poses: list[PoseTarget] = Field(default_factory=list)
    positions: list[TimedPosition] = Field(default_factory=list)
    contacts: list[ContactPhase] = Field(default_factory=list)
    free: list[Annotated[list[NonNegative], Field(min_length=2, max_length=2)]] = Field(
        default_factory=list, description="flight phases [start, end], seconds"
    )
    objective: ObjectiveSpec | None = None
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    torque_limit: Positive | None = None
    max_iterations: Annotated[int, Field(ge=1, le=10000)] = 200
    tolerance: Positive = 1e-6
