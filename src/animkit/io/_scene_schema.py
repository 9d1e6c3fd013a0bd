"""The scene file schema: pydantic models of what a scene file may say.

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

__all__ = [
    "EXTRAPOLATION_NAMES",
    "INTERPOLATION_NAMES",
    "SHAPE_NAMES",
    "CameraSpec",
    "ChannelSpec",
    "KeySpec",
    "ObjectSpec",
    "RenderSpec",
    "SceneSpec",
    "SkeletonSpec",
    "fields_at",
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, populate_by_name=False)


# ------------------------------------------------------------------------- value types
Number = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Fraction = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]
Vec3 = Annotated[list[Number], Field(min_length=3, max_length=3)]
Quat = Annotated[
    list[Number], Field(min_length=4, max_length=4, description="quaternion (w, x, y, z)")
]
Name = Annotated[
    str,
    Field(
        min_length=1,
        max_length=200,
        pattern=r"^[^/\s]([^/]*[^/\s])?$",
        description="a name without '/' and without spaces at either end",
    ),
]
Unit = Literal["radians", "degrees"]

InterpolationName = Literal[
    "step",
    "constant",
    "linear",
    "hermite",
    "bezier",
    "cubic_spline",
    "catmull_rom",
    "cardinal",
    "kochanek_bartels",
    "monotone",
    "lagrange",
    "slerp",
    "squad",
    "sine",
    "quad",
    "cubic",
    "quart",
    "quint",
    "expo",
    "circ",
    "back",
    "bounce",
    "elastic",
]
INTERPOLATION_NAMES: tuple[str, ...] = typing.get_args(InterpolationName)
ExtrapolationName = Literal["constant", "linear", "cycle", "cycle_offset", "mirror"]
EXTRAPOLATION_NAMES: tuple[str, ...] = typing.get_args(ExtrapolationName)
EasingName = Literal[
    "sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back", "bounce", "elastic"
]
HandleType = Literal["free", "aligned", "vector", "auto", "auto_clamped"]
ShapeName = Literal["sphere", "box", "cylinder", "capsule", "plane", "lamp"]
SHAPE_NAMES: tuple[str, ...] = typing.get_args(ShapeName)
EulerOrder = Literal[
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"
]
JointTypeName = Literal["fixed", "revolute", "prismatic", "universal", "ball", "ball_exp", "free"]


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _number_or_list(v: object) -> str:
    return "<list>" if isinstance(v, list) else "<number>"


NumberOrList = Annotated[
    Union[Annotated[Number, Tag("<number>")], Annotated[list[Number], Tag("<list>")]],  # noqa: UP007
    Discriminator(_number_or_list),
]
ScaleValue = Annotated[
    Union[Annotated[Positive, Tag("<number>")], Annotated[Vec3, Tag("<list>")]],  # noqa: UP007
    Discriminator(_number_or_list),
]


def _handle_form(v: object) -> str:
    if isinstance(v, list) and v and isinstance(v[0], list):
        return "<per_component>"
    return "<point>"


HandlePoint = Annotated[
    Union[  # noqa: UP007
        Annotated[Annotated[list[Number], Field(min_length=2, max_length=2)], Tag("<point>")],
        Annotated[
            list[Annotated[list[Number], Field(min_length=2, max_length=2)]],
            Tag("<per_component>"),
        ],
    ],
    Discriminator(_handle_form),
    Field(description="(time, value), or one (time, value) per component of a vector key"),
]


def _color_form(v: object) -> str:
    return "<name>" if isinstance(v, str) else "<rgb>"


Color = Annotated[
    Union[  # noqa: UP007
        Annotated[str, Tag("<name>"), Field(max_length=100)],
        Annotated[list[Fraction], Tag("<rgb>"), Field(min_length=3, max_length=3)],
    ],
    Discriminator(_color_form),
    Field(description="(r, g, b) in [0, 1], '#rrggbb', or a colour name such as 'white'"),
]


def _extrapolation_form(v: object) -> str:
    return "<pair>" if isinstance(v, list) else "<mode>"


Extrapolation = Annotated[
    Union[  # noqa: UP007
        Annotated[ExtrapolationName, Tag("<mode>")],
        Annotated[list[ExtrapolationName], Tag("<pair>"), Field(min_length=2, max_length=2)],
    ],
    Discriminator(_extrapolation_form),
    Field(description="before the first key and after the last: one mode or [before, after]"),
]


# ----------------------------------------------------------------------------- channels
_CHANNEL_TAGS = (
    ("keys", "<keyed>"),
    ("expression", "<expression>"),
    ("value", "<constant>"),
    ("bouncing_ball", "<bouncing_ball>"),
    ("clock", "<clock>"),
    ("angle", "<axis_angle>"),
    ("axis", "<axis_angle>"),
)
CHANNEL_KINDS = "keys, expression, value, bouncing_ball, clock, or axis and angle"


def _channel_form(v: object) -> str | None:
    if not isinstance(v, dict):
        return None
    found = {tag for key, tag in _CHANNEL_TAGS if key in v}
    return found.pop() if len(found) == 1 else None


class KeySpec(_Model):
    """One key: a time (or frame), a value, and how the curve leaves it."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["time"]}, {"required": ["frame"]}]}
    )

    time: Number | None = Field(None, description="key time, seconds")
    frame: Number | None = Field(None, description="key time as a frame: time = frame / fps")
    value: NumberOrList = Field(description="a number, or a list for a vector channel")
    interpolation: InterpolationName | None = Field(
        None, description="of the segment that starts at this key (default: the channel's)"
    )
    tangent: NumberOrList | None = Field(None, description="slope per second, in = out")
    in_tangent: NumberOrList | None = Field(None, description="slope arriving, per second")
    out_tangent: NumberOrList | None = Field(None, description="slope leaving, per second")
    easing: Literal["auto", "in", "out", "in_out"] | None = None
    handle_left: HandlePoint | None = None
    handle_right: HandlePoint | None = None
    handle_left_type: HandleType | None = None
    handle_right_type: HandleType | None = None
    back: Number | None = Field(None, description="overshoot of 'back' easing")
    amplitude: NonNegative | None = Field(None, description="amplitude of 'elastic' easing")
    period: Number | None = Field(None, description="period of 'elastic' easing, seconds")


