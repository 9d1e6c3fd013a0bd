"""Retargeting: animkit's whole-clip solve against per-frame warm-started IK (pink), in one
process, on the same clips, maps, targets and weights.

The per-frame side is what GMR-style tools do: for every frame, start from the previous
frame's answer and run differential IK for ``--iterations`` steps: pink (``solve_ik`` with
FrameTasks, its configuration limits, the daqp QP solver, on Pinocchio) and, when it is
installed, mink (the same tasks and limits on MuJoCo, the URDF compiled by MuJoCo with a free
root). Both are given the
targets and weights that animkit builds (``retarget(..., report=True)``): positions of the
mapped joints and orientations of pelvis, head, hands and feet, in the target's world.

Measured, per clip: foot skate while planted (mm per frame, the target's ankles, on the
source's contact frames), joint-limit violations (frames x parameters beyond the limits),
key-joint position error (median and p95, mm), jerk (mean |d3x/dt3| of the key joints, m/s3)
and throughput (frames per second, processor time of everything, one thread). The same clips
are also retargeted onto a BVH skeleton (CMU 94_01, 31 joints), animkit alone.

    python benchmarks/retarget.py [--frames 1000] [--iterations 5]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, both sides

import argparse  # noqa: E402
import importlib.metadata  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import animkit as ak  # noqa: E402

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "bvh"


def robots_dir() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def goal_rotations(report) -> np.ndarray:
    """(F, K, 3, 3) the orientation goal of each position joint: its target where it has
    one, else the identity (the tasks' orientation cost is 0 there)."""
    frames, k = report.position_targets.shape[:2]
    out = np.tile(np.eye(3), (frames, k, 1, 1))
    for m, name in enumerate(report.orientation_joints):
        out[:, report.position_joints.index(name)] = report.orientation_targets[:, m]
    return out


def link_param(sk, link: str) -> int:
    """animkit's parameter of the one-parameter URDF joint whose child is ``link``."""
    return sk.param_slice(sk.joint_index(link)).start


def metrics(positions, joints, report, frame_time, metres, lower=None, upper=None, q=None):
    """Skate (mm/frame), violations, key error median/p95 (mm), jerk (m/s^3) of (F, J, 3)."""
    idx = [joints.index(n) for n in report.position_joints]
    x = positions[:, idx] * metres
    err = np.linalg.norm(x - report.position_targets * metres, axis=-1) * 1000
    feet = [joints.index(n) for n in report.target_contact_joints]
    xf = positions[:, feet] * metres
    d = np.diff(xf, axis=0)
    d[..., 1] = 0.0  # Y up (the human model)
    step = np.linalg.norm(d, axis=-1)
    both = report.target_contacts[1:] & report.target_contacts[:-1]
    skate = (np.where(both, step, 0).sum(0) / np.maximum(both.sum(0), 1)).max() * 1000
    jerk = np.linalg.norm(np.diff(x, n=3, axis=0), axis=-1).mean() / frame_time**3
    viol = 0 if q is None else int(((q < lower - 1e-9) | (q > upper + 1e-9)).sum())
    # the same error without the planted feet on their contact frames (where a planted foot
    # holds still while the capture's own foot slides, by design)
    planted = np.zeros(err.shape, dtype=bool)
    for c, name in enumerate(report.target_contact_joints):
        if name in report.position_joints:
            planted[:, report.position_joints.index(name)] = report.target_contacts[:, c]
    return skate, viol, np.median(err), np.percentile(err, 95), jerk, np.median(err[~planted])


def run_pink(urdf: Path, report, frames: int, iterations: int, q0_animkit, sk_float):
    import pinocchio as pin
    from pink import Configuration, solve_ik
    from pink.limits import ConfigurationLimit
    from pink.tasks import FrameTask

    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    data = model.createData()
    length = 0.879  # the human's leg, as animkit's residuals are divided by it
    tasks = {}
    wpos = dict(zip(report.position_joints, report.position_weights, strict=True))
    wori = dict(zip(report.orientation_joints, report.orientation_weights, strict=True))
    for name in report.position_joints:
        tasks[name] = FrameTask(
            name, position_cost=wpos[name] / length, orientation_cost=wori.get(name, 0.0)
        )
    # start where animkit starts: its first frame's pose, in Pinocchio's layout
    q = pin.neutral(model)
    first = sk_float.fk(q0_animkit[None])[0]
    q[:3] = first[0, :3, 3]
    q[3:7] = pin.Quaternion(first[0, :3, :3]).coeffs()
    links = {f.parentJoint: f.name for f in model.frames if f.type == pin.FrameType.BODY}
    for jid in range(2, model.njoints):
        q[model.joints[jid].idx_q] = q0_animkit[link_param(sk_float, links[jid])]
    q = np.clip(q, model.lowerPositionLimit, model.upperPositionLimit)
    limits = [ConfigurationLimit(model)]
    out = np.empty((frames, model.nq))
    pos_t, rot_t = report.position_targets, goal_rotations(report)
    start = time.process_time()
    for f in range(frames):
        for k, name in enumerate(report.position_joints):
            tasks[name].set_target(pin.SE3(rot_t[f, k], pos_t[f, k]))
        for _ in range(iterations):
            conf = Configuration(model, data, q)
            v = solve_ik(conf, tasks.values(), 1.0, solver="daqp", damping=1e-6, limits=limits)
            q = pin.integrate(model, q, v)
        out[f] = q
    seconds = time.process_time() - start
    positions = np.empty(
        (frames, len(report.position_joints) + len(report.target_contact_joints), 3)
    )
    names = list(dict.fromkeys(report.position_joints + report.target_contact_joints))
    positions = np.empty((frames, len(names), 3))
    for f in range(frames):
        pin.framesForwardKinematics(model, data, out[f])
        for i, n in enumerate(names):
            positions[f, i] = data.oMf[model.getFrameId(n)].translation
    return (
        positions,
        names,
        seconds,
        out,
        model.lowerPositionLimit[7:],
        model.upperPositionLimit[7:],
    )


def mink_model(urdf: Path):
    """The human URDF as a MuJoCo model with a free root: visuals and collisions dropped,
    fixed links kept as bodies (they are the frames the tasks follow), the massless virtual
    links given a token mass so that MuJoCo compiles them."""
    import re

    import mujoco

    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", urdf.read_text(),
                  flags=re.S)  # fmt: skip
    options = ('<mujoco><compiler fusestatic="false" discardvisual="true" boundmass="0.001" '
               'boundinertia="0.000001"/></mujoco>')  # fmt: skip
    text = re.sub(r"(<robot[^>]*>)", r"\1" + options, text, count=1)
    spec = mujoco.MjSpec.from_string(text)
    spec.worldbody.first_body().add_freejoint()
    return spec.compile()


