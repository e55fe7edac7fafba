"""The live app's web server: a Starlette app served by uvicorn (``pip install 'rumbo[live]'``).

Routes: ``/`` the page and ``/static/`` its files (shipped in the package: nothing is
fetched from the network); ``/ws`` the WebSocket stream (the state on connecting, then
new samples, refits and the status; a browser that reconnects gets everything back);
``/api/state``; ``POST /api/save``, ``/api/export/{format}``, ``/api/send``, ``/api/stop``
and ``/api/reset``; ``/files/{name}`` the files this session wrote, and nothing else.

Every response carries a content-security policy that allows nothing but this server.
Every request is checked (:class:`Guard`): on a loopback address the ``Host`` header
must name the loopback (no DNS rebinding) and a POST or WebSocket must come from the
page's own origin; bound elsewhere (an explicit ``--host``), every request must also
carry the session's token — in the URL (``?token=``) the first time, then in the cookie
the server sets.
"""

from __future__ import annotations

import asyncio
import http.cookies
import ipaddress
import json
import secrets
import socket
import urllib.parse
from pathlib import Path
from typing import Any

import numpy as np

from .._optional import require
from ..errors import RumboError, whole_line
from .controller import Controller

__all__ = ["Guard", "create_app", "open_socket", "serve", "is_loopback", "new_token", "CONTENT_SECURITY_POLICY"]

STATIC = Path(__file__).resolve().parent / "static"

#: The page may talk to this server only (its scripts, styles, WebSocket and API).
CONTENT_SECURITY_POLICY = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
    "base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
