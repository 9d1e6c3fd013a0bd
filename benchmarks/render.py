"""Skeleton rendering: animkit's software renderer vs matplotlib's mplot3d, side by side.

Both draw the same 31-joint skeleton animation (the CMU capture ``cmu_05_20_mb.bvh`` from
``../shared/data/bvh``, or a synthetic 31-joint figure when that file or the BVH loader
is missing) at 640x480 and encode every frame to PNG bytes in memory:

- animkit: ``render_frames`` (octahedral bones, joint spheres, checker ground, contact
  shadow, 2x2 supersampling) then ``encode_png`` (zlib, level 1) -- and, as a second row,
  Pillow's PNG encoder at the same level;
- matplotlib: one ``Figure`` with a 3-D axes reused for every frame, one line per bone and
  a scatter of the joints, updated in place and saved with ``savefig(format="png")``.

Prints frames per second for each (the median of ``--repeat`` runs; the machine is shared
and noisy) and the ratio (animkit fps / matplotlib fps).

    python benchmarks/render.py [--frames 240] [--mpl-frames 60] [--repeat 3] [--size 640x480]
"""

from __future__ import annotations

import argparse
import io
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from animkit.render import Camera, Ground, encode_png, render_frames

BVH = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "bvh" / "cmu_05_20_mb.bvh"


