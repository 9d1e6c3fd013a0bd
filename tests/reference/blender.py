"""Run a script inside Blender (the ``bpy`` module from PyPI) and get its JSON answer.

Blender is an independent reference for F-curve evaluation and BVH import. Its ``bpy``
wheel needs numpy 1.x, so it lives in a virtual environment of its own, made by
``scripts/test.sh``; its interpreter is found through ``ANIMKIT_BLENDER_PYTHON`` or at
``.venv-blender/bin/python``. A script here reads the JSON payload from the file named by
``sys.argv[1]`` and writes its JSON answer to the file named by ``sys.argv[2]``.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = Path(__file__).resolve().parent


def blender_python() -> Path:
    """Path of the interpreter that has ``bpy``; raises if there is none."""
    env = os.environ.get("ANIMKIT_BLENDER_PYTHON")
    path = Path(env) if env else ROOT / ".venv-blender" / "bin" / "python"
    if not path.exists():
        raise RuntimeError(
            f"no Blender reference interpreter at {path}: run scripts/test.sh, which makes "
            "it, or set ANIMKIT_BLENDER_PYTHON"
        )
    return path


def run_blender(script: str, payload: Any, timeout: float = 600.0) -> Any:
    """Run ``tests/reference/<script>`` in Blender's Python with ``payload``; return its JSON."""
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "in.json"
        dst = Path(tmp) / "out.json"
        src.write_text(json.dumps(payload))
        proc = subprocess.run(
            [str(blender_python()), str(SCRIPTS / script), str(src), str(dst)],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
        if proc.returncode != 0 or not dst.exists():
            raise RuntimeError(
                f"Blender script {script} failed ({proc.returncode}):\n{proc.stderr[-4000:]}"
            )
        return json.loads(dst.read_text())
