"""Inverse kinematics: animkit against RTB's C++ ik_LM, IKPy and pink, in one process.

The protocol of ../shared/REFERENCES.md: targets are the forward kinematics of joint
configurations drawn uniformly inside the limits (seeded); every solver starts from the
zero pose clipped into the limits; an answer counts as a success when its position error is
below 1e-4 m, its orientation error (full pose rows) below 1e-3 rad and it lies inside the
joint limits -- judged here, by animkit's forward kinematics of the returned joint values
(checked against each peer's own model first), never by the solver's flag.

Rows: Franka Panda full pose, Panda position only, the human model's left hand (full pose,
the pelvis is the fixed root). Per solver: success rate, median and p95 wall time of a
single call (everything included: building the target, the call, reading the answer; animkit
calls a held ``ak.ik.Solver`` with the new target, and reports ``ak.ik.solve``'s median), and
the time per target in batch mode (animkit: one call with every target; the peers have no
batch mode, so their figure is the mean of their single calls).

Batch against RTB: the same batch targets go through animkit's batch call and through RTB's
single calls, in ``--rounds`` interleaved rounds (animkit, then RTB, then animkit, ...), so
that both sides see the same load; each side's wall and CPU time per target is the median
over the rounds, and the ratios are the medians of the per-round ratios. CPU time counts
what each side runs: animkit's batch the whole process (``time.process_time``, its two
threads together), RTB's calls the calling thread (``time.thread_time``; they run there
alone). Every answer of every round is judged by the same success test.

    python benchmarks/ik.py [--targets 1000] [--batch 10000] [--peers rtb,ikpy,pink]
        [--rounds 5]
"""

from __future__ import annotations

import argparse
import functools
import importlib.metadata
import math
import os
import re
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import animkit as ak

POS_TOL = 1e-4
BATCH_REPEAT = 3  # the figures of the general kernel and of one thread: the best of 3 runs
ORI_TOL = 1e-3
LIMIT_SLACK = 1e-9
# animkit runs with its defaults: ak.ik.solve(sk, constraint, p0) -- method "differential",
# restarts=None (up to ak.ik.AUTO_RESTARTS = 50 for the targets that did not converge),
# position tolerance 1e-7 characteristic lengths, orientation 1e-6 rad, 100 iterations an
# attempt. (RTB: slimit 100 searches.)


def robots_dir() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


@dataclass
class Row:
    name: str
    urdf: Path
    tip: str
    full_pose: bool


@dataclass
class Outcome:
    solver: str
    success: float
    median_ms: float
    p95_ms: float
    batch_us: float
    note: str = ""
    batch_cpu_us: float = math.nan


def stripped_urdf(path: Path, folder: Path) -> Path:
    """A copy of the URDF without visual and collision elements (no mesh packages)."""
    text = path.read_text()
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", text, flags=re.S)
    out = folder / path.name
    out.write_text(text)
    return out


def urdf_chain(path: Path, tip: str) -> list[str]:
    """Alternating link and joint names from the root link to ``tip``."""
    root = ET.parse(path).getroot()
    parent_of = {}
    for joint in root.iter("joint"):
        child = joint.find("child").attrib["link"]  # type: ignore[union-attr]
        parent = joint.find("parent").attrib["link"]  # type: ignore[union-attr]
        parent_of[child] = (joint.attrib["name"], parent)
    chain = [tip]
    while chain[-1] in parent_of:
        joint, parent = parent_of[chain[-1]]
        chain += [joint, parent]
    return chain[::-1]


def errors(sk: ak.Skeleton, tip: str, params: np.ndarray, targets: np.ndarray) -> tuple:
    """(position error (N,), orientation error (N,), inside limits (N,)) of answers."""
    got = sk.joint_to_world(params, tip)
    pos = np.linalg.norm(got[:, :3, 3] - targets[:, :3, 3], axis=-1)
    rel = got[:, :3, :3] @ np.swapaxes(targets[:, :3, :3], -1, -2)
    cos = np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    ori = np.arccos(cos)
    inside = np.all(
        (params >= sk.lower - LIMIT_SLACK) & (params <= sk.upper + LIMIT_SLACK), axis=-1
    ) & np.isfinite(params).all(axis=-1)
    return pos, ori, inside


def success(sk: ak.Skeleton, row: Row, params: np.ndarray, targets: np.ndarray) -> np.ndarray:
    pos, ori, inside = errors(sk, row.tip, params, targets)
    ok = (pos < POS_TOL) & inside
    if row.full_pose:
        ok &= ori < ORI_TOL
    return ok


