"""A short, derandomized fuzzing pass over every parser, and a check of the judge itself.

The full pass is ``python scripts/fuzz.py --inputs 100000``; this one runs the same targets
(tests/fuzz/targets.py) on a few dozen inputs each, drawn by hypothesis (derandomized by the
conftest profile), in this process. Every input must load with finite results or be refused
with an AnimkitError that names the place.
"""

from __future__ import annotations

import argparse
import importlib.util
import random
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from animkit.errors import InputError
from tests.fuzz import targets as tg
from tests.fuzz.base import Case, Target

ROOT = Path(__file__).resolve().parents[2]
Body = Callable[[Path], None]


def _pass(name: str, rnd: random.Random, tmp_path_factory: pytest.TempPathFactory) -> None:
    case = tg.TARGETS[name].make(rnd)
    folder = tmp_path_factory.mktemp(name)
    outcome, detail = tg.judge(case, folder)
    assert outcome in ("ok", "refused"), f"{outcome}: {detail}\n{case.note}\n{_shown(case)}"


def _shown(case: Case) -> str:
    """The input's text files, cut short, for the failure message."""
    return "\n".join(
        f"--- {name}\n{content[:1500].decode('utf-8', 'replace')}"
        for name, content in case.files.items()
        if name.startswith(("input", "scene"))
    )


@pytest.mark.parametrize("name", sorted(tg.TARGETS))
def test_every_input_loads_or_is_refused_naming_the_place(
    name: str, tmp_path_factory: pytest.TempPathFactory
) -> None:
    @settings(max_examples=25, suppress_health_check=list(HealthCheck))
    @given(st.randoms(use_true_random=False))
    def check(rnd: random.Random) -> None:
        _pass(name, rnd, tmp_path_factory)

    check()


