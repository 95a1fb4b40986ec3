"""The dashboard's web side: one asyncio server (``websockets``) for the page's static files and
the ``/ws`` live feed.

Static files: only regular files inside the package's ``static/`` folder are ever served.
:func:`resolve_static` decodes the request path once, refuses (403) any ``.``/``..`` segment,
backslash, NUL, absolute or drive path and any path whose real location (symlinks resolved) is
outside the folder, answers 404 for anything missing, hidden (dot files), a directory, or of a
file type not on the list, and 400 for a malformed target. Every response carries a strict
Content-Security-Policy (the page loads nothing from elsewhere), ``nosniff`` and ``no-store``.
When bound to loopback the ``Host`` header must name a loopback host (DNS-rebinding guard), and
a browser's WebSocket ``Origin`` must be this server.

Live feed: each client gets a ``hello`` (settings, colour map), then frames at
``frame_rate_hz`` built from :class:`~track_twin.dashboard.state.DashboardState` with the history
bins it has not seen yet for its selected (link, element). A slow client just gets frames less
often (``send`` waits for its buffer to drain; nothing queues up on the server). Client
messages: ``{"select": [link, element]}``, ``{"reset_peaks": true}``.
"""

from __future__ import annotations

import asyncio
import contextlib
import email.utils
import http
import ipaddress
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote, urlsplit

from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

STATIC_DIR = Path(__file__).resolve().parent / "static"
WS_PATH = "/ws"

CONTENT_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".ico": "image/x-icon",
    ".json": "application/json",
    ".txt": "text/plain; charset=utf-8",
}
SECURITY_HEADERS = (
    ("Content-Security-Policy", "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
                                "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"),
    ("X-Content-Type-Options", "nosniff"),
    ("Referrer-Policy", "no-referrer"),
    ("Cache-Control", "no-store"),
)
LOOPBACK_NAMES = ("localhost", "localhost.")

log = logging.getLogger("track_twin.dashboard.server")


def resolve_static(root: Path, target: str) -> tuple[int, Path | None]:
    """(HTTP status, file) for a request target. 200 only for a regular file whose real path is
    inside ``root``; 403 for traversal attempts, 404 for missing/hidden/directories/unknown types,
    400 for a malformed target."""
    root = root.resolve(strict=True)
    path = target.split("?", 1)[0].split("#", 1)[0]
    if not path.startswith("/"):
        return 400, None  # absolute-form (http://...) or garbage
    try:
        decoded = unquote(path, encoding="utf-8", errors="strict")
    except UnicodeDecodeError:
        return 400, None
    if "\x00" in decoded:
        return 400, None
    rel = decoded[1:]
    if rel == "":
        rel = "index.html"
    if "\\" in rel or rel.startswith("/") or (len(rel) > 1 and rel[1] == ":"):
        return 403, None  # backslash, absolute (//etc/passwd), drive letter
    parts = rel.split("/")
    if any(p in (".", "..") for p in parts):
        return 403, None
    if any(p == "" or p.startswith(".") for p in parts):
        return 404, None
    candidate = root.joinpath(*parts)
    try:
        real = candidate.resolve(strict=True)
    except (FileNotFoundError, NotADirectoryError):
        return 404, None
    except (OSError, RuntimeError):  # symlink loop, permission
        return 403, None
    if not real.is_relative_to(root):
        return 403, None  # a symlink pointing out of the folder
    if not real.is_file() or real.suffix.lower() not in CONTENT_TYPES:
        return 404, None
    return 200, real


def is_loopback(host: str) -> bool:
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _host_of(header: str) -> str:
    """Host name of a ``Host`` header value (``h``, ``h:port``, ``[v6]:port``)."""
    return urlsplit(f"//{header}").hostname or ""


def _response(status: int, body: bytes, content_type: str = "text/plain; charset=utf-8") -> Response:
    headers = Headers([("Date", email.utils.formatdate(usegmt=True)), ("Connection", "close"),
                       ("Content-Length", str(len(body))), ("Content-Type", content_type), *SECURITY_HEADERS])
    return Response(status, http.HTTPStatus(status).phrase, headers, body)


@dataclass
class _Client:
    selection: tuple[int, int | None] | None = None
    epoch: int | None = None
    seq: int = 0
    frames: int = 0