def run_single(
    solve_one: Callable[[np.ndarray], np.ndarray], targets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each target by a separate call: answers (N, P) and wall times (N,) in seconds."""
    solve_one(targets[0])  # warm-up (compilation, caches)
    answers, times = [], []
    for t in targets:
        t0 = time.perf_counter()
        answers.append(solve_one(t))
        times.append(time.perf_counter() - t0)
    return np.array(answers), np.array(times)


def timed(fn: Callable[[], object], cpu: Callable[[], float]) -> tuple[float, float, object]:
    """(wall seconds, CPU seconds by the clock ``cpu``, result) of fn()."""
    w0, c0 = time.perf_counter(), cpu()
    out = fn()
    return time.perf_counter() - w0, cpu() - c0, out


@dataclass
class Rounds:
    """Interleaved batch rounds of animkit and RTB on the same targets: per-target wall and
    CPU seconds (R,) of each side, and each side's success rate of its worst round."""

    ours_wall: np.ndarray
    ours_cpu: np.ndarray
    rtb_wall: np.ndarray
    rtb_cpu: np.ndarray
    ours_ok: float
    rtb_ok: float

    def line(self, name: str) -> str:
        def spread(a: np.ndarray) -> str:
            us = a * 1e6
            return f"{np.median(us):.1f} µs [{us.min():.1f}-{us.max():.1f}]"

        wall = self.rtb_wall / self.ours_wall
        cpu = self.rtb_cpu / self.ours_cpu
        return (
            f"{name}: batch of the same targets, {self.ours_wall.size} interleaved rounds, "
            f"median [min-max] per target: animkit wall {spread(self.ours_wall)}, CPU "
            f"{spread(self.ours_cpu)} ({self.ours_ok:.1%} solved); RTB wall "
            f"{spread(self.rtb_wall)}, CPU {spread(self.rtb_cpu)} ({self.rtb_ok:.1%}); "
            f"RTB / animkit: wall {np.median(wall):.1f}x [{wall.min():.1f}-{wall.max():.1f}], "
            f"CPU {np.median(cpu):.1f}x [{cpu.min():.1f}-{cpu.max():.1f}]"
        )


def interleave(
    ours: Callable[[], tuple[float, float, np.ndarray]],
    rtb: Callable[[], tuple[float, float, np.ndarray]],
    judge: Callable[[np.ndarray], np.ndarray],
    n: int,
    rounds: int,
) -> Rounds:
    """``rounds`` rounds of ours() then rtb() (each: wall s, CPU s, answers (n, P))."""
    rec: list[list[float]] = [[], [], [], [], [], []]
    for _ in range(rounds):
        for k, fn in ((0, ours), (2, rtb)):
            wall, cpu, answers = fn()
            rec[k].append(wall / n)
            rec[k + 1].append(cpu / n)
            rec[4 + k // 2].append(float(judge(answers).mean()))
    a = [np.array(r) for r in rec[:4]]
    return Rounds(a[0], a[1], a[2], a[3], min(rec[4]), min(rec[5]))


def outcome(
    name: str, ok: np.ndarray, times: np.ndarray, batch_us: float, note: str = ""
) -> Outcome:
    return Outcome(
        name,
        float(ok.mean()),
        float(np.median(times) * 1e3),
        float(np.percentile(times, 95) * 1e3),
        batch_us,
        note,
    )


# --------------------------------------------------------------------------- animkit


def bench_animkit(sk, row, targets, p0, batch_targets) -> tuple[list[Outcome], Callable]:
    """The outcomes, and the batch call (() -> (wall s, CPU s, params)) for the rounds."""

    def constraint(t):
        if row.full_pose:
            return ak.ik.Pose(row.tip, t)
        return ak.ik.Position(row.tip, t[..., :3, 3])

    solver = ak.ik.Solver(sk, constraint(targets[0]), backend="numba")  # held, new targets

    def one(t):
        return solver.solve(p0, constraint(t)).params

    def one_call(t):
        return ak.ik.solve(sk, constraint(t), p0).params

    answers, times = run_single(one, targets)
    ok = success(sk, row, answers, targets)
    face, face_times = run_single(one_call, targets)
    assert np.array_equal(face, answers)
    ak.ik.solve(sk, constraint(batch_targets[:100]), p0)  # warm-up

    def batch_call() -> tuple[float, float, np.ndarray]:
        wall, cpu, res = timed(
            lambda: ak.ik.solve(sk, constraint(batch_targets), p0), time.process_time
        )
        return wall, cpu, res.params  # type: ignore[attr-defined]

    wall, cpu, _ = batch_call()
    batch, batch_cpu = wall / batch_targets.shape[0] * 1e6, cpu / batch_targets.shape[0] * 1e6
    res = ak.ik.solve(sk, constraint(batch_targets), p0)
    ok_batch = success(sk, row, res.params, batch_targets)
    from animkit.ik import _kernel

    fast_path = _kernel.solve_batch
    _kernel.solve_batch = functools.partial(fast_path, fast=False)  # the general kernel
    general = math.inf
    for _ in range(BATCH_REPEAT):
        t0 = time.perf_counter()
        ak.ik.solve(sk, constraint(batch_targets), p0)
        general = min(general, (time.perf_counter() - t0) / batch_targets.shape[0] * 1e6)
    _kernel.solve_batch = fast_path

    every = _kernel.PARALLEL_FROM
    _kernel.PARALLEL_FROM = 1 << 62  # the same batch on one thread
    t0 = time.perf_counter()
    ak.ik.solve(sk, constraint(batch_targets), p0)
    one_thread = (time.perf_counter() - t0) / batch_targets.shape[0] * 1e6
    _kernel.PARALLEL_FROM = every
    out = [
        outcome(
            "animkit (numba)",
            ok,
            times,
            batch,
            f"single calls on a held Solver; ak.ik.solve per call: median "
            f"{np.median(face_times) * 1e3:.3f} ms; batch of {batch_targets.shape[0]}: "
            f"{ok_batch.mean():.1%} solved, {res.iterations.mean():.1f} iterations and "
            f"{res.attempts.mean():.2f} attempts per target; {one_thread:.1f} µs/target on one "
            f"thread; general residuals (no revolute-chain path): {general:.1f} µs/target",
        )
    ]
    out[0].batch_cpu_us = batch_cpu
    # the numpy reference path, batch mode on the first targets (for the record)
    n_ref = min(200, targets.shape[0])
    t0 = time.perf_counter()
    ref = ak.ik.solve(sk, constraint(targets[:n_ref]), p0, backend="numpy")
    ref_us = (time.perf_counter() - t0) / n_ref * 1e6
    ok_ref = success(sk, row, ref.params, targets[:n_ref])
    out.append(
        Outcome("animkit (numpy reference)", float(ok_ref.mean()), math.nan, math.nan, ref_us,
                f"batch mode only, {n_ref} targets")
    )  # fmt: skip
    return out, batch_call


# --------------------------------------------------------------------------- peers


def bench_rtb(sk, row, targets, p0, urdf: Path) -> tuple[Outcome, Callable]:
    """The outcome of single calls, and ``calls(targets) -> (wall s, CPU s of this thread,
    answers)``, every target by its own call."""
    import roboticstoolbox as rtb

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = rtb.Robot.URDF(str(urdf))
    ets = robot.ets(end=row.tip)
    # A sub-chain of a branched robot keeps the robot-wide joint numbers, which ik_LM then
    # reads as indices into its own q (on the human model it never converges): renumber.
    k = 0
    for e in ets:
        if e.isjoint:
            e.jindex = k
            k += 1
    # the joints on the path, base to tip (RTB names a link by its URDF link)
    path = []
    link = robot.link_dict[row.tip]
    while link is not None:
        if link.isjoint:
            path.append(link)
        link = link.parent
    index = [sk.param_index(_JOINT_OF_LINK[link.name]) for link in reversed(path)]
    q0 = p0[index]
    q = sk.clamp_to_limits(np.random.default_rng(1).uniform(sk.lower, sk.upper))
    assert np.allclose(ets.fkine(q[index]).A, sk.joint_to_world(q, row.tip), atol=1e-9)
    mask = None if row.full_pose else np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])

    def one(t):
        sol = ets.ik_LM(t, q0=q0, ilimit=30, slimit=100, tol=1e-12, mask=mask, joint_limits=True)
        p = p0.copy()
        p[index] = sol.q
        return p

    def calls(batch: np.ndarray) -> tuple[float, float, np.ndarray]:
        wall, cpu, answers = timed(lambda: np.array([one(t) for t in batch]), time.thread_time)
        return wall, cpu, answers  # type: ignore[return-value]

    answers, times = run_single(one, targets)
    ok = success(sk, row, answers, targets)
    return outcome(
        "RTB ik_LM (C++, tol 1e-12)", ok, times, times.mean() * 1e6,
        "no batch mode: mean of single calls",
    ), calls  # fmt: skip