class KeyedChannel(_Model):
    """A curve through keys."""

    keys: list[KeySpec] = Field(min_length=1)
    interpolation: InterpolationName | None = Field(
        None,
        description="the channel's kind; default bezier (step for visibility, slerp for rotations)",
    )
    extrapolation: Extrapolation = "constant"
    bc: Literal["natural", "clamped", "not-a-knot", "periodic"] = Field(
        "natural", description="end conditions of a cubic_spline"
    )
    tension: Number | None = Field(None, description="cardinal (default 0.5), kochanek_bartels")
    continuity: Number = Field(0.0, description="kochanek_bartels")
    bias: Number = Field(0.0, description="kochanek_bartels")
    smoothing: Literal["none", "cont_accel"] = Field(
        "cont_accel", description="auto handles of bezier keys (Blender's auto smoothing)"
    )
    unit: Unit | None = Field(None, description="of the key values of an angle channel")


def _param_form(v: object) -> str:
    return "<channel>" if isinstance(v, dict) else "<number>"


ParamValue = Annotated[
    Union[  # noqa: UP007
        Annotated[Number, Tag("<number>")], Annotated["ChannelSpec", Tag("<channel>")]
    ],
    Discriminator(_param_form),
]


class ExpressionChannel(_Model):
    """A formula of t (seconds) and named parameters, e.g. ``abs(sin(omega*t))``."""

    expression: str = Field(max_length=1000)
    params: dict[str, ParamValue] = Field(
        default_factory=dict, description="name -> a number or a (scalar) channel"
    )
    unit: Unit | None = Field(None, description="of the expression's values (angles)")


class ConstantChannel(_Model):
    """A value that does not change."""

    value: NumberOrList
    unit: Unit | None = None


class BouncingBallParams(_Model):
    omega: ParamValue = Field(description="angular frequency, rad/s: a bounce every pi/omega s")
    theta0: ParamValue = Field(0.0, description="phase at t = 0, radians")
    k: ParamValue = Field(0.0, description="decay per second")
    height: ParamValue = Field(1.0, description="height of the first arch")


class BouncingBallChannel(_Model):
    """height * abs(sin(omega t + theta0)) * exp(-k t)."""

    bouncing_ball: BouncingBallParams


class ClockParams(_Model):
    hand: Literal["hour", "minute", "second"]
    seconds: ParamValue | None = Field(
        None, description="the time the clock shows, s after 12:00 (default: t)"
    )


class ClockChannel(_Model):
    """The angle (radians, clockwise from 12) of one hand of a clock."""

    clock: ClockParams


class AxisAngleChannel(_Model):
    """A rotation about a fixed axis by an angle (radians) that may be animated."""

    axis: Vec3
    angle: ParamValue


