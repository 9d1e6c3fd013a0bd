"""Only the viewer's own page, opened at the printed address, can drive the viewer.

A raw websocket client and a real page served from other origins (headless Chromium) try
to connect to a running viewer: every attempt without the token, or from a foreign
``Origin`` or ``Host``, is refused with 403 before viser sees it, and the file stays as it
was. The same client with the right origin and token is served the scene.
"""

from __future__ import annotations

import http.client
import http.server
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser
import websockets.exceptions
import websockets.sync.client
import zstandard

from animkit.viewer import Editor, load_document, serve
from animkit.viewer.server import Access, is_loopback
from tests.viewer.test_browser import CHROMIUM, FLAGS

ROOT = Path(__file__).resolve().parents[2]
PROTOCOL = f"viser-v{viser.__version__}"


@pytest.fixture
def served(walk_bvh: Path) -> Iterator[tuple[Access, Path, bytes]]:
    """A viewer of a copy of the CMU walk; yields (access, file, the file's bytes)."""
    original = walk_bvh.read_bytes()
    server, app = serve(Editor(load_document(walk_bvh)), "127.0.0.1", 0)
    try:
        yield server.access, walk_bvh, original
    finally:
        app.stop()
        server.stop()


def _untouched(path: Path, original: bytes) -> None:
    assert path.read_bytes() == original
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]


# ----------------------------------------------------------------------------- the rules
class Headers(dict):  # type: ignore[type-arg]
    def get(self, key, default=None):  # type: ignore[no-untyped-def, override]
        return super().get(key, default)


def test_the_check_accepts_the_viewer_s_own_page_only() -> None:
    a = Access("127.0.0.1", 8080, token="T0K")
    own = {"Host": "127.0.0.1:8080"}
    ok = [
        ("/T0K/", own, False, "/"),
        ("/T0K", own, True, "/"),
        ("/T0K/?x=1", {**own, "Origin": "http://127.0.0.1:8080"}, True, "/"),
        ("/T0K/", {"Host": "localhost:8080", "Origin": "http://localhost:8080"}, True, "/"),
        ("/T0K/", {"Host": "[::1]:8080"}, False, "/"),
        ("/T0K/index.html", own, False, "/index.html"),
    ]
    for path, headers, ws, inner in ok:
        assert a.check(path, Headers(headers), ws) == (None, inner), (path, headers)
    refused = [
        ("/", own, False, "access token"),
        ("/", own, True, "access token"),
        ("/T0KEN/", own, True, "access token"),
        ("/t0k/", own, True, "access token"),
        ("/T0K/other", own, True, "token's path only"),
        ("/T0K/", {"Host": "evil.example:8080"}, True, "Host header"),  # DNS rebinding
        ("/T0K/", {"Host": "127.0.0.1:9090"}, False, "Host header"),
        ("/T0K/", {"Host": "127.0.0.1"}, False, "Host header"),
        ("/T0K/", {}, False, "Host header"),
        ("/T0K/", {"Host": "127.0.0.1:8080:1"}, False, "Host header"),
        ("/T0K/", {**own, "Origin": "http://evil.example"}, True, "evil.example"),
        ("/T0K/", {**own, "Origin": "http://127.0.0.1:9090"}, True, "9090"),
        ("/T0K/", {**own, "Origin": "null"}, True, "null"),
        ("/T0K/", {**own, "Origin": "https://127.0.0.1:8080"}, True, "https"),
        ("/T0K/", {**own, "Origin": "http://127.0.0.1:8080/x"}, True, "/x"),
    ]
    for path, headers, ws, reason in refused:
        refusal, _ = a.check(path, Headers(headers), ws)
        assert refusal is not None and reason in refusal, (path, headers, refusal)
    # served on one other address: that address only
    lan = Access("192.0.2.7", 8080, token="T0K")
    assert lan.check("/T0K/", Headers({"Host": "192.0.2.7:8080"}), True)[0] is None
    assert lan.check("/T0K/", Headers({"Host": "127.0.0.1:8080"}), True)[0] is not None
    # a fresh token per launch, long enough not to be guessed
    tokens = {Access("127.0.0.1").token for _ in range(20)}
    assert len(tokens) == 20 and min(len(t) for t in tokens) >= 32
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.0.2.7")


# ----------------------------------------------------------------------- a raw client
def _connect(url: str, origin: str | None) -> websockets.sync.client.ClientConnection:
    return websockets.sync.client.connect(
        url,
        origin=origin,
        subprotocols=[PROTOCOL],
        open_timeout=20,  # type: ignore[list-item]
    )


def _upgrade(access: Access, path: str, headers: dict[str, str]) -> int:
    """The status of a websocket upgrade request sent with exactly these headers."""
    conn = http.client.HTTPConnection("127.0.0.1", access.port, timeout=20)
    try:
        upgrade = {
            "Upgrade": "websocket",
            "Connection": "Upgrade",
            "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
            "Sec-WebSocket-Version": "13",
            "Sec-WebSocket-Protocol": PROTOCOL,
        }
        conn.request("GET", path, headers={**upgrade, **headers})
        return conn.getresponse().status
    finally:
        conn.close()


