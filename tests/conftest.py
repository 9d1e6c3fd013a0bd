"""Shared test fixtures: where the real files are, seeded random numbers."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"

# "ci" (the default) is derandomized, so a run is reproducible; "explore" searches anew
# with more examples each run: HYPOTHESIS_PROFILE=explore bash scripts/test.sh
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.register_profile("explore", max_examples=400, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """``../shared/data``: real motion-capture files. Missing data fails, never skips."""
    if not DATA.is_dir():
        pytest.fail(f"real test data missing: {DATA}")
    return DATA


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, so failures reproduce."""
    return np.random.default_rng(20261212)
