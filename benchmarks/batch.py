"""``batch convert`` over 200 BVH files: a pool of 1 and 2 processes, and a Dask LocalCluster
of 2 worker processes against the pool of 2.

The files are cut from the shared captures (``--frames`` frames each, CMU and LAFAN1 in
turn) into a temporary folder; each run converts all of them to .glb into a fresh folder.
Each figure is the wall time of ``ak.batch.run`` from start to the last output, the
processor time its workers spent on the files (``BatchReport.cpu_seconds``), and, apart,
its startup (starting the pool or connecting to the cluster, and preparing every worker
once: animkit imported, its compiled kernels loaded). Files go in tasks of several
(``--chunk``, default ``ak.batch.run``'s). The cluster is started once before the timings,
as a long-lived cluster would be; its first batch prepares its workers (in the startup),
later batches find them warm. The configurations run in turn for ``--repeat`` rounds and
the fastest of each is shown; the load average of the machine is printed beside each.

    python benchmarks/batch.py [--files 200] [--frames 240] [--chunk N] [--repeat 2]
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


def timed(folder: Path, out: Path, **kw: object) -> tuple[float, float, float, float]:
    """(seconds, startup seconds, load average over the last minute, the workers' processor
    seconds on the files) of one batch."""
    start = time.perf_counter()
    report = ak.batch.run("convert", str(folder / "*.bvh"), out, progress=None, **kw)  # type: ignore[arg-type]
    seconds = time.perf_counter() - start
    assert report.count("failed") == 0, report.table()
    return seconds, report.startup, os.getloadavg()[0], report.cpu_seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--files", type=int, default=200)
    parser.add_argument("--frames", type=int, default=240)
    parser.add_argument("--chunk", type=int, default=None, help="files per task")
    parser.add_argument("--repeat", type=int, default=2, help="rounds; the fastest is shown")
    args = parser.parse_args()
    from distributed import LocalCluster

    kw = {"chunk": args.chunk}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        src = root / "in"
        src.mkdir()
        make_files(src, args.files, args.frames)
        ak.io.convert(str(src / "take_000.bvh"), str(root / "warm.glb"))  # this process
        runs: dict[str, list[tuple[float, float, float, float]]] = {}
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            for r in range(args.repeat):  # the configurations in turn, so load hits all alike
                for name, opts in (("one", {"workers": 1}), ("two", {"workers": 2}),
                                   ("dask", {"scheduler": cluster.scheduler_address})):  # fmt: skip
                    runs.setdefault(name, []).append(timed(src, root / f"{name}{r}", **opts, **kw))
        resumed = timed(src, root / "two0", workers=2, **kw)
        one, two = min(runs["one"]), min(runs["two"])
        dask, dask_again = runs["dask"][0], min(runs["dask"][1:], default=runs["dask"][0])
    n = args.files
    print(f"\nbatch convert, {n} BVH files of {args.frames} frames -> .glb, "
          f"{os.cpu_count()} cores, the fastest of {args.repeat} rounds\n")  # fmt: skip
    print("| run | seconds | of which startup | files/s | processor s on the files | "
          "load average | ratio |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")

    def row(name: str, r: tuple[float, float, float, float], ratio: str) -> None:
        print(f"| {name} | {r[0]:.2f} | {r[1]:.2f} | {n / r[0]:.1f} | {r[3]:.2f} | {r[2]:.1f} "
              f"| {ratio} |")  # fmt: skip

    row("pool, 1 worker", one, "1.00")
    row("pool, 2 workers", two, f"speed-up {one[0] / two[0]:.2f}")
    for name, r in (("Dask LocalCluster, 2 workers, first batch", dask),
                    ("the same cluster, later batches (workers warm)", dask_again)):  # fmt: skip
        row(name, r, f"overhead vs pool {r[0] / two[0] - 1:+.0%}, without startups "
            f"{(r[0] - r[1]) / (two[0] - two[1]) - 1:+.0%}")  # fmt: skip
    print(f"| rerun, all outputs complete (resumed) | {resumed[0]:.2f} | | | | {resumed[2]:.1f} "
          "| |")  # fmt: skip


if __name__ == "__main__":
    main()
