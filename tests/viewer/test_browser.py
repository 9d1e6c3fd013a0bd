"""The viewer in a real browser: ``python -m animkit.viewer FILE --port PORT`` in a
subprocess, headless Chromium (Debian's, driven by Playwright; never a browser download)
with software WebGL.

One session does what a user does: the scene is drawn (the screenshot is not blank and
shows the joints), play and pause advance the frame, a click on the timeline scrubs, two
feet are pinned through the panel, the hand's gizmo is dragged with the mouse (the drag
events run the differential IK steps), a precise target is typed, a key is set and the
file is saved. The saved BVH, read back with animkit's reader, has the hand where it was
put, the feet where they were pinned and every other frame untouched; the original is the
backup; the browser fetched nothing from anywhere but the viewer, and the viewer opened no
file but its own and the backup (audited inside the subprocess).
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from animkit.io import load_bvh

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ROOT = Path(__file__).resolve().parents[2]
VIEW = (1280, 800)
HAND = "LeftHandIndex1_end"
FEET = ("LeftToeBase_end", "RightToeBase_end")
Y_ARROW = (120, 216, 155)  # the gizmo's y arrow as SwiftShader draws it

# Runs the viewer as `python -m animkit.viewer`, reporting every file it opens, renames or
# removes on stderr (an audit hook prints and opens nothing itself).
AUDITED = r"""
import os, runpy, sys
def hook(event, args):
    if event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        mode, flags = args[1], args[2]
        w = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
            isinstance(flags, int) and bool(flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT)))
        sys.stderr.write(f"AUDIT {'write' if w else 'read'} {os.fsdecode(args[0])}\n")
    elif event in ("os.rename", "os.replace"):
        sys.stderr.write(f"AUDIT write {os.fsdecode(args[0])}\n")
        sys.stderr.write(f"AUDIT write {os.fsdecode(args[1])}\n")
    elif event == "os.remove":
        sys.stderr.write(f"AUDIT write {os.fsdecode(args[0])}\n")
sys.addaudithook(hook)
sys.argv[0] = "animkit.viewer"
runpy.run_module("animkit.viewer", run_name="__main__", alter_sys=True)
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def viewer(walk_bvh: Path, tmp_path: Path) -> Iterator[tuple[str, subprocess.Popen[bytes], Path]]:
    """The viewer serving a copy of the CMU walk; yields (url, process, audit log)."""
    port = _free_port()
    out, err = tmp_path / "stdout.txt", tmp_path / "stderr.txt"
    with out.open("wb") as fo, err.open("wb") as fe:
        proc = subprocess.Popen(
            [sys.executable, "-c", AUDITED, str(walk_bvh), "--port", str(port)],
            stdout=fo,
            stderr=fe,
            cwd=ROOT,
        )
    try:
        deadline = time.monotonic() + 90
        while "animkit view: http" not in out.read_text():
            assert proc.poll() is None, err.read_text()[-2000:]
            assert time.monotonic() < deadline, "the viewer did not start in 90 s"
            time.sleep(0.2)
        url = out.read_text().split()[2]
        assert re.fullmatch(rf"http://127\.0\.0\.1:{port}/[A-Za-z0-9_-]{{32,}}/", url), url
        yield url, proc, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def _shot(page, path: Path) -> np.ndarray:  # type: ignore[no-untyped-def]
    page.screenshot(path=str(path), timeout=180_000)  # software WebGL on a busy machine
    return np.asarray(Image.open(path).convert("RGB")).astype(np.int64)


def _status(page) -> str:  # type: ignore[no-untyped-def]
    """The panel's status block (its first line says "Frame N of 1095")."""
    line = page.get_by_text(re.compile(r"of 1095")).first
    return str(line.locator("xpath=..").inner_text())


def _frame(page) -> int:  # type: ignore[no-untyped-def]
    match = re.search(r"Frame\s+(\d+) of 1095", _status(page))
    assert match, _status(page)
    return int(match.group(1))


