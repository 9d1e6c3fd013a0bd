"""One interactive IK step of the viewer on the CMU 31-joint skeleton, against pink.

What a drag event costs: the viewer (:class:`animkit.viewer.Editor`) assembles the
constraints (the dragged hand, both feet pinned) and takes one
:func:`animkit.ik.differential_step` (M from joint stiffness, limits, adaptive damping, the
null-space pull toward the frame's pose). The hand follows a drag path of ``--events``
small moves (a drag at 60 events per second), from frame 300 of ``cmu_05_20_mb.bvh``
(38 joints with the End Sites, 96 parameters).

Rows (median and p95 over the events, milliseconds; a 60 Hz frame is 16.7 ms):

- ``Editor.drag``: everything a drag event does in the editor (constraints, the step, the
  error report).
- ``differential_step`` alone, with the constraints built once.
- with the hand's orientation constrained too (6 + 6 rows).
- the drawing work of an event (FK of every joint, the bone instances), without the
  websocket.
- numpy floor: the closed form dp = M^-1 J^T (J M^-1 J^T)^-1 dv with the skeleton's
  Jacobians, no limits, no pull, no damping.
- pink 4 (``solve_ik`` with three position FrameTasks and a PostureTask, daqp) on a
  Pinocchio model built from the same skeleton (its FK is checked against animkit's first),
  one step per event: the peer for a differential IK step.

    python benchmarks/viewer_step.py [--events 300]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from animkit.ik import NaturalPose, Position, differential_step
from animkit.viewer import Editor, load_document
from animkit.viewer._drawing import bone_instances

ROOT = Path(__file__).resolve().parents[1]
BVH = ROOT.parent / "shared" / "data" / "bvh" / "cmu_05_20_mb.bvh"
HAND = "LeftHandIndex1_end"
FEET = ("LeftToeBase_end", "RightToeBase_end")
FRAME = 300
BUDGET_MS = 1000.0 / 60.0


def drag_path(start: np.ndarray, events: int, size: float) -> np.ndarray:
    """(events, 3) gizmo positions: a loop of a tenth of the figure's size."""
    a = np.linspace(0.0, 2.0 * np.pi, events)
    r = 0.1 * size
    return start + r * np.stack((np.sin(a), 1.0 - np.cos(a), 0.3 * np.sin(2.0 * a)), axis=1)


def timed(step: Callable[[np.ndarray], object], path: np.ndarray) -> np.ndarray:
    """Wall time of each call, seconds."""
    out = np.empty(len(path))
    for i, target in enumerate(path):
        t0 = time.perf_counter()
        step(target)
        out[i] = time.perf_counter() - t0
    return out


