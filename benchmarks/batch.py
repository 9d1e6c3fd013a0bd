"""``batch convert`` over 200 BVH files: a pool of 1 and 2 processes, and a Dask LocalCluster
of 2 worker processes against the pool of 2.

The files are cut from the shared captures (``--frames`` frames each, CMU and LAFAN1 in
turn) into a temporary folder; each run converts all of them to .glb into a fresh folder,
wall time of ``ak.batch.run`` from start to the last output. The pool's workers are forked
from this process, which has animkit imported; the cluster's workers import it once before
the timing, as long-lived cluster workers would have.

    python benchmarks/batch.py [--files 200] [--frames 240]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import animkit as ak

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "bvh"


def make_files(folder: Path, count: int, frames: int) -> None:
    clips = [
        ak.io.load_bvh(DATA / "cmu_05_20_mb.bvh"),
        ak.io.load_bvh(DATA / "freemocap_lafan1skel_bvhtools_test.bvh"),
    ]
    for i in range(count):
        clip = clips[i % 2]
        start = (i // 2 * 37) % (clip.num_frames - frames)
        part = ak.Motion(clip.skeleton, clip.params[start : start + frames], clip.frame_time)
        ak.io.save_bvh(folder / f"take_{i:03d}.bvh", part)


def timed(folder: Path, out: Path, **kw: object) -> float:
    start = time.perf_counter()
    report = ak.batch.run("convert", str(folder / "*.bvh"), out, progress=None, **kw)  # type: ignore[arg-type]
    seconds = time.perf_counter() - start
    assert report.count("failed") == 0, report.table()
    return seconds


def _warm(src: str, out: str) -> None:
    """Convert one file, so that the worker has animkit imported and its compiled kernels
    loaded (the pool's forked workers inherit both from this process)."""
    import os

    ak.io.convert(src, f"{out}.{os.getpid()}.glb")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--files", type=int, default=200)
    parser.add_argument("--frames", type=int, default=240)
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        src = root / "in"
        src.mkdir()
        make_files(src, args.files, args.frames)
        _warm(str(src / "take_000.bvh"), str(root / "warm"))
        one = timed(src, root / "pool1", workers=1)
        two = timed(src, root / "pool2", workers=2)
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            with Client(cluster) as client:  # long-lived workers: animkit imported once
                client.run(_warm, str(src / "take_000.bvh"), str(root / "warm"))
            dask = timed(src, root / "dask2", scheduler=cluster.scheduler_address)
        resumed = timed(src, root / "pool2", workers=2)
    n = args.files
    print(f"\nbatch convert, {n} BVH files of {args.frames} frames -> .glb\n")
    print("| run | seconds | files/s | ratio |")
    print("|---|---|---|---|")
    print(f"| pool, 1 worker | {one:.2f} | {n / one:.1f} | 1.00 |")
    print(f"| pool, 2 workers | {two:.2f} | {n / two:.1f} | speed-up {one / two:.2f} |")
    print(f"| Dask LocalCluster, 2 workers | {dask:.2f} | {n / dask:.1f} | "
          f"overhead vs pool {dask / two - 1:+.0%} |")  # fmt: skip
    print(f"| rerun, all outputs complete (resumed) | {resumed:.2f} | | |")


if __name__ == "__main__":
    main()
