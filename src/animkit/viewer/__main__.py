"""``python -m animkit.viewer FILE [--host 127.0.0.1] [--port 8080]``: serve the viewer.

Exit status 0 after Ctrl+C, 2 on bad input (one line on stderr), 1 on anything else.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from animkit.errors import AnimkitError, InputError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def run(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and serve; returns the exit status."""
    parser = _Parser(
        prog="animkit view",
        description="Open FILE (.bvh or .urdf) in a browser viewer where dragging an "
        "effector runs differential IK.",
    )
    parser.add_argument("file", help="a .bvh or .urdf file")
    parser.add_argument(
        "--host", default="127.0.0.1", help="address to serve on (default: this machine only)"
    )
    parser.add_argument("--port", type=int, default=8080, help="port (0: any free port)")
    try:
        args = parser.parse_args(argv)
        from animkit.viewer.server import main

        main(args.file, args.host, args.port)
        return 0
    except InputError as exc:
        print(f"animkit view: error: {exc}", file=sys.stderr)
        return 2
    except AnimkitError as exc:
        print(f"animkit view: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(run())