# ----------------------------------------------------------------- the judge and runner
def _load_runner() -> Any:
    spec = importlib.util.spec_from_file_location("animkit_fuzz", ROOT / "scripts/fuzz.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _Bad(Target):
    warm_up = False

    def __init__(self, name: str, body: Any) -> None:
        self.name = name
        self.body = body

    def make(self, rng: random.Random) -> Case:
        return Case({"input.txt": b"x"}, self.body, ("input.txt:",))


def _runner(
    monkeypatch: pytest.MonkeyPatch, targets: Mapping[str, Target | Body]
) -> tuple[Any, Callable[..., Any]]:
    """scripts/fuzz.py with ``targets`` (name -> a target, or the body of its one input.txt
    input) in its table for the test, and ``run(**given)``: ``fuzz.run`` over them with the
    command line's options, one worker, seed 0, 512 MiB, no time budget, nothing saved,
    quiet, but for those given (``inputs``, ``time_limit`` and ``wall_limit`` always are)."""
    fuzz = _load_runner()
    for name, target in targets.items():
        made = target if isinstance(target, Target) else _Bad(name, target)
        monkeypatch.setitem(fuzz.tg.TARGETS, name, made)

    def run(**given: Any) -> Any:
        options = {
            "targets": list(targets),
            "seed": 0,
            "workers": 1,
            "memory_limit": 512,
            "seconds": None,
            "failures": None,
            "quiet": True,
            **given,
        }
        return fuzz.run(argparse.Namespace(**options))

    return fuzz, run


def _spin(folder: Path) -> None:
    while True:
        pass


def _hog(folder: Path) -> None:
    np.ones(2**31)


def _sleep(folder: Path) -> None:
    time.sleep(60)


def _unlocated(folder: Path) -> None:
    raise InputError("no place named")


def _located(folder: Path) -> None:
    raise InputError("input.txt:3: a place named")


def _crash(folder: Path) -> None:
    raise KeyError("x")


def _nan(folder: Path) -> None:
    tg.finite("result", np.array([np.nan]))


def _numpy_warning(folder: Path) -> None:
    np.float64(1e308) * 10


def test_the_runner_tells_each_kind_of_failure(monkeypatch: pytest.MonkeyPatch) -> None:
    kinds = {
        "spin": (_spin, "timeout"),
        "hog": (_hog, "memory"),
        "sleep": (_sleep, "hang"),
        "unlocated": (_unlocated, "unlocated"),
        "located": (_located, "refused"),
        "crash": (_crash, "crash"),
        "nan": (_nan, "nonfinite"),
        "numpy": (_numpy_warning, "warning"),
    }
    _, run = _runner(monkeypatch, {name: body for name, (body, _) in kinds.items()})
    report = run(inputs=1, workers=2, time_limit=0.5, wall_limit=5.0)
    for name, (_, outcome) in kinds.items():
        assert report["targets"][name]["outcomes"] == {outcome: 1}, name
    failed = {f["target"] for f in report["failures"]}
    assert failed == set(kinds) - {"located"}


def _compile_then_refuse(folder: Path) -> None:
    """Compiles a kernel of its own (uncached: every worker compiles it afresh; a
    compilation costs far more than the 0.05 s limit below), then spins for less than
    the limit, then is refused."""
    import numba

    @numba.njit(cache=False)
    def kernel(x: np.ndarray) -> float:
        total = 0.0
        for i in range(x.shape[0]):
            total += np.sin(x[i]) * np.cos(x[i])
        return total

    kernel(np.ones(3))
    _located(folder)


def test_a_kernel_compiled_during_an_input_is_not_timed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """seed 47 bvh #358 (a 5,000-joint chain) was called a timeout: it was the first input
    large enough to take the compiled forward kinematics, whose compilation (7 s, once per
    install) was timed as the input's; the timeout killed the compilation before its
    machine code was cached, so every fresh worker paid it again."""
    _, run = _runner(monkeypatch, {"compile": _compile_then_refuse, "spin": _spin})
    report = run(inputs=2, chunk=2, time_limit=0.05, wall_limit=30.0)
    assert report["targets"]["compile"]["outcomes"] == {"refused": 2}
    assert report["targets"]["spin"]["outcomes"] == {"timeout": 2}  # the timer still runs


def test_a_kernel_compiled_during_an_input_is_not_held_to_its_memory_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """seed 47 scene #33431 ended in a MemoryError outside the loader in its worker and was
    refused when judged alone: the address space that LLVM reserves for a compilation
    counted against the input's limit."""
    _, run = _runner(monkeypatch, {"compile": _compile_then_refuse, "hog": _hog})
    report = run(inputs=1, chunk=1, time_limit=5.0, memory_limit=8, wall_limit=30.0)
    assert report["targets"]["compile"]["outcomes"] == {"refused": 1}
    assert report["targets"]["hog"]["outcomes"] == {"memory": 1}  # the limit still holds


class _Mixed(Target):
    """Inputs that spin (about one in four, by the input's own random stream) or are
    refused: a worker's job goes on past a timeout, in a fresh worker."""

    warm_up = False
    name = "mixed"

    def make(self, rng: random.Random) -> Case:
        spin = rng.random() < 0.25
        return Case(
            {"input.txt": b"x"}, _spin if spin else _located, ("input.txt:",), note=str(spin)
        )


def test_a_job_goes_on_after_a_failure_and_every_index_is_judged_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _, run = _runner(monkeypatch, {"mixed": _Mixed()})
    n = 12
    spins = [i for i in range(n) if tg.case_for("mixed", 3, i).note == "True"]
    assert 0 < len(spins) < n
    report = run(inputs=n, seed=3, chunk=5, time_limit=0.2, wall_limit=30.0)
    assert report["targets"]["mixed"]["outcomes"] == {
        "refused": n - len(spins),
        "timeout": len(spins),
    }
    assert sorted(f["index"] for f in report["failures"]) == spins


def _located_later(folder: Path) -> None:
    time.sleep(1.0)  # answers while the runner saves the other target's failure
    _located(folder)


def test_a_worker_that_answered_while_the_runner_was_busy_is_no_hang(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """seed 21 expression #3104 was called a hang: the runner spent longer than the wall
    limit saving another target's failing input (regenerated in the runner), and the
    expression worker's answers waited unread in its pipe meanwhile."""
    fuzz, run = _runner(monkeypatch, {"crash": _crash, "located": _located_later})
    save = fuzz._save

    def slow_save(*args: Any) -> None:
        time.sleep(3.0)
        save(*args)

    monkeypatch.setattr(fuzz, "_save", slow_save)
    failures = str(tmp_path / "failures")
    report = run(inputs=3, chunk=1, time_limit=1.0, wall_limit=2.0, failures=failures)
    assert report["targets"]["crash"]["outcomes"] == {"crash": 3}
    assert report["targets"]["located"]["outcomes"] == {"refused": 3}


class _Explodes(Target):
    """An input whose making itself allocates without bound (the runner makes a failing
    input again to save it: seed 21 left a runner of 15 GB doing so)."""

    warm_up = False
    name = "explodes"

    def make(self, rng: random.Random) -> Case:
        np.ones(2**40 // 8)  # 1 TiB: refused at once under the limits
        raise AssertionError("unreachable")  # pragma: no cover


def test_an_input_whose_making_explodes_is_saved_without_taking_the_runner_down(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    _, run = _runner(monkeypatch, {"explodes": _Explodes()})
    failures = str(tmp_path / "failures")
    report = run(inputs=2, seed=4, time_limit=1.0, wall_limit=30.0, failures=failures)
    assert report["targets"]["explodes"]["outcomes"] == {"memory": 2}
    for i in range(2):
        saved = tmp_path / "failures" / f"explodes-4-{i}" / "outcome.txt"
        assert saved.read_text().startswith("memory: MemoryError outside the loader")


_KEPT: list[Any] = []


def _keeps(folder: Path) -> None:
    _KEPT.append(np.ones(150 * 2**20 // 8))  # held after the input, as a cache would be
    raise InputError("input.txt:1: refused after allocating")


def test_each_input_gets_the_memory_limit_beyond_what_earlier_inputs_kept(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """seed 13 scene #3867 failed 'memory' outside the loader alone of its job: the limit
    was set once, at the worker's start, so what earlier inputs left allocated counted
    against later ones. Four inputs that each keep 150 MiB, under a 256 MiB limit."""
    _, run = _runner(monkeypatch, {"keeps": _keeps})
    report = run(inputs=4, time_limit=5.0, memory_limit=256, wall_limit=60.0)
    assert report["targets"]["keeps"]["outcomes"] == {"refused": 4}


def test_the_harness_writes_deep_shared_values_within_its_bounds() -> None:
    """A value nested 3,000 deep, copied 3,000 times into a document (the edit that once
    exhausted the harness itself): copied without recursion errors and written cut at
    MAX_CHARS, for both formats."""
    from tests.fuzz import mutate as mu

    deep: Any = 0
    for _ in range(3000):
        deep = {"a": deep}
    doc = {"objects": [mu.copy_value(deep) for _ in range(3000)]}
    for fmt in ("json", "yaml"):
        text = mu.dump_document(random.Random(0), doc, fmt)
        assert 1000 < len(text) <= mu.MAX_CHARS
        assert text.startswith('{"objects": [{"a": {"a": ')


def test_flow_writes_what_the_iterative_writer_writes() -> None:
    """The json.dumps path of mutate.flow (the runner's speed) writes the same text as the
    iterative writer, for edited seed documents and for the data it must step aside for."""
    from tests.fuzz import base
    from tests.fuzz import mutate as mu

    rng = random.Random(5)
    docs: list[Any] = []
    for i in range(len(base.scene_seeds())):
        docs.append(base.scene_seed_data(i))
    for i in range(len(base.gltf_seeds())):
        docs.append(base.gltf_seed_parts(i)[0])
    for d in list(docs):
        for _ in range(6):
            docs.append(mu.tree_edit(rng, base.fresh(d)))
    deep: Any = 1
    for _ in range(5000):
        deep = [deep]
    docs += [
        {True: 1, None: 2, 3: [1.5, float("nan"), -float("inf")]},
        {"big": 10**5000, "fits": 10**3000, "s": "\ud800 é \x00"},
        deep,
        [{"a": [0] * 50} for _ in range(5000)],  # more than MAX_VALUES values
        ("tuple", 1),
    ]
    for d in docs:
        assert mu.flow(d) == mu.flow_iterative(d)
