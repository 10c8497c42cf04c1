"""The page's clients: each subscribed websocket gets the bench's full state once, then only what changed, with
the board's time, at most `rate_hz` times a second of board time, from a queue that cannot grow.

A client holds the latest state and the frames since its last notification (at most FRAMES_QUEUED_MAX, the
oldest dropped): a client that stops reading blocks only its own sender, and when it reads again it gets the
latest state and the latest frames, never a backlog (drop to latest). The bench's thread hands each frame to
the event loop (on_bench); nothing in the bench waits for a client.
"""
import asyncio
import collections

from snailctl.serve import state as states

RATE_HZ_RANGE = (20, 50)
FRAMES_QUEUED_MAX = 64        # frames a notification carries at most (1.3 s of frames)


def frame_row(fields):
    """One frame for the page's chart and the notebook: [board_time_s, tail_us, head_us] (pulses None: 0)."""
    pulses = fields.get("pulses_us") or (0.0, 0.0)
    return [fields["board_time_s"], pulses[0], pulses[1]]


class Client:
    """One websocket's subscription (module docstring); `send(text)` is the websocket's coroutine."""

    def __init__(self, send, rate_hz):
        self.send = send
        self.min_gap_s = 1.0 / rate_hz
        self.subscribed = False
        self.latest = None
        self.sent = {}
        self.frames = collections.deque(maxlen=FRAMES_QUEUED_MAX)
        self.notifications = 0
        self.dropped_frames = 0
        self._sent_s = None          # the board time of the last state sent: the next waits min_gap_s past it
        self._wake = asyncio.Event()

    def offer(self, fields):
        """The bench's latest frame (on the event loop's thread)."""
        if len(self.frames) == self.frames.maxlen:
            self.dropped_frames += 1
        self.frames.append(frame_row(fields))
        self.latest = fields
        t = fields["board_time_s"]
        if self._sent_s is None or t - self._sent_s >= self.min_gap_s - 1e-9 or t < self._sent_s:
            self._wake.set()

    def full_state(self):
        self.sent = dict(self.latest or {})
        self._sent_s = self.sent.get("board_time_s")
        self.frames.clear()
        return self.sent

    async def run(self, dumps):
        """Send notifications until cancelled: each the changes since the last one sent, and the frames."""
        while True:
            await self._wake.wait()
            self._wake.clear()
            if not self.subscribed or self.latest is None:
                continue
            latest = self.latest
            changed = states.changes(self.sent, latest)
            changed["frames"] = list(self.frames)
            self.frames.clear()
            self.sent, self._sent_s = dict(latest), latest["board_time_s"]
            self.notifications += 1
            await self.send(dumps({"jsonrpc": "2.0", "method": "notify_state_update",
                                   "params": [changed, latest["board_time_s"]]}))


class Hub:
    """Every client of one server; on_bench() is the bench's listener (serve.bench), called from its thread."""

    def __init__(self, rate_hz=25):
        self.rate_hz = rate_hz
        self.clients = set()
        self.loop = None
        self.on_last_client_gone = None    # a callable, called on the loop when the last client leaves

    def attach(self, loop):
        self.loop = loop

    def on_bench(self, kind, fields):
        if kind != "frame" or self.loop is None or self.loop.is_closed():
            return
        self.loop.call_soon_threadsafe(self._offer, fields)

    def _offer(self, fields):
        for client in list(self.clients):
            client.offer(fields)

    def add(self, client):
        self.clients.add(client)

    def remove(self, client):
        self.clients.discard(client)
        if not self.clients and self.on_last_client_gone is not None:
            self.on_last_client_gone()
