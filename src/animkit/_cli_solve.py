"""``animkit solve SCENE -o OUT``: a scene's spacetime problem solved, the motion written.

One progress line per iteration goes to stderr; the output (a scene with the motion as
keys, glTF or BVH) is written atomically and only when the solve converged, so that a
failed or interrupted solve leaves nothing behind.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from animkit._cli_plot_physics import progress_line
from animkit.errors import AnimkitError, InputError
from animkit.skeleton import Ball, Fixed, Free, Motion, Prismatic, Revolute, Skeleton
from animkit.skeleton.joints import BVHChannels

__all__ = ["add_parser", "inline_joints", "solved_document"]

_SCENES = (".yaml", ".yml", ".json")
_OUTPUTS = (*_SCENES, ".glb", ".gltf", ".bvh")


def add_parser(sub: Any) -> None:
    """Register ``solve`` with the command line's subparsers."""
    p = sub.add_parser(
        "solve",
        help="solve a scene's spacetime problem and write the optimized motion",
        epilog="examples:\n  animkit solve jump.yaml -o jumped.yaml   # a scene with the motion\n"
        "  animkit solve jump.yaml -o jump.glb --fps 60",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", help="a scene (.yaml, .yml, .json) with a spacetime section")
    p.add_argument("-o", "--output", required=True, help="OUT.yaml, OUT.json, OUT.glb or OUT.bvh")
    p.add_argument("--fps", type=float, help="frames per second written (default the scene's)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_solve)


def _cmd_solve(args: argparse.Namespace) -> int:
    from animkit.io import load_scene

    out = Path(args.output)
    suffix = out.suffix.lower()
    if suffix not in _OUTPUTS:
        raise InputError(
            f"{args.output}: expected a .yaml, .yml, .json, .glb, .gltf or .bvh output, found "
            f"{suffix or 'no suffix'}"
        )
    if Path(args.input).suffix.lower() not in _SCENES:
        raise InputError(f"{args.input}: expected a scene (.yaml, .yml, .json)")
    if args.fps is not None and not (math.isfinite(args.fps) and 1.0 <= args.fps <= 1000.0):
        raise InputError(f"--fps: expected frames per second from 1 to 1000, found {args.fps:g}")
    scene = load_scene(args.input)
    setup = scene.spacetime
    if setup is None:
        raise InputError(f"{args.input}: no spacetime section to solve")
    fps = args.fps or scene.fps

    def progress(iteration: int, info: dict[str, float]) -> None:
        if not args.quiet:
            print(progress_line(iteration, info), file=sys.stderr, flush=True)

    res = setup.solve(progress)
    if not res.converged:
        raise AnimkitError(
            f"{args.input}: spacetime: did not converge in {res.iterations} iterations (KKT "
            f"residual {res.kkt_residual:.2e}, violation {res.violation:.2e}); nothing written "
            "(raise max_iterations, or change samples or the constraints)"
        )
    motion = res.to_motion(fps)
    if suffix == ".bvh":
        from animkit.io import save_bvh

        save_bvh(out, motion)
    elif suffix in (".glb", ".gltf"):
        from animkit.io import save_gltf

        save_gltf(out, motion)
    else:
        from animkit.io import save_scene

        save_scene(solved_document(scene, motion, out.parent), out)
    print(
        f"solved in {res.iterations} iterations ({res.seconds:.1f} s), effort "
        f"{res.objective:.4g}; wrote {out}"
    )
    return 0


def inline_joints(sk: Skeleton) -> list[dict[str, Any]]:
    """The skeleton as a scene file's inline ``joints`` (parameter names kept).

    Raises:
        InputError: for a joint type or offset that inline joints cannot write.
    """
    out: list[dict[str, Any]] = []
    offsets = np.asarray(sk.offsets)
    for j, name in enumerate(sk.names):
        jt = sk.joints[j]
        entry: dict[str, Any] = {"name": name}
        if sk.parents[j] >= 0:
            entry["parent"] = sk.names[sk.parents[j]]
        if offsets.ndim == 3:
            if not np.allclose(offsets[j, :3, :3], np.eye(3), atol=1e-12):
                raise InputError(f"joint {name!r}: a turned offset; write .glb or .bvh instead")
            offset = offsets[j, :3, 3]
        else:
            offset = offsets[j]
        entry["offset"] = [float(v) for v in offset]
        if isinstance(jt, Revolute | Prismatic):
            entry["type"] = "revolute" if isinstance(jt, Revolute) else "prismatic"
            entry["axis"] = [float(v) for v in jt.axis]
        elif isinstance(jt, Ball):
            entry.update(type="ball", order=jt.order)
        elif isinstance(jt, Free):
            entry.update(type="free", order=jt.order)
        elif isinstance(jt, BVHChannels):
            entry.update(type="free", order=_free_order(jt, name))
        elif isinstance(jt, Fixed):
            entry["type"] = "fixed"
        else:
            raise InputError(f"joint {name!r}: {jt!r} has no inline form; write .glb or .bvh")
        out.append(entry)
    return out


def _free_order(jt: BVHChannels, name: str) -> str:
    """The Euler order of a free joint equal to BVH channels (translations, then at most
    three different rotations)."""
    kinds = [p.kind for p in jt.primitives]
    rotations = [c[0] for c in jt.channels if c.endswith("rotation")]
    first_rotation = kinds.index("rotate") if "rotate" in kinds else len(kinds)
    if "translate" in kinds[first_rotation:] or len(set(rotations)) != len(rotations):
        raise InputError(f"joint {name!r}: channels {jt.channels} have no inline form")
    return "".join(rotations) + "".join(c for c in "ZYX" if c not in rotations)


def solved_document(scene: Any, motion: Motion, folder: Path) -> dict[str, Any]:
    """The scene's document with the solved ``motion`` as linear keys at every frame on
    the character (the built-in lamp added as an inline skeleton), its spacetime section
    removed."""
    setup = scene.spacetime
    data = scene.to_dict(folder)
    data.pop("spacetime", None)
    sk = motion.skeleton
    keys = {}
    for i, pname in enumerate(sk.param_names):
        keys[pname] = {
            "interpolation": "linear",
            "keys": [
                {"time": float(t), "value": float(v)}
                for t, v in zip(motion.times, motion.params[:, i], strict=True)
            ],
        }
    skeletons = data.setdefault("skeletons", [])
    entry = next((s for s in skeletons if s.get("name") == setup.character), None)
    if entry is None:
        entry = {"name": setup.character, "joints": inline_joints(sk), "up_axis": sk.up_axis}
        if setup.character == "luxo":
            entry["up_axis"] = "z"
        skeletons.append(entry)
    else:
        entry.pop("modifiers", None)
        entry.pop("ik", None)
        if "bvh" in entry:
            entry["motion"] = False
    entry["channels"] = keys
    data["fps"] = float(motion.fps)
    data["frame_range"] = [0, motion.num_frames - 1]
    return data