def synthetic_figure(frames: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A 31-joint stick figure walking in place, positions (F, 31, 3) and parents (31,)."""
    # (parent, offset) per joint: hips, two legs of 5, spine/neck/head of 6, two arms of 7.
    joints: list[tuple[int, tuple[float, float, float]]] = [(-1, (0.0, 9.5, 0.0))]
    for side in (-1.0, 1.0):
        chain = [(1.0 * side, -0.3, 0.0), (0.2 * side, -4.2, 0.0), (0.0, -4.0, 0.0),
                 (0.0, -0.6, 0.9), (0.0, 0.0, 0.8)]  # fmt: skip
        parent = 0
        for off in chain:
            joints.append((parent, off))
            parent = len(joints) - 1
    spine_top = 0
    for off in [(0.0, 1.2, 0.0), (0.0, 1.3, 0.0), (0.0, 1.3, 0.0), (0.0, 1.2, 0.0),
                (0.0, 0.8, 0.0), (0.0, 1.0, 0.0)]:  # fmt: skip
        joints.append((spine_top, off))
        spine_top = len(joints) - 1
    chest = spine_top - 2
    for side in (-1.0, 1.0):
        chain = [(0.8 * side, 0.0, 0.0), (1.0 * side, 0.0, 0.0), (0.0, -2.8, 0.0),
                 (0.0, -2.5, 0.0), (0.0, -0.4, 0.0), (0.0, -0.4, 0.0),
                 (0.0, -0.3, 0.0)]  # fmt: skip
        parent = chest
        for off in chain:
            joints.append((parent, off))
            parent = len(joints) - 1
    parents = np.array([p for p, _ in joints])
    offsets = np.array([o for _, o in joints])
    t = np.arange(frames) / 30.0
    swing = 0.5 * np.sin(2 * np.pi * t)
    pos = np.zeros((frames, len(joints), 3))
    for j, p in enumerate(parents):
        rel = np.broadcast_to(offsets[j], (frames, 3)).copy()
        if 1 <= j <= 10:  # legs swing about x
            a = swing * (1 if j <= 5 else -1)
            y, z = rel[:, 1].copy(), rel[:, 2].copy()
            rel[:, 1] = np.cos(a) * y - np.sin(a) * z
            rel[:, 2] = np.sin(a) * y + np.cos(a) * z
        pos[:, j] = rel if p < 0 else pos[:, p] + rel
    return pos, parents


def load_animation(frames: int) -> tuple[NDArray[np.float64], NDArray[np.int64], str]:
    try:
        from animkit.io import load_bvh

        motion = load_bvh(BVH)
    except (ImportError, OSError) as exc:
        pos, parents = synthetic_figure(frames)
        return pos, parents, f"synthetic 31-joint figure ({exc.__class__.__name__})"
    n = min(frames, motion.params.shape[0])
    pos = motion.skeleton.fk(motion.params[:n])[..., :3, 3]
    parents = np.asarray(motion.skeleton.parents)
    real = sum(1 for name in motion.skeleton.joint_names if not name.endswith("_end"))
    return pos, parents, f"{BVH.name}: {real} joints (+{len(parents) - real} end sites)"


def run_animkit(
    pos: NDArray[np.float64], parents: NDArray[np.int64], size: tuple[int, int],
    encode: Callable[[NDArray[np.uint8]], bytes],
) -> tuple[float, int]:  # fmt: skip
    """Frames per second and the bytes of the last PNG."""
    camera = Camera.fit(pos, size)
    ground = Ground(height=float(pos[..., 1].min()), tile=5.0)
    warm = render_frames(pos[:2], camera, size, parents=parents, ground=ground)
    for img in warm:  # compile / load the kernels and fill the background cache
        encode(img)
    t0 = time.perf_counter()
    n = 0
    data = b""
    for img in render_frames(pos, camera, size, parents=parents, ground=ground):
        data = encode(img)
        n += 1
    return n / (time.perf_counter() - t0), len(data)


def run_matplotlib(
    pos: NDArray[np.float64], parents: NDArray[np.int64], size: tuple[int, int]
) -> tuple[float, int]:
    dpi = 100
    fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    bones = [(j, int(p)) for j, p in enumerate(parents) if p >= 0]
    lines = [ax.plot([0, 0], [0, 0], [0, 0], color="#e0a030", lw=2)[0] for _ in bones]
    scatter = ax.scatter(pos[0, :, 0], pos[0, :, 2], pos[0, :, 1], color="#404040", s=8)
    lo, hi = pos.min(axis=(0, 1)), pos.max(axis=(0, 1))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[2], hi[2])
    ax.set_zlim(lo[1], hi[1])

    def frame(p: NDArray[np.float64]) -> bytes:
        for line, (a, b) in zip(lines, bones, strict=True):
            line.set_data_3d([p[a, 0], p[b, 0]], [p[a, 2], p[b, 2]], [p[a, 1], p[b, 1]])
        scatter._offsets3d = (p[:, 0], p[:, 2], p[:, 1])
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
        return buf.getvalue()

    frame(pos[0])
    t0 = time.perf_counter()
    data = b""
    for p in pos:
        data = frame(p)
    return pos.shape[0] / (time.perf_counter() - t0), len(data)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=240, help="frames for animkit")
    parser.add_argument("--mpl-frames", type=int, default=60, help="frames for matplotlib")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each; the median counts")
    parser.add_argument("--size", default="640x480")
    args = parser.parse_args()
    w, h = (int(v) for v in args.size.lower().split("x"))
    pos, parents, what = load_animation(max(args.frames, args.mpl_frames))
    print(f"animation: {what}; {w}x{h}; PNG bytes per frame encoded in memory")
    ours, theirs = pos[: args.frames], pos[: args.mpl_frames]
    runs: dict[str, Callable[[], tuple[float, int]]] = {
        "animkit, zlib PNG": lambda: run_animkit(ours, parents, (w, h), encode_png),
        "animkit, Pillow PNG": lambda: run_animkit(
            ours, parents, (w, h), lambda im: encode_png(im, encoder="pillow")
        ),
        "animkit, no encoding": lambda: run_animkit(ours, parents, (w, h), lambda im: b""),
        "matplotlib mplot3d": lambda: run_matplotlib(theirs, parents, (w, h)),
    }
    results: dict[str, list[tuple[float, int]]] = {name: [] for name in runs}
    for _ in range(max(args.repeat, 1)):  # interleaved, so that load changes hit all alike
        for name, run in runs.items():
            results[name].append(run())
    rows = [
        (name, float(np.median([r[0] for r in res])), res[-1][1]) for name, res in results.items()
    ]
    mpl_fps = rows[-1][1]
    print(f"{'':24} {'frames/s':>10} {'PNG bytes':>10} {'vs matplotlib':>14}")
    for name, fps, size in rows:
        print(f"{name:24} {fps:10.1f} {size:10d} {fps / mpl_fps:13.1f}x")


if __name__ == "__main__":
    main()
