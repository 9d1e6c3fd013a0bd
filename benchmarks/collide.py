"""Sphere-pair contact: the k-d tree broad phase against testing all pairs.

Run: ``.venv/bin/python benchmarks/collide.py [--bodies 50] [--repeat 5]``

Free bodies with three shapes each (a sphere, an offset sphere and a capsule) placed at
random in a box whose side grows with the cube root of their number (a pile of constant
density); the contact rows of one step (:meth:`SpherePairs.rows`, the broad phase then the
narrow phase on the pairs it keeps) are built with ``SpherePairs.near`` and with every pair.
Both give the same rows (checked before timing); the ratio is all pairs / broad phase.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from animkit import dynamics as dyn
from animkit.dynamics.collide import ContactRows, SpherePairs
from animkit.skeleton import Free, SkeletonBuilder


def pile(bodies: int, rng: np.random.Generator):
    b = SkeletonBuilder()
    for i in range(bodies):
        b.add(f"j{i}", Free("ZYX"))
    sk = b.build()
    shapes: list = []
    for i in range(bodies):
        shapes += [(f"j{i}", 0.1), (f"j{i}", 0.05, (0.1, 0, 0)),
                   (f"j{i}", 0.04, (0, -0.1, 0), (0, 0.1, 0.05))]  # fmt: skip
    side = 0.5 * bodies ** (1 / 3)
    p = np.zeros(sk.dof)
    for i in range(bodies):
        p[6 * i : 6 * i + 3] = rng.uniform(0, side, 3)
        p[6 * i + 3 : 6 * i + 6] = rng.uniform(-3, 3, 3)
    return sk, dyn.Spheres(shapes), p


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--bodies", type=int, nargs="+", default=[34, 50, 100])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    print(f"{'shapes':>7} {'pairs':>7} {'kept':>6} {'broad ms':>9} {'all ms':>8} {'ratio':>6}")
    for bodies in args.bodies:
        sk, spheres, p = pile(bodies, rng)
        pd = 0.02 * rng.normal(size=sk.dof)  # a settling pile: slow bodies
        broad, every = SpherePairs(sk, spheres), SpherePairs(sk, spheres)
        every.near = lambda x, margin, every=every: every.pairs  # type: ignore[method-assign]

        def rows(pairs: SpherePairs, sk=sk, p=p, pd=pd) -> ContactRows:
            out = ContactRows()
            pairs.rows(sk, p, pd, 1 / 240, out)
            return out

        a, b = rows(broad), rows(every)
        assert np.array_equal(np.array(a.rows), np.array(b.rows)) and a.targets == b.targets
        kept = len(broad.near(broad.world(sk, p)[1], 0.05))
        t_broad = best(lambda rows=rows, broad=broad: rows(broad), args.repeat)
        t_all = best(lambda rows=rows, every=every: rows(every), args.repeat)
        print(f"{3 * bodies:7d} {len(broad.pairs):7d} {kept:6d} {1e3 * t_broad:9.2f} "
              f"{1e3 * t_all:8.2f} {t_all / t_broad:6.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
