"""The scene file schema: pydantic models of what a scene file may say.

Value types, channels and modifiers live in :mod:`.schema_channels` (re-exported here);
this module has objects, skeletons, camera, render and the whole scene.

These models check the structure of a scene file (types, required and unknown fields,
ranges, names from fixed lists); :mod:`animkit.io.scene` checks the rest (key order,
channel and joint names, files) and builds the library objects. Every model refuses
unknown fields and converts nothing silently (strict: a quoted ``"1.5"`` is not a
number, ``true`` is not 1).

Where a value may take one of several forms (a number or a list, a constant or a
channel), the form is chosen from the value's own type, so an error names the one form
meant. Those choices appear in pydantic's error locations as ``<tag>`` parts, which the
loader drops from the paths it reports.

Units: seconds; radians for angles (a channel may say ``unit: degrees``); degrees for
the camera's ``fov``; lengths in the scene's own unit.
"""

from __future__ import annotations

import types
import typing
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

from animkit.io.scenefile.schema_channels import (
    EXTRAPOLATION_NAMES,
    INTERPOLATION_NAMES,
    SHAPE_NAMES,
    AxisAngleChannel,
    BouncingBallChannel,
    BouncingBallParams,
    ChannelSpec,
    ChartSpec,
    ClockChannel,
    ClockParams,
    Color,
    ConstantChannel,
    EulerOrder,
    ExpressionChannel,
    Fraction,
    JointTypeName,
    KeyedChannel,
    KeySpec,
    Name,
    Number,
    NumberOrList,
    ObjectModifier,
    OneKindModel,
    Positive,
    Quat,
    ScaleValue,
    ShapeName,
    SkeletonModifier,
    SquashStretchSpec,
    StrictModel,
    TimingSpec,
    Vec3,
)
from animkit.io.scenefile.schema_graph import (
    ConstraintEntry,
    LayerSpec,
    NodeRef,
    SkeletonLayerSpec,
)
from animkit.io.scenefile.schema_physics import PhysicsSpec, SpacetimeSpec

__all__ = [
    "EXTRAPOLATION_NAMES",
    "INTERPOLATION_NAMES",
    "SHAPE_NAMES",
    "AxisAngleChannel",
    "BouncingBallChannel",
    "CameraSpec",
    "ChannelSpec",
    "ChartSpec",
    "ClockChannel",
    "ConstantChannel",
    "ExpressionChannel",
    "KeySpec",
    "KeyedChannel",
    "ObjectSpec",
    "RenderSpec",
    "SceneSpec",
    "SkeletonSpec",
    "SquashStretchSpec",
    "TimingSpec",
    "fields_at",
]


# ---------------------------------------------------------------------------- rotations
class EulerRotation(StrictModel):
    """Euler angles about the axes of ``order`` (intrinsic unless ``extrinsic``)."""

    euler: Vec3
    order: EulerOrder = "XYZ"
    degrees: bool = Field(False, description="angles in degrees (default radians)")
    extrinsic: bool = Field(False, description="about the fixed axes (Blender's Euler modes)")


class AxisAngleRotation(StrictModel):
    """A turn by ``angle`` about ``axis``."""

    axis: Vec3
    angle: Number
    degrees: bool = Field(False, description="the angle in degrees (default radians)")


class QuaternionRotation(StrictModel):
    quaternion: Quat


def _rotation_form(v: object) -> str:
    if isinstance(v, dict):
        for key, tag in (("euler", "<euler>"), ("axis", "<axis_angle>"), ("angle", "<axis_angle>")):
            if key in v:
                return tag
        return "<quaternion>"
    return "<list>"


Rotation = Annotated[
    Union[  # noqa: UP007
        Annotated[Quat, Tag("<list>")],
        Annotated[EulerRotation, Tag("<euler>")],
        Annotated[AxisAngleRotation, Tag("<axis_angle>")],
        Annotated[QuaternionRotation, Tag("<quaternion>")],
    ],
    Discriminator(_rotation_form),
    Field(
        description="a quaternion [w, x, y, z], {euler: [..], order: XYZ, degrees: true}, "
        "{axis: [x, y, z], angle: a, degrees: true} or {quaternion: [w, x, y, z]}"
    ),
]