ChannelSpec = Annotated[
    Union[  # noqa: UP007
        Annotated[KeyedChannel, Tag("<keyed>")],
        Annotated[ExpressionChannel, Tag("<expression>")],
        Annotated[ConstantChannel, Tag("<constant>")],
        Annotated[BouncingBallChannel, Tag("<bouncing_ball>")],
        Annotated[ClockChannel, Tag("<clock>")],
        Annotated[AxisAngleChannel, Tag("<axis_angle>")],
    ],
    Discriminator(
        _channel_form,
        custom_error_type="channel_kind",
        custom_error_message=f"expected a channel: a mapping with one of {CHANNEL_KINDS}",
    ),
]


def _target_form(v: object) -> str:
    return "<channel>" if isinstance(v, dict) else "<value>"


Vec3OrChannel = Annotated[
    Union[Annotated[Vec3, Tag("<value>")], Annotated[ChannelSpec, Tag("<channel>")]],  # noqa: UP007
    Discriminator(_target_form),
]
QuatOrChannel = Annotated[
    Union[Annotated[Quat, Tag("<value>")], Annotated[ChannelSpec, Tag("<channel>")]],  # noqa: UP007
    Discriminator(_target_form),
]


# ---------------------------------------------------------------------------- modifiers
class SquashStretchSpec(_Model):
    """Volume-preserving stretch along the motion, squash on impact (drives 'stretch')."""

    motion: str = Field("position", description="the channel that moves: position or position.y")
    strength: NonNegative = 0.5
    reference_speed: Positive = Field(1.0, description="length units per second")
    up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    ground: Number = Field(0.0, description="height of the moving point at contact")
    contact: NonNegative = Field(0.05, description="distance above ground where squash acts")


class AnticipationSpec(_Model):
    """A counter-movement before the action from start to end (seconds)."""

    channel: str
    start: Number
    end: Number
    amount: NonNegative = 0.2
    duration: Positive = 0.25


class FollowThroughSpec(_Model):
    """An overshoot after the action and a damped settle."""

    channel: str
    start: Number
    end: Number
    amount: NonNegative = 0.1
    duration: Positive = 0.5
    bounces: Annotated[int, Field(ge=1, le=100)] = 2
    damping: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.4


class HoldSpec(_Model):
    time: Number
    duration: Positive


def _ease_kind_form(v: object) -> str:
    return "<power>" if _is_number(v) else "<name>"


class EaseSpec(_Model):
    start: Number
    end: Number
    mode: Literal["in", "out", "in_out"] = "in_out"
    kind: Annotated[
        Union[  # noqa: UP007
            Annotated[EasingName, Tag("<name>")],
            Annotated[float, Field(ge=1, allow_inf_nan=False), Tag("<power>")],
        ],
        Discriminator(_ease_kind_form),
    ] = "quad"


class ChartSpec(_Model):
    """A timing chart: where n inbetweens fall between two keys."""

    inbetweens: Annotated[int, Field(ge=0, le=1000)]
    spacing: Annotated[
        Union[  # noqa: UP007
            Annotated[Literal["even", "halves", "thirds"], Tag("<name>")],
            Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False), Tag("<power>")],
        ],
        Discriminator(_ease_kind_form),
    ] = "even"
    mode: Literal["in", "out", "in_out"] = "in_out"


def _chart_form(v: object) -> str:
    if v is None:
        return "<even>"
    return "<chart>" if isinstance(v, dict) else "<fractions>"


Chart = Annotated[
    Union[  # noqa: UP007
        Annotated[None, Tag("<even>")],
        Annotated[list[Number], Tag("<fractions>")],
        Annotated[ChartSpec, Tag("<chart>")],
    ],
    Discriminator(_chart_form),
]


class RetimeSpec(_Model):
    key_times: list[Number] = Field(min_length=2, description="the keys' times now, seconds")
    new_times: list[Number] = Field(min_length=2, description="their new times, seconds")
    charts: list[Chart] | None = Field(None, description="one per interval: null, fractions")


class TimingSpec(_Model):
    """Retime channels: hold a pose, ease between two times, or move keys by charts."""

    model_config = ConfigDict(
        json_schema_extra={
            "oneOf": [
                {"required": ["hold"]},
                {"required": ["ease"]},
                {"required": ["retime_keys"]},
            ]
        }
    )

    channel: str | None = Field(None, description="default: every channel of the owner")
    hold: HoldSpec | None = None
    ease: EaseSpec | None = None
    retime_keys: RetimeSpec | None = None


_ONE = ConfigDict(json_schema_extra={"minProperties": 1, "maxProperties": 1})


class ObjectModifier(_Model):
    """One modifier: a mapping with one of its kinds."""

    model_config = _ONE

    squash_stretch: SquashStretchSpec | None = None
    anticipation: AnticipationSpec | None = None
    follow_through: FollowThroughSpec | None = None
    timing: TimingSpec | None = None


