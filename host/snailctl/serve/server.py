"""`snailctl serve` without printing: open the board once (session.connected), keep it, relay other snailctl
commands to it (board.served), step it (serve.bench) and serve the page (serve.app) until stopped.

When it stops (Ctrl-C, SIGTERM) while the robot walks, the board is sent STOP (the servos hold), as every other
command does; the registry entry and its socket are removed.
"""
import contextlib
import dataclasses

from snailctl.board import ports, served, session
from snailctl.serve import app as apps
from snailctl.serve.bench import Bench
from snailctl.serve.hub import Hub
from snailctl.serve.motion import DriverMotion

# uvicorn's own log lines (a request, a websocket) stay quiet: snailctl's -v says what matters.
UVICORN_LOG_LEVEL = "warning"


@dataclasses.dataclass(frozen=True)
class ServeSettings:
    url: str
    host: str = "127.0.0.1"
    http_port: int = 8765
    token: str = None
    stop_on_disconnect: bool = False
    rate_hz: float = 25
    paced: bool = True


def page_url(host, port, token=None):
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/" + (f"?token={token}" if token else "")


def serve(settings, calibration, gait, on_ready=None, recorder=None):
    """Serve until interrupted (KeyboardInterrupt or Terminated leave through here, after cleanup).
    on_ready(page_url, relay) is called once the page is served; recorder(board), once the board is connected and
    before anything is sent, gives the session's recorder (serve.record.SessionRecorder) or None."""
    import uvicorn
    apps.check_bind(settings.host, settings.http_port, settings.token, settings.rate_hz)
    existing = served.read_entry(ports.resolve(settings.url))     # `auto`: the UNO's device path
    if existing is not None:
        raise served.BoardError(f"{settings.url} is served already by snailctl serve (pid {existing['pid']}"
                                f"{', ' + existing['http'] if existing.get('http') else ''}): use that one")
    with contextlib.ExitStack() as stack:
        board = stack.enter_context(session.connected(settings.url, calibration))
        bench = Bench(board, calibration, lambda b: DriverMotion(b, gait), paced=settings.paced)
        hub = Hub(settings.rate_hz)
        bench.listeners.append(hub.on_bench)
        record = None if recorder is None else recorder(board)
        if record is not None:
            bench.listeners.append(record.on_bench)
            stack.callback(record.close)
        info = {"port": board.name, "board": dict(board.info or {}), "calibration": calibration.as_dict()}
        app = apps.make_app(bench, hub, info, settings.host, settings.token, settings.stop_on_disconnect)
        config = uvicorn.Config(app, host=settings.host, port=settings.http_port, log_level=UVICORN_LOG_LEVEL,
                                ws="websockets-sansio", lifespan="on", ws_max_size=64 * 1024)
        server = uvicorn.Server(config)
        stack.callback(_stop_if_walking, bench)
        bench.start()
        stack.callback(bench.close)
        relay = served.LinkRelay(board, board.name, bench.lock, http=None)   # the port as opened

        async def started():
            port = server.servers[0].sockets[0].getsockname()[1] if server.servers else settings.http_port
            relay.http = page_url(settings.host, port)
            relay.start()
            stack.callback(relay.close)
            if on_ready is not None:
                on_ready(page_url(settings.host, port, settings.token), relay)

        _run(server, started)


def _run(server, started):
    import asyncio

    async def main():
        task = asyncio.create_task(server.serve())
        while not server.started:
            if task.done():
                return task.result()
            await asyncio.sleep(0.02)
        await started()
        await task

    asyncio.run(main())


def _stop_if_walking(bench):
    """STOP if the robot walks as the server ends (the servos hold)."""
    motion = bench.motion
    with contextlib.suppress(served.BoardError):
        if motion is None or motion.playing:
            bench.locked(bench.board.stop, urgent=True)
