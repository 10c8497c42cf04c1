"""snailctl calibrate on snailsim://, whose servos follow a calibration of their own (the URL's calibration=FILE:
the truth, 19.2 and -21.5 us/mm, not the built-in 20): lines on stdin or from a file, and keys through a real
pseudo-terminal. The lengths typed are the truth's, L = mm0 + (us - us0) / us_per_mm written out here, and the
simulated board's own servo model must show the same; the written file must load and give the truth back."""
import os
import pty
import re
import select
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from snailctl.board import session
from snailctl.cli import cli
from snailctl.table import calibration as calib
from tests.support.paths import ROOT

TRUTH = {"tail": (110.0, 1480.0, 19.2), "head": (116.0, 1525.0, -21.5)}    # mm0, us0, us_per_mm
TRUTH_TOML = "".join(f"[{n}]\nmm0 = {a}\nus0 = {b}\nus_per_mm = {c}\nmin_us = 800.0\nmax_us = 2200.0\n"
                     for n, (a, b, c) in TRUTH.items())
SNAILCTL = os.path.join(os.path.dirname(sys.executable), "snailctl")


def true_mm(servo, us):
    mm0, us0, us_per_mm = TRUTH[servo]
    return mm0 + (us - us0) / us_per_mm


@pytest.fixture()
def truth_url(tmp_path):
    path = tmp_path / "truth.toml"
    path.write_text(TRUTH_TOML)
    return f"snailsim://?calibration={path}"


def session_lines(pulses):
    lines = []
    for servo, values in pulses.items():
        for k, us in enumerate(values):
            lines.append(f"{servo} {us}us")
            lines.append(f"measure {true_mm(servo, us):.3f}mm")
            if k in (0, len(values) - 1):
                lines.append("end")
    return "\n".join(lines + ["done"]) + "\n"


def assert_the_truth(path):
    got = calib.load(str(path))
    for servo, (mm0, us0, us_per_mm) in TRUTH.items():
        c = got.channel(servo)
        assert c.us_per_mm == pytest.approx(us_per_mm, abs=2e-3)
        assert c.us0 == pytest.approx(us0 + us_per_mm * (c.mm0 - mm0), abs=0.05)
    return got


def test_lines_on_stdin_give_the_servos_own_calibration_and_every_jog_keeps_the_boards_rules(truth_url, tmp_path,
                                                                                             monkeypatch):
    records, real_run = [], session.run
    monkeypatch.setattr(session, "run", lambda board, plan, **k: records.append(real_run(board, plan, **k))
                        or records[-1])
    out = tmp_path / "servos.toml"
    pulses = {"tail": [1000, 1300, 1700, 2150], "head": [900, 1400, 2100]}
    done = CliRunner().invoke(cli, ["calibrate", "--port", truth_url, "-o", str(out)], input=session_lines(pulses))
    assert done.exit_code == 0, done.output
    got = assert_the_truth(out)
    assert (got.channel("tail").min_us, got.channel("tail").max_us) == (1000.0, 2150.0)
    assert (got.channel("head").min_us, got.channel("head").max_us) == (900.0, 2100.0)
    assert done.stdout.endswith(f"calibration written to {out}\n")
    shown = [float(v) for v in re.findall(r"shows L[12] = ([\d.]+) mm", done.stderr)]
    assert shown == pytest.approx([true_mm(s, us) for s, v in pulses.items() for us in v], abs=0.01)
    # every jog: pulses within the limits, a ramp of at most 20 ticks (10 us) a frame, as a run's
    assert len(records) == 1 + 7
    for record in records:
        ticks = [p for p in record.pulses if p is not None]
        for ch in (0, 1):
            series = [p[ch] for p in ticks]
            assert all(1600 <= t <= 4400 for t in series)
            assert max(abs(a - b) for a, b in zip(series, series[1:])) <= 20


def test_the_commands_from_a_file_as_the_readme_shows(tmp_path):
    out = tmp_path / "servos.toml"
    done = CliRunner().invoke(cli, ["calibrate", "--port", "snailsim://", "-o", str(out), "--commands",
                                    str(ROOT / "docs/examples/calibrate-session.txt"), "--json"])
    assert done.exit_code == 0, done.output
    import json
    report = json.loads(done.stdout)
    assert dict(calib.load(str(out)).as_dict(), source=str(out)) == report["calibration"]
    assert [s["points"] for s in report["servos"]] == [4, 4]
    assert report["servos"][0]["us_per_mm"] == pytest.approx(20.0, abs=0.1)


@pytest.mark.parametrize("text, sentence", [
    ("tail 1300us\nmeasure 100mm\ntail 1500us\nmeasure 110mm\ndone\n",
     "line 5 of stdin ('done'): the tail servo has 2 measured points: measure L at 3 or more pulses"),
    ("tail 1300us\nmeasure 100mm\ntail 1500us\nmeasure 90mm\ntail 1700us\nmeasure 95mm\ndone\n",
     "the tail servo's lengths are not monotonic in its pulse (90 mm at 1500 us, then 95 mm at 1700 us)"),
    ("tail 2300us\n", "line 1 of stdin ('tail 2300us'): the tail servo's pulse must lie within its limits "
                      "800..2200 us, not 2300 us."),
    ("head -800us\n", "the head servo's pulse must lie within its limits 800..2200 us, not 700 us."),
    ("measure far\n", "line 1 of stdin ('measure far'): 'far' is not a length: write it as measure 121.5mm"),
    ("measure inf\n", "'inf' is not a length"),
    ("jump\n", "line 1 of stdin ('jump'): not a command: use tail/head [PULSE]"),
    ("tail 1300us\n", "stdin ended before `done`: nothing written (end the commands with a line `done`)."),
])
def test_too_few_points_or_not_monotonic_or_a_bad_line_is_one_sentence_and_nothing_written(tmp_path, text,
                                                                                          sentence):
    out = tmp_path / "servos.toml"
    done = CliRunner().invoke(cli, ["calibrate", "--port", "snailsim://", "-o", str(out)], input=text)
    assert done.exit_code == 2 and isinstance(done.exception, SystemExit) and "Traceback" not in done.output
    *said, last = done.stderr.splitlines()        # where the servo is after each line, then the one error
    assert all(" servo at " in line or ": L = " in line for line in said), said
    assert last.startswith("Error: ") and sentence in last and last.endswith("."), last
    assert not out.exists() and done.stdout == ""


