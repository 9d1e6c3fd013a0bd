"""The skeleton tests run the compiled kernels on every call, small ones included (the
numpy path of small calls has its own tests in test_small_path.py)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from animkit.skeleton import compiling


@pytest.fixture(autouse=True)
def _compiled_kernels(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setattr(compiling, "SMALL_WORK", -1)
    yield