def run_mink(urdf: Path, report, frames: int, iterations: int, q0_animkit, sk_float):
    import mink
    import mujoco

    model = mink_model(urdf)
    length = 0.879
    wpos = dict(zip(report.position_joints, report.position_weights, strict=True))
    wori = dict(zip(report.orientation_joints, report.orientation_weights, strict=True))
    tasks = {
        name: mink.FrameTask(name, "body", position_cost=wpos[name] / length,
                             orientation_cost=wori.get(name, 0.0))
        for name in report.position_joints
    }  # fmt: skip
    q = np.zeros(model.nq)
    first = sk_float.fk(q0_animkit[None])[0]
    q[:3] = first[0, :3, 3]
    mujoco.mju_mat2Quat(q[3:7], first[0, :3, :3].reshape(-1).copy())
    for j in range(1, model.njnt):
        link = model.body(model.jnt_bodyid[j]).name
        q[model.jnt_qposadr[j]] = q0_animkit[link_param(sk_float, link)]
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    adr = model.jnt_qposadr[1:]
    q[adr] = np.clip(q[adr], lo, hi)
    conf = mink.Configuration(model, q)
    limits = [mink.ConfigurationLimit(model)]
    out = np.empty((frames, model.nq))
    pos_t, rot_t = report.position_targets, goal_rotations(report)
    start = time.process_time()
    for f in range(frames):
        for k, name in enumerate(report.position_joints):
            tasks[name].set_target(mink.SE3.from_rotation_and_translation(
                mink.SO3.from_matrix(rot_t[f, k]), pos_t[f, k]))  # fmt: skip
        for _ in range(iterations):
            v = mink.solve_ik(conf, list(tasks.values()), 1.0, solver="daqp", damping=1e-6,
                              limits=limits)  # fmt: skip
            conf.integrate_inplace(v, 1.0)
        out[f] = conf.q
    seconds = time.process_time() - start
    names = list(dict.fromkeys(report.position_joints + report.target_contact_joints))
    data = mujoco.MjData(model)
    positions = np.empty((frames, len(names), 3))
    ids = [model.body(n).id for n in names]
    for f in range(frames):
        data.qpos[:] = out[f]
        mujoco.mj_kinematics(model, data)
        positions[f] = data.xpos[ids]
    return positions, names, seconds, out[:, adr], lo, hi


