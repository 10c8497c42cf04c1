"""The record of a live session in the lab notebook (snailctl.experiment.live_record): every frame the bench steps
(or every state a Driver reports, for `snailctl drive`) and every command, written by a thread of its own a batch at a
time, so the board never waits for the disk.

The queue between them holds at most QUEUED_FRAMES_MAX frames: a notebook slower than the board loses the frames
past it, and the session's row counts them (frames_dropped). The notebook is checked (writable, not damaged) and
the session begun before the board moves: a notebook that cannot take it is one sentence, and nothing is sent.
"""
import threading

from snailctl import __version__
from snailctl.experiment import live_record, notebook

QUEUED_FRAMES_MAX = 50 * 60        # a minute of frames waiting for the notebook
FLUSH_S = 1.0                      # a batch a second


def frame_row(fields):
    """The notebook's frame (live_record.FRAME_KEYS) of a bench frame's fields (serve.state) or a Driver's state."""
    pulses = fields.get("pulses_us") or (None, None)
    feet = fields.get("feet_mm") or (None, None, None)
    motion = fields.get("motion") or fields
    return {"board_time_s": fields.get("board_time_s", fields.get("t_s")), "state": fields["state"],
            "tail_us": pulses[0], "head_us": pulses[1], "x1_mm": feet[0], "x2_mm": feet[1], "x3_mm": feet[2],
            "phase_s": motion.get("phase_s"), "period_s": motion.get("period_s"),
            "va_mm_s": motion.get("va_mm_s", motion.get("speed_mm_s"))}


class SessionRecorder:
    """Records one live session of `kind` ('serve' or 'drive') into the notebook at `path` (None: the default)."""

    def __init__(self, path, kind, port, gait, calibration, board_info):
        with notebook.open_notebook(path) as book:
            book.check_writable()
            self.path = book.path
            self.session_id = live_record.start(book, kind, port, gait, calibration, board_info, __version__)
        self._frames, self._events, self._dropped = [], [], 0
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self.error = None
        self._thread = threading.Thread(target=self._write_loop, name="snailctl-record", daemon=True)
        self._thread.start()

    def on_bench(self, kind, fields):
        """A bench listener (serve.bench): frames and commands, queued."""
        if kind == "frame":
            self.add_frame(fields)
        elif kind == "command":
            self.add_event(fields.get("board_time_s", self._last_time()), fields.get("method", "?"),
                           fields.get("params", []), {k: v for k, v in fields.items() if k not in ("method", "params")})

    def add_frame(self, fields):
        row = frame_row(fields)
        with self._lock:
            if len(self._frames) >= QUEUED_FRAMES_MAX:
                self._dropped += 1
            else:
                self._frames.append(row)
            self._last_s = row["board_time_s"]

    def add_event(self, board_time_s, method, params, outcome):
        with self._lock:
            self._events.append({"board_time_s": board_time_s, "method": method, "params": params,
                                 "outcome": outcome})

    def _last_time(self):
        return getattr(self, "_last_s", 0.0) or 0.0

    def _write_loop(self):
        with notebook.open_notebook(self.path) as book:
            while True:
                closing = self._closing.wait(FLUSH_S)
                with self._lock:
                    frames, events, dropped = self._frames, self._events, self._dropped
                    self._frames, self._events, self._dropped = [], [], 0
                try:
                    live_record.add(book, self.session_id, frames, events, dropped, finished=closing)
                except Exception as e:      # the board goes on; close() says so
                    self.error = e
                    return
                if closing:
                    return

    def close(self):
        """Write what is queued and mark the session finished."""
        self._closing.set()
        self._thread.join(30)
