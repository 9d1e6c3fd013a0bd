"""The ``animkit`` command line: a thin face over the library.

Exit status 0 on success, 2 on bad input (one line on stderr naming the place), 1 on
anything else; a traceback only with ``--debug``.
"""

from __future__ import annotations

import argparse
import math
import re
import signal
import sys
import threading
import traceback
import warnings
from collections.abc import Sequence
from typing import Any, TextIO

from animkit import __version__
from animkit.errors import AnimkitError, InputError

__all__ = ["main"]


def add_command(
    sub: Any, name: str, help: str, examples: Sequence[str] = (), note: str = ""
) -> argparse.ArgumentParser:
    """The subcommand ``name`` (``help`` in the command list), its ``examples`` (command
    lines) and a ``note`` after them shown as written below its options."""
    word = "example" if len(examples) == 1 else "examples"
    lines = [f"{word}:", *(f"  {line}" for line in examples)] if examples else []
    lines += [note] if note else []
    parser: argparse.ArgumentParser = sub.add_parser(
        name,
        help=help,
        epilog="\n".join(lines) or None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    return parser


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _cmd_demo(args: argparse.Namespace) -> int:
    from animkit.demos import DEMOS, run_demo

    if args.list:
        for name, (default, _, about) in sorted(DEMOS.items()):
            print(f"{name:<10} {about} (writes {default})")
        return 0
    options: dict[str, object] = {}
    if args.size:
        options["size"] = _size(args.size)
    if args.fps is not None:
        options["fps"] = args.fps
    if args.forces:  # the jump's contact forces as arrows
        if args.name != "jump":
            raise InputError(f"--forces: only the jump demo draws forces, not {args.name!r}")
        options["forces"] = True
    path = run_demo(args.name, args.output, **options)
    print(f"wrote {path}")
    return 0


_SIZE = re.compile(r"\s*([0-9]{1,5})\s*[xX]\s*([0-9]{1,5})\s*")
_FRAME_RANGE = re.compile(r"\s*([0-9]{0,9})\s*:\s*([0-9]{0,9})\s*")
#: Frames per second accepted by ``--fps``.
FPS_RANGE = (1.0, 1000.0)


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 40 else repr(text[:40]) + f"... ({len(text)} characters)"


def _size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` (ASCII digits) -> (width, height) pixels, each 16 to 8192."""
    match = _SIZE.fullmatch(text)
    if match is not None:
        w, h = int(match.group(1)), int(match.group(2))
        if 16 <= w <= 8192 and 16 <= h <= 8192:
            return w, h
    raise InputError(
        f"--size: expected WIDTHxHEIGHT in pixels (16 to 8192), like 640x480; found {_shown(text)}"
    )


def _frames(text: str) -> slice:
    """``FIRST:LAST`` (inclusive frame numbers in ASCII digits, either may be empty) -> a
    slice."""
    match = _FRAME_RANGE.fullmatch(text)
    if match is None:
        raise InputError(
            f"--frames: expected FIRST:LAST frame numbers (0 to 999999999), like 0:120; "
            f"found {_shown(text)}"
        )
    first, last = match.groups()
    start = int(first) if first else None
    stop = int(last) + 1 if last else None
    if stop is not None and start is not None and stop <= start:
        raise InputError(f"--frames: expected 0 <= FIRST <= LAST; found {_shown(text)}")
    return slice(start, stop)


def _fps(text: str) -> float:
    """``--fps`` (argparse type): a number of frames per second within :data:`FPS_RANGE`."""
    lo, hi = FPS_RANGE
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(
            f"expected frames per second from {lo:g} to {hi:g}, found {_shown(text)}"
        )
    return value


#: Most frames a render may make (the limit of scene frame ranges).
MAX_FRAMES = 1_000_000


def _check_resampling(motion: object, fps: float | None) -> None:
    """Refuse an ``--fps`` that resamples a motion into more than :data:`MAX_FRAMES`."""
    frame_time = float(getattr(motion, "frame_time", 0.0))
    frames = int(getattr(motion, "num_frames", 0))
    if fps is None or frames < 2:
        return
    implied = (frames - 1) * frame_time * fps + 1
    if implied > MAX_FRAMES:
        raise InputError(
            f"--fps: {frames} frames {frame_time:g} s apart resampled at {fps:g} fps make "
            f"{implied:.0f} frames: at most {MAX_FRAMES}"
        )


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Warnings on one line each, in animkit's words (no source line, no file path)."""
    text = " ".join(str(message).split())
    if issubclass(category, RuntimeWarning):  # numpy's: say what it is, not where
        text = f"numerical problem: {text}"
    print(f"animkit: warning: {text}", file=sys.stderr if file is None else file)


_SCENE_SUFFIXES = (".yaml", ".yml", ".json")
_MOTION_SUFFIXES = (".bvh", ".glb", ".gltf", ".urdf")
_EVERY_FORMAT = "a scene (.yaml, .yml, .json), .bvh, .glb, .gltf or .urdf file"


def _load_motion(path: str, fps: float | None = None) -> Any:
    """A Motion from a motion or model file: BVH, glTF (its first animation, sampled at
    ``fps`` or the file's rate) or URDF (one second at rest), refusing other suffixes."""
    from pathlib import Path

    import numpy as np

    from animkit import io
    from animkit.skeleton import Motion

    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        return io.load_bvh(path)
    if suffix in (".glb", ".gltf"):
        return io.load_gltf(path).motion(fps)
    if suffix == ".urdf":
        sk = io.load_urdf(path)
        rate = fps or 24.0
        frames = round(rate) + 1
        return Motion(sk, np.broadcast_to(sk.rest, (frames, sk.dof)).copy(), 1.0 / rate)
    raise InputError(f"{path}: expected {_EVERY_FORMAT}, found {suffix or 'no suffix'}")


def _cmd_render(args: argparse.Namespace) -> int:
    from pathlib import Path

    from animkit.render import render_motion
    from animkit.skeleton import Motion
    from animkit.skeleton.frames import stand_up

    size = _size(args.size) if args.size else None
    frames = _frames(args.frames) if args.frames else None
    if Path(args.input).suffix.lower() in _SCENE_SUFFIXES:
        from animkit.io import load_scene
        from animkit.render.scene import render_scene

        scene = load_scene(args.input)
        if args.output is None and scene.render.output is None:
            raise InputError(
                f"{args.input}: no output: give -o OUT (.mp4, .gif or a folder) or "
                "render.output in the scene"
            )
        if frames is not None:  # frame numbers of the scene -> indices of rendered frames
            rate = args.fps or scene.render.fps or scene.fps
            offset = scene.frame_range[0]
            scale = rate / scene.fps
            start = None if frames.start is None else round((frames.start - offset) * scale)
            stop = None if frames.stop is None else round((frames.stop - offset) * scale)
            frames = slice(None if start is None else max(start, 0), stop)
        out = render_scene(scene, args.output, size=size, fps=args.fps, frames=frames)
    else:
        if args.output is None:
            raise InputError(f"{args.input}: give -o OUT (.mp4, .gif or a folder of PNGs)")
        motion = _load_motion(args.input, args.fps)
        _check_resampling(motion, args.fps)
        # drawn Y-up, as scenes are; and at the file's own rate when it is close to the
        # 30 fps cap, so that FIRST:LAST keeps every frame of a rounded frame time
        motion = Motion(
            stand_up(motion.skeleton), motion.params, motion.frame_time, motion.start_time
        )
        rate = args.fps
        if rate is None:
            rate = motion.fps if motion.fps <= 30.0 * (1.0 + 1e-3) else 30.0
        from animkit.render.scene import urdf_link_meshes  # drawn instead of sticks

        urdf = Path(args.input).suffix.lower() == ".urdf"
        out = render_motion(
            motion,
            args.output,
            size=size or (640, 480),
            fps=rate,
            frames=frames or slice(None),
            meshes=urdf_link_meshes(args.input, motion.skeleton) if urdf else (),
        )
    print(f"wrote {out}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from animkit.render.plots import save_motion_plot, save_scene_plot

    if not args.output.lower().endswith(".png"):
        raise InputError(f"{args.output}: expected a .png output file")
    from animkit._cli_plot_physics import plot_physics  # --dynamics, --spacetime

    if plot_physics(args):
        print(f"wrote {args.output}")
        return 0
    suffix = Path(args.input).suffix.lower()
    if suffix in _SCENE_SUFFIXES:
        from animkit.io import load_scene

        save_scene_plot(load_scene(args.input), args.output, quaternions=args.quaternions)
    elif suffix in (".bvh", ".glb", ".gltf"):
        save_motion_plot(_load_motion(args.input), args.output, quaternions=args.quaternions)
    else:
        raise InputError(
            f"{args.input}: expected a scene (.yaml, .yml, .json), .bvh, .glb or .gltf file, "
            f"found {suffix or 'no suffix'}"
        )
    print(f"wrote {args.output}")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from animkit.io import scene_json_schema

    print(json.dumps(scene_json_schema(), indent=2))
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from animkit._cli_info import describe

    for line in describe(args.input):
        print(line)
    return 0


def _cmd_convert(args: argparse.Namespace) -> int:
    from animkit.io import convert

    if args.fps is not None and not args.fps > 0:
        raise InputError(f"--fps: expected a positive number, found {args.fps}")
    scale = 1.0 if args.scale is None else args.scale
    if args.clip_per_layer:
        from animkit._cli_layers import convert_layers

        convert_layers(args.input, args.output, fps=args.fps, up_axis=args.up_axis, scale=scale)
    else:
        convert(args.input, args.output, fps=args.fps, up_axis=args.up_axis, scale=scale)
    print(f"wrote {args.output}")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from animkit.viewer import main as view

    view(args.input, args.host, args.port)
    return 0


def _build_parser() -> argparse.ArgumentParser:
    from animkit.demos import DEFAULT_DEMO, DEMOS

    parser = _Parser(
        prog="animkit",
        description="Computer animation: keyframe curves, skeletons, kinematics.",
        epilog="examples:\n"
        "  animkit demo                                   # the lamp hop, to luxo.mp4\n"
        "  animkit demo curves -o curves.png              # every interpolation\n"
        "  animkit render examples/scenes/bounce.yaml -o bounce.mp4\n"
        "  animkit plot examples/scenes/bounce.yaml -o curves.png\n"
        "  animkit convert walk.bvh walk.glb\n"
        "  animkit view walk.bvh                          # prints the address to open\n"
        "  animkit info walk.bvh\n"
        "  animkit schema > scene.schema.json\n"
        "\n'animkit COMMAND --help' describes each command.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"animkit {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    demo = add_command(
        sub,
        "demo",
        "run a built-in demo (no files needed)",
        (
            "animkit demo                 # the lamp hop, to luxo.mp4",
            "animkit demo bounce -o bounce.gif",
            "animkit demo curves -o curves.png",
        ),
    )
    demo.add_argument(
        "name",
        nargs="?",
        default=DEFAULT_DEMO,
        help=f"which demo: {', '.join(sorted(DEMOS))} (default: {DEFAULT_DEMO})",
    )
    demo.add_argument("-o", "--output", help="output file (default: the demo's own name)")
    demo.add_argument("--size", help="WIDTHxHEIGHT in pixels, for the video demos")
    demo.add_argument("--fps", type=_fps, help="frames per second, for the video demos")
    demo.add_argument("--list", action="store_true", help="list the demos and exit")
    demo.add_argument("--forces", action="store_true", help="jump: draw the contact forces")
    demo.set_defaults(func=_cmd_demo)

    render = add_command(
        sub,
        "render",
        "render a scene or a motion to .mp4, .gif or a folder of PNGs",
        (
            "animkit render examples/scenes/bounce.yaml -o bounce.mp4",
            "animkit render walk.bvh -o frames/ --size 320x240 --frames 0:120",
        ),
    )
    render.add_argument("input", help=_EVERY_FORMAT)
    render.add_argument(
        "-o", "--output", help="OUT.mp4, OUT.gif or a folder (default: a scene's render.output)"
    )
    render.add_argument("--size", help="WIDTHxHEIGHT in pixels (default 640x480)")
    render.add_argument("--fps", type=_fps, help="frames per second of the output")
    render.add_argument("--frames", help="FIRST:LAST frame numbers, both included")
    render.set_defaults(func=_cmd_render)

    conv = sub.add_parser("convert", help="convert .bvh <-> .glb/.gltf, scene -> .glb/.gltf")
    conv.add_argument("input", help="a .bvh, .glb, .gltf or scene (.yaml, .yml, .json) file")
    conv.add_argument("output", help="a .glb, .gltf or .bvh file")
    conv.add_argument("--fps", type=_fps, help="sampling rate for what is resampled")
    conv.add_argument(
        "--up-axis", choices=("x", "y", "z"), help="the figure's up axis (default: its file's)"
    )
    conv.add_argument("--scale", type=float, help="multiply lengths (0.01: cm to metres)")
    conv.add_argument(
        "--clip-per-layer",
        action="store_true",
        help="scene -> glTF: after the blended animation, one per layer (named after it)",
    )
    conv.set_defaults(func=_cmd_convert)

    info = sub.add_parser(
        "info", help="describe a file: objects, joints and their limits, channels, frames"
    )
    info.add_argument("input", help=_EVERY_FORMAT)
    info.set_defaults(func=_cmd_info)

    plot = add_command(
        sub,
        "plot",
        "draw the channels of a scene, BVH or glTF file as they play (graph editor)",
        ("animkit plot examples/scenes/bounce.yaml -o curves.png",),
    )
    plot.add_argument("input", help="a scene (.yaml, .yml, .json), .bvh, .glb or .gltf file")
    plot.add_argument("-o", "--output", required=True, help="OUT.png")
    plot.add_argument(
        "--quaternions",
        action="store_true",
        help="draw rotations as quaternion components (default: Euler angles in degrees)",
    )
    from animkit._cli_plot_physics import add_plot_options

    add_plot_options(plot)
    plot.set_defaults(func=_cmd_plot)

    view = add_command(
        sub,
        "view",
        "open a scene, BVH, glTF or URDF in the browser viewer; drag effectors to run IK",
        ("animkit view walk.bvh --port 8080   # then open the address it prints",),
        "(http://127.0.0.1:8080/TOKEN/: the token, new at each launch, is required)",
    )
    view.add_argument("input", help=_EVERY_FORMAT)
    view.add_argument("--host", default="127.0.0.1", help="address to serve on (default local)")
    view.add_argument("--port", type=int, default=8080, help="port (default 8080; 0: any free)")
    view.set_defaults(func=_cmd_view)

    schema = sub.add_parser("schema", help="print the scene files' JSON Schema (for editors)")
    schema.set_defaults(func=_cmd_schema)
    from animkit._cli_mocap import add_parser as add_mocap_parsers  # retarget, batch

    add_mocap_parsers(sub)
    from animkit._cli_solve import add_parser as add_solve_parser  # solve

    add_solve_parser(sub)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP: unwinds like Ctrl-C, so that partial outputs are removed."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _terminate(signum: int, frame: object) -> None:
    for s in _SIGNALS:  # a second signal must not cut the clean-up short
        signal.signal(s, signal.SIG_IGN)
    raise _Terminated(signum)


_SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code.

    SIGTERM and SIGHUP are handled as Ctrl-C is: what was being written is removed, and
    the exit status is 128 plus the signal's number.
    """
    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {s: signal.signal(s, _terminate) for s in _SIGNALS}
    try:
        return _main(argv)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    with warnings.catch_warnings():  # a warning is one line in animkit's words
        warnings.showwarning = _show_warning
        return _run(argv, debug)


def _run(argv: list[str], debug: bool) -> int:
    try:
        parser = _build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        code: int = args.func(args)
        return code
    except InputError as exc:
        if debug:
            traceback.print_exc()
        print(f"animkit: error: {exc}", file=sys.stderr)
        return 2
    except AnimkitError as exc:
        if debug:
            traceback.print_exc()
        print(f"animkit: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader went away (``animkit info x | head``)
        sys.stderr.close()
        return 0
    except OSError as exc:
        if debug:
            traceback.print_exc()
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"animkit: error: {where}{exc.strerror or exc}", file=sys.stderr)
        missing = (FileNotFoundError, IsADirectoryError, NotADirectoryError)
        return 2 if isinstance(exc, missing) else 1
    except _Terminated as exc:
        print(f"animkit: stopped by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("animkit: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if debug:
            traceback.print_exc()
        print(
            f"animkit: internal error: {type(exc).__name__}: {exc} (run with --debug for details)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