class SkeletonModifier(_Model):
    """One modifier of skeleton parameter channels."""

    model_config = _ONE

    anticipation: AnticipationSpec | None = None
    follow_through: FollowThroughSpec | None = None
    timing: TimingSpec | None = None


# ------------------------------------------------------------------------------ objects
class TransformSpec(_Model):
    """Where the object is; the shape turns and scales about the object's origin."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rotation: Quat = Field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    scale: ScaleValue = 1.0
    offset: Vec3 = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        description="the shape's centre in the object's own frame (a clock hand's "
        "half-length, so that it turns about one end)",
    )


class ObjectSpec(_Model):
    """A primitive shape with a transform, channels and modifiers."""

    name: Name
    shape: ShapeName
    size: NumberOrList | None = Field(
        None,
        description="sphere: radius; box: edge or [x, y, z]; cylinder: radius or "
        "[radius, height]; capsule: radius or [radius, length]; plane: edge or [x, z]; "
        "lamp: scale",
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


# ---------------------------------------------------------------------------- skeletons
class JointSpec(_Model):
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


class IKPositionSpec(_Model):
    joint: str
    target: Vec3OrChannel
    point: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    weight: Positive = 1.0


class IKOrientationSpec(_Model):
    joint: str
    target: QuatOrChannel
    weight: Positive = 1.0


class IKPoseSpec(_Model):
    joint: str
    position: Vec3OrChannel
    orientation: QuatOrChannel
    point: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    weight: Positive = 1.0


class IKEntry(_Model):
    """One IK constraint: a mapping with one of position, orientation, pose."""

    model_config = _ONE

    position: IKPositionSpec | None = None
    orientation: IKOrientationSpec | None = None
    pose: IKPoseSpec | None = None


class SkeletonSpec(_Model):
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
    motion: bool = Field(True, description="play the BVH file's own motion")
    position_channels: Literal["replace", "add"] = Field("replace", description="BVH reading")
    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict, description="parameter name (e.g. LeftKnee.x) -> channel"
    )
    modifiers: list[SkeletonModifier] = Field(default_factory=list)
    ik: list[IKEntry] = Field(default_factory=list)
    ik_method: Literal["differential", "penalty", "sqp"] = "differential"


# --------------------------------------------------------------------- camera, render
class CameraSpec(_Model):
    """A look-at camera; position, look_at and fov may be animated by channels."""

    position: Vec3
    look_at: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    fov: Annotated[float, Field(gt=0, lt=180, allow_inf_nan=False)] = Field(
        40.0, description="vertical field of view, degrees"
    )
    projection: Literal["perspective", "orthographic"] = "perspective"
    height: Positive | None = Field(None, description="orthographic view height")
    near: Positive = 1e-3
    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict, description="position, look_at, fov (degrees), or position.x ..."
    )


class OnionSkinSpec(_Model):
    before: Annotated[int, Field(ge=0, le=100)] = 2
    after: Annotated[int, Field(ge=0, le=100)] = 0
    step: Annotated[int, Field(ge=1, le=1000)] = 1
    opacity: Fraction = 0.45
    tint_before: Color | None = None
    tint_after: Color | None = None


class GroundSpec(_Model):
    height: Number = 0.0
    kind: Literal["checker", "grid"] = "checker"
    tile: Positive = 1.0
    colors: Annotated[list[Color], Field(min_length=2, max_length=2)] | None = None
    shadow: Fraction = 0.55


class SkySpec(_Model):
    top: Color
    horizon: Color


def _switch_form(v: object) -> str:
    return "<settings>" if isinstance(v, dict) else "<switch>"


def _background_form(v: object) -> str:
    return "<gradient>" if isinstance(v, dict) else "<color>"


class RenderSpec(_Model):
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


class SceneSpec(_Model):
    """An animkit scene."""

    model_config = ConfigDict(title="animkit scene")

    schema_: str | None = Field(None, alias="$schema", description="a JSON Schema for editors")
    description: str | None = None
    fps: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False)] = 24.0
    frame_range: Annotated[list[int], Field(min_length=2, max_length=2)] | None = Field(
        None, description="[first, last] frames, inclusive (default: to the last key)"
    )
    camera: CameraSpec | None = None
    objects: list[ObjectSpec] = Field(default_factory=list)
    skeletons: list[SkeletonSpec] = Field(default_factory=list)
    render: RenderSpec = Field(default_factory=lambda: RenderSpec.model_validate({}))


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
