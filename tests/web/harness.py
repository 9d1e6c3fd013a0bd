"""The web tools the glTF tests drive: the Khronos validator (node) and three.js (Chromium).

Both come from ``tests/web/node_modules`` (``bash scripts/setup-web.sh`` installs them, and
Debian's Chromium); a missing tool fails the test that needs it, with that instruction.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

WEB = Path(__file__).resolve().parent
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
_SETUP = "run `bash scripts/setup-web.sh` (installs gltf-validator, three and chromium)"


def _need(path: Path, what: str) -> None:
    if not path.exists():
        pytest.fail(f"{what} missing at {path}: {_SETUP}")


def validate(paths: Sequence[Path]) -> list[dict[str, Any]]:
    """Khronos glTF validator reports, one per file (its JSON report format)."""
    node = shutil.which("node")
    if node is None:
        pytest.fail(f"node is missing: {_SETUP}")
    _need(WEB / "node_modules" / "gltf-validator", "gltf-validator")
    proc = subprocess.run(
        [node, str(WEB / "validate.mjs"), *map(str, paths)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"validator failed ({proc.returncode}): {proc.stderr[-3000:]}")
    reports: list[dict[str, Any]] = json.loads(proc.stdout)
    return reports


class _Handler(http.server.SimpleHTTPRequestHandler):
    """Serves tests/web, and the folder of the files under test at /files/."""

    files: Path = WEB
    extensions_map = {  # noqa: RUF012 - the base class's attribute, replaced
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".js": "text/javascript",
        ".mjs": "text/javascript",
        ".glb": "model/gltf-binary",
        ".gltf": "model/gltf+json",
    }

    def translate_path(self, path: str) -> str:
        if path.startswith("/files/"):
            return str(self.files / path[len("/files/") :].split("?")[0])
        return super().translate_path(path)

    def log_message(self, format: str, *args: Any) -> None:
        pass


class ThreeSampler:
    """A three.js page in headless Chromium; :meth:`sample` reads node world positions."""

    def __init__(self, page: Any, files: Path, port: int) -> None:
        self.page = page
        self.files = files
        self.port = port

    def sample(self, file: Path, nodes: Sequence[int], times: Sequence[float]) -> dict[str, Any]:
        """three.js's answer for ``file`` (which must lie in :attr:`files`): positions
        (T, N, 3) of the nodes at the times, the clip's duration, its tracks."""
        url = f"http://127.0.0.1:{self.port}/files/{file.name}"
        result: dict[str, Any] = self.page.evaluate(
            "([u, n, t]) => window.sampleGLTF(u, n, t)", [url, list(nodes), list(times)]
        )
        return result

    def world(self, file: Path, nodes: Sequence[int], times: Sequence[float]) -> dict[str, Any]:
        """three.js's world matrices (T, N, 4, 4 row-major) of the nodes at the times, its
        cameras (type, fov in degrees, aspect, near, far), the nodes' parents' names, and
        the count of meshes and of their vertices."""
        import numpy as np

        url = f"http://127.0.0.1:{self.port}/files/{file.name}"
        result: dict[str, Any] = self.page.evaluate(
            "([u, n, t]) => window.sampleWorld(u, n, t)", [url, list(nodes), list(times)]
        )
        m = np.array(result["matrices"], dtype=np.float64).reshape(len(times), len(nodes), 4, 4)
        result["matrices"] = np.swapaxes(m, -1, -2)  # three.js stores columns
        return result


@contextlib.contextmanager
def three_sampler() -> Iterator[ThreeSampler]:
    """Start a localhost server and Chromium once; yield a :class:`ThreeSampler`."""
    _need(WEB / "node_modules" / "three" / "build" / "three.module.js", "three")
    _need(CHROMIUM, "chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright (Python) is missing: pip install playwright")
    with tempfile.TemporaryDirectory() as tmp:
        files = Path(tmp) / "files"
        files.mkdir()
        handler = type("Handler", (_Handler,), {"files": files})
        server = http.server.ThreadingHTTPServer(
            ("127.0.0.1", 0), functools.partial(handler, directory=str(WEB))
        )
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        try:
            with sync_playwright() as pw:
                context = pw.chromium.launch_persistent_context(
                    str(Path(tmp) / "profile"),
                    executable_path=str(CHROMIUM),
                    headless=True,
                    args=CHROMIUM_FLAGS,
                )
                try:
                    page = context.new_page()
                    errors: list[str] = []
                    page.on("pageerror", lambda e: errors.append(str(e)))
                    port = server.server_address[1]
                    page.goto(f"http://127.0.0.1:{port}/sample.html")
                    try:
                        page.wait_for_function("window.samplerReady === true", timeout=30_000)
                    except Exception as e:
                        raise RuntimeError(f"three.js page did not load: {errors}") from e
                    yield ThreeSampler(page, files, port)
                finally:
                    context.close()
        finally:
            server.shutdown()
            server.server_close()
