"""The one-kind entries of the scene schema (IK constraints, modifiers, constraints)."""

from __future__ import annotations

import pytest

from animkit.io.scenefile.schema import IKEntry
from animkit.io.scenefile.schema_channels import ObjectModifier, OneKindModel, SkeletonModifier
from animkit.io.scenefile.schema_graph import CONSTRAINT_KINDS, ConstraintEntry

ENTRIES = [IKEntry, ObjectModifier, SkeletonModifier, ConstraintEntry]


@pytest.mark.parametrize("model", ENTRIES)
def test_schema_says_one_property(model: type[OneKindModel]) -> None:
    schema = model.model_json_schema()
    assert (schema["minProperties"], schema["maxProperties"]) == (1, 1)
    assert schema["additionalProperties"] is False  # still strict
    assert list(schema["properties"]) == model.kinds()


def test_kinds_in_schema_order() -> None:
    assert IKEntry.kinds() == ["position", "orientation", "pose", "pole"]
    assert ObjectModifier.kinds() == [
        "squash_stretch",
        "anticipation",
        "follow_through",
        "timing",
    ]
    assert list(CONSTRAINT_KINDS) == ConstraintEntry.kinds()


def test_given_and_not_one() -> None:
    one = IKEntry.model_validate({"pole": {"joint": "b", "root": "a", "effector": "c",
                                           "target": [0.0, 1.0, 0.0]}})  # fmt: skip
    ((kind, spec),) = one.given()
    assert kind == "pole" and spec is one.pole
    assert one.not_one() is None
    two = ObjectModifier.model_validate(
        {"squash_stretch": {}, "timing": {"hold": {"time": 0.5, "duration": 1.0}}}
    )
    assert [k for k, _ in two.given()] == ["squash_stretch", "timing"]
    assert two.not_one("one modifier, one of") == (
        "expected one modifier, one of squash_stretch, anticipation, follow_through, timing; "
        "found squash_stretch, timing"
    )
    assert ConstraintEntry.model_validate({}).not_one() == (
        f"expected one of {', '.join(CONSTRAINT_KINDS)}; found none"
    )