def test_quit_writes_nothing(tmp_path):
    out = tmp_path / "servos.toml"
    done = CliRunner().invoke(cli, ["calibrate", "--port", "snailsim://", "-o", str(out)], input="tail 1300\nquit\n")
    assert done.exit_code == 1 and "quit: nothing written" in done.stderr and not out.exists()


def _controlling_terminal():
    """In the child, after setsid: its stdin, the pty, becomes its controlling terminal (Ctrl-C is SIGINT)."""
    import fcntl
    import termios
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)


class Terminal:
    """snailctl on a real pseudo-terminal: keys in, what it shows out."""

    def __init__(self, args):
        self.master, slave = pty.openpty()
        env = dict(os.environ, COLUMNS="200", SNAILCTL_PORT="")
        self.proc = subprocess.Popen([SNAILCTL, *args], stdin=slave, stdout=slave, stderr=slave, env=env,
                                     close_fds=True, start_new_session=True, preexec_fn=_controlling_terminal)
        os.close(slave)
        self.seen = ""

    def wait_for(self, pattern, timeout_s=180):   # a bound against a hang, not a speed: loaded machines are slow
        deadline = time.monotonic() + timeout_s
        while True:
            found = list(re.finditer(pattern, self.seen))
            if found:
                return found
            left = deadline - time.monotonic()
            assert left > 0, f"no {pattern!r} in {self.seen[-2000:]!r}"
            if select.select([self.master], [], [], min(left, 1.0))[0]:
                try:
                    self.seen += os.read(self.master, 4096).decode(errors="replace")
                except OSError:
                    assert False, f"the terminal closed: {self.seen[-2000:]!r}"

    def type(self, text, then):
        """Type `text` a character at a time and wait until `then` shows once more than before."""
        before = len(re.findall(then, self.seen))
        for ch in text:
            os.write(self.master, ch.encode())
        self._until(then, before, text)

    def key(self, key, then):
        """Press `key` and wait until `then` shows once more than before."""
        before = len(re.findall(then, self.seen))
        os.write(self.master, key.encode())
        self._until(then, before, key)

    def _until(self, then, before, key):
        deadline = time.monotonic() + 180
        while len(re.findall(then, self.seen)) <= before:
            assert time.monotonic() < deadline, f"no {then!r} after {key!r}: {self.seen[-2000:]!r}"
            if select.select([self.master], [], [], 1.0)[0]:
                self.seen += os.read(self.master, 4096).decode(errors="replace")

    def close(self):
        code = self.proc.wait(timeout=60)
        os.close(self.master)
        return code


def test_keys_on_a_terminal_jog_measure_and_write(truth_url, tmp_path):
    out = tmp_path / "servos.toml"
    term = Terminal(["calibrate", "--port", truth_url, "-o", str(out), "--step", "50"])
    at = r"(tail|head) servo at ([\d.]+) us \(\S+ shows L[12] = ([\d.]+) mm\), step (\d+) us"
    term.wait_for(at)
    for servo, moves in (("tail", ["-"] * 4 + ["+"] * 6 + ["\x1b[C"] * 2), ("head", ["+"] * 6 + ["-"] * 10)):
        term.key(servo[0], at)
        for k, move in enumerate(moves):
            term.key(move, at)
            if k % 4 == 3:                  # every fourth jog, measure: the length the truth gives there
                *_, last = term.wait_for(at)
                assert last.group(1) == servo
                us = float(last.group(2))
                assert float(last.group(3)) == pytest.approx(true_mm(servo, us), abs=0.01)
                asked = r"L[12] at ([\d.]+) us, in mm: "
                term.key("m", asked)
                us = float(term.wait_for(asked)[-1].group(1))   # the pulse the point is taken at, as the prompt says
                # the answer, then the point counted and the status line after it, before the next key
                counted = rf"{servo}: \d+ points?\r?\n[^\n]*step \d+ us"
                term.type(f"{true_mm(servo, us):.3f}\r", counted)
    term.key("d", r"calibration written to")
    assert term.close() == 0
    assert_the_truth(out)


def test_keys_refuse_too_few_points_and_go_on_then_q_writes_nothing(tmp_path):
    out = tmp_path / "servos.toml"
    term = Terminal(["calibrate", "--port", "snailsim://", "-o", str(out)])
    term.wait_for(r"servo at")
    term.key("d", r"refused: the tail servo has 0 measured points")
    term.key("q", r"quit: nothing written")
    assert term.close() == 1 and not out.exists()


def test_ctrl_c_on_a_terminal_stops_and_writes_nothing(tmp_path):
    out = tmp_path / "servos.toml"
    term = Terminal(["calibrate", "--port", "snailsim://", "-o", str(out)])
    term.wait_for(r"servo at")
    os.write(term.master, b"\x03")
    term.wait_for(r"Stopped by Ctrl-C\.")
    assert term.close() == 130 and not out.exists()