# ------------------------------------------------------------------------------ objects
class TransformSpec(StrictModel):
    """Where the object is; the shape turns and scales about the object's origin."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rotation: Rotation = Field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    scale: ScaleValue = 1.0
    offset: Vec3 = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        description="the shape's centre in the object's own frame (a clock hand's "
        "half-length, so that it turns about one end)",
    )


class ObjectSpec(StrictModel):
    """A primitive shape with a transform, channels and modifiers."""

    name: Name
    shape: ShapeName
    size: NumberOrList | None = Field(
        None,
        description="sphere: radius; box: edge or [x, y, z]; cylinder: radius or "
        "[radius, height]; capsule: radius or [radius, length]; plane: edge or [x, z]; "
        "lamp: scale; image: width or [width, height]",
    )
    color: Color | None = None
    transform: TransformSpec = Field(default_factory=TransformSpec)
    visible: bool = True
    shadow: bool = True
    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict,
        description="position, rotation, scale, color, visibility, or one component such "
        "as position.y or color.r",
    )
    modifiers: list[ObjectModifier] = Field(default_factory=list)
    image: str | None = Field(None, description="image: a PNG or JPEG file, relative to the scene")
    alpha: Fraction = Field(1.0, description="image: overall opacity")
    parent: NodeRef | None = Field(None, description="an object, or skeleton/joint")
    constraints: list[ConstraintEntry] = Field(default_factory=list)


# ---------------------------------------------------------------------------- skeletons
class JointSpec(StrictModel):
    """One joint of an inline skeleton (offsets in length units, limits in radians)."""

    name: Name
    parent: str | None = None
    type: JointTypeName = "fixed"
    axis: Vec3 | None = Field(None, description="revolute, prismatic")
    axis1: Vec3 | None = Field(None, description="universal")
    axis2: Vec3 | None = Field(None, description="universal")
    order: EulerOrder | None = Field(None, description="ball (default ZXY), free (default ZYX)")
    offset: Vec3 = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], description="rest position in the parent"
    )
    lower: NumberOrList | None = None
    upper: NumberOrList | None = None
    rest: NumberOrList | None = None
    degrees: bool = Field(False, description="angle limits and rest in degrees")


class SkeletonTransformSpec(StrictModel):
    """Where the figure stands in the scene: ``T(position) R(rotation) S(scale)`` applied
    after its up axis is turned to +Y."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rotation: Rotation = Field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    scale: Positive = Field(1.0, description="uniform: 0.01 shows centimetres as metres")


def _ik_target_form(v: object) -> str:
    if isinstance(v, str):
        return "<object>"
    return "<channel>" if isinstance(v, dict) else "<value>"


ObjectRef = Annotated[
    str, Field(pattern=r"^objects/[^/]+$", description="objects/<name>: follow that object")
]
# An IK target is a fixed value, or follows a channel or an object: the two followed forms
# are the same for every target.
Followed = Union[Annotated[ChannelSpec, Tag("<channel>")], Annotated[ObjectRef, Tag("<object>")]]  # noqa: UP007
Vec3Target = Annotated[
    Union[Annotated[Vec3, Tag("<value>")], Followed],  # noqa: UP007
    Discriminator(_ik_target_form),
]
QuatTarget = Annotated[
    Union[Annotated[Quat, Tag("<value>")], Followed],  # noqa: UP007
    Discriminator(_ik_target_form),
]


class IKPositionSpec(StrictModel):
    joint: str
    target: Vec3Target
    point: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    weight: Positive = 1.0


class IKOrientationSpec(StrictModel):
    joint: str
    target: QuatTarget
    weight: Positive = 1.0


class IKPoseSpec(StrictModel):
    joint: str
    position: Vec3Target
    orientation: QuatTarget
    point: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    weight: Positive = 1.0


