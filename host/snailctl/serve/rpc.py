"""The page's one websocket: JSON-RPC 2.0 in Moonraker's manner (docs/live.md has every message and its schema).

`bench.subscribe` answers with the full state, then the client gets `notify_state_update` notifications (serve.hub).
Commands are methods, run in order on the bench's thread (serve.bench); `bench.emergency_stop` is its own method,
run at once on a thread of its own, past every queue. A request is at most REQUEST_BYTES_MAX bytes; a number
must be finite and within its bound; anything else is an error object with one sentence, and nothing is sent.
"""
import asyncio
import concurrent.futures
import json
import math

from snailctl import __version__
from snailctl.errors import BoardError, SnailError, UsageError
from snailctl.serve.bench import Cancelled

REQUEST_BYTES_MAX = 4096
PARSE_ERROR, INVALID_REQUEST, METHOD_NOT_FOUND, INVALID_PARAMS = -32700, -32600, -32601, -32602
BOARD_ERROR, CANCELLED = -32000, -32001
SPEED_MAX_MM_S = 1000.0       # a slider's speed: far beyond any servo's reach, so the model's reach speaks first
PERIOD_MAX_S = 3600.0
_ESTOP = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="snailctl-estop")


class RpcError(Exception):
    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


def dumps(obj):
    """Strict JSON (no NaN or Infinity), compact."""
    return json.dumps(obj, allow_nan=False, separators=(",", ":"))


def _number(params, name, lo, hi):
    value = params.get(name) if isinstance(params, dict) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not lo <= value <= hi:
        raise RpcError(INVALID_PARAMS, f"{name} must be a number from {lo:g} to {hi:g}, not {value!r}"[:300])
    return float(value)


class Session:
    """One websocket's requests; `client` its serve.hub.Client."""

    def __init__(self, bench, hub, client, info):
        self.bench, self.hub, self.client, self.info = bench, hub, client, info

    async def handle(self, text):
        """The reply's text to one message (None for a notification, which gets none)."""
        if len(text.encode("utf-8", "surrogatepass")) > REQUEST_BYTES_MAX:
            return dumps(_error(None, INVALID_REQUEST, f"a request is at most {REQUEST_BYTES_MAX} bytes"))
        try:
            request = json.loads(text)
        except ValueError:
            return dumps(_error(None, PARSE_ERROR, "the message is not JSON"))
        if not isinstance(request, dict) or request.get("jsonrpc") != "2.0" or not isinstance(request.get("method"), str):
            return dumps(_error(None, INVALID_REQUEST, "a request is an object with jsonrpc \"2.0\" and a method"))
        rid = request.get("id")
        try:
            result = await self.call(request["method"], request.get("params", {}))
        except RpcError as e:
            return None if "id" not in request else dumps(_error(rid, e.code, str(e)))
        except Cancelled as e:
            return None if "id" not in request else dumps(_error(rid, CANCELLED, str(e)))
        except UsageError as e:
            return None if "id" not in request else dumps(_error(rid, INVALID_PARAMS, str(e)))
        except (BoardError, SnailError) as e:
            return None if "id" not in request else dumps(_error(rid, BOARD_ERROR, str(e)))
        return None if "id" not in request else dumps({"jsonrpc": "2.0", "result": result, "id": rid})

    async def call(self, method, params):
        bench = self.bench
        if method == "bench.emergency_stop":
            return await asyncio.get_running_loop().run_in_executor(_ESTOP, bench.emergency_stop)
        if method == "server.info":
            return dict(self.info, version=__version__, clients=len(self.hub.clients), rate_hz=self.hub.rate_hz)
        if method == "bench.subscribe":
            self.client.subscribed = True
            return self.client.full_state()
        if method == "motion.stop":
            return await self._queued(method, bench.stop)
        if method == "motion.release":
            return await self._queued(method, bench.release)
        motion = bench.motion
        if motion is None and method.startswith("motion."):
            raise RpcError(METHOD_NOT_FOUND, "this server plays no gait (it only watches the board)")
        if method == "motion.set_speed":
            return await self._queued(method, motion.set_speed, _number(params, "speed_mm_s", -SPEED_MAX_MM_S,
                                                                        SPEED_MAX_MM_S))
        if method == "motion.set_phase":
            return await self._queued(method, motion.set_phase, _number(params, "phase_s", 0, PERIOD_MAX_S * 1.5))
        if method == "motion.set_period":
            return await self._queued(method, motion.set_period, _number(params, "period_s", 0, PERIOD_MAX_S))
        raise RpcError(METHOD_NOT_FOUND, f"no method {method[:80]!r} (docs/live.md lists them)")

    async def _queued(self, name, call, *args):
        return await asyncio.wrap_future(self.bench.submit(name, call, *args))


def _error(rid, code, message):
    return {"jsonrpc": "2.0", "error": {"code": code, "message": message}, "id": rid}
