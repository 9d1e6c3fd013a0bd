"""BVH: load each real file and compute every joint's world position at every frame.

animkit (``load_bvh(path).positions()``) against pybvh (``read_bvh_file(path)
.node_positions()``) and bvhio (``readAsHierarchy`` then ``loadPose`` and ``PositionWorld``
per frame), side by side in one process, on the files of ``../shared/data/bvh``. Prints the
median wall time of each and the ratios (peer time / animkit time: above 1 means animkit is
faster). bvhio builds an object per joint and frame and takes seconds per file, so it runs
once per file (``--no-bvhio`` leaves it out).

    python benchmarks/bvh.py [--repeat 5] [--no-bvhio]
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from animkit.io import load_bvh

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "bvh"


def median_time(fn: Callable[[], object], repeat: int, warm_up: bool = True) -> float:
    """Median wall time of ``repeat`` calls, seconds (after one warm-up call)."""
    if warm_up:
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def animkit_positions(path: Path) -> np.ndarray:
    return load_bvh(path).positions()


def pybvh_positions(path: Path) -> np.ndarray:
    import pybvh

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pybvh guesses the up axis and says so
        return pybvh.read_bvh_file(path).node_positions()


def bvhio_positions(path: Path) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # bvhio's "import glm" is deprecated
        import bvhio

        root = bvhio.readAsHierarchy(str(path))
    joints = [j for j, _, _ in root.layout()]
    frames = root.getKeyframeRange()[1] + 1
    out = np.empty((frames, len(joints), 3))
    for f in range(frames):
        root.loadPose(f)
        for k, joint in enumerate(joints):
            out[f, k] = tuple(joint.PositionWorld)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-bvhio", action="store_true", help="leave out bvhio (slow)")
    args = parser.parse_args()
    files = sorted(DATA.glob("*.bvh"))
    if not files:
        raise SystemExit(f"no BVH files in {DATA}")
    header = f"{'file':<42} {'frames':>6} {'joints':>6} {'animkit':>9} {'pybvh':>9} {'ratio':>6}"
    if not args.no_bvhio:
        header += f" {'bvhio':>9} {'ratio':>7}"
    print(header)
    for path in files:
        positions = animkit_positions(path)  # also warms up the compiled FK
        ours = median_time(lambda p=path: animkit_positions(p), args.repeat)
        theirs = median_time(lambda p=path: pybvh_positions(p), args.repeat)
        line = (
            f"{path.name:<42} {positions.shape[0]:>6} {positions.shape[1]:>6} "
            f"{ours * 1e3:>7.1f}ms {theirs * 1e3:>7.1f}ms {theirs / ours:>5.2f}x"
        )
        if not args.no_bvhio:
            slow = median_time(lambda p=path: bvhio_positions(p), 1, warm_up=False)
            line += f" {slow:>8.2f}s {slow / ours:>6.0f}x"
        print(line, flush=True)


if __name__ == "__main__":
    main()
