"""``batch convert`` over 200 BVH files: a pool of 1 and 2 processes, and a Dask LocalCluster
of 2 worker processes against the pool of 2.

The files are cut from the shared captures (``--frames`` frames each, CMU and LAFAN1 in
turn) into a temporary folder; each run converts all of them to .glb into a fresh folder.
Each figure is the wall time of ``ak.batch.run`` from start to the last output, and, apart,
its startup (starting the pool or connecting to the cluster, and preparing every worker
once: animkit imported, its compiled kernels loaded). Files go in tasks of several
(``--chunk``, default ``ak.batch.run``'s). The cluster is started before the timing, as a
long-lived cluster would be; its workers are prepared inside the timing (in the startup).
The load average of the machine is printed beside each run.

    python benchmarks/batch.py [--files 200] [--frames 240]
"""

from __future__ import annotations

import argparse
import os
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


def timed(folder: Path, out: Path, **kw: object) -> tuple[float, float, float]:
    """(seconds, startup seconds, load average over the last minute) of one batch."""
    start = time.perf_counter()
    report = ak.batch.run("convert", str(folder / "*.bvh"), out, progress=None, **kw)  # type: ignore[arg-type]
    seconds = time.perf_counter() - start
    assert report.count("failed") == 0, report.table()
    return seconds, report.startup, os.getloadavg()[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--files", type=int, default=200)
    parser.add_argument("--frames", type=int, default=240)
    parser.add_argument("--chunk", type=int, default=None, help="files per task")
    args = parser.parse_args()
    from distributed import LocalCluster

    kw = {"chunk": args.chunk}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        src = root / "in"
        src.mkdir()
        make_files(src, args.files, args.frames)
        ak.io.convert(str(src / "take_000.bvh"), str(root / "warm.glb"))  # this process
        one = timed(src, root / "pool1", workers=1, **kw)
        two = timed(src, root / "pool2", workers=2, **kw)
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            dask = timed(src, root / "dask2", scheduler=cluster.scheduler_address, **kw)
            dask_again = timed(src, root / "dask2b", scheduler=cluster.scheduler_address, **kw)
        resumed = timed(src, root / "pool2", workers=2, **kw)
    n = args.files
    print(f"\nbatch convert, {n} BVH files of {args.frames} frames -> .glb, "
          f"{os.cpu_count()} cores\n")  # fmt: skip
    print("| run | seconds | of which startup | files/s | load average | ratio |")
    print("|---|---|---|---|---|---|")

    def row(name: str, r: tuple[float, float, float], ratio: str) -> None:
        print(f"| {name} | {r[0]:.2f} | {r[1]:.2f} | {n / r[0]:.1f} | {r[2]:.1f} | {ratio} |")

    row("pool, 1 worker", one, "1.00")
    row("pool, 2 workers", two, f"speed-up {one[0] / two[0]:.2f}")
    for name, r in (("Dask LocalCluster, 2 workers", dask),
                    ("the same cluster again (workers warm)", dask_again)):  # fmt: skip
        row(name, r, f"overhead vs pool {r[0] / two[0] - 1:+.0%}, without startups "
            f"{(r[0] - r[1]) / (two[0] - two[1]) - 1:+.0%}")  # fmt: skip
    print(f"| rerun, all outputs complete (resumed) | {resumed[0]:.2f} | | | {resumed[2]:.1f} | |")


if __name__ == "__main__":
    main()
