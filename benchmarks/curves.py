"""Curve evaluation and construction: animkit vs SciPy, side by side in one process.

Rows: 1,000-key cubic spline, Hermite and monotone curves evaluated at 1,000,000 sorted and
1,000,000 shuffled times; construction with 100,000 keys. Prints the median of several
runs for each library and the ratio (SciPy time / animkit time: above 1 means animkit is
faster).

    python benchmarks/curves.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline, PchipInterpolator

import animkit as ak


def best_of(fn: Callable[[], object], repeat: int) -> float:
    """Median wall time of ``repeat`` calls, seconds (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    rng = np.random.default_rng(0)

    k = 1000
    x = np.cumsum(rng.uniform(0.5, 1.5, k))
    y = rng.normal(size=k)
    m = rng.normal(size=k)
    n = 1_000_000
    sorted_t = np.linspace(x[0], x[-1], n)
    shuffled_t = rng.permutation(sorted_t)

    pairs = {
        "cubic spline": (ak.curves.cubic_spline(x, y, bc="not-a-knot"), CubicSpline(x, y)),
        "hermite": (ak.curves.hermite(x, y, m), CubicHermiteSpline(x, y, m)),
        "monotone": (ak.curves.monotone(x, y), PchipInterpolator(x, y)),
    }
    rows: list[tuple[str, float, float, str]] = []
    for name, (ours, theirs) in pairs.items():
        for label, t in (("sorted", sorted_t), ("shuffled", shuffled_t)):
            np.testing.assert_allclose(ours(t[:1000]), theirs(t[:1000]), rtol=1e-9, atol=1e-12)
            ta = best_of(lambda c=ours, tt=t: c(tt), args.repeat)
            ts = best_of(lambda c=theirs, tt=t: c(tt), args.repeat)
            rows.append((f"eval {name}, 1e6 {label} times", ta, ts, "samples/s"))

    kb = 100_000
    xb = np.cumsum(rng.uniform(0.5, 1.5, kb))
    yb = rng.normal(size=kb)
    mb = rng.normal(size=kb)
    builds: dict[str, tuple[Callable[[], object], Callable[[], object]]] = {
        "cubic spline (not-a-knot)": (
            lambda: ak.curves.cubic_spline(xb, yb, bc="not-a-knot"),
            lambda: CubicSpline(xb, yb),
        ),
        "cubic spline (natural)": (
            lambda: ak.curves.cubic_spline(xb, yb, bc="natural"),
            lambda: CubicSpline(xb, yb, bc_type="natural"),
        ),
        "hermite": (lambda: ak.curves.hermite(xb, yb, mb), lambda: CubicHermiteSpline(xb, yb, mb)),
        "monotone": (lambda: ak.curves.monotone(xb, yb), lambda: PchipInterpolator(xb, yb)),
    }
    for name, (fa, fs) in builds.items():
        ta = best_of(fa, args.repeat)
        ts = best_of(fs, args.repeat)
        rows.append((f"build {name}, 1e5 keys", ta, ts, "ms"))

    print(f"cores: {os.cpu_count()}, numpy {np.__version__}")
    print(f"{'row':<44} {'animkit':>14} {'SciPy':>14} {'ratio':>7}")
    for name, ta, ts, unit in rows:
        if unit == "samples/s":
            a, s = f"{n / ta / 1e6:9.1f} M/s", f"{n / ts / 1e6:9.1f} M/s"
        else:
            a, s = f"{ta * 1e3:9.2f} ms", f"{ts * 1e3:9.2f} ms"
        print(f"{name:<44} {a:>14} {s:>14} {ts / ta:6.2f}x")


if __name__ == "__main__":
    main()
