"""The ``animkit`` command line: a thin face over the library.

Exit status 0 on success, 2 on bad input (one line on stderr naming the place), 1 on
anything else; a traceback only with ``--debug``.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import TextIO

from animkit import __version__
from animkit.errors import AnimkitError, InputError

__all__ = ["main"]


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


def _load_motion(path: str) -> object:
    """A Motion from a motion file (BVH), refusing what cannot be animated."""
    from pathlib import Path

    from animkit import io

    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        return io.load_bvh(path)
    raise InputError(f"{path}: expected a .bvh motion file, found {suffix or 'no suffix'}")


_SCENE_SUFFIXES = (".yaml", ".yml", ".json")


def _cmd_render(args: argparse.Namespace) -> int:
    from pathlib import Path

    from animkit.render import render_motion

    size = _size(args.size) if args.size else None
    frames = _frames(args.frames) if args.frames else None
    if Path(args.input).suffix.lower() in _SCENE_SUFFIXES:
        from animkit.io import load_scene
        from animkit.render.scene import render_scene

        scene = load_scene(args.input)
        if frames is not None:  # frame numbers of the scene -> indices of rendered frames
            rate = args.fps or scene.render.fps or scene.fps
            offset = scene.frame_range[0]
            scale = rate / scene.fps
            start = None if frames.start is None else round((frames.start - offset) * scale)
            stop = None if frames.stop is None else round((frames.stop - offset) * scale)
            frames = slice(None if start is None else max(start, 0), stop)
        out = render_scene(scene, args.output, size=size, fps=args.fps, frames=frames)
    else:
        motion = _load_motion(args.input)
        _check_resampling(motion, args.fps)
        out = render_motion(
            motion,
            args.output,
            size=size or (640, 480),
            fps=args.fps,
            frames=frames or slice(None),
        )
    print(f"wrote {out}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from animkit.io import load_scene
    from animkit.render.plots import save_scene_plot

    if not args.output.lower().endswith(".png"):
        raise InputError(f"{args.output}: expected a .png output file")
    save_scene_plot(load_scene(args.input), args.output)
    print(f"wrote {args.output}")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from animkit.io import scene_json_schema

    print(json.dumps(scene_json_schema(), indent=2))
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from pathlib import Path

    from animkit import io

    path = Path(args.input)
    suffix = path.suffix.lower()
    if suffix in _SCENE_SUFFIXES:
        scene = io.load_scene(path)
        first, last = scene.frame_range
        print(f"{path}: scene")
        print(f"  frames: {first}..{last} at {scene.fps:g} fps ({scene.num_frames} frames)")
        for name, obj in scene.objects.items():
            print(f"  object {name}: {obj.shape}")
        for name, entry in scene.skeletons.items():
            ik = f", IK on {', '.join(c.joint for c in entry.ik)}" if entry.ik else ""
            print(
                f"  skeleton {name} ({entry.source}): {entry.skeleton.num_joints} joints, "
                f"{entry.skeleton.dof} parameters, {len(entry.paths)} driven{ik}"
            )
        print(f"  keyed channels: {len(scene.curves)}")
        for channel in sorted(scene.curves):
            print(f"    {channel}")
        return 0
    if suffix == ".bvh":
        motion = io.load_bvh(path)
        sk = motion.skeleton
        print(f"{path}: BVH motion")
        length = motion.num_frames * motion.frame_time
        print(f"  frames: {motion.num_frames} at {motion.fps:g} fps ({length:g} s)")
    elif suffix == ".urdf":
        sk = io.load_urdf(path)
        print(f"{path}: URDF model")
    else:
        raise InputError(
            f"{path}: expected a scene (.yaml, .yml, .json), .bvh or .urdf file, "
            f"found {suffix or 'no suffix'}"
        )
    print(f"  joints: {sk.num_joints}, parameters: {sk.dof}")
    depth = [0] * sk.num_joints  # parents come first: one pass, whatever the depth
    for j, name in enumerate(sk.names):
        parent = int(sk.parents[j])
        depth[j] = depth[parent] + 1 if parent >= 0 else 0
        params = sk.param_names[sk.param_slice(j)]
        indent = "  " * min(depth[j], 32)
        print(f"  {indent}{name}" + (f"  [{', '.join(params)}]" if params else ""))
    return 0


def _cmd_convert(args: argparse.Namespace) -> int:
    from animkit.io import convert

    convert(args.input, args.output, fps=args.fps)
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
        "  animkit view walk.bvh                          # http://127.0.0.1:8080/\n"
        "  animkit info walk.bvh\n"
        "  animkit schema > scene.schema.json\n"
        "\n'animkit COMMAND --help' describes each command.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"animkit {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    demo = sub.add_parser(
        "demo",
        help="run a built-in demo (no files needed)",
        epilog="examples:\n  animkit demo                 # the lamp hop, to luxo.mp4\n"
        "  animkit demo bounce -o bounce.gif\n  animkit demo curves -o curves.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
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
    demo.set_defaults(func=_cmd_demo)

    render = sub.add_parser(
        "render",
        help="render a scene or a motion to .mp4, .gif or a folder of PNGs",
        epilog="examples:\n  animkit render examples/scenes/bounce.yaml -o bounce.mp4\n"
        "  animkit render walk.bvh -o frames/ --size 320x240 --frames 0:120",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    render.add_argument("input", help="a scene (.yaml, .yml, .json) or a .bvh motion file")
    render.add_argument("-o", "--output", required=True, help="OUT.mp4, OUT.gif or a folder")
    render.add_argument("--size", help="WIDTHxHEIGHT in pixels (default 640x480)")
    render.add_argument("--fps", type=_fps, help="frames per second of the output")
    render.add_argument("--frames", help="FIRST:LAST frame numbers, inclusive")
    render.set_defaults(func=_cmd_render)

    conv = sub.add_parser("convert", help="convert .bvh <-> .glb/.gltf, scene -> .glb/.gltf")
    conv.add_argument("input", help="a .bvh, .glb, .gltf or scene (.yaml, .yml, .json) file")
    conv.add_argument("output", help="a .glb, .gltf or .bvh file")
    conv.add_argument("--fps", type=_fps, help="sampling rate for what is resampled")
    conv.set_defaults(func=_cmd_convert)

    info = sub.add_parser(
        "info", help="describe a scene, BVH or URDF file: objects, joints, channels, frames"
    )
    info.add_argument("input", help="a scene (.yaml, .yml, .json), .bvh or .urdf file")
    info.set_defaults(func=_cmd_info)

    plot = sub.add_parser(
        "plot",
        help="draw a scene's channels as a graph editor does, with a timing chart",
        epilog="example:\n  animkit plot examples/scenes/bounce.yaml -o curves.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    plot.add_argument("input", help="a scene (.yaml, .yml, .json)")
    plot.add_argument("-o", "--output", required=True, help="OUT.png")
    plot.set_defaults(func=_cmd_plot)

    view = sub.add_parser(
        "view",
        help="open a scene, BVH, glTF or URDF in the browser viewer; drag effectors to run IK",
        epilog="example:\n  animkit view walk.bvh --port 8080   # then open http://127.0.0.1:8080/",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    view.add_argument("input", help="a scene (.yaml, .yml, .json), .bvh, .glb/.gltf or .urdf")
    view.add_argument("--host", default="127.0.0.1", help="address to serve on (default local)")
    view.add_argument("--port", type=int, default=8080, help="port (default 8080; 0: any free)")
    view.set_defaults(func=_cmd_view)

    schema = sub.add_parser("schema", help="print the scene files' JSON Schema (for editors)")
    schema.set_defaults(func=_cmd_schema)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    with warnings.catch_warnings():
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
