"""The scene file schema of the ``secondary`` skeleton modifier (a pydantic model).

Standalone (it imports nothing of the other schema modules), so that
:mod:`.schema_channels` can list it among the skeleton modifiers; the modifier itself is
applied by :mod:`animkit.io.scenefile.physics` once the primary animation is known.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SecondarySpec"]

_NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
_Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class SecondarySpec(BaseModel):
    """Spring chains driven by the primary animation (follow-through and overlapping
    action from physics: a tail, an antenna, a lamp's cable): the parameters of ``joints``
    move by :func:`animkit.dynamics.secondary`, pulled towards the keyed values."""

    model_config = ConfigDict(extra="forbid", strict=True, populate_by_name=False)

    joints: list[str] = Field(min_length=1, description="the chain's joints, by name")
    stiffness: _NonNegative | list[_NonNegative] = Field(
        50.0, description="torque per radian: one number or one per chain parameter"
    )
    damping: _NonNegative | list[_NonNegative] = Field(
        1.0, description="torque per radian per second: one number or one per chain parameter"
    )
    max_step: _Positive = Field(1 / 480, description="longest integration step, seconds")