class IKPoleSpec(StrictModel):
    """The elbow/knee plane: ``joint`` (the middle of root -> joint -> effector) swings
    towards ``target``."""

    joint: str
    root: str
    effector: str
    target: Vec3Target
    weight: Positive = 1.0


class IKEntry(OneKindModel):
    """One IK constraint: a mapping with one of position, orientation, pose, pole."""

    position: IKPositionSpec | None = None
    orientation: IKOrientationSpec | None = None
    pose: IKPoseSpec | None = None
    pole: IKPoleSpec | None = None


class SkeletonSpec(StrictModel):
    """An articulated figure from a BVH file, a URDF file, or joints written inline."""

    model_config = ConfigDict(
        json_schema_extra={
            "oneOf": [{"required": ["bvh"]}, {"required": ["urdf"]}, {"required": ["joints"]}]
        }
    )

    name: Name
    bvh: str | None = Field(None, description="a .bvh file, relative to the scene file")
    urdf: str | None = Field(None, description="a .urdf file, relative to the scene file")
    joints: list[JointSpec] | None = None
    up_axis: Literal["x", "y", "z"] | None = Field(
        None, description="the figure's up axis (default its file's: URDF z, BVH y)"
    )
    transform: SkeletonTransformSpec = Field(
        default_factory=lambda: SkeletonTransformSpec.model_validate({})
    )
    motion: bool = Field(True, description="play the BVH file's own motion")
    position_channels: Literal["replace", "add"] = Field("replace", description="BVH reading")
    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict, description="parameter name (LeftKnee.rx) or alias -> channel"
    )
    modifiers: list[SkeletonModifier] = Field(default_factory=list)
    ik: list[IKEntry] = Field(default_factory=list)
    parent: NodeRef | None = Field(None, description="the root follows an object or a joint")
    layers: list[SkeletonLayerSpec] = Field(default_factory=list)
    ik_method: Literal["differential", "penalty", "sqp"] = Field(
        "differential",
        description="differential (least-norm steps), penalty (optimization of the "
        "constraint error) or sqp (Lagrange multipliers)",
    )


# --------------------------------------------------------------------- camera, render
class CameraSpec(StrictModel):
    """A look-at camera; position, look_at and fov may be animated by channels."""

    position: Vec3
    look_at: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    fov: Annotated[float, Field(ge=1, le=179, allow_inf_nan=False)] = Field(
        40.0, description="vertical field of view, degrees (1 to 179)"
    )
    projection: Literal["perspective", "orthographic"] = "perspective"
    height: Positive | None = Field(None, description="orthographic view height")
    near: Positive = 1e-3
    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict, description="position, look_at, fov (degrees), or position.x ..."
    )
    parent: NodeRef | None = Field(None, description="an object, or skeleton/joint")
    constraints: list[ConstraintEntry] = Field(default_factory=list)


class OnionSkinSpec(StrictModel):
    before: Annotated[int, Field(ge=0, le=100)] = 2
    after: Annotated[int, Field(ge=0, le=100)] = 0
    step: Annotated[int, Field(ge=1, le=1000)] = 1
    opacity: Fraction = 0.45
    tint_before: Color | None = None
    tint_after: Color | None = None


class GroundSpec(StrictModel):
    height: Number = 0.0
    kind: Literal["checker", "grid"] = "checker"
    tile: Positive = 1.0
    colors: Annotated[list[Color], Field(min_length=2, max_length=2)] | None = None
    shadow: Fraction = 0.55


class SkySpec(StrictModel):
    top: Color
    horizon: Color


def _switch_form(v: object) -> str:
    return "<settings>" if isinstance(v, dict) else "<switch>"


def _background_form(v: object) -> str:
    return "<gradient>" if isinstance(v, dict) else "<color>"


