"""The guard's page served on 127.0.0.1 with a per-run token: the page, its frames (JPEG), a stream of
server-sent events with the state, and the answer endpoint; nothing else."""

from __future__ import annotations

import asyncio
import json
import math
import secrets
import socket
import threading
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass
from html import escape
from pathlib import Path
from urllib.parse import parse_qs

import cv2
import numpy as np
import uvicorn
from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, PlainTextResponse, Response, StreamingResponse
from starlette.routing import Route
from starlette.types import ASGIApp, Receive, Scope, Send

from sim.person.guard import Desk, GuardView, Reply
from world.layout import CameraSpec

MAX_BODY = 1024  # bytes: a larger request is refused
TRUST_NOTES = {  # what the page says of the filter's trust in the person (sim.run --learn-guard)
    True: "The cop learns how far to trust your answers from how well they fit what its camera sees "
    "(the trust above; python -m sim.run --no-learn-guard trusts you as its model guard instead).",
    False: "The cop trusts your answers as much as its model guard's (started with --no-learn-guard: "
    "it does not learn how far to trust you).",
}
MAX_STATEMENT = 200  # characters
SUPERVISOR = "supervisor"
PAGE = Path(__file__).with_name("page.html")
JPEG_QUALITY = 85


def _jpeg(rgb: np.ndarray) -> bytes:
    ok, data = cv2.imencode(
        ".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY]
    )
    if not ok:
        raise ValueError("could not encode a frame as JPEG")
    return data.tobytes()


class Hub:
    """The latest view, as JSON for the event streams and JPEG frames for the images; the episode's
    thread publishes, the server's event loop reads and is woken on each change."""

    def __init__(
        self,
        cameras: tuple[CameraSpec, ...],
        supervisor: bool,
        statements: tuple[str, ...] = (),
        learns: bool = False,
    ) -> None:
        """`statements`: the known statements the page suggests as the person types; `learns`: the
        filter learns how far to trust the person's answers (the page says so)."""
        self.cameras = tuple({"name": c.name, "room": c.room} for c in cameras)
        self.supervisor = supervisor
        self.statements = statements
        self.learns = learns
        self.names = frozenset([*(c.name for c in cameras), *([SUPERVISOR] if supervisor else [])])
        self._lock = threading.Lock()
        self._frames: dict[str, bytes] = {}
        self._state = json.dumps({"version": 0, "done": False, "cameras": self.cameras})
        self._version = 0
        self.done = False
        self.watchers = 0  # pages connected to the event stream now
        self._loop: asyncio.AbstractEventLoop | None = None
        self._changed = asyncio.Event()

    def publish(self, view: GuardView) -> None:
        frames = {name: _jpeg(rgb) for name, rgb in (view.cameras or {}).items()}
        if view.supervisor is not None and self.supervisor:
            frames[SUPERVISOR] = _jpeg(view.supervisor)
        state = json.dumps(self._state_of(view))
        with self._lock:
            self._frames.update(frames)
            self._state, self._version, self.done = state, view.version, view.done
            loop = self._loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(self._wake)

    def _state_of(self, view: GuardView) -> dict:
        q = view.question
        question = None
        if q is not None:
            question = {
                "id": q.id,
                "text": q.text,
                "room": q.room,
                "camera": q.camera,
                "step": q.step,
                "remaining_s": round(q.remaining_s(time.monotonic()), 3),
                "timeout_s": q.timeout_s,
            }
        return {
            "version": view.version,
            "frame_version": view.frame_version,
            "steps_run": view.steps_run,
            "steps": view.steps,
            "time_s": round(view.time_s, 3),
            "entropy": round(view.entropy, 4),
            # the filter's trust in the person's answers (the probability that one is right)
            "guard_reliability": round(view.guard_reliability, 4)
            if math.isfinite(view.guard_reliability)
            else None,
            "question": question,
            "message": view.message,
            "done": view.done,
            "cameras": self.cameras,
            "supervisor": self.supervisor,
        }

    def _wake(self) -> None:
        event, self._changed = self._changed, asyncio.Event()
        event.set()

    def frame(self, name: str) -> bytes | None:
        with self._lock:
            return self._frames.get(name)

    async def states(self) -> AsyncIterator[str]:
        """Server-sent events: the state now, then each new one, a comment now and then to keep the
        connection alive; the stream ends after the episode's last view."""
        self._loop = asyncio.get_running_loop()
        sent = 0  # version 0 is the empty state before the episode's first view
        self.watchers += 1
        try:
            while True:
                changed = self._changed
                with self._lock:
                    state, version, done = self._state, self._version, self.done
                if version != sent:
                    sent = version
                    yield f"data: {state}\n\n"
                if done:
                    return
                try:
                    await asyncio.wait_for(changed.wait(), timeout=10.0)
                except TimeoutError:
                    yield ": still here\n\n"
        finally:
            self.watchers -= 1


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key.lower() == name:
            return value.decode("latin-1")
    return None


