"""Serving the viewer: a viser server that only its own user's browser can drive.

A browser page from any site can open a websocket to ``127.0.0.1``, so binding to loopback
is not enough. Every request the server receives (the page and the websocket alike) is
checked before viser sees it, as Jupyter checks its own:

- the ``Host`` header must name the viewer's own address and port (a page that rebinds a
  name of its own to 127.0.0.1 sends that name), and an ``Origin`` header, when there is
  one, must be the viewer's own origin;
- the path must start with the per-launch secret token that :func:`main` prints in the
  viewer's address (``http://127.0.0.1:8080/TOKEN/``); viser's page connects its websocket
  to the path it was loaded from, so the token reaches the websocket too.

Anything else gets ``403 Forbidden`` and never reaches viser. The check is installed on
the ``process_request`` hook of the websockets server that viser starts; a viser whose
server takes no such hook is refused (the viewer never serves unguarded).
"""

from __future__ import annotations

import contextlib
import errno
import hmac
import http
import inspect
import io
import ipaddress
import os
import secrets
import signal
import socket
import sys
import threading
import urllib.parse
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

from animkit.errors import AnimkitError, InputError
from animkit.viewer.app import ViewerApp
from animkit.viewer.document import load_document
from animkit.viewer.editor import Editor

__all__ = ["Access", "main", "serve"]

_WILDCARDS = ("0.0.0.0", "::", "")
_PATCH_LOCK = threading.Lock()


def _ip(name: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(name)
    except ValueError:
        return None


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) reaches this machine only."""
    if host.lower() == "localhost":
        return True
    ip = _ip(host)
    if ip is not None:
        return ip.is_loopback
    try:
        infos = socket.getaddrinfo(host, None)
    except (socket.gaierror, UnicodeError):
        return False
    addresses = [_ip(str(info[4][0]).split("%")[0]) for info in infos]
    return bool(addresses) and all(a is not None and a.is_loopback for a in addresses)


def _split_host(value: str) -> tuple[str, int | None] | None:
    """``name:port``, ``[v6]:port`` or a bare name -> (lower-case name, port or None)."""
    value = value.strip().lower()
    if value.startswith("["):
        name, bracket, rest = value[1:].partition("]")
        if not bracket or (rest and not rest.startswith(":")):
            return None
        port_text = rest[1:] if rest else ""
    elif value.count(":") == 1:
        name, _, port_text = value.partition(":")
    elif ":" in value:
        return None  # an IPv6 address must be bracketed in a Host header
    else:
        name, port_text = value, ""
    if not name:
        return None
    if not port_text:
        return name, None
    if not port_text.isascii() or not port_text.isdigit() or len(port_text) > 5:
        return None
    return name, int(port_text)


@dataclass
class Access:
    """Who may use a viewer: its address and its per-launch token.

    Attributes:
        host: the address served on (as given to :func:`serve`).
        port: the port served on.
        token: the secret that the path of every request must start with.
    """

    host: str
    port: int = 0
    token: str = field(default_factory=lambda: secrets.token_urlsafe(24))
    _own: dict[str, bool] = field(default_factory=dict, repr=False)

    @property
    def url(self) -> str:
        """The address to open: ``http://HOST:PORT/TOKEN/``."""
        shown = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{shown}:{self.port}/{self.token}/"

    def _own_name(self, name: str) -> bool:
        """Whether a host name of a request names this viewer's machine and address."""
        if name in self._own:
            return self._own[name]
        bound = self.host.lower().strip("[]")
        loopback_names = {"localhost", "127.0.0.1", "::1"}
        ip = _ip(name)
        if name == bound:
            own = True
        elif is_loopback(bound):
            own = name in loopback_names or (ip is not None and ip.is_loopback)
        elif bound not in _WILDCARDS:  # one address: that address only
            own = False
        else:  # a wildcard: any name or address of this machine
            names = loopback_names | {socket.gethostname().lower(), socket.getfqdn().lower()}
            own = name in names or (ip is not None and _bindable(ip))
        if len(self._own) < 64:  # names a client sends are remembered, a few of them
            self._own[name] = own
        return own

    def _own_host(self, value: str) -> bool:
        parts = _split_host(value)
        if parts is None:
            return False
        name, port = parts
        return (port if port is not None else 80) == self.port and self._own_name(name)

    def check(self, path: str, headers: Any, websocket: bool) -> tuple[str | None, str]:
        """Judge one request: (the reason it is refused, or None; the path viser is to see).

        Args:
            path: the request target (path and query).
            headers: the request headers (``get(name)`` gives a value or None).
            websocket: whether the request asks for a websocket.
        """
        hosts, origins = _values(headers, "Host"), _values(headers, "Origin")
        if len(hosts) != 1 or not self._own_host(hosts[0]):
            return f"the Host header {', '.join(hosts)!r} is not this viewer's address", path
        if len(origins) > 1:
            return "a request with several Origin headers is not accepted", path
        origin = origins[0] if origins else None
        if origin is not None:
            parsed = urllib.parse.urlsplit(origin)
            if parsed.scheme != "http" or parsed.path or not self._own_host(parsed.netloc):
                return f"requests from the page {origin!r} are not accepted", path
        route = path.partition("?")[0]
        first, _, rest = route.lstrip("/").partition("/")
        if not hmac.compare_digest(first.encode("utf-8", "replace"), self.token.encode()):
            return (
                "open the address that 'animkit view' printed (it carries the access token)",
                path,
            )
        if websocket and rest:
            return "the websocket is served at the token's path only", path
        return None, "/" + rest

    def wrap(self, inner: Callable[..., Any] | None) -> Callable[..., Any]:
        """A websockets ``process_request`` hook: :meth:`check`, then ``inner`` (viser's
        page server) with the token taken off the path."""

        async def process_request(connection: Any, request: Any) -> Any:
            upgrade = any(v.lower() == "websocket" for v in _values(request.headers, "Upgrade"))
            refusal, path = self.check(request.path, request.headers, upgrade)
            if refusal is not None:
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"animkit view: {refusal}\n")
            if inner is None:
                return None
            result = inner(connection, replace(request, path=path))
            if inspect.isawaitable(result):
                result = await result
            return result

        return process_request