class RenderSpec(StrictModel):
    """How frames are drawn and where they go."""

    size: Annotated[
        list[Annotated[int, Field(ge=1, le=16384)]], Field(min_length=2, max_length=2)
    ] = Field(default_factory=lambda: [640, 480], description="[width, height] in pixels")
    fps: Positive | None = Field(None, description="render at this rate instead of the scene's")
    background: (
        Annotated[
            Union[Annotated[Color, Tag("<color>")], Annotated[SkySpec, Tag("<gradient>")]],  # noqa: UP007
            Discriminator(_background_form),
        ]
        | None
    ) = None
    ground: Annotated[
        Union[Annotated[bool, Tag("<switch>")], Annotated[GroundSpec, Tag("<settings>")]],  # noqa: UP007
        Discriminator(_switch_form),
    ] = True
    onion_skin: Annotated[
        Union[Annotated[bool, Tag("<switch>")], Annotated[OnionSkinSpec, Tag("<settings>")]],  # noqa: UP007
        Discriminator(_switch_form),
    ] = False
    output: str | None = Field(None, description=".mp4, .gif or a folder, relative to the scene")
    supersample: Annotated[int, Field(ge=1, le=4)] = 2


class SceneSpec(StrictModel):
    """An animkit scene."""

    model_config = ConfigDict(title="animkit scene")

    schema_: str | None = Field(None, alias="$schema", description="a JSON Schema for editors")
    description: str | None = None
    physics: PhysicsSpec | None = None  # schema_physics.py
    spacetime: SpacetimeSpec | None = None
    fps: Annotated[float, Field(ge=0.001, le=1000, allow_inf_nan=False)] = 24.0
    frame_range: Annotated[list[int], Field(min_length=2, max_length=2)] | None = Field(
        None, description="[first, last] frames, inclusive (default: to the last key)"
    )
    camera: CameraSpec | None = None
    objects: list[ObjectSpec] = Field(default_factory=list)
    skeletons: list[SkeletonSpec] = Field(default_factory=list)
    render: RenderSpec = Field(default_factory=lambda: RenderSpec.model_validate({}))
    layers: list[LayerSpec] = Field(default_factory=list)


ExpressionChannel.model_rebuild()
BouncingBallParams.model_rebuild()
ClockParams.model_rebuild()
AxisAngleChannel.model_rebuild()
SceneSpec.model_rebuild()


# --------------------------------------------------------------------- field lookup
def _members(tp: Any) -> list[tuple[Any, tuple[Any, ...]]]:
    """(type, metadata) pairs of the members of a union (or the type itself)."""
    meta: tuple[Any, ...] = ()
    while typing.get_origin(tp) is Annotated:
        args = typing.get_args(tp)
        tp, meta = args[0], meta + tuple(args[1:])
    if typing.get_origin(tp) in (Union, types.UnionType):
        out = []
        for arg in typing.get_args(tp):
            out.extend(_members(arg))
        return out
    return [(tp, meta)]


def _resolve(tp: Any) -> Any:
    if isinstance(tp, typing.ForwardRef | str):
        name = tp.__forward_arg__ if isinstance(tp, typing.ForwardRef) else tp
        return globals()[name]
    return tp


def _step(tp: Any, part: str | int) -> Any | None:
    """The type found one location part below ``tp``, or None."""
    candidates = _members(_resolve(tp))
    if isinstance(part, str) and part.startswith("<"):
        for member, meta in candidates:
            if any(isinstance(m, Tag) and m.tag == part for m in meta):
                return member
        return None
    for member, _ in candidates:
        member = _resolve(member)
        origin = typing.get_origin(member)
        if isinstance(member, type) and issubclass(member, BaseModel):
            for name, info in member.model_fields.items():
                if part in (name, info.alias):
                    return info.annotation
        elif origin is list and isinstance(part, int):
            return typing.get_args(member)[0]
        elif origin is dict and isinstance(part, str):
            return typing.get_args(member)[1]
    return None


def fields_at(loc: tuple[str | int, ...]) -> list[str] | None:
    """The field names allowed in the mapping at pydantic location ``loc``, or None."""
    tp: Any = SceneSpec
    for part in loc:
        tp = _step(tp, part)
        if tp is None:
            return None
    for member, _ in _members(_resolve(tp)):
        member = _resolve(member)
        if isinstance(member, type) and issubclass(member, BaseModel):
            return [info.alias or name for name, info in member.model_fields.items()]
    return None