class Gate:
    """Refuses, before any route: a request for another host name (DNS rebinding), from another
    origin, with a body over MAX_BODY bytes, or without the run's token (query `token` or header
    `X-Guard-Token`); websockets are not served."""

    def __init__(self, app: ASGIApp, token: str, port: int) -> None:
        self.app, self.token = app, token
        self.hosts = {f"127.0.0.1:{port}", f"localhost:{port}"}
        self.origins = {f"http://{host}" for host in self.hosts}

    def refusal(self, scope: Scope) -> tuple[int, str] | None:
        if _header(scope, b"host") not in self.hosts:
            return 403, "refused: unknown host"
        origin = _header(scope, b"origin")
        if origin is not None and origin not in self.origins:
            return 403, "refused: another origin"
        if _header(scope, b"sec-fetch-site") not in (None, "same-origin", "none"):
            return 403, "refused: a request from another site"
        length = _header(scope, b"content-length")
        if length is not None and (not length.isdigit() or int(length) > MAX_BODY):
            return 413, f"refused: a body over {MAX_BODY} bytes"
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        given = _header(scope, b"x-guard-token") or (query.get("token") or [""])[0]
        if not secrets.compare_digest(given.encode(), self.token.encode()):
            return 403, "refused: no valid token"
        return None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008})
            return
        refused = self.refusal(scope)
        if refused is not None:
            status, text = refused
            await PlainTextResponse(text, status_code=status)(scope, receive, send)
            return
        await self.app(scope, receive, send)


@dataclass(frozen=True)
class _Handlers:
    hub: Hub
    desk: Desk
    nonce: str

    async def page(self, request: Request) -> Response:
        options = "".join(f'<option value="{escape(text)}"></option>' for text in self.hub.statements)
        html = (
            PAGE.read_text()
            .replace("{{nonce}}", self.nonce)
            .replace("{{statements}}", options)
            .replace("{{trust}}", escape(TRUST_NOTES[self.hub.learns]))
        )
        csp = (
            "default-src 'none'; img-src 'self'; connect-src 'self'; style-src 'unsafe-inline'; "
            f"script-src 'nonce-{self.nonce}'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"
        )
        headers = {
            "Content-Security-Policy": csp,
            "Cache-Control": "no-store",
            "Referrer-Policy": "no-referrer",
            "X-Frame-Options": "DENY",
        }
        return HTMLResponse(html, headers=headers)

    async def events(self, request: Request) -> Response:
        headers = {"Cache-Control": "no-store", "X-Accel-Buffering": "no"}
        return StreamingResponse(self.hub.states(), media_type="text/event-stream", headers=headers)

    async def frame(self, request: Request) -> Response:
        file = request.path_params["file"]
        name = file.removesuffix(".jpg")
        data = self.hub.frame(name) if file.endswith(".jpg") and name in self.hub.names else None
        if data is None:
            return PlainTextResponse("not found", status_code=404)
        return Response(data, media_type="image/jpeg", headers={"Cache-Control": "no-store"})

    async def answer(self, request: Request) -> Response:
        if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
            return JSONResponse({"ok": False, "message": "send JSON"}, status_code=415)
        body = b""
        async for chunk in request.stream():
            body += chunk
            if len(body) > MAX_BODY:
                return PlainTextResponse(f"refused: a body over {MAX_BODY} bytes", status_code=413)
        reply = _reply(body)
        if reply is None:
            message = 'expected {"question": id, "answer": "yes"|"no"|"cant_tell"} or {"statement": text}'
            return JSONResponse({"ok": False, "message": message}, status_code=400)
        try:
            outcome = await asyncio.wait_for(asyncio.wrap_future(self.desk.submit(reply)), timeout=10.0)
        except TimeoutError:
            return JSONResponse(
                {"ok": False, "message": "the episode did not take the reply"}, status_code=503
            )
        payload = {
            "ok": outcome.ok,
            "message": outcome.message,
            "version": outcome.version,
            "entropy_before": outcome.entropy_before,
            "entropy_after": outcome.entropy_after,
        }
        return JSONResponse(payload, status_code=200 if outcome.ok else 422)