_JOINT_OF_LINK: dict[str, str] = {}  # URDF child link -> joint


def bench_ikpy(sk, row, targets, p0, urdf: Path) -> Outcome:
    from ikpy.chain import Chain

    elements = urdf_chain(urdf, row.tip)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = Chain.from_urdf_file(str(urdf), base_elements=elements, base_element_type="link")
        mask = [link.joint_type != "fixed" and sk.has_param(link.name) for link in chain.links]
        chain = Chain.from_urdf_file(
            str(urdf), base_elements=elements, base_element_type="link", active_links_mask=mask
        )
    index = [
        sk.param_index(link.name) if m else -1 for link, m in zip(chain.links, mask, strict=True)
    ]
    init = np.array([p0[i] if i >= 0 else 0.0 for i in index])
    q = sk.clamp_to_limits(np.random.default_rng(1).uniform(sk.lower, sk.upper))
    probe = np.array([q[i] if i >= 0 else 0.0 for i in index])
    assert np.allclose(chain.forward_kinematics(probe), sk.joint_to_world(q, row.tip), atol=1e-9)

    def one(t):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if row.full_pose:
                sol = chain.inverse_kinematics(
                    t[:3, 3], t[:3, :3], orientation_mode="all", initial_position=init
                )
            else:
                sol = chain.inverse_kinematics(t[:3, 3], initial_position=init)
        p = p0.copy()
        for k, i in enumerate(index):
            if i >= 0:
                p[i] = sol[k]
        return p

    answers, times = run_single(one, targets)
    ok = success(sk, row, answers, targets)
    return outcome("IKPy", ok, times, times.mean() * 1e6, "no batch mode")


