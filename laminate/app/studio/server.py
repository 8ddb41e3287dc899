"""The studio's web server: starlette routes over one :class:`~laminate.app.studio.state.Studio`,
run by uvicorn on a socket bound before it starts (port 0: a free one).

What a request can reach is fixed here, by name: the page (``/``), the page's own assets
(:data:`ASSETS`, read from this package, and meshcat's viewer script), the outputs the studio made
for this design (``/files/<name>``, looked up in memory) and the API. No route turns any part of a
request into a path on disk, so no request can read another file. The two actions that do work
(``/api/simulate``, ``/api/build``) take JSON only: a page of another site cannot send that without
a CORS preflight, which this server never answers.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import json
import signal
import socket
import threading
from collections.abc import AsyncIterator, Callable
from importlib import resources
from typing import Any

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, Response, StreamingResponse
from starlette.routing import Route

from laminate.app.studio.snapshot import POSE, SCENE
from laminate.app.studio.state import BuildRefused, Studio

ASSETS = {"studio.js": "text/javascript", "studio.css": "text/css"}
"""The page's own files in ``assets/``, besides ``index.html`` and meshcat's script."""
KEEPALIVE_S = 15.0
"""A comment line on the event stream this often, so a page notices a dead server."""
NO_STORE = {"cache-control": "no-store"}


def read_assets() -> dict[str, tuple[str, bytes]]:
    """Every asset the server serves, by name, read once at start."""
    from kinematics.view.scene import viewer_script

    folder = resources.files("laminate.app.studio") / "assets"
    assets = {name: (kind, (folder / name).read_bytes()) for name, kind in ASSETS.items()}
    assets["index.html"] = ("text/html; charset=utf-8", (folder / "index.html").read_bytes())
    assets["meshcat.js"] = ("text/javascript", viewer_script().encode("utf-8"))
    return assets


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an address or ``localhost``) is this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _json_body(request: Request) -> bool:
    return request.headers.get("content-type", "").split(";")[0].strip() == "application/json"


def studio_app(studio: Studio) -> Starlette:
    """The ASGI app of ``studio``; it watches the design file while it runs."""
    assets = read_assets()

    def page(request: Request) -> Response:
        kind, body = assets["index.html"]
        return Response(body, media_type=kind, headers=NO_STORE)

    def asset(request: Request) -> Response:
        found = assets.get(request.path_params["name"])
        if found is None or request.path_params["name"] == "index.html":
            return Response("not found", status_code=404)
        return Response(found[1], media_type=found[0], headers=NO_STORE)

    async def output(request: Request) -> Response:
        name = request.path_params["name"]
        found = await asyncio.to_thread(studio.file, name) if name not in (SCENE, POSE) else None
        if found is None:
            return Response("not found", status_code=404)
        return Response(found[1], media_type=found[0], headers=NO_STORE)

    def state(request: Request) -> Response:
        return JSONResponse(studio.state(), headers=NO_STORE)

    async def scene(request: Request) -> Response:  # /api/scene and /api/pose
        found = await asyncio.to_thread(studio.file, request.url.path.rsplit("/", 1)[1])
        if found is None:
            return Response("no design loaded", status_code=404)
        return Response(found[1], media_type=found[0], headers=NO_STORE)

    def sweep(request: Request) -> Response:
        from kinematics.view.viewer import FPS, frames_per_sweep, sweep_configurations

        if studio.view is None:
            return Response("no design loaded", status_code=404)
        chain = studio.view.context.chain
        frames = sweep_configurations(chain, frames_per_sweep(chain))
        return JSONResponse({"fps": FPS, "frames_rad": frames.round(6).tolist()}, headers=NO_STORE)

    async def events(request: Request) -> Response:
        return StreamingResponse(_event_stream(studio, request), media_type="text/event-stream", headers=NO_STORE)

    routes = [
        Route("/", page), Route("/assets/{name}", asset), Route("/files/{name}", output),
        Route("/api/state", state), Route("/api/scene", scene), Route("/api/pose", scene), Route("/api/sweep", sweep),
        Route("/api/events", events),
        Route("/api/simulate", _action(studio, _simulate), methods=["POST"]),
        Route("/api/build", _action(studio, _build), methods=["POST"]),
    ]

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        watcher = asyncio.create_task(studio.watch())
        await studio.update()  # a save between the first build and the watcher's start
        yield
        watcher.cancel()

    return Starlette(routes=routes, lifespan=lifespan)


async def _event_stream(studio: Studio, request: Request) -> AsyncIterator[str]:
    """``data: <version>`` for the version the page connects at and each one after."""
    queue = studio.listen()
    try:
        yield f"data: {studio.version}\n\n"
        while not await request.is_disconnected():
            try:
                version = await asyncio.wait_for(queue.get(), KEEPALIVE_S)
            except asyncio.TimeoutError:
                yield ": keep-alive\n\n"
                continue
            yield f"data: {version}\n\n"
    finally:
        studio.unlisten(queue)


Action = Callable[[Studio, dict[str, Any]], Any]


def _action(studio: Studio, act: Action) -> Callable[[Request], Any]:
    """A POST route taking a JSON object, answering JSON (400 with the error for bad input)."""

    async def route(request: Request) -> Response:
        if not _json_body(request):
            return JSONResponse({"error": "send the options as application/json"}, status_code=415)
        try:
            body = json.loads(await request.body() or b"{}")
        except json.JSONDecodeError as err:
            return JSONResponse({"error": f"not JSON: {err}"}, status_code=400)
        if not isinstance(body, dict):
            return JSONResponse({"error": "send a JSON object"}, status_code=400)
        return await act(studio, body)

    return route


async def _simulate(studio: Studio, options: dict[str, Any]) -> Response:
    from kinematics.sim.errors import TaskError
    from laminate.app.studio.simulation import SimulationInputError

    try:
        return JSONResponse(await studio.simulate(options))
    except (SimulationInputError, TaskError) as err:
        return JSONResponse({"error": str(err)}, status_code=400)


async def _build(studio: Studio, options: dict[str, Any]) -> Response:
    try:
        return JSONResponse({"folder": await studio.build()})
    except BuildRefused as err:
        return JSONResponse({"error": str(err)}, status_code=409)


def bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port`` (0: a free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    sock.listen(128)
    return sock


def url_of(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    return f"http://[{host}]:{port}/" if ":" in host else f"http://{host}:{port}/"


def run(studio: Studio, sock: socket.socket, seconds: float | None = None) -> None:
    """Serve ``studio`` on ``sock`` until Ctrl-C (or for ``seconds``)."""
    import uvicorn

    config = uvicorn.Config(studio_app(studio), log_level="warning", timeout_graceful_shutdown=1, lifespan="on")
    server = uvicorn.Server(config)

    def stop(*_: object) -> None:
        server.should_exit = True

    # Ctrl-C or SIGTERM stops the server and the command ends normally (uvicorn's own handlers
    # raise the signal again once it has stopped, ending the command with 130)
    server.capture_signals = contextlib.nullcontext  # type: ignore[method-assign, assignment]
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    timer = threading.Timer(seconds, stop) if seconds is not None else None
    if timer is not None:
        timer.start()
    try:
        server.run(sockets=[sock])
    finally:
        if timer is not None:
            timer.cancel()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