COOKIE = "rumbo_live_token"
#: Samples per WebSocket message when a page catches up.
CHUNK = 20_000
#: Seconds between two looks at the state for each page.
POLL_S = 0.1
#: Seconds between two status messages.
STATUS_S = 0.5


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is this machine's loopback.

    Examples
    --------
    >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("::1"), is_loopback("0.0.0.0")
    (True, True, True, False)
    """
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def new_token() -> str:
    """A fresh random token for a server bound beyond the loopback."""
    return secrets.token_urlsafe(24)


def _headers(scope: dict[str, Any]) -> dict[str, str]:
    return {key.decode("latin-1").lower(): value.decode("latin-1") for key, value in scope.get("headers", [])}


class Guard:
    """ASGI middleware: the checks of the module notes on every HTTP request and WebSocket."""

    def __init__(self, app: Any, *, port: int, token: str | None) -> None:
        self.app, self.port, self.token = app, port, token
        self.hosts = {f"{name}:{port}" for name in ("127.0.0.1", "localhost", "[::1]")}

    def refusal(self, scope: dict[str, Any]) -> str | None:
        """Why this request is refused, or None."""
        headers = _headers(scope)
        host = headers.get("host", "")
        if self.token is None and host not in self.hosts:
            return f"this server answers only to 127.0.0.1:{self.port} or localhost:{self.port}"
        origin = headers.get("origin")
        writes = scope["type"] == "websocket" or scope.get("method", "GET") not in ("GET", "HEAD")
        if writes and origin is not None and origin != f"http://{host}":
            return "cross-origin request refused"
        if self.token is not None:
            query = urllib.parse.parse_qs(scope.get("query_string", b"").decode("latin-1"))
            given = query.get("token", [None])[0]
            if given is None:
                cookies = http.cookies.SimpleCookie(headers.get("cookie", ""))
                given = cookies[COOKIE].value if COOKIE in cookies else None
            if given is None or not secrets.compare_digest(given, self.token):
                return "a token is needed: open the address rumbo live printed (it ends in ?token=...)"
        return None

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        reason = self.refusal(scope)
        if reason is not None:
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008, "reason": reason[:120]})
                return
            body = (reason + "\n").encode()
            await send(
                {
                    "type": "http.response.start",
                    "status": 403,
                    "headers": [
                        (b"content-type", b"text/plain; charset=utf-8"),
                        (b"content-length", b"%d" % len(body)),
                    ],
                }
            )
            await send({"type": "http.response.body", "body": body})
            return

        async def secured(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers += [
                    (b"content-security-policy", CONTENT_SECURITY_POLICY.encode()),
                    (b"x-content-type-options", b"nosniff"),
                    (b"referrer-policy", b"no-referrer"),
                    (b"cache-control", b"no-store"),
                ]
                if self.token is not None:
                    cookie = f"{COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                    headers.append((b"set-cookie", cookie.encode()))
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, secured)


def _points(values: np.ndarray) -> list[float]:
    return np.round(values, 4).reshape(-1).tolist()


def create_app(controller: Controller, *, port: int, token: str | None = None) -> Any:
    """The ASGI app of the module notes for ``controller``, guarded for ``port`` (and ``token``)."""
    require("starlette", "live", "the live calibration page (rumbo live)")
    from starlette.applications import Starlette
    from starlette.requests import Request
    from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response
    from starlette.routing import Mount, Route, WebSocketRoute
    from starlette.staticfiles import StaticFiles
    from starlette.websockets import WebSocket, WebSocketDisconnect

    async def index(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", media_type="text/html; charset=utf-8")

    async def state(request: Request) -> Response:
        return JSONResponse({"hello": controller.hello(), "status": controller.status(), "fit": controller.fit})

    async def action(request: Request) -> Response:
        name = request.path_params["name"]
        try:
            body = json.loads((await request.body()) or b"{}")
        except json.JSONDecodeError:
            return JSONResponse({"ok": False, "message": "the request body is not JSON"}, status_code=400)
        body = body if isinstance(body, dict) else {}
        actions = {
            "save": lambda: controller.save(aligned=bool(body.get("aligned"))),
            "send": controller.send,
            "stop": controller.stop,
            "reset": controller.reset,
        }
        if name not in actions:
            return JSONResponse({"ok": False, "message": f"no action {name!r}"}, status_code=404)
        try:
            return JSONResponse(await asyncio.to_thread(actions[name]))
        except RumboError as exc:
            return JSONResponse({"ok": False, "message": whole_line(exc)}, status_code=400)

    async def export(request: Request) -> Response:
        try:
            return JSONResponse(await asyncio.to_thread(controller.export, request.path_params["format"]))
        except RumboError as exc:
            return JSONResponse({"ok": False, "message": whole_line(exc)}, status_code=400)

    async def download(request: Request) -> Response:
        path = controller.files.get(request.path_params["name"])  # only what this session wrote
        if path is None:
            return PlainTextResponse("no such file in this session\n", status_code=404)
        return FileResponse(path, filename=path.name, media_type="application/octet-stream")

    async def stream(websocket: WebSocket) -> None:
        await websocket.accept()
        listener = asyncio.ensure_future(websocket.receive_text())
        cursor, segment, fit_version, status_at = 0, None, -1, 0.0
        loop = asyncio.get_running_loop()
        try:
            await websocket.send_json(controller.hello())
            while not listener.done():
                session = controller.session
                with session.lock:
                    now_segment, count = session.segment, session.count
                if now_segment != segment:
                    segment, cursor = now_segment, 0
                    await websocket.send_json({"type": "reset", "segment": segment})
                while count > cursor:
                    upto = min(count, cursor + CHUNK)
                    values = session.magnetometer(cursor, upto)
                    await websocket.send_json({"type": "points", "start": cursor, "values": _points(values)})
                    cursor += len(values)
                    if len(values) == 0:
                        break
                if controller.fit_version != fit_version and controller.fit.get("segment", segment) == segment:
                    fit_version = controller.fit_version
                    await websocket.send_json(controller.fit)
                if loop.time() - status_at >= STATUS_S:
                    status_at = loop.time()
                    await websocket.send_json(controller.status())
                await asyncio.wait([listener], timeout=POLL_S)
        except (WebSocketDisconnect, RuntimeError, ConnectionError):
            pass
        finally:
            listener.cancel()

    routes = [
        Route("/", index),
        Route("/api/state", state),
        Route("/api/export/{format}", export, methods=["POST"]),
        Route("/api/{name}", action, methods=["POST"]),
        Route("/files/{name}", download),
        WebSocketRoute("/ws", stream),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    return Guard(Starlette(routes=routes), port=port, token=token)


def open_socket(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (port 0: any free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
    except OSError as exc:
        sock.close()
        from ..errors import InputError

        raise InputError(f"cannot listen on {host}:{port}: {exc.strerror}; choose another --http-port") from None
    sock.listen(64)
    sock.set_inheritable(True)
    return sock


def serve(app: Any, sock: socket.socket) -> None:
    """Serve ``app`` on ``sock`` until Ctrl-C (uvicorn; its own log only for warnings)."""
    uvicorn = require("uvicorn", "live", "the live calibration page (rumbo live)")
    from uvicorn.config import WS_PROTOCOLS

    ws = "websockets-sansio" if "websockets-sansio" in WS_PROTOCOLS else "websockets"
    config = uvicorn.Config(app, log_level="warning", lifespan="off", ws=ws)
    uvicorn.Server(config).run(sockets=[sock])
