"""The bench's web server: one page and one websocket (Starlette; uvicorn runs it), and its safety rules.

It binds 127.0.0.1 unless told otherwise (check_bind: another address needs a token); with a token every
request carries it (`?token=` or `Authorization: Bearer`), compared in constant time. A request whose Host is
not one of this server's names is refused (DNS rebinding), and so is a websocket whose Origin is not this
server's page (a page the user happens to visit must not drive the robot). When the last client leaves while
the robot walks, it walks on (or, with stop_on_disconnect, stops).
"""
import asyncio
import contextlib
import hmac
import ipaddress
from importlib import resources

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.responses import PlainTextResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocketDisconnect

from snailctl.errors import UsageError
from snailctl.serve import rpc
from snailctl.serve.hub import RATE_HZ_RANGE, Client

TOKEN_CHARS_RANGE = (16, 256)
PAGE_FILES = {"/": ("index.html", "text/html; charset=utf-8"), "/page.js": ("page.js", "text/javascript"),
              "/page.css": ("page.css", "text/css")}


def is_loopback(host):
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_bind(host, port, token, rate_hz):
    """(host, port) to bind, or UsageError: another address than loopback needs a token of TOKEN_CHARS_RANGE
    printable characters; the port 1-65535 (0: any free one); the rate within RATE_HZ_RANGE."""
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise UsageError(f"the HTTP port must be from 0 to 65535, not {port!r}.", "http")
    if token is not None and (not TOKEN_CHARS_RANGE[0] <= len(token) <= TOKEN_CHARS_RANGE[1]
                              or not token.isprintable() or " " in token):
        raise UsageError(f"a token is {TOKEN_CHARS_RANGE[0]} to {TOKEN_CHARS_RANGE[1]} printable characters without "
                         "spaces (`python3 -c 'import secrets; print(secrets.token_urlsafe())'` makes one).", "token")
    if not is_loopback(host) and token is None:
        raise UsageError(f"serving on {host}, beyond this machine, needs --token: anyone who reaches it could drive "
                         "the robot.", "http")
    if not RATE_HZ_RANGE[0] <= rate_hz <= RATE_HZ_RANGE[1]:
        raise UsageError(f"the notification rate must be from {RATE_HZ_RANGE[0]} to {RATE_HZ_RANGE[1]} Hz, not "
                         f"{rate_hz!r}.", "rate_hz")
    return host, port


def allowed_hosts(host):
    names = {"127.0.0.1", "localhost", "::1", "[::1]"}
    if host not in ("0.0.0.0", "::"):
        names.add(host)
    else:
        names.add("*")    # every address of this machine: the token guards it
    return sorted(names)


def _token_ok(scope_headers, query, token):
    if token is None:
        return True
    given = query.get("token")
    auth = scope_headers.get("authorization", "")
    if given is None and auth.lower().startswith("bearer "):
        given = auth[7:]
    return given is not None and hmac.compare_digest(given.encode(), token.encode())


def _origin_ok(origin, host_header, hosts):
    """A browser's Origin must be this server's own page: http://<one of its names>:<its port>."""
    if origin is None:
        return True       # not a browser (a script holds the token or is on this machine)
    scheme, _, rest = origin.partition("://")
    return scheme in ("http", "https") and rest == host_header and (
        "*" in hosts or rest.rpartition(":")[0] in hosts or rest in hosts)


def make_app(bench, hub, info, host="127.0.0.1", token=None, stop_on_disconnect=False):
    """The Starlette app of one bench (serve.bench.Bench) and its hub (serve.hub.Hub); `info`: server.info's."""
    hosts = allowed_hosts(host)

    async def page(request):
        if not _token_ok(request.headers, request.query_params, token):
            return PlainTextResponse("this server needs its token: open the address snailctl serve printed\n", 401)
        name, media = PAGE_FILES[request.url.path]
        return Response(resources.files("snailctl.serve").joinpath("page", name).read_bytes(), media_type=media,
                        headers={"Cache-Control": "no-store", "X-Frame-Options": "DENY"})

    async def websocket(ws):
        if not _token_ok(ws.headers, ws.query_params, token) or not _origin_ok(
                ws.headers.get("origin"), ws.headers.get("host", ""), hosts):
            await ws.close(code=1008)
            return
        await ws.accept()
        client = Client(ws.send_text, hub.rate_hz)
        session = rpc.Session(bench, hub, client, info)
        hub.add(client)
        sender = asyncio.create_task(client.run(rpc.dumps))
        try:
            while True:
                text = await ws.receive_text()
                reply = await session.handle(text)
                if reply is not None:
                    await ws.send_text(reply)
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            hub.remove(client)

    def last_client_gone():
        motion = bench.motion
        if stop_on_disconnect and motion is not None and motion.playing:
            bench.submit("motion.stop", bench.stop)

    hub.on_last_client_gone = last_client_gone

    @contextlib.asynccontextmanager
    async def lifespan(app):
        hub.attach(asyncio.get_running_loop())
        yield

    routes = [Route(path, page) for path in PAGE_FILES] + [WebSocketRoute("/websocket", websocket)]
    return Starlette(routes=routes, lifespan=lifespan,
                     middleware=[Middleware(TrustedHostMiddleware, allowed_hosts=hosts)])

