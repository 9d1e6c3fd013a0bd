"""The first (compiling) call of a kernel says so on stderr; later calls say nothing."""

from __future__ import annotations

import pytest

from animkit.skeleton import compiling


class _Dispatcher:
    """Stands for a numba dispatcher whose first call compiles."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, x: int) -> int:
        if self.calls == 0:  # "compiling": wait until the notice went out (bounded)
            assert compiling._said.wait(timeout=10.0)
        self.calls += 1
        return 2 * x


def test_a_long_first_call_is_announced_once(monkeypatch, capsys):
    monkeypatch.setattr(compiling, "NOTICE_AFTER", 0.0)
    monkeypatch.setattr(compiling, "_said", compiling.threading.Event())
    monkeypatch.setattr(compiling, "_warm", set())
    kernel = _Dispatcher()
    assert compiling.first_call(kernel, 21) == 42
    err = capsys.readouterr().err
    assert err.count("animkit: compiling animkit's kernels to machine code") == 1
    assert err.count("\n") == 1  # one line
    assert compiling.first_call(kernel, 1) == 2  # compiled: no timer, no line
    assert capsys.readouterr().err == ""


def test_a_warm_kernel_is_called_directly(monkeypatch, capsys):
    monkeypatch.setattr(compiling, "_said", compiling.threading.Event())
    monkeypatch.setattr(compiling, "NOTICE_AFTER", 0.0)

    def kernel(x: int) -> int:
        return x + 1

    monkeypatch.setattr(compiling, "_warm", {kernel})
    assert compiling.first_call(kernel, 1) == 2
    assert capsys.readouterr().err == ""
    assert not compiling._said.is_set()
    with pytest.raises(TypeError):
        compiling.first_call(kernel)


def test_any_compilation_past_the_notice_time_is_announced(monkeypatch, capsys):
    import numba

    monkeypatch.setattr(compiling, "_said", compiling.threading.Event())
    monkeypatch.setattr(compiling, "NOTICE_AFTER", 0.0)

    @numba.njit(cache=False)
    def fresh(x: float) -> float:  # never compiled before: this call compiles it
        return x * 3.0

    assert fresh(2.0) == 6.0
    assert capsys.readouterr().err.count("animkit: compiling animkit's kernels") == 1
    assert fresh(1.0) == 3.0  # compiled: nothing more
    assert capsys.readouterr().err == ""


def test_the_notice_says_what_compiles(monkeypatch, capsys):
    """In words: the renderer, forward kinematics, the dynamics ... by the kernel's package."""
    from animkit.dynamics import _kernels
    from animkit.render import raster

    assert compiling.describe(raster.fill_triangles) == "the renderer"
    assert compiling.describe(_kernels.rnea_kernel).startswith("the dynamics kernels")
    assert compiling.describe(len) == "animkit's kernels"
    monkeypatch.setattr(compiling, "NOTICE_AFTER", 0.0)
    monkeypatch.setattr(compiling, "_said", compiling.threading.Event())
    monkeypatch.setattr(compiling, "_warm", set())
    kernel = _Dispatcher()
    kernel.__module__ = "animkit.render.raster"
    assert compiling.first_call(kernel, 1) == 2
    assert "animkit: compiling the renderer to machine code" in capsys.readouterr().err


def test_a_first_run_says_at_most_once_what_it_compiles(tmp_path):
    """A fresh process on an empty compiled-code cache: the first frame compiles the
    renderer's scan kernel (about 0.9 s of CPU, under NOTICE_AFTER on a free machine, so
    the notice may or may not come); stderr holds that one line at most, naming the
    renderer; run again (the kernel cached), nothing at all."""
    import os
    import subprocess
    import sys

    script = (
        "from animkit.demos.bounce import write_bounce\n"
        f"write_bounce({str(tmp_path / 'b.gif')!r}, size=(64, 48), frames=1, onion=False)\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    for first in (True, False):
        run = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600
        )
        assert run.returncode == 0, run.stderr
        said = run.stderr.count("animkit: compiling the renderer to machine code")
        assert said == run.stderr.count("\n")  # that line only
        assert said <= (1 if first else 0)
    assert any((tmp_path / "cache").rglob("*.nbi"))  # the first run cached what it compiled
