"""``animkit retarget`` and ``animkit batch``: the command-line faces of :mod:`animkit.mocap`
and :mod:`animkit.batch`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from animkit.errors import InputError

__all__ = ["add_parser"]


def _load_source(path: str) -> Any:
    from animkit import io

    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        return io.load_bvh(path)
    if suffix in (".glb", ".gltf"):
        return io.load_gltf(path).motion()
    raise InputError(f"{path}: expected a .bvh or .glb/.gltf motion, found {suffix or 'no suffix'}")


def _cmd_retarget(args: argparse.Namespace) -> int:
    from animkit.batch import load_target, save_motion
    from animkit.mocap import retarget

    suffix = Path(args.output).suffix.lower()
    if suffix not in (".bvh", ".glb", ".gltf"):
        raise InputError(f"{args.output}: expected a .bvh, .glb or .gltf output")
    if not Path(args.onto).is_file():
        raise InputError(f"--onto {args.onto}: no such file")
    source = _load_source(args.input)
    target = load_target(args.onto)
    motion, report = retarget(
        source,
        target,
        args.map or "auto",
        smoothness=args.smoothness,
        contacts=None if args.no_contacts else "auto",
        report=True,
    )
    save_motion(args.output, motion)
    planted = int(report.contacts.any(axis=1).sum()) if report.contacts.size else 0
    print(
        f"wrote {args.output}: {motion.num_frames} frames on {motion.skeleton.num_joints} "
        f"joints (scale {report.scale:.4g}, {planted} frames with a planted foot)"
    )
    return 0


def _cmd_batch(args: argparse.Namespace) -> int:
    from animkit.batch import run

    options: dict[str, Any] = {}
    if args.to:
        options["to"] = args.to
    if args.command_name == "retarget":
        if not args.onto:
            raise InputError("batch retarget: expected --onto TARGET")
        options["onto"] = str(Path(args.onto).resolve())
        if args.map:
            options["map"] = str(Path(args.map).resolve())
    elif args.onto or args.map:
        raise InputError(f"batch {args.command_name}: --onto and --map are for retarget only")
    if args.fps is not None:
        if args.command_name not in ("convert", "render") or not args.fps > 0:
            raise InputError("--fps: expected a positive number, for convert or render")
        options["fps"] = args.fps
    report = run(
        args.command_name,
        args.pattern,
        args.output,
        scheduler=args.scheduler,
        workers=args.workers,
        options=options,
        resume=not args.no_resume,
        progress=None if args.quiet else sys.stderr,
        chunk=args.chunk,
    )
    if args.json == "-":
        print(report.to_json())
    else:
        print(report.table())
        if args.json:
            Path(args.json).write_text(report.to_json(), encoding="utf-8")
    return 1 if report.count("failed") else 0


def add_parser(sub: Any) -> None:
    """Add ``retarget`` and ``batch`` to the ``animkit`` subcommands."""
    from animkit.cli import add_command

    rt = add_command(
        sub,
        "retarget",
        "retarget a motion onto another skeleton (BVH, glTF or URDF) by whole-clip IK",
        (
            "animkit retarget walk.bvh --onto human.urdf -o walk_human.glb",
            "animkit retarget walk.bvh --onto lafan.bvh -o out.bvh --map map.yaml",
        ),
    )
    rt.add_argument("input", help="the source motion (.bvh, .glb/.gltf)")
    rt.add_argument("--onto", required=True, help="the target: .bvh, .glb/.gltf or .urdf")
    rt.add_argument("-o", "--output", required=True, help="OUT.bvh, OUT.glb or OUT.gltf")
    rt.add_argument("--map", help="a YAML joint map (role: [source joint, target joint])")
    rt.add_argument("--smoothness", type=float, default=1.0, help="temporal smoothness weight")
    rt.add_argument("--no-contacts", action="store_true", help="do not plant the feet")
    rt.set_defaults(func=_cmd_retarget)

    bt = add_command(
        sub,
        "batch",
        "run retarget, convert, render or info over many files (a pool or a Dask cluster)",
        (
            "animkit batch convert 'captures/**/*.bvh' -o out/ --workers 2",
            "animkit batch retarget '*.bvh' --onto human.urdf -o out/ --scheduler tcp://h:8786",
            "animkit batch info '*.bvh' -o info/ --json report.json",
        ),
    )
    bt.add_argument(
        "command_name",
        metavar="COMMAND",
        choices=("retarget", "convert", "render", "info"),
        help="retarget, convert, render or info",
    )
    bt.add_argument("pattern", metavar="GLOB", help="the input files ('**' recurses; quote it)")
    bt.add_argument("-o", "--output", required=True, help="the output folder")
    bt.add_argument("--workers", type=int, help="local processes (default: the CPU count)")
    bt.add_argument("--scheduler", help="a Dask scheduler address, tcp://HOST:PORT")
    bt.add_argument("--chunk", type=int, help="files per task (default: about 8 tasks a worker)")
    bt.add_argument("--onto", help="retarget: the target file")
    bt.add_argument("--map", help="retarget: a YAML joint map")
    bt.add_argument("--to", help="output suffix (.glb, .bvh, .gif, .mp4, ...)")
    bt.add_argument("--fps", type=float, help="convert/render: the frame rate")
    bt.add_argument("--json", help="write the summary as JSON to this file ('-': stdout)")
    bt.add_argument("--no-resume", action="store_true", help="redo outputs that exist")
    bt.add_argument("--quiet", action="store_true", help="no progress bar")
    bt.set_defaults(func=_cmd_batch)