def bench_pink(sk, row, targets, p0, urdf: Path) -> Outcome:
    import pink
    import pinocchio as pin
    from pink.limits import ConfigurationLimit
    from pink.tasks import FrameTask

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    names = [model.names[j] for j in range(1, model.njoints)]
    idx_q = [model.joints[j].idx_q for j in range(1, model.njoints)]

    def to_pin(p):
        q = np.zeros(model.nq)
        for name, k in zip(names, idx_q, strict=True):
            q[k] = p[sk.param_index(name)] if sk.has_param(name) else 0.0
        return q

    def from_pin(q):
        p = p0.copy()
        for name, k in zip(names, idx_q, strict=True):
            if sk.has_param(name):
                p[sk.param_index(name)] = q[k]
        return p

    q0 = np.clip(to_pin(p0), model.lowerPositionLimit, model.upperPositionLimit)
    limits = [ConfigurationLimit(model)]
    frame = model.getFrameId(row.tip)
    probe = sk.clamp_to_limits(np.random.default_rng(1).uniform(sk.lower, sk.upper))
    pin.framesForwardKinematics(model, data, to_pin(probe))
    assert np.allclose(data.oMf[frame].homogeneous, sk.joint_to_world(probe, row.tip), atol=1e-9)

    def one(t):
        configuration = pink.Configuration(model, data, q0)
        task = FrameTask(
            row.tip,
            position_cost=1.0,
            orientation_cost=1.0 if row.full_pose else 0.0,
            lm_damping=1e-6,
        )
        task.set_target(pin.SE3(t[:3, :3], t[:3, 3]))
        for _ in range(200):
            err = task.compute_error(configuration)
            if np.linalg.norm(err[:3]) < 0.5 * POS_TOL and (
                not row.full_pose or np.linalg.norm(err[3:]) < 0.5 * ORI_TOL
            ):
                break
            v = solve_ik(configuration, [task], 1.0, solver="daqp", limits=limits)
            configuration.integrate_inplace(v, 1.0)
        return from_pin(configuration.q)

    from pink import solve_ik

    answers, times = run_single(one, targets)
    ok = success(sk, row, answers, targets)
    return outcome("pink (FrameTask, limits, daqp)", ok, times, times.mean() * 1e6, "no batch mode")


