"""The teacher's dashboard: an ASGI app (Starlette) with static pages, a JSON API and a WebSocket.

    GET  /                          the teacher's page: localisation tab (seed fig. 4.3), room, stations
    GET  /student/<cf>              a student's page: its Crazyflie and the "use UWB" tick
    GET  /api/state                 everything the pages show (docs/classroom.md lists the fields)
    WS   /ws                        the same state, pushed PUSH_HZ times a second
    POST /api/uwb        {"allowed": true|false}                       teacher token
    POST /api/anchors    {"yaml": "<anchors file>", "name": "a.yaml"}  teacher token
    POST /api/calibrate                                                teacher token
    POST /api/offset     {"x": dx, "y": dy, "z": dz} (any of them)     teacher token
    POST /api/mirror                                                   teacher token
    POST /api/area       {"cf": name, "min": [x,y,z], "max": [x,y,z]} or {"cf": name, "area": null}
    POST /api/slot       {"cf": name, "slot": n | null}  TWR time slot (null: by radio address)  teacher token
    POST /api/students/<cf>/use_uwb  {"use_uwb": true|false}           the station's key or the token

Write calls carry `Authorization: Bearer <secret>`. A request with a wrong or missing secret, a
body that is not the JSON object expected, or one beyond MAX_BODY_BYTES is refused with a one-line
JSON error, counted (in the state's `refused`) and logged, and changes nothing.
"""
from __future__ import annotations

import asyncio
import json
import logging
import math
import time
from collections.abc import Awaitable, Callable
from importlib import resources
from typing import Any, Protocol

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..areas import Area, AreaError
from ..keys import KeySpaceError, check_name

log = logging.getLogger("uwbloc.classroom.dashboard")

MAX_BODY_BYTES = 64 * 1024
PUSH_HZ = 25.0
#: A snapshot younger than this is reused (several pages open cost one snapshot per tick).
SNAPSHOT_REUSE_S = 0.02


class TeacherApi(Protocol):
    """What the dashboard needs of the teacher (uwbloc.classroom.teacher.Teacher)."""
    refusals: Any

    def snapshot(self) -> dict[str, Any]: ...
    def check_token(self, token: str | None) -> bool: ...
    def check_station_key(self, cf: str, token: str | None) -> bool: ...
    def set_uwb_allowed(self, allowed: bool) -> Any: ...
    def load_anchor_text(self, text: str, source: str) -> Any: ...
    def calibrate(self) -> Any: ...
    def apply_offset(self, offset: tuple[float, float, float]) -> Any: ...
    def mirror(self) -> Any: ...
    def set_area(self, cf: str, area: Area | None) -> None: ...
    def set_slot(self, cf: str, slot: int | None) -> None: ...
    def select(self, cf: str, use_uwb: bool) -> Any: ...


class Refused(Exception):
    def __init__(self, status: int, reason: str, message: str) -> None:
        super().__init__(message)
        self.status, self.reason = status, reason


def _static() -> Any:
    return resources.files("uwbloc.classroom.dashboard").joinpath("static")


def _bearer(request: Request) -> str | None:
    auth = request.headers.get("authorization", "")
    scheme, _, token = auth.partition(" ")
    return token.strip() if scheme.lower() == "bearer" and token.strip() else None


async def _body(request: Request) -> bytes:
    declared = request.headers.get("content-length")
    if declared is not None and (not declared.isdigit() or int(declared) > MAX_BODY_BYTES):
        raise Refused(413, "http_oversized", f"request body over {MAX_BODY_BYTES} bytes")
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BODY_BYTES:
            raise Refused(413, "http_oversized", f"request body over {MAX_BODY_BYTES} bytes")
        chunks.append(chunk)
    return b"".join(chunks)


async def _json_object(request: Request, allowed: set[str], required: set[str] = frozenset()) -> dict[str, Any]:  # type: ignore[assignment]
    raw = await _body(request)
    if not raw and not required:
        return {}
    try:
        d = json.loads(raw)
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise Refused(400, "http_malformed", "the body is not JSON") from None
    if not isinstance(d, dict):
        raise Refused(400, "http_malformed", "the body is not a JSON object")
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise Refused(400, "http_malformed", f"unknown field {unknown[0]!r} (known: {', '.join(sorted(allowed))})")
    missing = sorted(required - set(d))
    if missing:
        raise Refused(400, "http_malformed", f"missing field {missing[0]!r}")
    return d


