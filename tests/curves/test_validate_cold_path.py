"""The key checks' numpy path (taken while their kernels are cold) finds the same first
bad time and the same first non-finite value as the compiled kernels."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from animkit.curves import _validate
from animkit.skeleton import compiling

_SPECIAL = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 1.0, 1.0 + 1e-13, -1e300])
_TIMES = st.lists(st.one_of(st.floats(-1e3, 1e3), _SPECIAL), min_size=1, max_size=12)


def _cold(mp: pytest.MonkeyPatch) -> None:
    """The kernels as on a first run: not called in this process, not in the cache."""
    mp.setattr(compiling, "_warm", set())
    mp.setattr(compiling, "_on_disk", set())
    mp.setattr(compiling, "_small", {})
    mp.setattr(compiling, "_cached", lambda dispatcher: False)


@given(_TIMES, st.booleans())
def test_numpy_checks_equal_the_kernels(values: list[float], sort: bool) -> None:
    t = np.array(sorted(values) if sort else values, dtype=np.float64)
    with pytest.MonkeyPatch.context() as mp:
        _cold(mp)
        bad, non_finite = _validate.first_bad_time(t), _validate.first_non_finite(t)
        assert not compiling._warm  # the numpy path answered
    assert bad == _validate._first_bad_time(t)
    assert non_finite == _validate._first_non_finite(t)


def test_increasing_keys_closer_than_the_gap(monkeypatch: pytest.MonkeyPatch) -> None:
    _cold(monkeypatch)
    t = np.array([0.0, 1.0, 1.0 + 1e-13, 2.0, np.nan])
    assert _validate.first_bad_time(t) == 2
    assert _validate.first_non_finite(t) == 4
    assert not compiling._warm
