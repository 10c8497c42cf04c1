"""The board as `snailctl serve` keeps it: one connected BoardClient, stepped one 20 ms frame at a time by one
thread, its state handed to listeners each frame; commands queued to that thread, and an emergency stop that
goes past the queue.

Every use of the board (this thread, the emergency stop, the relay of other snailctl commands: board.served)
holds the one LinkLock for one exchange at a time. A frame: on to the next 20 ms of the board's clock (a
virtual board's own, advanced here; a real board's, waited for), STATUS (its pulses), the observer's feet where
the board simulates them, then the state (serve.state) to each listener. With `paced`, frames follow the wall clock (a person
watches); without, they run as fast as the board does (tests step them: tick()).

emergency_stop() sends STOP at once from the caller's thread, ahead of every waiting holder of the lock, and
cancels every queued command and the one in progress (each step of a command checks that no stop came since
it began), so nothing queued before the stop plays after it.
"""
import concurrent.futures
import contextlib
import logging
import queue
import threading
import time

from snailctl.board.served import LinkLock
from snailctl.errors import BoardError, SnailError
from snailctl.serve import state as states
from snailctl.wire.defs import FRAME_S

log = logging.getLogger("snailctl.serve")
COMMANDS_QUEUED_MAX = 16     # commands waiting for the board thread; more are refused (busy), never dropped silently


class Cancelled(BoardError):
    """A command that an emergency stop cut short."""