# --------------------------------------------------------------------------- main


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000)
    parser.add_argument("--batch", type=int, default=10000)
    parser.add_argument("--peers", default="rtb,ikpy,pink")
    parser.add_argument("--rows", default="panda-pose,panda-position,human-hand")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=5, help="interleaved batch rounds")
    args = parser.parse_args()
    robots = robots_dir()
    panda = robots / "panda_description/urdf/panda.urdf"
    human = robots / "human_description/robots/human.urdf"
    rows = {
        "panda-pose": Row("Panda, full pose", panda, "panda_hand_tcp", True),
        "panda-position": Row("Panda, position only", panda, "panda_hand_tcp", False),
        "human-hand": Row("Human left hand, full pose (pelvis fixed)", human, "left_hand", True),
    }
    peers = [p for p in args.peers.split(",") if p]
    folder = Path(tempfile.mkdtemp())
    table: list[tuple[str, Outcome]] = []
    interleaved: list[tuple[str, Rounds]] = []
    for key in args.rows.split(","):
        row = rows[key]
        sk = ak.io.load_urdf(row.urdf)
        urdf = stripped_urdf(row.urdf, folder)
        _JOINT_OF_LINK.clear()
        for joint in ET.parse(urdf).getroot().iter("joint"):
            _JOINT_OF_LINK[joint.find("child").attrib["link"]] = joint.attrib["name"]  # type: ignore[union-attr]
        rng = np.random.default_rng(args.seed)
        q = rng.uniform(sk.lower, sk.upper, (max(args.targets, args.batch), sk.dof))
        all_targets = sk.joint_to_world(q, row.tip)
        targets = all_targets[: args.targets]
        batch_targets = all_targets[: args.batch]
        p0 = sk.clamp_to_limits(np.zeros(sk.dof))
        print(f"== {row.name}: {args.targets} targets", flush=True)
        results, ours = bench_animkit(sk, row, targets, p0, batch_targets)
        for name, bench in (("rtb", bench_rtb), ("ikpy", bench_ikpy), ("pink", bench_pink)):
            if name not in peers:
                continue
            try:
                got = bench(sk, row, targets, p0, urdf)
            except ImportError as exc:
                results.append(
                    Outcome(name, math.nan, math.nan, math.nan, math.nan, f"not installed: {exc}")
                )
                continue
            if name == "rtb":
                got, calls = got
                n = batch_targets.shape[0]
                r = interleave(
                    ours,
                    functools.partial(calls, batch_targets),
                    functools.partial(success, sk, row, targets=batch_targets),
                    n,
                    args.rounds,
                )
                interleaved.append((row.name, r))
                results[0].batch_us = float(np.median(r.ours_wall) * 1e6)
                results[0].batch_cpu_us = float(np.median(r.ours_cpu) * 1e6)
                got.batch_us = float(np.median(r.rtb_wall) * 1e6)
                got.batch_cpu_us = float(np.median(r.rtb_cpu) * 1e6)
                got.note = f"no batch mode: its calls on the {n} batch targets"
                print("   " + r.line(row.name), flush=True)
            results.append(got)
        for r in results:
            table.append((row.name, r))
            print(
                f"   {r.solver:34s} {r.success:7.1%}  median {r.median_ms:8.3f} ms  "
                f"p95 {r.p95_ms:8.3f} ms  batch {r.batch_us:9.1f} us/target  {r.note}",
                flush=True,
            )
    print()
    print(f"load average at the end: {os.getloadavg()[0]:.2f} (2 cores; other work shares them)")
    print(
        "| row | solver | success | median / call | p95 / call | per target, batch mode "
        "(wall) | CPU | note |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for row_name, r in table:

        def ms(v):
            return "–" if math.isnan(v) else f"{v:.3f} ms"

        us = "–" if math.isnan(r.batch_us) else f"{r.batch_us:.1f} µs"
        cpu = "–" if math.isnan(r.batch_cpu_us) else f"{r.batch_cpu_us:.1f} µs"
        cells = [
            row_name, r.solver, f"{r.success:.1%}", ms(r.median_ms), ms(r.p95_ms), us, cpu,
            r.note,
        ]  # fmt: skip
        print("| " + " | ".join(cells) + " |")
    print()
    by_row: dict[str, dict[str, Outcome]] = {}
    for row_name, r in table:
        by_row.setdefault(row_name, {})[r.solver] = r
    for row_name, rs in by_row.items():
        ours = rs["animkit (numba)"]
        rtb_r = next((v for k, v in rs.items() if k.startswith("RTB")), None)
        if rtb_r is not None and not math.isnan(rtb_r.median_ms):
            print(
                f"{row_name}: median per call, RTB / animkit = "
                f"{rtb_r.median_ms / ours.median_ms:.2f}x; time per target, RTB calls / "
                f"animkit batch = {rtb_r.batch_us / ours.batch_us:.1f}x"
            )
    for row_name, r in interleaved:
        print(r.line(row_name))


if __name__ == "__main__":
    main()