class DashboardServer:
    """HTTP (static files) + WebSocket (``/ws``) server of one dashboard."""

    def __init__(self, state, host: str = "127.0.0.1", port: int = 8080, frame_rate_hz: float = 25.0,
                 static_dir: Path = STATIC_DIR, hello: dict | None = None, on_clients=None):
        self.state = state
        self.host = host
        self.port = port
        self.period = 1.0 / frame_rate_hz
        self.static_dir = Path(static_dir).resolve(strict=True)
        self.hello = {"type": "hello", "frame_rate_hz": frame_rate_hz, **(hello or {})}
        self.on_clients = on_clients or (lambda n: None)
        self.clients: set[ServerConnection] = set()
        self._server = None
        self.frames_sent = 0

    @property
    def bound(self) -> list[tuple]:
        """Socket addresses actually bound."""
        return [s.getsockname() for s in self._server.sockets] if self._server else []

    async def start(self) -> None:
        self._server = await serve(self._handler, self.host, self.port, process_request=self._process_request,
                                   compression=None, max_size=2**16, ping_interval=20, ping_timeout=20)
        self.port = self.bound[0][1]

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
            with contextlib.suppress(Exception):
                await asyncio.wait_for(self._server.wait_closed(), 5.0)

    # ---- HTTP -----------------------------------------------------------------------------------
    def _process_request(self, connection: ServerConnection, request: Request) -> Response | None:
        host_header = request.headers.get("Host", "")
        if is_loopback(self.host) and not is_loopback(_host_of(host_header)):
            return _response(403, b"Forbidden: this dashboard answers only to a loopback Host.\n")
        path = request.path.split("?", 1)[0]
        upgrade = "websocket" in request.headers.get("Upgrade", "").lower()
        if path == WS_PATH:
            origin = request.headers.get("Origin")
            if origin is not None and urlsplit(origin).netloc != host_header:
                return _response(403, b"Forbidden: cross-origin WebSocket.\n")
            if not upgrade:
                return _response(426, b"Upgrade to a WebSocket.\n")
            return None
        if upgrade:
            return _response(404, b"Not Found\n")
        status, file = resolve_static(self.static_dir, request.path)
        if status != 200:
            return _response(status, f"{status} {'Forbidden' if status == 403 else 'Not Found'}\n".encode())
        return _response(200, file.read_bytes(), CONTENT_TYPES[file.suffix.lower()])

    # ---- WebSocket ------------------------------------------------------------------------------
    async def _handler(self, ws: ServerConnection) -> None:
        client = _Client()
        self.clients.add(ws)
        self.on_clients(len(self.clients))
        reader = asyncio.create_task(self._read(ws, client))
        try:
            await ws.send(json.dumps(self.hello))
            loop = asyncio.get_running_loop()
            next_t = loop.time()
            while not reader.done():
                frame = self.state.frame(client.selection, client.seq, client.epoch)
                h = frame.get("history")
                if h is not None:
                    client.seq, client.epoch = h["seq"], h["epoch"]
                    if client.selection is None:
                        client.selection = tuple(h["entry"])
                await ws.send(json.dumps(frame, allow_nan=False, separators=(",", ":")))
                client.frames += 1
                self.frames_sent += 1
                next_t = max(next_t + self.period, loop.time())
                await asyncio.sleep(next_t - loop.time())
        except ConnectionClosed:
            pass
        finally:
            reader.cancel()
            self.clients.discard(ws)
            self.on_clients(len(self.clients))

    async def _read(self, ws: ServerConnection, client: _Client) -> None:
        with contextlib.suppress(ConnectionClosed):
            async for raw in ws:
                try:
                    msg = json.loads(raw)
                except (ValueError, TypeError):
                    continue
                if not isinstance(msg, dict):
                    continue
                sel = msg.get("select")
                if isinstance(sel, list) and 1 <= len(sel) <= 2 and all(isinstance(x, int) for x in sel):
                    client.selection = (sel[0], sel[1] if len(sel) == 2 else None)
                    client.epoch, client.seq = None, 0  # full history of the new entry
                if msg.get("reset_peaks") is True:
                    self.state.reset_peaks()