def _values(headers: Any, name: str) -> list[str]:
    """Every value of header ``name`` (a websockets ``Headers`` or a mapping)."""
    get_all = getattr(headers, "get_all", None)
    if callable(get_all):
        return [str(v) for v in get_all(name)]
    value = headers.get(name)
    return [] if value is None else [str(value)]


def _bindable(ip: ipaddress.IPv4Address | ipaddress.IPv6Address) -> bool:
    """Whether ``ip`` is an address of this machine (a socket can be bound to it)."""
    family = socket.AF_INET6 if ip.version == 6 else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((str(ip), 0))
        except OSError:
            return False
    return True


@contextlib.contextmanager
def _guarded(access: Access, installed: list[bool]) -> Iterator[None]:
    """While viser starts its server: every websockets server started gets ``access``'s
    check on its ``process_request`` hook (``installed`` records that it happened)."""
    import websockets.asyncio.server as ws_server

    original = ws_server.serve

    class GuardedServe(original):  # type: ignore[misc, valid-type]
        def __init__(self, *args: Any, process_request: Any = None, **kwargs: Any) -> None:
            installed.append(True)
            super().__init__(*args, process_request=access.wrap(process_request), **kwargs)

    with _PATCH_LOCK:
        setattr(ws_server, "serve", GuardedServe)  # noqa: B010 - the module's own name
        try:
            yield
        finally:
            setattr(ws_server, "serve", original)  # noqa: B010


def _check_port(host: str, port: int) -> None:
    """Refuse a host that cannot be served or a port already in use (viser would quietly
    move to the next free port)."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise InputError(f"--port: expected a whole number from 0 to 65535, found {port!r}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        reason = exc.strerror if isinstance(exc, socket.gaierror) else "not a host name"
        raise InputError(f"--host: cannot serve on {host!r}: {reason}") from None
    family, kind, proto, _, address = infos[0]
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise InputError(f"--port: port {port} on {host} is in use") from None
            raise InputError(f"--host: cannot serve on {host}:{port}: {exc.strerror}") from None


def _local_server(access: Access) -> Any:
    """A viser server guarded by ``access``, whose share link (a tunnel to a public relay)
    is switched off; viser's start-up banner is not shown."""
    try:
        import viser
    except ImportError:
        raise AnimkitError(
            "animkit view needs the viser package: pip install 'viser>=1.1'"
        ) from None

    class LocalServer(viser.ViserServer):
        def request_share_url(self, verbose: bool = True) -> None:
            """Refused: the viewer serves only on its own host."""
            return None

    installed: list[bool] = []
    with _guarded(access, installed), contextlib.redirect_stdout(io.StringIO()):
        server = LocalServer(host=access.host, port=access.port, verbose=False)
    if not installed:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(Exception):
            server.stop()
        raise AnimkitError(
            f"animkit view: viser {getattr(viser, '__version__', '?')} starts its server in a "
            "way animkit cannot guard against other web pages; install viser>=1.1,<2"
        )
    access.port = int(server.get_port())
    server.access = access
    return server


def serve(editor: Editor, host: str = "127.0.0.1", port: int = 8080) -> tuple[Any, ViewerApp]:
    """Start a guarded viser server for ``editor`` on ``host:port`` (port 0: any free port).

    Returns:
        (server, app); ``server.get_port()`` is the port served on and ``server.access``
        the :class:`Access` (``server.access.url`` the address to open, token included).

    Raises:
        InputError: the host cannot be served or the port is in use.
    """
    _check_port(host, port)
    server = _local_server(Access(host, port))
    if port != 0 and server.get_port() != port:
        server.stop()
        raise InputError(f"--port: port {port} on {host} is in use")
    try:
        app = ViewerApp(editor, server)
    except BaseException:
        server.stop()
        raise
    return server, app


def main(
    path: str | os.PathLike[str],
    host: str = "127.0.0.1",
    port: int = 8080,
    *,
    out: Any = None,
) -> None:
    """Serve the viewer for a file until interrupted (Ctrl+C, SIGTERM); blocks.

    Args:
        path: a scene, ``.bvh``, ``.glb``/``.gltf`` or ``.urdf`` file.
        host: the address to serve on; only this machine by default (another address
            prints a warning on stderr).
        port: the port (0: any free port); a port in use is an error.
        out: where the address is announced (default: stdout), one line:
            ``animkit view: http://HOST:PORT/TOKEN/ FILE``.

    Raises:
        InputError: a file that cannot be read, a bad host or a port in use.
    """
    doc = load_document(path)
    editor = Editor(doc)
    server, app = serve(editor, host, port)
    stream = sys.stdout if out is None else out
    if not is_loopback(host):
        print(
            f"animkit view: warning: serving on {host}, which other machines can reach; "
            "anyone with the address below can edit the file",
            file=sys.stderr,
            flush=True,
        )
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, lambda *_: app.stop())
    try:
        print(f"animkit view: {server.access.url} {doc.path}", file=stream, flush=True)
        app.run()
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(Exception):
            server.stop()
