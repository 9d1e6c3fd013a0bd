"""Forward kinematics and Jacobians: animkit vs Pinocchio (and BVH files vs pybvh).

Run: ``.venv/bin/python benchmarks/fk.py [--poses 10000] [--repeat 5]``

Everything runs side by side in one process; each figure is the best of ``--repeat`` runs
after a warm-up (the warm-up loads or compiles animkit's numba kernels, reported once).
Ratios are peer time / animkit time: above 1 means animkit is faster.

Rows:
- FK of N random Panda poses (inside the limits) to every link: ``sk.fk(p)`` on the whole
  batch vs Pinocchio in a Python loop (``forwardKinematics`` + ``updateFramePlacements``),
  once without and once with copying every link's placement into an (N, J, 4, 4) array
  (what ``sk.fk`` returns).
- The Jacobian of the Panda tool frame (``panda_hand_tcp``) for N poses: ``sk.jacobian`` vs
  ``pin.computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` in a loop.
- One pose: FK to every link, and the tool Jacobian (the latency an interactive caller or
  an IK iteration sees).
- BVH: load each real file and compute every joint's world position at every frame, vs
  pybvh doing the same (:func:`bvh_rows`).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from animkit.io import load_urdf

ROOT = Path(__file__).resolve().parents[1]
BVH_DIR = ROOT.parent / "shared" / "data" / "bvh"
BVH_FILES = {  # file -> short label for the table
    "cmu_05_20_mb.bvh": "CMU 05_20",
    "freemocap_lafan1skel_bvhtools_test.bvh": "LAFAN1 (bvhtools test)",
    "cmu_94_01.bvh": "CMU 94_01",
}


@dataclass
class Row:
    task: str
    animkit_s: float
    peer: str
    peer_s: float
    items: int  # poses or frames, for the throughput column

    @property
    def ratio(self) -> float:
        return self.peer_s / self.animkit_s


def best(fn: Callable[[], object], repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls, seconds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def panda_path() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    robots = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return robots / "panda_description" / "urdf" / "panda.urdf"


def panda_rows(n: int, repeat: int) -> list[Row]:
    import pinocchio as pin

    path = panda_path()
    sk = load_urdf(path)
    model = pin.buildModelFromUrdf(str(path), mimic=True)  # the finger follows its master
    data = model.createData()
    assert model.nq == sk.dof
    # each parameter is a URDF joint's (an alias of the animkit name <joint>.<channel>)
    q_index = [0] * sk.dof
    for j in range(1, model.njoints):
        if model.joints[j].nq == 1 and sk.has_param(model.names[j]):
            q_index[sk.param_index(model.names[j])] = model.joints[j].idx_q
    assert sorted(q_index) == list(range(sk.dof))
    poses = np.random.default_rng(0).uniform(sk.lower, sk.upper, size=(n, sk.dof))
    qs = np.zeros((n, model.nq))
    qs[:, q_index] = poses
    frames = [model.getFrameId(link, pin.BODY) for link in sk.names]
    tool = "panda_hand_tcp"
    tool_frame = model.getFrameId(tool, pin.BODY)

    t0 = time.perf_counter()
    sk.fk(poses[:2])
    sk.jacobian(poses[:2], tool)
    print(f"animkit kernel warm-up (numba cache load or compile): {time.perf_counter() - t0:.2f} s")

    # Same answers first.
    world = sk.fk(poses[:50])
    for i in range(50):
        pin.forwardKinematics(model, data, qs[i])
        pin.updateFramePlacements(model, data)
        got = np.stack([data.oMf[f].homogeneous for f in frames])
        assert np.abs(got - world[i]).max() < 1e-10
        jac = pin.computeFrameJacobian(model, data, qs[i], tool_frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(jac[:, q_index] - sk.jacobian(poses[i], tool)).max() < 1e-10

    def pin_fk() -> None:
        for q in qs:
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)

    out = np.empty((n, len(frames), 4, 4))

    def pin_fk_copy() -> None:
        for i, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            for j, f in enumerate(frames):
                out[i, j] = data.oMf[f].homogeneous

    def pin_jacobian() -> None:
        for q in qs:
            pin.computeFrameJacobian(model, data, q, tool_frame, pin.LOCAL_WORLD_ALIGNED)

    one = poses[0]

    def pin_one() -> None:
        pin.forwardKinematics(model, data, qs[0])
        pin.updateFramePlacements(model, data)

    calls = 2000

    def ak_many() -> None:
        for _ in range(calls):
            sk.fk(one)

    def pin_many() -> None:
        for _ in range(calls):
            pin_one()

    def ak_jacobian_many() -> None:
        for _ in range(calls):
            sk.jacobian(one, tool)

    def pin_jacobian_many() -> None:
        q = qs[0]
        for _ in range(calls):
            pin.computeFrameJacobian(model, data, q, tool_frame, pin.LOCAL_WORLD_ALIGNED)

    return [
        Row(f"FK, {n} Panda poses, all {sk.num_joints} links", best(lambda: sk.fk(poses), repeat),
            "pin loop", best(pin_fk, repeat), n),
        Row(f"FK, {n} Panda poses, all links, as an array", best(lambda: sk.fk(poses), repeat),
            "pin loop + copy", best(pin_fk_copy, max(1, repeat // 2)), n),
        Row(f"Jacobian, {n} Panda poses, {tool}", best(lambda: sk.jacobian(poses, tool), repeat),
            "pin computeFrameJacobian", best(pin_jacobian, repeat), n),
        Row("FK, 1 Panda pose, all links (per call)",
            best(ak_many, repeat) / calls,
            "pin single call", best(pin_many, repeat) / calls, 1),
        Row(f"Jacobian, 1 Panda pose, {tool} (per call)",
            best(ak_jacobian_many, repeat) / calls,
            "pin single call", best(pin_jacobian_many, repeat) / calls, 1),
    ]  # fmt: skip


# ---------------------------------------------------------------------------------------
# BVH rows: load each real file and compute every joint's world position at every frame,
# animkit (load_bvh + Motion.positions, i.e. sk.fk of all frames) vs pybvh (read_bvh_file +
# frames_to_node_positions). Kept in this one function so it can grow with the BVH loader.
# ---------------------------------------------------------------------------------------
def bvh_rows(repeat: int) -> list[Row]:
    try:
        import pybvh
    except ImportError:
        print("BVH rows skipped: pybvh is not installed (pip install pybvh)")
        return []
    try:
        from animkit.io import load_bvh
    except ImportError as e:
        print(f"BVH rows skipped: animkit.io.load_bvh is not available ({e})")
        return []
    rows = []
    for name, label in BVH_FILES.items():
        path = BVH_DIR / name
        if not path.exists():
            print(f"BVH row skipped: {path} is missing")
            continue
        motion = load_bvh(path)
        ours = motion.positions()
        theirs = pybvh.frames_to_node_positions(pybvh.read_bvh_file(path, world_up="+y"))
        node_names = [node.name for node in pybvh.read_bvh_file(path, world_up="+y").nodes]
        common = [(k, motion.skeleton.names.index(nm)) for k, nm in enumerate(node_names)
                  if nm in motion.skeleton.names]  # fmt: skip
        diff = np.abs(theirs[:, [k for k, _ in common]] - ours[:, [j for _, j in common]]).max()
        print(f"{name}: {len(common)} joints in common with pybvh, largest difference {diff:.1e}")

        def ours_fn(path: Path = path) -> object:
            return load_bvh(path).positions()

        def theirs_fn(path: Path = path) -> object:
            return pybvh.frames_to_node_positions(pybvh.read_bvh_file(path, world_up="+y"))

        frames = motion.num_frames
        size = path.stat().st_size / 1e6
        rows.append(
            Row(f"BVH load + FK, {label}, {frames} frames, {size:.1f} MB",
                best(ours_fn, repeat), "pybvh", best(theirs_fn, repeat), frames)
        )  # fmt: skip
        sk, params = motion.skeleton, motion.params
        fk_only = best(lambda: sk.fk(params), repeat)  # noqa: B023 (called right here)
        print(f"  of which animkit FK of all {frames} frames: {fk_only * 1e3:.2f} ms")
    return rows


def print_table(rows: list[Row]) -> None:
    width = max(len(r.task) for r in rows)
    head = (
        f"{'task':{width}} {'animkit':>10}  {'peer':<24} {'peer time':>10} {'ratio':>7} "
        f"{'animkit/s':>10}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r.task:{width}} {fmt(r.animkit_s):>10}  {r.peer:<24} {fmt(r.peer_s):>10} "
            f"{r.ratio:>6.2f}x {r.items / r.animkit_s:>10.3g}"
        )


def fmt(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} us"
    return f"{seconds * 1e3:.2f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rows = panda_rows(args.poses, args.repeat)
    rows += bvh_rows(max(1, args.repeat // 2))
    print()
    print_table(rows)
    print("\nratio = peer time / animkit time (> 1: animkit faster); animkit/s = poses or frames")


if __name__ == "__main__":
    main()