def test_a_raw_websocket_client_needs_the_origin_and_the_token(
    served: tuple[Access, Path, bytes],
) -> None:
    access, path, original = served
    own_origin = f"http://127.0.0.1:{access.port}"
    ws_url = access.url.replace("http://", "ws://").rstrip("/")
    attempts = [
        (ws_url, "http://evil.example"),  # the token, from a foreign page
        (ws_url, f"http://127.0.0.1:{access.port + 1}"),  # another local port
        (ws_url, "null"),
        (f"ws://127.0.0.1:{access.port}/", own_origin),  # no token
        (f"ws://127.0.0.1:{access.port}/{access.token[:-1]}", own_origin),
    ]
    for url, origin in attempts:
        with pytest.raises(websockets.exceptions.InvalidStatus) as refused:
            _connect(url, origin)
        assert refused.value.response.status_code == 403, (url, origin)
    # a rebinding page: its own name in Host, its own origin, even with the token
    for headers in (
        {"Host": f"evil.example:{access.port}", "Origin": f"http://evil.example:{access.port}"},
        {"Host": f"127.0.0.1:{access.port}", "Origin": own_origin + ", http://evil.example"},
    ):
        assert _upgrade(access, f"/{access.token}", headers) == 403, headers
    assert _upgrade(access, f"/{access.token}", {"Host": f"127.0.0.1:{access.port}"}) == 101
    _untouched(path, original)
    # the viewer's own page (origin and token) is served the scene
    with _connect(ws_url, own_origin) as ws:
        assert ws.subprotocol == PROTOCOL
        message = ws.recv(timeout=30)  # the scene's backlog, zstd-compressed by viser
        assert isinstance(message, bytes)
        start = message.index(b"\x28\xb5\x2f\xfd")  # the zstd frame's magic number
        scene = zstandard.ZstdDecompressor().decompressobj().decompress(message[start:])
        assert b"walk.bvh" in scene  # the panel's title names the file
    _untouched(path, original)


def test_the_page_is_served_at_the_token_s_path_only(served: tuple[Access, Path, bytes]) -> None:
    access, _, _ = served

    def get(path: str, **headers: str) -> tuple[int, bytes]:
        conn = http.client.HTTPConnection("127.0.0.1", access.port, timeout=20)
        try:
            conn.request("GET", path, headers=headers)
            response = conn.getresponse()
            return response.status, response.read()
        finally:
            conn.close()

    status, body = get(f"/{access.token}/")
    assert status == 200 and b"<html" in body.lower()
    status, body = get("/")
    assert status == 403 and b"access token" in body
    status, _ = get(f"/{access.token}/", Host=f"evil.example:{access.port}")
    assert status == 403
    status, _ = get(f"/{access.token}/", Origin="http://evil.example")
    assert status == 403
    status, _ = get(f"/{access.token}/../{access.token}/")
    assert status in (403, 404)


# --------------------------------------------------------------------- a real browser
EVIL_PAGE = """<!doctype html><html><body><script>
window.results = [];
function attempt(url) {
  return new Promise((done) => {
    let ws;
    try { ws = new WebSocket(url, [PROTOCOL]); } catch (e) { done("throw " + e); return; }
    ws.binaryType = "arraybuffer";
    ws.onopen = () => {
      // what a hostile page would do once connected: listen, and keep the line open
      setTimeout(() => { ws.close(); done("open"); }, 500);
    };
    ws.onerror = () => done("error");
    ws.onclose = (e) => done("close " + e.code);
  });
}
(async () => {
  for (const url of URLS) { window.results.push([url, await attempt(url)]); }
  window.finished = true;
})();
</script></body></html>"""


def test_a_page_from_another_origin_cannot_connect(
    served: tuple[Access, Path, bytes], tmp_path: Path
) -> None:
    from playwright.sync_api import sync_playwright

    assert CHROMIUM.exists(), f"{CHROMIUM} is missing: run scripts/setup-web.sh"
    access, path, original = served
    with_token = access.url.replace("http://", "ws://").rstrip("/")
    urls = [with_token, f"ws://localhost:{access.port}/{access.token}", with_token[:-3]]
    page_text = EVIL_PAGE.replace("PROTOCOL", repr(PROTOCOL)).replace("URLS", repr(urls))
    site = tmp_path / "site"
    site.mkdir()
    (site / "index.html").write_text(page_text)

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            super().__init__(*args, directory=str(site), **kwargs)

        def log_message(self, *args: object) -> None:
            pass

    evil = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    thread = threading.Thread(target=evil.serve_forever, daemon=True)
    thread.start()
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=FLAGS)
            try:
                for origin in (f"http://127.0.0.1:{evil.server_port}", "http://localhost:"):
                    page = browser.new_page()
                    if origin.endswith(":"):
                        origin += str(evil.server_port)
                    page.goto(f"{origin}/index.html")
                    page.wait_for_function("window.finished === true", timeout=60_000)
                    results = page.evaluate("window.results")
                    assert [u for u, _ in results] == urls
                    assert all(r != "open" for _, r in results), (origin, results)
                    page.close()
                # the control: the viewer's own page, opened at the printed address, connects
                page = browser.new_page()
                sockets: list[str] = []
                page.on("websocket", lambda ws: sockets.append(ws.url))
                page.goto(access.url)
                page.get_by_text("walk.bvh").first.wait_for(timeout=60_000)
                assert sockets == [with_token]
                page.close()
            finally:
                browser.close()
    finally:
        evil.shutdown()
        evil.server_close()
    _untouched(path, original)


def test_another_address_than_loopback_is_announced_with_a_warning(walk_bvh: Path) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "animkit.viewer", str(walk_bvh), "--host", "0.0.0.0", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line.startswith("animkit view: http://0.0.0.0:"), line
        url = line.split()[2]
        token = url.rstrip("/").rsplit("/", 1)[1]
        assert len(token) >= 32
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    warnings = [w for w in err.splitlines() if w.strip()]
    assert len(warnings) == 1 and warnings[0].startswith(
        "animkit view: warning: serving on 0.0.0.0"
    )
    assert proc.returncode == 0