def _wait(page, condition, what: str, timeout: float = 20.0):  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        assert time.monotonic() < deadline, f"timed out waiting for {what}: {_status(page)}"
        page.wait_for_timeout(100)


def _target(page) -> np.ndarray:  # type: ignore[no-untyped-def]
    first = page.get_by_label("Target", exact=True)
    inputs = [first, first.locator("xpath=following::input[1]")]
    inputs.append(inputs[1].locator("xpath=following::input[1]"))
    return np.array([float(i.input_value()) for i in inputs])


def _choose_effector(page, name: str) -> None:  # type: ignore[no-untyped-def]
    page.get_by_label("Effector", exact=True).click()
    page.get_by_role("option", name=name, exact=True).click()
    _wait(page, lambda: f"Effector {name}" in _status(page), f"effector {name}")


def test_the_viewer_in_a_browser(
    viewer: tuple[str, subprocess.Popen[bytes], Path], walk_bvh: Path, tmp_path: Path
) -> None:
    from playwright.sync_api import sync_playwright

    assert CHROMIUM.exists(), f"{CHROMIUM} is missing: run scripts/setup-web.sh"
    url, proc, audit = viewer
    original = walk_bvh.read_bytes()
    before = load_bvh(walk_bvh)
    requests: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            str(tmp_path / "chromium"),  # a fresh --user-data-dir
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport={"width": VIEW[0], "height": VIEW[1]},
        )
        try:
            page = browser.pages[0] if browser.pages else browser.new_page()
            page.on("request", lambda r: requests.append(r.url))
            page.goto(url)
            _wait(page, lambda: page.get_by_text(re.compile(r"of 1095")).count(), "the panel", 60)

            # drawn: the 3D view left of the panel is not blank and shows the joints (the
            # viewer fades new objects in, so look until they are there)
            def drawn() -> tuple[float, int] | None:
                img = _shot(page, tmp_path / "drawn.png")[:, :860]
                not_white = (img < 235).any(axis=-1).mean()
                r, g, b = img[..., 0], img[..., 1], img[..., 2]
                joints = int(((b - r > 45) & (b - g > 20) & (b > 120) & (r > 60)).sum())
                return (not_white, joints) if not_white > 0.02 and joints > 800 else None

            _wait(page, drawn, "the skeleton to be drawn", 180)

            # timeline: play, pause, scrub by a click on the slider
            page.get_by_role("button", name="Play").click()
            _wait(page, lambda: _frame(page) > 10, "playback")
            page.get_by_role("button", name="Pause").click()
            paused = _frame(page)
            page.wait_for_timeout(400)
            assert _frame(page) == paused
            bar = page.locator(".mantine-Slider-track").first.bounding_box()
            assert bar is not None
            page.mouse.click(bar["x"] + 0.45 * bar["width"], bar["y"] + bar["height"] / 2)
            _wait(page, lambda: 300 < _frame(page) < 700, "a scrub")

            # pin both feet through the panel, then take the hand
            for foot in FEET:
                _choose_effector(page, foot)
                page.get_by_role("button", name="Pin effector").click()
                _wait(page, lambda f=foot: f in _status(page).split("Pinned")[1], f"pin {foot}")
            _choose_effector(page, HAND)
            page.wait_for_timeout(500)
            start = _target(page)

            # drag the gizmo's y arrow upward with the mouse
            img = _shot(page, tmp_path / "gizmo.png")
            arrow = np.abs(img - Y_ARROW).sum(axis=-1) < 40
            arrow[:, 860:] = False
            arrow[700:, :120] = False  # the corner axes
            ys, xs = np.nonzero(arrow)
            assert ys.size > 100, "the gizmo is not drawn"
            k = int(np.argmin(np.abs(ys - (ys.min() + 40))))
            x, y = int(xs[k]), int(ys[k])
            page.mouse.move(x, y)
            page.mouse.down()
            for step in range(1, 16):
                page.mouse.move(x, y - 5 * step)
                page.wait_for_timeout(40)
            page.mouse.up()
            _wait(page, lambda: "pose edited" in _status(page), "the drag")
            dragged = np.array(
                _wait(page, lambda: (t := _target(page))[1] > start[1] + 1.0 and [*t], "a lift")
            )
            after_drag = _shot(page, tmp_path / "dragged.png")[:, :860]
            assert np.abs(after_drag - img[:, :860]).sum(axis=-1).astype(bool).mean() > 0.002

            # type a precise target: the steps run until the hand is there
            typed = round(float(dragged[0]) - 2.0, 3)
            field = page.get_by_label("Target", exact=True)
            field.fill(f"{typed:.3f}")
            field.press("Enter")
            _wait(page, lambda: abs(_target(page)[0] - typed) < 2e-3, "the typed target")
            reached = _target(page)

            # key and save
            page.get_by_role("button", name="Set key").click()
            keyed = _wait(
                page, lambda: re.search(r"key set at frame (\d+)", _status(page)), "a key"
            )
            frame = int(keyed.group(1))
            assert frame == _frame(page) and 300 < frame < 700
            page.get_by_role("button", name="Save").click()
            _wait(page, lambda: "saved walk.bvh" in _status(page), "the save")
            _shot(page, tmp_path / "saved.png")
        finally:
            browser.close()

    proc.send_signal(signal.SIGTERM)
    assert proc.wait(20) == 0

    # the browser talked to the viewer only
    ws = url.replace("http://", "ws://").rstrip("/")
    origin = url.split("/", 3)[:3]
    local = (url, ws, f"blob:{'/'.join(origin)}/", "data:")
    elsewhere = [u for u in requests if not u.startswith(local)]
    assert requests and not elsewhere, elsewhere

    # the file: the hand where it was put, the feet where they were pinned, the rest as it was
    assert walk_bvh.with_name("walk.bvh.bak").read_bytes() == original
    after = load_bvh(walk_bvh)
    sk = after.skeleton
    keep = np.arange(after.num_frames) != frame
    np.testing.assert_allclose(after.params[keep], before.params[keep], atol=1e-7)
    assert np.abs(after.params[frame] - before.params[frame]).max() > 1e-2
    hand = sk.points(after.params[frame], HAND)
    assert abs(hand[0] - typed) < 1e-4
    np.testing.assert_allclose(hand, reached, atol=1.5e-3)  # the panel shows 3 decimals
    np.testing.assert_allclose(hand[1:], dragged[1:], atol=1.5e-3)
    for foot in FEET:
        np.testing.assert_allclose(
            sk.points(after.params[frame], foot), sk.points(before.params[frame], foot), atol=1e-3
        )

    # the viewer opened no file but its own and the backup (and their temporaries)
    folder = walk_bvh.parent
    allowed = {"walk.bvh", "walk.bvh.bak"}
    python = {Path(p).resolve() for p in (sys.prefix, sys.base_prefix, ROOT / "src")}
    system = [Path(p) for p in ("/usr", "/etc", "/proc", "/sys", "/dev", "/lib")]
    touched = []
    for line in audit.read_text().splitlines():
        if not line.startswith("AUDIT "):
            continue
        kind, path = line.split(" ", 2)[1:]
        p = Path(path)
        if not p.is_absolute():
            p = ROOT / p
        if p.parent == folder or folder in p.parents:
            name = p.name
            assert name in allowed or any(name.startswith(f".{a}.") for a in allowed), line
            touched.append(name)
        elif kind == "write":  # compiled-code caches only: __pycache__ or NUMBA_CACHE_DIR
            cache = os.environ.get("NUMBA_CACHE_DIR")
            assert "__pycache__" in p.parts or (cache and p.is_relative_to(cache)), line
        else:
            resolved = p.resolve()
            assert any(resolved.is_relative_to(d) for d in (*python, *system)), line
    assert {"walk.bvh", "walk.bvh.bak"} <= set(touched)
    assert sorted(os.listdir(folder)) == ["walk.bvh", "walk.bvh.bak"]
