"""snailctl drive as a person uses it: drive lines on a pipe (CliRunner: stdin is not a terminal), and the keys of a
real pseudo-terminal (the command in its own process, its stdin and stdout a pty, snailsim:// behind it)."""
import json
import os
import pty
import re
import select
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from snailctl.cli import cli

SNAILCTL = os.path.join(os.path.dirname(sys.executable), "snailctl")


def drive(lines, *args):
    return CliRunner().invoke(cli, ["drive", "--port", "snailsim://", *args], input=lines,
                              env={"SNAILCTL_PORT": None})


def test_lines_forward_then_backward_as_json():
    result = drive("phase T/2\nwait 30s\nphase T\nwait 30s\nstop\n", "--json")
    assert result.exit_code == 0, result.output
    states = [json.loads(line) for line in result.stdout.splitlines()]
    names = [s["state"] for s in states]
    assert names[:3] == ["IDLE", "RAMP", "RUN"] and set(names[2:-1]) == {"RUN"} and names[-1] == "HOLD"
    x2 = [s["feet_mm"][1] for s in states]
    turn = next(i for i, s in enumerate(states) if s["target_phase_s"] > 7.5)
    assert x2[turn] - x2[2] > 100 and x2[-1] - x2[turn] < -100     # 2A = 58 mm a cycle, two cycles each way


def test_a_bad_or_refused_line_is_one_sentence_and_the_rest_plays():
    result = drive("phase T/2\nfly away\nperiod 0.01s\nspeed 10\nperiod 0.5\nwait 1s\nstop\n")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "Error: cannot read the drive line 'fly away': write phase PHI, period S, speed MM_S, wait S, stop, release "
        "or quit (line 2).",
        "Error: the period must be from 0.02667 s to 873.8 s, not 0.01 s: the board plays a cycle (3T/2, the "
        "cosine-line cycle) of 2 to 65535 frames of 20 ms (line 3).",
        "Error: +10 mm/s is beyond this gait's reach: at T = 10 s the cosine-line drive walks from -3.867 mm/s to "
        "+3.867 mm/s over the phases T/2 to T (line 4).",
        "Error: the tail servo would have to move L1 at 364.4 mm/s, faster than its 200 mm/s limit (max_mm_s in the "
        "calibration): use a period of at least 0.911 s or a smaller amplitude, or --ignore-speed-limit to try it "
        "anyway (line 5)."]
    assert "Traceback" not in result.output


def test_quit_ends_the_lines():
    result = drive("speed 2\nquit\nphase bogus\n", "--json")
    assert result.exit_code == 0 and result.stderr == ""
    assert json.loads(result.stdout.splitlines()[-1])["speed_mm_s"] == pytest.approx(2.0, abs=1e-3)


def test_speed_and_phase_together_are_refused():
    result = drive("", "--speed", "1", "--phase", "T")
    assert result.exit_code == 2 and "give --phase or --speed, not both" in result.output


class Terminal:
    """`snailctl drive` with a pseudo-terminal as its stdin and stdout; keys in, the screen's text out."""

    def __init__(self, *args):
        self.master, slave = pty.openpty()
        env = dict(os.environ, SNAILCTL_PORT="", TERM="xterm")
        self.proc = subprocess.Popen([SNAILCTL, "drive", *args], stdin=slave, stdout=slave, stderr=subprocess.PIPE,
                                     env=env, close_fds=True)
        os.close(slave)
        self.screen = ""

    def press(self, keys):
        os.write(self.master, keys)

    def until(self, pattern, timeout_s=30.0):
        """Read the screen until the last status line matches `pattern`; that line. (A bound on the wait, not a
        speed: the command answers at once on snailsim://.)"""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            ready, _, _ = select.select([self.master], [], [], 0.2)
            if ready:
                try:
                    self.screen += os.read(self.master, 4096).decode(errors="replace")
                except OSError:
                    break
            line = self.screen.rsplit("\r", 1)[-1]
            if re.search(pattern, line):
                return line
        raise AssertionError(f"no status line matching {pattern!r}; the screen ends {self.screen[-300:]!r}")

    def close(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        os.close(self.master)


@pytest.fixture
def terminal():
    t = Terminal("--port", "snailsim://")
    yield t
    t.close()


def test_the_keys_of_a_terminal(terminal):
    terminal.until(r"^IDLE .*phi 0\.500 T  T 10 s  \+0\.00 mm/s")
    terminal.press(b"\x1b[A\x1b[A")                        # up twice: two eighths of the reach, forward
    line = terminal.until(r"^(RAMP|RUN ) .*\+0\.97 mm/s  feet")
    terminal.press(b"\x1b[D")                              # left: backward at the same speed
    terminal.until(r"^RUN  .*-0\.97 mm/s  feet")
    terminal.press(b"\x1b[B")                              # down: slower
    terminal.until(r"^RUN  .*-0\.48 mm/s")
    terminal.press(b" ")                                   # space: hold
    terminal.until(r"^HOLD .*\+0\.00 mm/s")
    terminal.press(b"r")                                   # r: release, no pulses
    terminal.until(r"^IDLE ")
    terminal.press(b"q")
    assert terminal.proc.wait(timeout=30) == 0
    assert "Traceback" not in terminal.proc.stderr.read().decode()
    assert line


def test_a_drive_session_is_recorded_in_the_notebook(tmp_path):
    """Every state the Driver reported (its JSON lines, independently printed) and every command with its outcome,
    in the notebook's live session, as serve's are."""
    import sqlite3
    nb = tmp_path / "nb.sqlite"
    result = drive("phase T/2\nwait 20s\nperiod 0.01s\nphase T\nwait 20s\nstop\n", "--json", "--notebook", str(nb))
    assert result.exit_code == 2, result.output            # the period the servos cannot follow: refused, the rest plays
    states = [json.loads(line) for line in result.stdout.splitlines()]
    with sqlite3.connect(nb) as db:
        (kind, frames, finished), = db.execute("SELECT kind, frames, finished_at FROM live_sessions").fetchall()
        rows = db.execute("SELECT board_time_s, state, x2_mm FROM live_frames ORDER BY rowid").fetchall()
        events = db.execute("SELECT method, params_json, outcome_json FROM live_events ORDER BY rowid").fetchall()
    assert kind == "drive" and finished is not None and frames == len(rows) == len(states)
    assert [(t, s, x) for t, s, x in rows] == [(st["t_s"], st["state"], st["feet_mm"][1]) for st in states]
    assert [m for m, _, _ in events] == ["phase", "wait", "period", "phase", "wait", "stop"]
    assert json.loads(events[0][1]) == [5.0] and json.loads(events[2][2])["error"].startswith("the period must be from")
    assert all(json.loads(o) == {"ok": True} for m, _, o in events if m != "period")