class Bench:
    """One board, its frames and its commands (module docstring). `motion`: what plays the gait (set_phase,
    set_period, set_speed, stop, release, state), given the bench's `locked` to make its requests with."""

    def __init__(self, board, calibration, motion_factory=None, paced=True, observer=None):
        self.board = board
        self.calibration = calibration
        self.lock = LinkLock()
        self.paced = paced
        self.observer = board.observer if observer is None else observer
        self.motion = None if motion_factory is None else motion_factory(self)
        self.listeners = []           # callables taking (kind, fields): "frame" (the state) and "command"
        self.state = {}
        self.frames = 0
        self.estops = 0
        self._model_feet = states.ModelFeet(calibration)
        self._commands = queue.Queue(COMMANDS_QUEUED_MAX)
        self._thread = None
        self._closing = threading.Event()
        self._t0_host = time.monotonic()
        self._next_frame_s = None     # a virtual board's clock at the next frame: a frame every 20 ms of it

    # The board under the lock.
    def locked(self, call, *args, since=None, urgent=False):
        """call(*args) holding the lock; Cancelled if an emergency stop came after `since` (an estops count)."""
        with self.lock.hold(urgent=urgent):
            if since is not None and self.estops != since:
                raise Cancelled("an emergency stop cancelled the command")
            return call(*args)

    def clock_s(self):
        """The board's clock: a virtual board's own, else the host's since the bench began (a real board's
        STATUS has no clock)."""
        return self.observer.clock_s() if self.observer is not None else time.monotonic() - self._t0_host

    # Frames.
    def tick(self):
        """One frame: on to the next 20 ms of the board's clock, then its state to every listener; the state."""
        if self.observer is not None:
            now_s = self.locked(self.clock_s)
            self._next_frame_s = now_s + FRAME_S if self._next_frame_s is None else self._next_frame_s + FRAME_S
            if self._next_frame_s > now_s:
                self.locked(self.board.sleep, self._next_frame_s - now_s)
            else:                                # behind (a long command): on from now
                self._next_frame_s = now_s
        status = self.locked(self.board.status)
        board_time_s = self.locked(self.clock_s)
        pulses_us, feet = states.status_pulses_us(status), None
        if self.observer is not None:
            feet = self.locked(self.observer.feet_mm)
        source = "simulated" if feet is not None else "model"
        if feet is None:
            feet = self._model_feet.add(*(pulses_us or (None, None)))
        fields = states.frame_state(status, board_time_s, pulses_us, feet, source, self.calibration)
        if self.motion is not None:
            fields["motion"] = self.motion.state(status)
        fields["estops"] = self.estops
        self.state = fields
        self.frames += 1
        self._tell("frame", fields)
        return fields

    def _tell(self, kind, fields):
        for listener in list(self.listeners):
            try:
                listener(kind, fields)
            except Exception:    # a listener's fault must not stop the board's frames
                log.exception("a bench listener failed")

    # Commands.
    def submit(self, name, call, *args):
        """Queue call(*args) (a command named `name`) for the board thread; a Future of its result. BoardError
        if COMMANDS_QUEUED_MAX are waiting already."""
        future = concurrent.futures.Future()
        try:
            self._commands.put_nowait((name, call, args, future, self.estops))
        except queue.Full:
            raise BoardError(f"{COMMANDS_QUEUED_MAX} commands are waiting for the board already: try again") from None
        if self._thread is None:          # stepped by hand (tests): run it now
            self._run_commands()
        return future

    def _run_commands(self):
        while True:
            try:
                name, call, args, future, since = self._commands.get_nowait()
            except queue.Empty:
                return
            if not future.set_running_or_notify_cancel():
                continue
            try:
                if self.estops != since:
                    raise Cancelled("an emergency stop cancelled the command")
                result = call(since, *args)
            except SnailError as e:
                future.set_exception(e)
                self._tell("command", {"method": name, "params": list(args), "error": str(e),
                                       "board_time_s": self.state.get("board_time_s")})
            except Exception as e:        # a bug: the future says so, the board thread goes on
                log.exception("command %s failed", name)
                future.set_exception(BoardError(f"{name} failed: {e}"))
            else:
                future.set_result(result)
                self._tell("command", {"method": name, "params": list(args), "result": result,
                                       "board_time_s": self.state.get("board_time_s")})

    def emergency_stop(self):
        """STOP now, ahead of the queue (module docstring); the board's time and state right after, and the frames
        the board had counted when the stop was asked and when STOP was answered."""
        self.estops += 1
        while True:
            try:
                _, _, _, future, _ = self._commands.get_nowait()
            except queue.Empty:
                break
            future.set_exception(Cancelled("an emergency stop cancelled the command"))
        asked_s = self.locked(self.clock_s, urgent=True)
        self.locked(self.board.stop, urgent=True)
        if self.motion is not None:
            self.motion.stopped()
        status = self.locked(self.board.status, urgent=True)
        held_s = self.locked(self.clock_s, urgent=True)
        fields = {"state": states.STATE_NAMES.get(status["state"]), "asked_board_time_s": round(asked_s, 4),
                  "held_board_time_s": round(held_s, 4), "estops": self.estops}
        self._tell("command", {"method": "emergency_stop", "params": [], "board_time_s": fields["asked_board_time_s"],
                               **fields})
        return fields

    def release(self, since=None):
        """RELEASE: no pulses, the servos go limp."""
        self.locked(self.board.release, since=since)
        if self.motion is not None:
            self.motion.stopped()
        return {"state": states.STATE_NAMES.get(self.locked(self.board.status)["state"])}

    def stop(self, since=None):
        """STOP: the servos hold their pulses."""
        self.locked(self.board.stop, since=since)
        if self.motion is not None:
            self.motion.stopped()
        return {"state": states.STATE_NAMES.get(self.locked(self.board.status)["state"])}

    # The thread.
    def start(self):
        """Run frames and commands on a thread of its own until close()."""
        self._thread = threading.Thread(target=self._loop, name="snailctl-bench", daemon=True)
        self._thread.start()
        return self

    def _loop(self):
        wall_t0, board_t0 = time.monotonic(), None
        while not self._closing.is_set():
            try:
                self._run_commands()
                fields = self.tick()
            except BoardError as e:
                self._tell("error", {"error": str(e)})
                log.error("%s", e)
                self._closing.wait(0.5)
                continue
            if self.paced:
                board_t0 = fields["board_time_s"] if board_t0 is None else board_t0
                ahead_s = (fields["board_time_s"] - board_t0) - (time.monotonic() - wall_t0)
                if self.observer is None:
                    ahead_s = FRAME_S - (time.monotonic() - wall_t0) % FRAME_S
                if ahead_s > 0:
                    self._closing.wait(ahead_s)
                elif ahead_s < -1.0:          # a slow emulator: do not race to catch up
                    wall_t0, board_t0 = time.monotonic(), fields["board_time_s"]

    def close(self):
        self._closing.set()
        if self._thread is not None:
            self._thread.join(5)
        with contextlib.suppress(queue.Empty):
            while True:
                self._commands.get_nowait()[3].set_exception(Cancelled("the server is stopping"))
