"""The scene file schema of the scene graph: parents, constraints and layers.

``parent: NAME`` (an object, or ``skeleton/joint``) sits on objects, the camera and
skeletons; ``constraints:`` (a list of one-kind mappings, evaluated in order) on objects
and the camera; ``layers:`` on the scene (channels named by clip path,
``objects/ball/position.y``) and on a skeleton (channels named by parameter). Every
``influence`` and ``weight`` is a number or a scalar channel. Constraint targets name an
object (``ball``) or a skeleton joint (``walker/LeftHand``).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Discriminator, Field, Tag

from animkit.io.scenefile.schema_channels import (
    ChannelSpec,
    EulerOrder,
    Name,
    Number,
    OneKindModel,
    ParamValue,
    StrictModel,
    Vec3,
)

__all__ = [
    "ConstraintEntry",
    "LayerSpec",
    "NodeRef",
    "SkeletonLayerSpec",
]

NodeRef = Annotated[
    str,
    Field(
        min_length=1,
        max_length=401,
        pattern=r"^[^/\s]([^/]*[^/\s])?(/[^/\s]([^/]*[^/\s])?)?$",
        description="an object's name, or skeleton/joint (walker/LeftHand)",
    ),
]
Influence = Annotated[
    ParamValue, Field(description="0 (no effect) to 1 (full effect): a number or a channel")
]
Bounds = Annotated[list[Number | None], Field(min_length=3, max_length=3)]


class _Targeted(StrictModel):
    target: NodeRef
    influence: Influence = 1.0


class ChildOfSpec(_Targeted):
    """world = target_to_world @ world (the target's motion carries the owner)."""


class CopyLocationSpec(_Targeted):
    axes: Annotated[list[bool], Field(min_length=3, max_length=3)] = Field(
        default_factory=lambda: [True, True, True], description="copy x, y, z"
    )


class CopyRotationSpec(_Targeted):
    pass


class CopyTransformsSpec(_Targeted):
    pass


class AimSpec(_Targeted):
    """Track-to: the owner's local ``axis`` points at the target, ``up`` towards world_up."""

    axis: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    world_up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])


class LookAtSpec(_Targeted):
    """A camera's aim: its -Z at the target, +Y towards world_up."""

    world_up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])


class LimitLocationSpec(StrictModel):
    min: Bounds | None = Field(None, description="[x, y, z] lower bounds (null: none)")
    max: Bounds | None = Field(None, description="[x, y, z] upper bounds (null: none)")
    influence: Influence = 1.0


class LimitRotationSpec(StrictModel):
    min: Bounds | None = Field(None, description="Euler angles (null: no bound)")
    max: Bounds | None = None
    order: EulerOrder = "XYZ"
    degrees: bool = Field(False, description="bounds in degrees (default radians)")
    influence: Influence = 1.0


def _path_form(v: object) -> str:
    return "<object>" if isinstance(v, str) else "<channel>"


class FollowPathSpec(StrictModel):
    """Constant speed along a path: a keyed 3-vector channel, or an object whose keyed
    position is the path."""

    path: Annotated[
        Union[  # noqa: UP007
            Annotated[ChannelSpec, Tag("<channel>")], Annotated[NodeRef, Tag("<object>")]
        ],
        Discriminator(_path_form),
        Field(description="keys [x, y, z], or an object whose position is keyed"),
    ]
    start: Number = Field(0.0, description="seconds: when the travel starts")
    duration: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = Field(
        None, description="seconds to travel the whole path (default: the path's key span)"
    )
    fraction: ParamValue | None = Field(
        None, description="the fraction of the length travelled (animated), instead of start"
    )
    follow: bool = Field(True, description="turn the owner's axis along the path")
    axis: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    world_up: Vec3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    banking: bool | Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(
        False, description="tilt into turns (a factor; true is 1)"
    )
    influence: Influence = 1.0


class ConstraintEntry(OneKindModel):
    """One constraint: a mapping with one kind (zero or several are refused)."""

    child_of: ChildOfSpec | None = None
    copy_location: CopyLocationSpec | None = None
    copy_rotation: CopyRotationSpec | None = None
    copy_transforms: CopyTransformsSpec | None = None
    aim: AimSpec | None = None
    look_at: LookAtSpec | None = None
    limit_location: LimitLocationSpec | None = None
    limit_rotation: LimitRotationSpec | None = None
    follow_path: FollowPathSpec | None = None


CONSTRAINT_KINDS: tuple[str, ...] = tuple(ConstraintEntry.model_fields)


class LayerSpec(StrictModel):
    """An animation layer over the scene's own channels (bottom first)."""

    name: Name
    mode: Literal["override", "additive"] = "override"
    weight: ParamValue = Field(1.0, description="a number or a channel")
    mute: bool = False
    solo: bool = Field(False, description="when any layer is solo, only solo layers play")
    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict,
        description="clip path (objects/ball/position.y, camera/fov, "
        "skeletons/walker/LeftKnee.x) -> channel",
    )


class SkeletonLayerSpec(LayerSpec):
    """A layer of one skeleton: channels named by parameter (LeftKnee.x)."""

    channels: dict[str, ChannelSpec] = Field(
        default_factory=dict, description="parameter name -> channel"
    )
