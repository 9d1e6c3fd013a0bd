"""The failure classes the fuzz runs found, each checked in general (not only the sample
that showed it): scripts/fuzz.py names them by target, seed and index."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from animkit.channels import _ir, expression
from animkit.channels.expression import ExpressionError
from animkit.errors import AnimkitError
from animkit.io import load_scene
from animkit.io.scenefile.schema_channels import OneKindModel
from animkit.io.scenefile.schema_graph import CONSTRAINT_KINDS, ConstraintEntry


# ----------------------------------------------- scene: a one-kind entry with 0 or 2 kinds
def _models(cls: type) -> list[type]:
    out = []
    for sub in cls.__subclasses__():
        out += [sub, *_models(sub)]
    return out


@pytest.mark.parametrize(
    "entry, found",
    [
        ({}, "none"),
        ({"aim": None}, "none"),
        ({"aim": {"target": "b"}, "child_of": {"target": "b"}}, "child_of, aim"),
    ],
)
def test_the_schema_refuses_a_constraint_of_no_kind_or_several(
    entry: dict[str, Any], found: str
) -> None:
    with pytest.raises(ValidationError) as info:
        ConstraintEntry.model_validate(entry, strict=False)
    (err,) = info.value.errors()
    assert err["type"] == "one_kind"
    assert err["msg"] == f"expected one of {', '.join(CONSTRAINT_KINDS)}; found {found}"


def test_every_one_kind_model_refuses_an_empty_mapping() -> None:
    models = _models(OneKindModel)
    assert ConstraintEntry in models
    for model in models:
        with pytest.raises(ValidationError, match="expected one of"):
            model.model_validate({})


@pytest.mark.parametrize("owner", ["objects[1]", "camera"])
@pytest.mark.parametrize("entry", ["{}", "{aim: null}", "{aim: {target: a}, look_at: {target: a}}"])
def test_a_constraint_of_no_kind_or_several_is_a_located_refusal(
    tmp_path: Path, owner: str, entry: str
) -> None:
    """seed 7 scene #1120: a constraint mapping with no kind ended in StopIteration."""
    constraints = f"constraints: [{entry}]"
    text = textwrap.dedent(
        f"""\
        frame_range: [0, 10]
        camera:
          position: [0, 0, 5]
          {constraints if owner == "camera" else ""}
        objects:
          - {{name: a, shape: sphere}}
          - name: b
            shape: box
            {constraints if owner != "camera" else ""}
        """
    )
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(AnimkitError) as info:
        load_scene(path)
    message = str(info.value)
    line = 4 if owner == "camera" else 9
    assert f"{path}:{line}: {owner}.constraints[0]: expected one of child_of, " in message
    assert "; found " in message


# ------------------------------ expression: locating a non-finite value in a shared tree
def _counting(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    calls: list[str] = []
    for op, f in list(_ir.IMPL.items()):

        def counted(*args: Any, _f: Any = f, _op: str = op) -> Any:
            calls.append(_op)
            return _f(*args)

        monkeypatch.setitem(_ir.IMPL, op, counted)
    return calls


_GROWING = (
    "((abs(sin(omega*tau + theta0))*exp(-k*t)) / (abs(sin(omega*t + theta0))*exp(-k*t))) "
    "** ((abs(sin(omega*t + theta0))*exp(-k*t)) / (abs(sin(omega*t + theta0))*exp(-k*t)))"
)


@pytest.mark.parametrize("order", [3, 5, 8])
def test_a_non_finite_derivative_is_located_visiting_each_node_once(
    monkeypatch: pytest.MonkeyPatch, order: int
) -> None:
    """seed 7 expression #5201: the walk that names the culprit of a NaN went down every
    path of the shared derivative tree (exponential in the order: > 2 s at order 5)."""
    params = {"k": 2.3335870247552997, "omega": -1.4397718770729142, "theta0": -0.24656867555422757}
    e = expression(_GROWING, params, name="f")
    nodes, _ = _ir.size(e._tree_of(order))
    calls = _counting(monkeypatch)
    with pytest.raises(ExpressionError, match=r"^f '.*column \d+: .*not finite"):
        e.derivative(np.linspace(-5.0, 50.0, 64), order)
    assert len(calls) <= 2 * nodes  # evaluated once, then walked once


def _located_reference(node: _ir.Node, env: dict[str, Any]) -> _ir.Node | None:
    """The culprit by a plain recursive walk of every path (left to right)."""

    def walk(n: _ir.Node) -> tuple[Any, _ir.Node | None]:
        if n.op in ("num", "var"):
            v = _ir.evaluate(n, env)
            return v, None if np.isfinite(v) else n
        vals = []
        for a in n.args:
            v, bad = walk(a)
            if bad is not None:
                return v, bad
            vals.append(v)
        v = _ir.IMPL[n.op](*vals)
        return v, None if np.isfinite(v) else n

    return walk(node)[1]


@pytest.mark.parametrize(
    "src",
    [
        "sin(t) + log(t - 100)",
        "sqrt(t - 9) * log(t) + log(-t)",
        "exp(t) * (1 / (t - 2) + log(t - 3))",
        "t ** t + (t - 1) ** -1 + acos(t)",
        "max(log(t - 5), 1) + sqrt(4 - t)",
    ],
)
def test_the_culprit_is_the_one_a_walk_of_every_path_names(src: str) -> None:
    e = expression(src)
    for order in (0, 1, 2, 3):
        tree = e._tree_of(order)
        for t in (-2.0, 0.0, 1.0, 2.0, 3.0, 10.0):
            env = {"t": np.float64(t)}
            with np.errstate(all="ignore"):
                assert _ir.locate_non_finite(tree, env) is _located_reference(tree, env)
