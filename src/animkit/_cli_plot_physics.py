"""The physics faces of ``animkit plot``: joint torques and energies of a figure's motion
(``--dynamics``, also spelt ``--torques`` and ``--energy``), and a scene's spacetime solve
(``--spacetime``: torques, contact forces, convergence history)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import InputError

__all__ = ["add_plot_options", "info_lines", "plot_physics", "progress_line"]

_SCENES = (".yaml", ".yml", ".json")


def add_plot_options(plot: argparse.ArgumentParser) -> None:
    """Add the physics options to the ``plot`` parser."""
    plot.add_argument(
        "--dynamics",
        "--torques",
        "--energy",
        dest="dynamics",
        action="store_true",
        help="draw the joint torques (inverse dynamics) and the energies of a figure's "
        "motion: a scene skeleton with bodies (physics:), or a BVH or glTF humanoid "
        "(anthropometric masses, 70 kg)",
    )
    plot.add_argument(
        "--skeleton", help="with --dynamics: which scene skeleton (default: the first with bodies)"
    )
    plot.add_argument(
        "--spacetime",
        action="store_true",
        help="solve the scene's spacetime problem; draw torques, contact forces, convergence",
    )


def progress_line(iteration: int, info: dict[str, float]) -> str:
    """One line of a solve's progress."""
    parts = [f"solve: iteration {iteration:3d}"]
    for key in ("objective", "violation", "kkt"):
        if key in info:
            parts.append(f"{key} {float(info[key]):.3e}")
    return ", ".join(parts)


def plot_physics(args: argparse.Namespace) -> bool:
    """Draw what the physics options ask for; False when none is given."""
    dynamics = getattr(args, "dynamics", False)
    spacetime = getattr(args, "spacetime", False)
    if not (dynamics or spacetime):
        if getattr(args, "skeleton", None):
            raise InputError("--skeleton: goes with --dynamics")
        return False
    if dynamics and spacetime:
        raise InputError("--dynamics and --spacetime: give one of them")
    suffix = Path(args.input).suffix.lower()
    if spacetime:
        if suffix not in _SCENES:
            raise InputError(f"{args.input}: --spacetime expects a scene (.yaml, .yml, .json)")
        _plot_spacetime(args)
    else:
        from animkit.dynamics import save_dynamics_plot

        motion, gravity = _figure_motion(args.input, suffix, args.skeleton)
        save_dynamics_plot(motion, args.output, gravity=gravity)
    return True


def _plot_spacetime(args: argparse.Namespace) -> None:
    from animkit.io import load_scene
    from animkit.render.spacetime_plot import save_spacetime_plot

    scene = load_scene(args.input)
    if scene.spacetime is None:
        raise InputError(f"{args.input}: no spacetime section to solve")
    res = scene.spacetime.solve(
        lambda i, info: print(progress_line(i, info), file=sys.stderr, flush=True)
    )
    if not res.converged:
        print(f"animkit: warning: {args.input}: the solve did not converge", file=sys.stderr)
    save_spacetime_plot(res, args.output)


def _figure_motion(path: str, suffix: str, name: str | None) -> tuple[Any, Any]:
    """(motion with bodies, gravity in the figure's frame or None)."""
    from animkit import dynamics as dyn

    if suffix in _SCENES:
        from animkit.io import load_scene

        scene = load_scene(path)
        with_bodies = [n for n, s in scene.skeletons.items() if s.skeleton.bodies is not None]
        if name is None:
            if not with_bodies:
                raise InputError(
                    f"{path}: no skeleton has bodies: give them in physics.skeletons "
                    "(bodies, anthropometric or bodies_from_bones)"
                )
            name = with_bodies[0]
        if name not in scene.skeletons:
            raise InputError(
                f"--skeleton: unknown skeleton {name!r}; known: "
                f"{', '.join(scene.skeletons) or 'none'}"
            )
        if name not in with_bodies:
            raise InputError(
                f"--skeleton: skeleton {name!r} has no bodies (give them in physics.skeletons)"
            )
        entry = scene.skeletons[name]
        motion = scene.solve_ik(name) if entry.ik else scene.motion(name)
        physics = scene.document.get("physics") or {}
        g = physics.get("gravity", 9.81)
        g_scene = (
            np.array(g, dtype=float) if isinstance(g, list) else np.array([0.0, -float(g), 0.0])
        )
        gravity = np.linalg.solve(np.asarray(entry.to_world)[:3, :3], g_scene)
        return motion, gravity
    if suffix in (".bvh", ".glb", ".gltf"):
        from animkit import io
        from animkit.skeleton import Motion

        motion = io.load_bvh(path) if suffix == ".bvh" else io.load_gltf(path).motion(None)
        try:
            bodies = dyn.anthropometric(motion.skeleton, 70.0)
        except InputError as exc:
            raise InputError(
                f"{path}: {exc}; for other figures give bodies in a scene's physics section"
            ) from None
        sk = motion.skeleton.with_bodies(bodies)
        return Motion(sk, motion.params, motion.frame_time, motion.start_time), _human_gravity(sk)
    raise InputError(
        f"{path}: --dynamics expects a scene (.yaml, .yml, .json), .bvh, .glb or .gltf file"
    )


HUMAN_STATURE_M = 1.75  # the stature a capture with no length unit is taken at


def _human_gravity(sk: Any) -> Any:
    """Gravity (3,) in the figure's own unit for a capture with no length unit (None when
    it has one): the figure is taken as a human of :data:`HUMAN_STATURE_M`, its rest
    pose's extent along its up axis giving the units per metre; a note says so."""
    if sk.unit is not None:
        return None
    axis = "xyz".index(str(sk.up_axis)[-1])
    sign = -1.0 if str(sk.up_axis).startswith("-") else 1.0
    extent = float(np.ptp(np.asarray(sk.fk(sk.rest))[:, axis, 3]))
    if not np.isfinite(extent) or extent <= 0.0:
        return None  # the dynamics name the problem
    per_metre = extent / HUMAN_STATURE_M
    print(
        f"animkit: note: the capture has no length unit; taken as a {HUMAN_STATURE_M} m tall "
        f"human ({per_metre:.4g} units per metre)",
        file=sys.stderr,
    )
    gravity = np.zeros(3)
    gravity[axis] = -sign * 9.81 * per_metre
    return gravity


def info_lines(scene: Any) -> list[str]:
    """``animkit info`` lines for a scene's bodies, simulation and spacetime problem."""
    lines = []
    physics = scene.document.get("physics") or {}
    simulated = [e["name"] for e in physics.get("objects", [])]
    simulated += [e["name"] for e in physics.get("skeletons", []) if e.get("simulate", True)]
    if simulated:
        lines.append(f"  simulated (physics): {', '.join(simulated)}")
    for name, entry in scene.skeletons.items():
        bodies = entry.skeleton.bodies
        if bodies is not None:
            lines.append(
                f"  bodies of {name}: {len(bodies)}, total mass {bodies.total_mass:.4g} kg"
            )
    setup = scene.spacetime
    if setup is not None:
        prob = setup.problem
        phases = ", ".join(
            f"{a:g}-{b:g} s {'contact' if active else 'free'}" for a, b, active in prob.phases()
        )
        lines.append(
            f"  spacetime: {setup.character}, {prob.duration:g} s, {prob.samples} samples; "
            f"{phases} (animkit solve)"
        )
    return lines
