"""The scene file schema, part one: value types, channels and modifiers (pydantic models).

See :mod:`animkit.io.scenefile.schema` for the rules every model keeps (strict, no
unknown fields, one form chosen per value by its own type).
"""

from __future__ import annotations

import typing
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, model_validator
from pydantic_core import PydanticCustomError

from animkit.io.scenefile.schema_secondary import SecondarySpec

__all__ = [
    "CHANNEL_KINDS",
    "EXTRAPOLATION_NAMES",
    "INTERPOLATION_NAMES",
    "ONE_KIND",
    "SHAPE_NAMES",
    "AnticipationSpec",
    "AxisAngleChannel",
    "BouncingBallChannel",
    "BouncingBallParams",
    "ChannelSpec",
    "Chart",
    "ChartSpec",
    "ClockChannel",
    "ClockParams",
    "Color",
    "ConstantChannel",
    "EaseSpec",
    "EasingName",
    "EulerOrder",
    "ExpressionChannel",
    "Extrapolation",
    "ExtrapolationName",
    "FollowThroughSpec",
    "Fraction",
    "HandlePoint",
    "HandleType",
    "HoldSpec",
    "InterpolationName",
    "JointTypeName",
    "KeySpec",
    "KeyedChannel",
    "Name",
    "NonNegative",
    "Number",
    "NumberOrList",
    "ObjectModifier",
    "OneKindModel",
    "ParamValue",
    "Positive",
    "Quat",
    "QuatOrChannel",
    "RetimeSpec",
    "ScaleValue",
    "ShapeName",
    "SkeletonModifier",
    "SquashStretchSpec",
    "StrictModel",
    "TimingSpec",
    "Unit",
    "Vec3",
    "Vec3OrChannel",
    "is_number",
    "number_or_list",
]


class StrictModel(BaseModel):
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
ShapeName = Literal["sphere", "box", "cylinder", "capsule", "plane", "lamp", "image"]
SHAPE_NAMES: tuple[str, ...] = typing.get_args(ShapeName)
EulerOrder = Literal[
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"
]
JointTypeName = Literal["fixed", "revolute", "prismatic", "universal", "ball", "ball_exp", "free"]


def is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def number_or_list(v: object) -> str:
    return "<list>" if isinstance(v, list) else "<number>"


NumberOrList = Annotated[
    Union[Annotated[Number, Tag("<number>")], Annotated[list[Number], Tag("<list>")]],  # noqa: UP007
    Discriminator(number_or_list),
]
ScaleValue = Annotated[
    Union[Annotated[Positive, Tag("<number>")], Annotated[Vec3, Tag("<list>")]],  # noqa: UP007
    Discriminator(number_or_list),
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


class KeySpec(StrictModel):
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
    period: Positive | None = Field(
        None, description="period of 'elastic' easing, seconds (default 4.1 frames)"
    )
    period_frames: Positive | None = Field(
        None, description="period of 'elastic' easing in frames (Blender's unit)"
    )


class KeyedChannel(StrictModel):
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


class ExpressionChannel(StrictModel):
    """A formula of t (seconds) and named parameters, e.g. ``abs(sin(omega*t))``."""

    expression: str = Field(max_length=1000)
    params: dict[str, ParamValue] = Field(
        default_factory=dict, description="name -> a number or a (scalar) channel"
    )
    unit: Unit | None = Field(None, description="of the expression's values (angles)")


class ConstantChannel(StrictModel):
    """A value that does not change."""

    value: NumberOrList
    unit: Unit | None = None


class BouncingBallParams(StrictModel):
    omega: ParamValue = Field(description="angular frequency, rad/s: a bounce every pi/omega s")
    theta0: ParamValue = Field(0.0, description="phase at t = 0, radians")
    k: ParamValue = Field(0.0, description="decay per second")
    height: ParamValue = Field(1.0, description="height of the first arch")


class BouncingBallChannel(StrictModel):
    """height * abs(sin(omega t + theta0)) * exp(-k t)."""

    bouncing_ball: BouncingBallParams


class ClockParams(StrictModel):
    hand: Literal["hour", "minute", "second"]
    seconds: ParamValue | None = Field(
        None, description="the time the clock shows, s after 12:00 (default: t)"
    )


class ClockChannel(StrictModel):
    """The angle (radians, clockwise from 12) of one hand of a clock."""

    clock: ClockParams


class AxisAngleChannel(StrictModel):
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
class SquashStretchSpec(StrictModel):
    """Volume-preserving stretch along the motion, squash on impact (drives 'stretch')."""

    motion: str = Field("position", description="the channel that moves: position or position.y")
    strength: NonNegative = 0.5
    reference_speed: Positive | None = Field(
        None,
        description="length units per second that give the full stretch (default: the "
        "motion's own top speed over the frame range)",
    )
    up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    ground: Number | None = Field(
        None,
        description="height of the moving point at contact (default: its lowest height "
        "over the frame range)",
    )
    contact: NonNegative | None = Field(
        None,
        description="distance above ground where squash acts (default: what the motion "
        "travels in about one frame near the ground)",
    )


class AnticipationSpec(StrictModel):
    """A counter-movement before the action from start to end (seconds)."""

    channel: str
    start: Number
    end: Number
    amount: NonNegative = 0.2
    duration: Positive = 0.25


class FollowThroughSpec(StrictModel):
    """An overshoot after the action and a damped settle."""

    channel: str
    start: Number
    end: Number
    amount: NonNegative = 0.1
    duration: Positive = 0.5
    bounces: Annotated[int, Field(ge=1, le=100)] = 2
    damping: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.4


class HoldSpec(StrictModel):
    time: Number
    duration: Positive


def _ease_kind_form(v: object) -> str:
    return "<power>" if is_number(v) else "<name>"


class EaseSpec(StrictModel):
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


class ChartSpec(StrictModel):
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


class RetimeSpec(StrictModel):
    key_times: list[Number] = Field(min_length=2, description="the keys' times now, seconds")
    new_times: list[Number] = Field(min_length=2, description="their new times, seconds")
    charts: list[Chart] | None = Field(None, description="one per interval: null, fractions")


class TimingSpec(StrictModel):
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


ONE_KIND = ConfigDict(json_schema_extra={"minProperties": 1, "maxProperties": 1})


class OneKindModel(StrictModel):
    """A mapping that holds exactly one of its fields (each a kind): zero or several are
    refused by the schema itself (error type ``one_kind``), as its JSON schema says."""

    model_config = ONE_KIND

    @model_validator(mode="after")
    def _exactly_one_kind(self) -> OneKindModel:
        kinds = list(type(self).model_fields)
        given = [k for k in kinds if getattr(self, k) is not None]
        if len(given) != 1:
            raise PydanticCustomError(
                "one_kind",
                "expected one of {kinds}; found {given}",
                {"kinds": ", ".join(kinds), "given": ", ".join(given) or "none"},
            )
        return self


class ObjectModifier(StrictModel):
    """One modifier: a mapping with one of its kinds."""

    model_config = ONE_KIND

    squash_stretch: SquashStretchSpec | None = None
    anticipation: AnticipationSpec | None = None
    follow_through: FollowThroughSpec | None = None
    timing: TimingSpec | None = None


class SkeletonModifier(StrictModel):
    """One modifier of skeleton parameter channels."""

    model_config = ONE_KIND

    anticipation: AnticipationSpec | None = None
    follow_through: FollowThroughSpec | None = None
    timing: TimingSpec | None = None
    secondary: SecondarySpec | None = None