def _flag(d: dict[str, Any], key: str) -> bool:
    v = d[key]
    if not isinstance(v, bool):
        raise Refused(400, "http_malformed", f"{key}: true or false")
    return v


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise Refused(400, "http_malformed", f"{what}: a finite number")
    return float(v)


class _SnapshotCache:
    """The last snapshot's JSON, reused by the pushes of the next SNAPSHOT_REUSE_S."""

    def __init__(self) -> None:
        self.t = 0.0
        self.text = ""


_Handler = Callable[[Request], Awaitable["dict[str, Any] | None"]]
_Endpoint = Callable[[Request], Awaitable[Response]]


def create_app(teacher: TeacherApi) -> Starlette:
    snapshot_cache = _SnapshotCache()

    def snapshot_text(fresh: bool = False) -> str:
        now = time.monotonic()
        if fresh or now - snapshot_cache.t > SNAPSHOT_REUSE_S:
            snapshot_cache.text = json.dumps(teacher.snapshot(), separators=(",", ":"), allow_nan=False)
            snapshot_cache.t = now
        return snapshot_cache.text

    def refuse(request: Request, e: Refused) -> JSONResponse:
        teacher.refusals.add(e.reason, f"{request.method} {request.url.path}: {e}")
        return JSONResponse({"error": str(e)}, status_code=e.status)

    def write(check: str = "teacher") -> Callable[[_Handler], _Endpoint]:
        """A write endpoint: the secret checked first, refusals counted, the teacher's own
        refusals (TeacherError: against the tab's rules) passed on with their status."""
        def wrap(handler: _Handler) -> _Endpoint:
            async def endpoint(request: Request) -> Response:
                try:
                    token = _bearer(request)
                    cf = request.path_params.get("cf")
                    ok = teacher.check_token(token) or (check == "station" and cf is not None
                                                        and teacher.check_station_key(cf, token))
                    if not ok:
                        raise Refused(401, "http_token", "missing or wrong secret (Authorization: Bearer <token>)")
                    result = await handler(request)
                except Refused as e:
                    return refuse(request, e)
                except Exception as e:  # noqa: BLE001 - TeacherError and friends, by duck type
                    status = getattr(e, "status", None)
                    if status is None:
                        log.exception("%s %s failed", request.method, request.url.path)
                        return JSONResponse({"error": "internal error"}, status_code=500)
                    return refuse(request, Refused(status, "http_refused", str(e)))
                snapshot_cache.t = 0.0  # the next push shows the change
                return JSONResponse({"ok": True, **(result or {})})
            return endpoint
        return wrap

    async def page_teacher(request: Request) -> Response:
        return FileResponse(str(_static().joinpath("teacher.html")), headers=_NO_CACHE)

    async def page_student(request: Request) -> Response:
        try:
            check_name(request.path_params["cf"])
        except KeySpaceError:
            return JSONResponse({"error": "no such station"}, status_code=404)
        return FileResponse(str(_static().joinpath("student.html")), headers=_NO_CACHE)

    async def api_state(request: Request) -> Response:
        return Response(snapshot_text(fresh=True), media_type="application/json", headers=_NO_CACHE)

    @write()
    async def api_uwb(request: Request) -> dict[str, Any]:
        d = await _json_object(request, {"allowed"}, {"allowed"})
        await run_in_threadpool(teacher.set_uwb_allowed, _flag(d, "allowed"))
        return {}

    @write()
    async def api_anchors(request: Request) -> dict[str, Any]:
        d = await _json_object(request, {"yaml", "name"}, {"yaml"})
        if not isinstance(d["yaml"], str) or not isinstance(d.get("name", ""), str):
            raise Refused(400, "http_malformed", "yaml: the anchors file's text; name: its file name")
        name = (d.get("name") or "uploaded anchors file")[:100]
        await run_in_threadpool(teacher.load_anchor_text, d["yaml"], name)
        return {}

    @write()
    async def api_calibrate(request: Request) -> dict[str, Any]:
        await _json_object(request, set())
        await run_in_threadpool(teacher.calibrate)
        return {}

    @write()
    async def api_offset(request: Request) -> dict[str, Any]:
        d = await _json_object(request, {"x", "y", "z"})
        if not d:
            raise Refused(400, "http_malformed", "give at least one of x, y, z (metres)")
        offset = (_number(d.get("x", 0.0), "x"), _number(d.get("y", 0.0), "y"), _number(d.get("z", 0.0), "z"))
        await run_in_threadpool(teacher.apply_offset, offset)
        return {}

    @write()
    async def api_mirror(request: Request) -> dict[str, Any]:
        await _json_object(request, set())
        await run_in_threadpool(teacher.mirror)
        return {}

    @write()
    async def api_area(request: Request) -> dict[str, Any]:
        d = await _json_object(request, {"cf", "min", "max", "area"}, {"cf"})
        if not isinstance(d["cf"], str):
            raise Refused(400, "http_malformed", "cf: a Crazyflie's name")
        area = None
        if "area" in d:
            if d["area"] is not None or "min" in d or "max" in d:
                raise Refused(400, "http_malformed", "either min and max, or area: null to remove the area")
        else:
            try:
                area = Area.from_mapping({k: d.get(k) for k in ("min", "max")})
            except AreaError as e:
                raise Refused(400, "http_malformed", str(e)) from None
        await run_in_threadpool(teacher.set_area, d["cf"], area)
        return {}

    @write()
    async def api_slot(request: Request) -> dict[str, Any]:
        d = await _json_object(request, {"cf", "slot"}, {"cf", "slot"})
        slot = d["slot"]
        if not isinstance(d["cf"], str):
            raise Refused(400, "http_malformed", "cf: a Crazyflie's name")
        if slot is not None and (isinstance(slot, bool) or not isinstance(slot, int) or slot < 0):
            raise Refused(400, "http_malformed", "slot: a time slot number, or null for the radio address's")
        await run_in_threadpool(teacher.set_slot, d["cf"], slot)
        return {}

    @write(check="station")
    async def api_use_uwb(request: Request) -> dict[str, Any]:
        d = await _json_object(request, {"use_uwb"}, {"use_uwb"})
        st = await run_in_threadpool(teacher.select, request.path_params["cf"], _flag(d, "use_uwb"))
        return {"source": st.source, "use_uwb": st.use_uwb}

    async def ws_state(ws: WebSocket) -> None:
        await ws.accept()
        period = 1.0 / PUSH_HZ
        nxt = time.monotonic()
        try:
            while True:
                await ws.send_text(snapshot_text())
                nxt += period
                delay = nxt - time.monotonic()
                if delay < -period:  # fell behind (a slow client): drop the ticks, do not burst
                    nxt = time.monotonic()
                    delay = 0.0
                await asyncio.sleep(max(0.0, delay))
        except (WebSocketDisconnect, RuntimeError, OSError):
            return

    routes = [
        Route("/", page_teacher),
        Route("/student/{cf}", page_student),
        Route("/api/state", api_state),
        Route("/api/uwb", api_uwb, methods=["POST"]),
        Route("/api/anchors", api_anchors, methods=["POST"]),
        Route("/api/calibrate", api_calibrate, methods=["POST"]),
        Route("/api/offset", api_offset, methods=["POST"]),
        Route("/api/mirror", api_mirror, methods=["POST"]),
        Route("/api/area", api_area, methods=["POST"]),
        Route("/api/slot", api_slot, methods=["POST"]),
        Route("/api/students/{cf}/use_uwb", api_use_uwb, methods=["POST"]),
        WebSocketRoute("/ws", ws_state),
        Mount("/static", app=StaticFiles(directory=str(_static())), name="static"),
    ]
    return Starlette(routes=routes, middleware=[Middleware(_SecurityHeaders)])


class _SecurityHeaders:
    """Every HTTP response: scripts, styles and connections from this server only."""

    HEADERS = [(b"content-security-policy", b"default-src 'self'; connect-src 'self'; img-src 'self' data:"),
               (b"x-content-type-options", b"nosniff"), (b"referrer-policy", b"no-referrer")]

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Any) -> None:
            if message["type"] == "http.response.start":
                message = dict(message, headers=list(message.get("headers", [])) + self.HEADERS)
            await send(message)
        await self.app(scope, receive, send_with_headers)


_NO_CACHE = {"Cache-Control": "no-store"}