ANSWERS = {"yes": True, "no": False, "cant_tell": None}


def _reply(body: bytes) -> Reply | None:
    """A reply from the answer endpoint's JSON body, or None when it is not one."""
    try:
        data = json.loads(body)
    except (ValueError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict):
        return None
    statement = data.get("statement")
    if isinstance(statement, str) and set(data) == {"statement"}:
        text = statement.strip()
        return Reply("web", statement=text) if 0 < len(text) <= MAX_STATEMENT else None
    question, answer = data.get("question"), data.get("answer")
    if set(data) != {"question", "answer"} or type(question) is not int or answer not in ANSWERS:
        return None
    return Reply("web", question_id=question, answer=ANSWERS[answer])


def make_app(hub: Hub, desk: Desk, token: str, port: int) -> Starlette:
    handlers = _Handlers(hub, desk, secrets.token_urlsafe(12))
    routes = [
        Route("/", handlers.page, methods=["GET"]),
        Route("/events", handlers.events, methods=["GET"]),
        Route("/frames/{file}", handlers.frame, methods=["GET"]),
        Route("/answer", handlers.answer, methods=["POST"]),
    ]
    return Starlette(routes=routes, middleware=[Middleware(Gate, token=token, port=port)])


class WebGuard:
    """The web page as the episode's Guard: each view is published to the page's hub."""

    source = "web"

    def __init__(self, hub: Hub) -> None:
        self.hub = hub

    def show(self, view: GuardView) -> None:
        self.hub.publish(view)


class WebServer:
    """uvicorn serving the guard's app on 127.0.0.1 (port 0: a free one) in a thread of its own.
    OSError when the port cannot be had."""

    def __init__(self, hub: Hub, desk: Desk, port: int = 0) -> None:
        self.token = secrets.token_urlsafe(24)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            self._socket.bind(("127.0.0.1", port))
        except OSError:
            self._socket.close()
            raise
        self.port = int(self._socket.getsockname()[1])
        config = uvicorn.Config(
            make_app(hub, desk, self.token, self.port),
            lifespan="off",
            # "error": any local client's malformed request made a warning on the run's stderr
            log_level="error",
            access_log=False,
            timeout_graceful_shutdown=2,
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(
            target=self._server.run, kwargs={"sockets": [self._socket]}, name="guard-web", daemon=True
        )

    def url(self, view: str = "guard") -> str:
        extra = "&view=supervisor" if view == SUPERVISOR else ""
        return f"http://127.0.0.1:{self.port}/?token={self.token}{extra}"

    def start(self, timeout_s: float = 15.0) -> None:
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise OSError(f"the web server did not start on port {self.port}")
            time.sleep(0.01)

    def close(self) -> None:
        self._server.should_exit = True
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self._socket.close()

    def __enter__(self) -> WebServer:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
