"""The ``animkit`` command line: a thin face over the library.

Exit status 0 on success, 2 on bad input (one line on stderr naming the place), 1 on
anything else; a traceback only with ``--debug``.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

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
    path = run_demo(args.name, args.output)
    print(f"wrote {path}")
    return 0


def _build_parser() -> argparse.ArgumentParser:
    from animkit.demos import DEMOS

    parser = _Parser(
        prog="animkit",
        description="Computer animation: keyframe curves, skeletons, kinematics.",
    )
    parser.add_argument("--version", action="version", version=f"animkit {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    demo = sub.add_parser("demo", help="run a built-in demo (no files needed)")
    demo.add_argument(
        "name",
        nargs="?",
        default="curves",
        help=f"which demo: {', '.join(sorted(DEMOS))} (default: curves)",
    )
    demo.add_argument("-o", "--output", help="output file (default: the demo's own name)")
    demo.add_argument("--list", action="store_true", help="list the demos and exit")
    demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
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
    except OSError as exc:
        if debug:
            traceback.print_exc()
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"animkit: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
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
