"""The monitor's web server (aiohttp): the page, its assets, a stream, the stop.

- ``GET /`` the page, ``GET /static/…`` its scripts and styles (uPlot bundled:
  ``static/uPlot.LICENSE``), nothing fetched from elsewhere (labs are often offline);
- ``GET /stream`` server-sent events: one ``header`` (names, units, limits), then an
  ``update`` every :data:`UPDATE_PERIOD` s (:class:`hybridlab.monitor.scopes.Scopes`)
  and ``end`` when the recording is complete. A page that connects late receives every
  update sent before, so all pages show the same;
- ``POST /stop`` with ``{"token": …}``: the run's safe stop, the same path as Ctrl-C
  (SIGINT to the run's process: ramp-down, an ``interrupted`` event, exit 130). Without
  the run's token, or with another, it is refused (403); a replay has nothing to stop
  (409).

For a live run this module is the monitor process (``python -m hybridlab.monitor.server``,
started by :class:`hybridlab.monitor.process.LiveMonitor`): it reads its job, token
included, as one JSON line from its standard input (so that the token is never on a
command line other users can read), prints ``listening URL`` once bound, and ends when
its standard input closes (the run is over, or its process died) after the last update.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import os
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from aiohttp import web

from hybridlab.errors import HybridlabError
from hybridlab.monitor.scopes import Scopes

STATIC = Path(__file__).with_name("static")
UPDATE_PERIOD = 0.1
"""Seconds between two updates of the page."""
REFUSED = "refused: the stop needs this run's token, printed in the terminal that started it"


class Hub:
    """Computes the updates and sends each to every connected page."""

    def __init__(self, scopes: Scopes, title: str) -> None:
        self.scopes = scopes
        self.title = title
        self.history: list[bytes] = [_event("header", scopes.header() | {"title": title})]
        self.pages: set[asyncio.Queue[bytes | None]] = set()
        self.done = asyncio.Event()

    def _send(self, message: bytes | None) -> None:
        if message is not None:
            self.history.append(message)
        for queue in self.pages:
            queue.put_nowait(message)

    async def pump(self) -> None:
        """Update every :data:`UPDATE_PERIOD` s until the recording is complete."""
        while True:
            update = self.scopes.update()
            self._send(_event("update", update))
            if update["finished"]:
                break
            await asyncio.sleep(UPDATE_PERIOD)
        self._send(_event("end", {}))
        self.done.set()

    def join(self) -> asyncio.Queue[bytes | None]:
        queue: asyncio.Queue[bytes | None] = asyncio.Queue()
        for message in self.history:
            queue.put_nowait(message)
        if self.done.is_set():
            queue.put_nowait(None)
        self.pages.add(queue)
        return queue


def _event(kind: str, data: dict[str, Any]) -> bytes:
    return f"event: {kind}\ndata: {json.dumps(data, allow_nan=False)}\n\n".encode()


def make_app(hub: Hub, token: str | None, stop: Callable[[], None] | None) -> web.Application:
    """The routes of the module docstring; ``stop`` is ``None`` for a replay."""

    async def page(request: web.Request) -> web.FileResponse:
        return web.FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def stream(request: web.Request) -> web.StreamResponse:
        response = web.StreamResponse(
            headers={"Content-Type": "text/event-stream", "Cache-Control": "no-store"}
        )
        await response.prepare(request)
        queue = hub.join()
        try:
            while (message := await queue.get()) is not None:
                await response.write(message)
                if message.startswith(b"event: end"):
                    break
        except (ConnectionResetError, asyncio.CancelledError):
            pass
        finally:
            hub.pages.discard(queue)
        return response

    async def stop_run(request: web.Request) -> web.Response:
        if stop is None:
            return web.json_response({"error": "a replay has no run to stop"}, status=409)
        try:
            body = await request.json()
        except (ValueError, UnicodeDecodeError):
            body = {}
        given = str(body.get("token", "")) if isinstance(body, dict) else ""
        if token is None or not hmac.compare_digest(given.encode(), token.encode()):
            return web.json_response({"error": REFUSED}, status=403)
        stop()
        return web.json_response({"stopping": True}, status=202)

    app = web.Application()
    app.router.add_get("/", page)
    app.router.add_get("/stream", stream)
    app.router.add_post("/stop", stop_run)
    app.router.add_static("/static", STATIC)
    return app


async def _listen(app: web.Application, host: str, port: int) -> tuple[web.AppRunner, str]:
    """Start ``app`` on ``host:port``; the runner and the page's URL."""
    runner = web.AppRunner(app, handle_signals=False, access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, host, port)
    try:
        await site.start()
    except OSError as err:
        await runner.cleanup()
        raise HybridlabError(
            f"the monitor cannot listen on {host}:{port} ({err.strerror or err})"
        ) from None
    bound = runner.addresses[0]
    shown = f"[{bound[0]}]" if ":" in bound[0] else bound[0]
    return runner, f"http://{shown}:{bound[1]}/"


async def serve_replay(scopes: Scopes, title: str, host: str, port: int) -> None:
    """Serve a replay until the process is interrupted (Ctrl-C, SIGTERM)."""
    hub = Hub(scopes, title)
    runner, url = await _listen(make_app(hub, None, None), host, port)
    print(f"monitor: {url}  (Ctrl-C ends it)", flush=True)
    ended = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, ended.set)
    pump = asyncio.create_task(hub.pump())
    try:
        await ended.wait()
    finally:
        pump.cancel()
        await runner.cleanup()


async def _serve_live(job: dict[str, Any]) -> None:
    """The monitor process of a live run (module docstring)."""
    from hybridlab.monitor.feeds import LiveFeed

    feed = LiveFeed(job)
    scopes = Scopes(feed)
    hub = Hub(scopes, job["title"])
    run_pid = int(job["pid"])

    def stop() -> None:  # the run's own Ctrl-C path
        feed.stopped_here = True
        os.kill(run_pid, signal.SIGINT)

    runner, url = await _listen(make_app(hub, job["token"], stop), job["host"], job["port"])
    loop = asyncio.get_running_loop()

    def wait_for_end() -> None:  # the run's process closes our stdin when it is over
        sys.stdin.buffer.read()
        loop.call_soon_threadsafe(setattr, feed, "over", True)

    threading.Thread(target=wait_for_end, daemon=True).start()
    # every thread is started before we say so: the run's process moves them all off its
    # core and lowers their priority once it reads this line
    print(f"listening {url}", flush=True)
    await hub.pump()
    await asyncio.sleep(2 * UPDATE_PERIOD)  # the pages receive the last update and the end
    await runner.cleanup()
    feed.close()


def _main() -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C in the terminal is the run's
    job = json.loads(sys.stdin.buffer.readline())
    try:
        asyncio.run(_serve_live(job))
    except HybridlabError as err:
        print(f"error {err}", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(_main())
