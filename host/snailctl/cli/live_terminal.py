"""The terminal side of `snailctl drive`: keys from a terminal in cbreak mode, and the status line."""
import os
import select
import sys
import termios
import time
import tty

_ESCAPES = {b"A": "up", b"B": "down", b"C": "right", b"D": "left"}


class KeyReader:
    """The terminal on stdin in cbreak mode (keys as they are typed, Ctrl-C still a signal), restored on exit."""

    def __enter__(self):
        self.fd = sys.stdin.fileno()
        self.saved = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)
        self.last = time.monotonic()
        self.pending = b""
        return self

    def __exit__(self, *exc):
        termios.tcsetattr(self.fd, termios.TCSADRAIN, self.saved)

    def read(self, timeout_s, driver):
        """The keys typed within timeout_s ("up", "down", "left", "right" or the character); meanwhile the driver's
        board goes on: a virtual board's clock follows the wall clock, a real one is polled."""
        ready, _, _ = select.select([self.fd], [], [], timeout_s)
        now = time.monotonic()
        if driver.board.observer is not None:
            driver.wait(min(now - self.last, 1.0))
        else:
            driver.poll()
        self.last = now
        if ready:
            data = os.read(self.fd, 64)
            if not data:
                return ["q"]       # the terminal went away
            self.pending += data
        return list(self._keys())

    def _keys(self):
        data, self.pending = self.pending, b""
        i = 0
        while i < len(data):
            if data[i:i + 1] == b"\x1b":
                if len(data) - i < 3:          # an escape sequence not all here yet
                    self.pending = data[i:]
                    return
                if data[i + 1:i + 2] in (b"[", b"O") and data[i + 2:i + 3] in _ESCAPES:
                    yield _ESCAPES[data[i + 2:i + 3]]
                i += 3
                continue
            yield data[i:i + 1].decode("latin-1").lower()
            i += 1


def status_text(state, note=""):
    """One line: state, phase (in T), T, speed, then the feet (simulated) or the pulses, and a note."""
    text = (f"{state['state']:4} phi {state['phase_T']:.3f} T  T {state['period_s']:.3g} s  "
            f"{state['speed_mm_s']:+.2f} mm/s")
    if state["feet_mm"] is not None:
        text += "  feet " + " ".join(f"{x:.1f}" for x in state["feet_mm"]) + " mm"
    elif state["pulses_us"] is not None:
        text += "  pulses " + "/".join(f"{x:.0f}" for x in state["pulses_us"]) + " us"
    return text + (f"  {note}" if note else "")