def _timed(fn):
    """fn() and the processor seconds it took (one thread: the time on one core)."""
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--iterations", type=int, default=5, help="pink/mink steps per frame")
    args = parser.parse_args()
    try:
        import mink  # noqa: F401

        have_mink = True
    except ImportError:
        have_mink = False
    urdf = robots_dir() / "human_description" / "robots" / "human.urdf"
    human = ak.io.load_urdf(urdf)
    clips = {
        "CMU 05_20 (120 fps)": ak.io.load_bvh(DATA / "cmu_05_20_mb.bvh"),
        "LAFAN1 walk (30 fps, cm)": ak.io.load_bvh(DATA / "freemocap_lafan1skel_bvhtools_test.bvh"),
    }
    bvh_target = ak.io.load_bvh(DATA / "cmu_94_01.bvh").skeleton
    load = os.getloadavg()[0]
    for motion in clips.values():  # compile the kernels outside the timings
        ak.mocap.retarget(ak.Motion(motion.skeleton, motion.params[:50], motion.frame_time), human)
    rows, bvh_rows = [], []
    for title, motion in clips.items():
        n = min(args.frames, motion.num_frames)
        clip = ak.Motion(motion.skeleton, motion.params[:n], motion.frame_time)
        (out, report), ours_s = _timed(
            lambda clip=clip: ak.mocap.retarget(clip, human, report=True)
        )
        sk = out.skeleton
        ours = metrics(out.positions(), list(sk.names), report, clip.frame_time, 1.0,
                       sk.lower, sk.upper, out.params)  # fmt: skip
        free, free_s = _timed(lambda clip=clip: ak.mocap.retarget(clip, human, contacts=None))
        loose = metrics(free.positions(), list(sk.names), report, clip.frame_time, 1.0,
                        sk.lower, sk.upper, free.params)  # fmt: skip
        pos, names, pink_s, qp, lo, hi = run_pink(
            urdf, report, n, args.iterations, out.params[0], sk
        )
        base = metrics(pos, names, report, clip.frame_time, 1.0, lo, hi, qp[:, 7:])
        solvers = [("animkit whole clip", ours, n / ours_s),
                   ("animkit, no contacts", loose, n / free_s),
                   ("pink per frame", base, n / pink_s)]  # fmt: skip
        if have_mink:
            pos, names, mink_s, qm, lo, hi = run_mink(
                urdf, report, n, args.iterations, out.params[0], sk
            )
            solvers.append(("mink per frame", metrics(pos, names, report, clip.frame_time,
                            1.0, lo, hi, qm), n / mink_s))  # fmt: skip
        rows.append((title, n, solvers))
        tries = []
        for _ in range(3):  # the best of three (the machine is shared)
            wall = time.perf_counter()
            (onto, rep_b), bvh_s = _timed(
                lambda clip=clip: ak.mocap.retarget(clip, bvh_target, report=True)
            )
            tries.append((bvh_s, time.perf_counter() - wall))
        bvh_s, bvh_wall = min(t[0] for t in tries), min(t[1] for t in tries)
        metres = 0.0254 / 0.45  # the CMU unit
        m = metrics(onto.positions(), list(bvh_target.names), rep_b, clip.frame_time, metres,
                    bvh_target.lower, bvh_target.upper, onto.params)  # fmt: skip
        bvh_rows.append((title, n, m, n / bvh_s, n / bvh_wall, os.getloadavg()[0]))
    print(f"\nhuman URDF target ({human.num_joints} joints, {human.dof + 6} parameters), one "
          f"thread, processor time; pink/mink: {args.iterations} steps per frame, warm-started; "
          f"load average {load:.1f} on {os.cpu_count()} cores\n")  # fmt: skip
    head = ("clip", "frames", "solver", "skate mm/frame", "limit violations", "key error median mm",
            "key error p95 mm", "jerk m/s^3", "frames/s",
            "key error median, planted feet out")  # fmt: skip
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for title, n, solvers in rows:
        for name, m, rate in solvers:
            print(f"| {title} | {n} | {name} | {m[0]:.3f} | {m[1]} | {m[2]:.1f} | {m[3]:.1f} | "
                  f"{m[4]:.1f} | {rate:.0f} | {m[5]:.1f} |")  # fmt: skip
        (_, ours, fps), (_, loose, lfps), (_, base, pfps) = solvers[:3]
        for name, m, rate in (("animkit / pink", ours, fps), ("no contacts / pink", loose, lfps)):
            print(f"| {title} | | ratio {name} | {m[0] / max(base[0], 1e-12):.3f} | | "
                  f"{m[2] / base[2]:.2f} | {m[3] / base[3]:.2f} | {m[4] / base[4]:.2f} | "
                  f"{rate / pfps:.1f} | {m[5] / base[5]:.2f} |")  # fmt: skip
    print(f"\nCMU 94_01 BVH skeleton as target ({bvh_target.num_joints} joints with end sites, "
          f"{bvh_target.dof} parameters), animkit only; the best of three, processor and "
          "wall time\n")  # fmt: skip
    print("| clip | frames | skate mm/frame | limit violations | key error median mm | jerk m/s^3 "
          "| frames/s (processor) | ms/frame (processor) | frames/s (wall) | load |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for title, n, m, rate, wall_rate, at in bvh_rows:
        print(f"| {title} | {n} | {m[0]:.3f} | {m[1]} | {m[2]:.1f} | {m[4]:.1f} | {rate:.0f} | "
              f"{1000 / rate:.2f} | {wall_rate:.0f} | {at:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