def pinocchio_model(sk):  # type: ignore[no-untyped-def]
    """The skeleton as a Pinocchio model: one 1-dof joint per BVH channel (in order), an
    operational frame per animkit joint; returns (model, q index of every parameter)."""
    import pinocchio as pin

    model = pin.Model()
    kinds = {
        "Xposition": pin.JointModelPX,
        "Yposition": pin.JointModelPY,
        "Zposition": pin.JointModelPZ,
        "Xrotation": pin.JointModelRX,
        "Yrotation": pin.JointModelRY,
        "Zrotation": pin.JointModelRZ,
    }
    last = [0] * sk.num_joints  # the Pinocchio joint that carries each animkit joint
    last_frame = [0] * sk.num_joints
    q_index = np.zeros(sk.dof, dtype=np.int64)
    for j, name in enumerate(sk.names):
        parent = int(sk.parents[j])
        pj = 0 if parent < 0 else last[parent]
        placement = pin.SE3(sk.offsets[j][:3, :3].copy(), sk.offsets[j][:3, 3].copy())
        if parent >= 0:  # the parent's frame may sit on its Pinocchio joint with an offset
            placement = model.frames[last_frame[parent]].placement * placement
        channels = getattr(sk.joints[j], "channels", ())
        start = sk.param_slice(j).start
        for k, channel in enumerate(channels):
            pj = model.addJoint(pj, kinds[channel](), placement, f"{name}:{channel}")
            q_index[start + k] = model.joints[pj].idx_q
            placement = pin.SE3.Identity()
        last[j] = pj
        frame = pin.Frame(name, pj, placement, pin.FrameType.OP_FRAME)
        last_frame[j] = model.addFrame(frame)
    return model, q_index


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=300)
    args = parser.parse_args()

    editor = Editor(load_document(BVH))
    editor.set_frame(FRAME)
    for foot in FEET:
        editor.pin(foot)
    sk = editor.skeleton
    size = editor.size()
    start = editor.effector_to_world()[:3, 3]
    path = drag_path(start, args.events, size)
    editor.drag(path[0])  # warm-up: numba kernels load
    editor.reset_pose()
    rows: list[tuple[str, np.ndarray]] = []

    rows.append(("animkit Editor.drag (hand + 2 pinned feet)", timed(editor.drag, path)))
    reached = np.linalg.norm(editor.effector_to_world()[:3, 3] - path[-1])
    feet_drift = max(
        float(np.linalg.norm(editor.effector_to_world(f)[:3, 3] - editor.pins[f][:3, 3]))
        for f in FEET
    )

    editor.reset_pose()
    p = [editor.pose]
    pins = [Position(f, editor.pins[f][:3, 3]) for f in FEET]
    objective = NaturalPose(editor.natural_pose(), editor.stiffness)
    m = editor.stiffness

    def raw(target: np.ndarray) -> None:
        p[0] = differential_step(
            sk, p[0], [Position(HAND, target), *pins], M=m, objective=objective
        )

    rows.append(("animkit differential_step alone", timed(raw, path)))

    editor.reset_pose()
    editor.orientation = True
    rotation = editor.effector_to_world()[:3, :3]
    rows.append(
        (
            "animkit Editor.drag, hand orientation too",
            timed(lambda t: editor.drag(t, rotation), path),
        )
    )
    editor.orientation = False
    editor.reset_pose()

    pairs = editor.bones()

    def draw(_: np.ndarray) -> None:
        x = editor.joint_positions()
        bone_instances(x[pairs[:, 0]], x[pairs[:, 1]], 0.005 * size)

    rows.append(("drawing work of an event (FK + bones)", timed(draw, path)))

    q = [editor.pose]
    held = [editor.pins[f][:3, 3] for f in FEET]
    m_inv = 1.0 / m

    def closed_form(target: np.ndarray) -> None:
        x, jh = sk.points_and_jacobian(q[0], HAND)
        rows_j = [jh[:3]]
        dv = [target - x]
        for f, h in zip(FEET, held, strict=True):
            xf, jf = sk.points_and_jacobian(q[0], f)
            rows_j.append(jf[:3])
            dv.append(h - xf)
        jac = np.concatenate(rows_j)
        jm = jac * m_inv
        q[0] = q[0] + jm.T @ np.linalg.solve(jm @ jac.T, np.concatenate(dv))

    rows.append(("numpy floor: closed-form step, no limits/pull", timed(closed_form, path)))

    peer_note = ""
    try:
        import pink
        import pinocchio as pin
        from pink.tasks import FrameTask, PostureTask

        model, q_index = pinocchio_model(sk)
        data = model.createData()
        pose = editor.pose
        qp = np.zeros(model.nq)
        qp[q_index] = pose
        pin.framesForwardKinematics(model, data, qp)
        world = sk.fk(pose)
        for j, name in enumerate(sk.names):
            got = data.oMf[model.getFrameId(name)].homogeneous
            assert np.allclose(got, world[j], atol=1e-9), name
        configuration = pink.Configuration(model, data, qp.copy())
        hand = FrameTask(HAND, position_cost=1.0, orientation_cost=0.0)
        feet = [FrameTask(f, position_cost=1.0, orientation_cost=0.0) for f in FEET]
        for f, task in zip(FEET, feet, strict=True):
            task.set_target(configuration.get_transform_frame_to_world(f))
        posture = PostureTask(cost=1e-2)
        posture.set_target(qp.copy())
        tasks = [hand, *feet, posture]
        target_pose = configuration.get_transform_frame_to_world(HAND).copy()

        def pink_step(target: np.ndarray) -> None:
            target_pose.translation = target
            hand.set_target(target_pose)
            v = pink.solve_ik(configuration, tasks, 1.0, solver="daqp")
            configuration.integrate_inplace(v, 1.0)

        pink_step(path[0])
        configuration.update(qp.copy())
        rows.append(
            (
                f"pink {importlib.metadata.version('pin-pink')} solve_ik (daqp)",
                timed(pink_step, path),
            )
        )
        pink_reached = np.linalg.norm(
            configuration.get_transform_frame_to_world(HAND).translation - path[-1]
        )
        peer_note = f"pink's hand ends {pink_reached:.2e} from the last target"
    except ImportError as exc:
        peer_note = f"pink not installed ({exc.name})"

    print(
        f"one drag event, {BVH.name} frame {FRAME}: {sk.num_joints} joints, {sk.dof} "
        f"parameters, {args.events} events; a 60 Hz frame is {BUDGET_MS:.1f} ms"
    )
    base = float(np.median(rows[0][1]))
    print(f"{'':50s} {'median ms':>10s} {'p95 ms':>8s} {'x frame':>8s} {'vs drag':>8s}")
    for name, t in rows:
        med, p95 = float(np.median(t)), float(np.percentile(t, 95))
        print(
            f"{name:50s} {1e3 * med:10.3f} {1e3 * p95:8.3f} {1e3 * med / BUDGET_MS:8.3f} "
            f"{med / base:8.2f}"
        )
    print(
        f"animkit's hand ends {reached:.2e} from the last target (figure size {size:.1f}), "
        f"the pinned feet within {feet_drift:.2e}; {peer_note}"
    )


if __name__ == "__main__":
    main()
