"""The failure classes the fuzz runs found, each checked in general (not only the sample
that showed it): scripts/fuzz.py names them by target, seed and index."""

from __future__ import annotations

import ast
import json
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from animkit.channels import _ir, expression
from animkit.channels.expression import ExpressionError
from animkit.errors import AnimkitError
from animkit.io import load_scene
from animkit.io.scenefile.schema_channels import OneKindModel, SquashStretchSpec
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
def test_a_constraint_of_no_kind_or_several_is_named_by_its_entry(
    entry: dict[str, Any], found: str
) -> None:
    parsed = ConstraintEntry.model_validate(entry, strict=False)
    assert parsed.not_one() == f"expected one of {', '.join(CONSTRAINT_KINDS)}; found {found}"


def test_every_one_kind_model_names_an_empty_mapping() -> None:
    models = _models(OneKindModel)
    assert ConstraintEntry in models
    for model in models:
        problem = model.model_validate({}).not_one()
        assert problem is not None and problem.startswith("expected ")
        assert problem.endswith("; found none")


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


# -------------------------------------------- scene: N copies of one object cost O(N)
def _copies(tmp_path: Path, n: int, extra: str = "") -> Path:
    """examples/scenes/bounce.yaml with its ball copied ``n`` times, ``extra`` added to its
    expression (seed 0 scene #1004: 3,001 copies took ~6 s to load, in squash-and-stretch
    defaults and expression parses)."""
    root = Path(__file__).resolve().parents[2]
    doc = yaml.safe_load((root / "examples/scenes/bounce.yaml").read_text())
    ball = doc["objects"][0]
    ball["channels"]["position.y"]["expression"] += extra
    doc["objects"] = [{**ball, "name": f"ball{i}"} for i in range(n)]
    path = tmp_path / f"copies{n}{len(extra)}.json"
    path.write_text(json.dumps(doc))
    return path


def _calls(fn: Any) -> int:
    count = 0

    def tally(frame: Any, event: str, arg: Any) -> None:
        nonlocal count
        if event == "call":
            count += 1

    sys.setprofile(tally)
    try:
        fn()
    finally:
        sys.setprofile(None)
    return count


def test_a_scene_of_n_copies_costs_linear_work_and_parses_its_expression_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from animkit.io.scenefile import modifiers as mods

    load_scene(_copies(tmp_path, 2))  # the other caches warm
    parses: list[str] = []
    defaults: list[int] = []
    parse, find = ast.parse, mods.squash_defaults

    def parse_counted(source: str, *args: Any, **kwargs: Any) -> Any:
        parses.append(source)
        return parse(source, *args, **kwargs)

    def find_counted(*args: Any) -> Any:
        defaults.append(1)
        return find(*args)

    monkeypatch.setattr(ast, "parse", parse_counted)
    monkeypatch.setattr(mods, "squash_defaults", find_counted)
    paths = {n: _copies(tmp_path, n, " + 0.125") for n in (4, 8, 16)}
    for p in paths.values():
        load_scene(p)
    assert len(parses) == 1  # one text, parsed once for all 28 objects
    assert len(defaults) == 28  # each object's motion looked at once (the sample check)
    calls = {n: _calls(lambda p=p: load_scene(p)) for n, p in paths.items()}
    per_object = (calls[8] - calls[4]) / 4
    assert calls[16] - calls[8] == pytest.approx(8 * per_object, rel=0.02)
    assert calls[4] > 4 * per_object  # the fixed part: per_object is the copies' own

    # a scene refused before its channels are sampled (all its copies named alike, as in
    # #1004) looks at no motion for the defaults
    defaults.clear()
    alike = json.loads(paths[16].read_text())
    for obj in alike["objects"]:
        obj["name"] = "ball"
    paths[0] = tmp_path / "alike.json"
    paths[0].write_text(json.dumps(alike))
    with pytest.raises(AnimkitError, match=r"objects\[15\]\.name: duplicate object name"):
        load_scene(paths[0])
    assert defaults == []

    # found when first needed, once, and the same as found at once (as before)
    scene = load_scene(paths[4])
    stretch = scene.channels["objects/ball2/stretch"]
    assert isinstance(stretch, mods.MotionDefaults)
    defaults.clear()
    assert stretch.reference_speed > 0 and np.isfinite(stretch.sample(np.arange(3.0))).all()
    assert defaults == []
    spec = SquashStretchSpec.model_validate({"strength": 0.35})
    eager = find(stretch.motion, spec, (0, 96), 24.0, stretch)
    assert (stretch.reference_speed, stretch.ground, stretch.contact) == eager
    assert stretch.ground == pytest.approx(0.375, abs=1e-4)  # radius + 0.125: the lowest


def test_squash_defaults_are_found_once_when_first_read_and_are_read_only() -> None:
    from animkit.channels import squash_stretch
    from animkit.curves import cubic_spline
    from animkit.io.scenefile.modifiers import MotionDefaults

    motion = cubic_spline([0.0, 0.5, 1.0], [[0.0, 2.0, 0.0], [1.0, 0.2, 0.0], [2.0, 2.0, 0.0]])
    made = squash_stretch(motion, strength=0.4)
    found: list[int] = []

    def find() -> tuple[float, float, float]:
        found.append(1)
        return 3.0, 0.25, 0.125

    lazy = MotionDefaults(made, find)
    assert found == []  # made, not yet looked at
    t = np.linspace(0.0, 1.0, 9)
    eager = squash_stretch(motion, strength=0.4, reference_speed=3.0, ground=0.25, contact=0.125)
    np.testing.assert_array_equal(lazy.sample(t), eager.sample(t))
    assert (lazy.reference_speed, lazy.ground, lazy.contact) == (3.0, 0.25, 0.125)
    assert found == [1]
    assert (made.reference_speed, made.ground, made.contact) == (1.0, 0.0, 0.05)  # untouched
    for stretch in (made, lazy):
        with pytest.raises(AttributeError, match="read-only"):
            stretch.ground = 1.0


# ---------------------------------- scene: file names the file system cannot encode
@pytest.mark.parametrize("name", ["\ud800", "a\udfff.bvh", "x\ud83d.png"])
@pytest.mark.parametrize("field", ["bvh", "urdf", "image", "output"])
def test_a_file_name_with_a_lone_surrogate_is_a_located_refusal(
    tmp_path: Path, name: str, field: str
) -> None:
    """seed 13 scene #4304: ``"bvh": "\\ud800"`` (a JSON escape) ended in UnicodeEncodeError
    from the file system call."""
    doc: dict[str, Any] = {"frame_range": [0, 4]}
    where = {"bvh": "skeletons[0].bvh", "urdf": "skeletons[0].urdf"}.get(field)
    if field in ("bvh", "urdf"):
        doc["skeletons"] = [{"name": "s", field: name}]
    elif field == "image":
        doc["objects"] = [{"name": "p", "shape": "image", "image": name}]
        where = "objects[0].image"
    else:
        doc["render"] = {"output": name}
        where = "render.output"
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(AnimkitError) as info:
        load_scene(path)
    assert f"{path}:1: {where}: expected a " in str(info.value)
    assert "file" in str(info.value) and repr(name) in str(info.value)
