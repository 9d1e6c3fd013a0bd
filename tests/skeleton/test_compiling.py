"""The first (compiling) call of a kernel says so on stderr; later calls say nothing."""

from __future__ import annotations

import pytest

from animkit.skeleton import compiling


class _Dispatcher:
    """Stands for a numba dispatcher: no signatures until its first call returns."""

    def __init__(self) -> None:
        self.signatures: list[str] = []

    def __call__(self, x: int) -> int:
        # "compiling": wait until the notice went out (bounded), then return
        said = compiling._said.wait(timeout=10.0)
        assert said
        self.signatures.append("int64")
        return 2 * x


def test_a_long_first_call_is_announced_once(monkeypatch, capsys):
    monkeypatch.setattr(compiling, "NOTICE_AFTER", 0.0)
    monkeypatch.setattr(compiling, "_said", compiling.threading.Event())
    kernel = _Dispatcher()
    assert compiling.first_call(kernel, 21) == 42
    err = capsys.readouterr().err
    assert err.count("preparing the compiled kernels") == 1
    assert compiling.first_call(kernel, 1) == 2  # compiled: no timer, no line
    assert capsys.readouterr().err == ""


def test_a_compiled_kernel_is_called_directly(monkeypatch, capsys):
    monkeypatch.setattr(compiling, "_said", compiling.threading.Event())

    def kernel(x: int) -> int:
        return x + 1

    kernel.signatures = ["int64"]  # type: ignore[attr-defined]
    assert compiling.first_call(kernel, 1) == 2
    assert capsys.readouterr().err == ""
    with pytest.raises(TypeError):
        compiling.first_call(kernel)
