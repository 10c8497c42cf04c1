"""Every bad command-line input is refused with its exit code and one sentence, before a port is opened.

Rows are (command line, exit code, a fragment of the sentence). Exit 2: bad input, checked before
any port is opened (run and save are given --port snailsim:// and must open no simulated board;
predict and sweep never open one). Exit 1: a port that is missing, busy, forbidden or not our
board (real ptys, whose other end stays silent, answers garbage or answers as another device).
"""
import errno
import fcntl
import os
import re
import threading

import pytest
import serial
from click.testing import CliRunner

from snailctl.board import ports
from snailctl.cli import cli
from snailctl.wire.codec import FrameDecoder, encode_frame
from snailctl.wire.defs import Status
from tests.support.paths import ROOT

SIM = "snailsim://"
GAIT_FILE = ROOT / "docs" / "gaits" / "fastest.csv"
GOOD_HEAD = "[head]\nmm0 = 113\nus0 = 1500\nus_per_mm = -20\nmin_us = 800\nmax_us = 2200\n"
GOOD_TAIL = GOOD_HEAD.replace("head", "tail").replace("-20", "20")

# (id, options, fragment): bad gait input, refused the same way by run, save, predict and sweep.
GAIT_ROWS = [
    ("phase_T/0", ["--phase", "T/0"], "cannot read the phase 'T/0' (division by zero): write it like T/2"),
    ("phase_abc", ["--phase", "abc"], "cannot read the phase 'abc': write it like T/2"),
    ("phase_dash", ["--phase", "-"], "cannot read the phase '-': write it like"),
    ("phase_1e999", ["--phase", "1e999"], "cannot read the phase '1e999' (too large)"),
    ("phase_3T/", ["--phase", "3T/"], "cannot read the phase '3T/': write it like"),
    ("phase_empty", ["--phase", ""], "cannot read the phase '': write it like"),
    ("phase_nan", ["--phase", "nan"], "cannot read the phase 'nan'"),
    ("phase_T/1e-999", ["--phase", "T/1e-999"], "cannot read the phase 'T/1e-999' (division by zero)"),
    ("phase_missing", ["--phase"], "Option '--phase' requires an argument."),
    ("period_0", ["--period", "0"], "the period must be above 0 s, not 0 s (--period)."),
    ("period_negative", ["--period", "-2"], "the period must be above 0 s, not -2 s (--period)."),
    ("period_abc", ["--period", "abc"], "the period must be a number, not 'abc' (--period)."),
    ("period_1e999", ["--period", "1e999"], "the period must be a finite number, not '1e999' (--period)."),
    ("period_nan", ["--period", "nan"], "the period must be a finite number, not 'nan' (--period)."),
    ("amplitude_negative", ["--amplitude", "-1"], "the amplitude must be 0 mm or more, not -1 mm (--amplitude)."),
    ("amplitude_abc", ["--amplitude", "abc"], "the amplitude must be a number, not 'abc' (--amplitude)."),
    ("offset_below_amplitude", ["--offset", "20"],
     "the offset (20 mm) must exceed the amplitude (29 mm), or the feet would collide (--offset)."),
    ("offset_equals_amplitude", ["--offset", "29"], "or the feet would collide (--offset)."),
    ("offset_inf", ["--offset", "inf"], "the offset must be a finite number, not 'inf' (--offset)."),
    ("waveform_sine", ["--waveform", "sine"], "Invalid value for '--waveform': 'sine' is not one of"),
    ("waveform_empty", ["--waveform", ""], "Invalid value for '--waveform': '' is not one of"),
    ("unknown_option", ["--velocity", "3"], "No such option '--velocity'."),
    ("speed_beyond_the_reach", ["--speed", "9"], "+9 mm/s is beyond this gait's reach: at T = 10 s the cosine-line "
     "drive walks from -3.867 mm/s to +3.867 mm/s over the phases T/2 to T (--speed)."),
    ("speed_not_a_number", ["--speed", "fast"], "the speed must be a number of mm/s (-3 or -3mm/s), not 'fast' "
     "(--speed)."),
    ("speed_inf", ["--speed", "-inf"], "the speed must be a finite number of mm/s, not '-inf' (--speed)."),
    ("speed_and_phase", ["--speed", "1", "--phase", "T"], "--speed picks the phase: give --phase or --speed, not both."),
    ("speed_of_a_gait_file", ["--gait", str(GAIT_FILE), "--speed", "1"], "--speed picks the phase of a built-in "
     "waveform: a gait file gives its own L2, leave --speed out."),
    ("gait_missing_file", ["--gait", "no-such-gait.toml"], "cannot read the gait file no-such-gait.toml: "),
    ("gait_not_a_gait_file", ["--gait", "gait.txt"], "a gait file is .toml or .csv, not gait.txt."),
    ("gait_and_period", ["--gait", str(GAIT_FILE), "--period", "3"],
     f"the gait file {GAIT_FILE} gives the whole gait: leave --period out."),
]
# Gaits that are well formed but leave the calibration's limits (the planner refuses them).
LIMIT_ROWS = [
    ("amplitude_beyond_the_tail_servo", ["--amplitude", "40"],
     "the tail servo would need 2300 us at L1 = 153 mm (t = 0.00 s), 100 us above its 2200 us limit."),
    ("offset_beyond_the_guide", ["--offset", "200"], "the tail servo would need 3820 us at L1 = 229 mm"),
    ("offset_too_short", ["--offset", "80"], "us below its 800 us limit."),
]
CALIBRATION_ROWS = [
    ("calibration_not_toml", "this is [not toml", "is not valid TOML"),
    ("calibration_missing_key", GOOD_TAIL.replace("max_us = 2200\n", "") + GOOD_HEAD,
     "[tail] is missing the key 'max_us'."),
    ("calibration_wrong_type", GOOD_TAIL.replace("us_per_mm = 20", "us_per_mm = 'fast'") + GOOD_HEAD,
     "tail.us_per_mm must be a finite number, not \"fast\"."),
    ("calibration_no_head", GOOD_TAIL, "the [head] table is missing."),
    ("calibration_zero_slope", GOOD_TAIL.replace("us_per_mm = 20", "us_per_mm = 0") + GOOD_HEAD,
     "tail.us_per_mm must be 0.1 to 1000 us/mm in size (either sign), not 0."),
    ("calibration_limits_reversed", GOOD_TAIL.replace("min_us = 800", "min_us = 2300") + GOOD_HEAD,
     "the tail limits must satisfy 500 <= min_us < max_us <= 2500"),
    ("calibration_too_narrow_for_the_gait", GOOD_TAIL.replace("max_us = 2200", "max_us = 2000") + GOOD_HEAD,
     "the tail servo would need 2080 us at L1 = 142 mm (t = 0.00 s), 80 us above its 2000 us limit."),
    ("calibration_missing_file", None, "cannot read the calibration file"),
]
CYCLES_ROWS = [
    ("cycles_0", ["--cycles", "0"], "the number of cycles must be a whole number from 1 to 4294967295, not 0"),
    ("cycles_negative", ["--cycles", "-3"], "the number of cycles must be a whole number from 1 to 4294967295, not -3"),
    ("cycles_too_many", ["--cycles", "4294967296"], "from 1 to 4294967295, not 4294967296"),
    ("cycles_two", ["--cycles", "two"], "Invalid value for '--cycles': 'two' is not a valid integer."),
    ("cycles_fraction", ["--cycles", "1.5"], "Invalid value for '--cycles': '1.5' is not a valid integer."),
]
FRICTION_ROWS = [
    ("friction_negative", ["--friction-n", "-1"], "the friction must be a force from 1e-06 N to 1e+06 N, not -1 N (--friction-n)."),
    ("friction_0", ["--friction-n", "0"], "the friction must be a force from 1e-06 N to 1e+06 N, not 0 N (--friction-n)."),
    ("friction_inf", ["--friction-n", "inf"], "the friction must be a force from 1e-06 N to 1e+06 N, not inf N (--friction-n)."),
    ("friction_abc", ["--friction-n", "abc"], "Invalid value for '--friction-n': 'abc' is not a valid float."),
]
SWEEP_ROWS = [
    ("points_0", ["--points", "0"], "the number of points must be from 1 to 1000, not 0 (--points)."),
    ("points_many", ["--points", "1001"], "the number of points must be from 1 to 1000, not 1001 (--points)."),
    ("points_abc", ["--points", "abc"], "Invalid value for '--points': 'abc' is not a valid integer."),
]
SAVE_ROWS = [
    ("save_cycles_without_autorun", ["--cycles", "3"], "--cycles sets how long the saved table plays at power-up"),
    ("save_cycles_0", ["--autorun", "--cycles", "0"], "not 0 (leave --cycles out to play until power-off)."),
    ("save_autorun_value", ["--autorun=1"], "Option '--autorun' does not take a value."),
]
PORT_USAGE_ROWS = [
    ("url_unknown_scheme", ["--port", "foo://bar"], "cannot open the port 'foo://bar': invalid URL, protocol 'foo' not known."),
    ("url_bad_sim_option", ["--port", "snailsim://?bogus=1"], "unknown snailsim:// option 'bogus'"),
    ("url_bad_sim_value", ["--port", "snailsim://?speed=fast"], "snailsim:// option speed needs a number, not 'fast'"),
    ("url_bad_emu_option", ["--port", "avrsim://?bogus=1"], "avrsim:// does not understand the option bogus='1'"),
    ("url_bad_emu_mode", ["--port", "avrsim://?mode=fast"], "avrsim:// does not understand the option mode='fast'"),
    ("url_sim_imu_seed_without_robot", ["--port", "snailsim://?imu=1&imu_seed=3"],
     "snailsim:// options imu_seed= and imu_noise_ug= need robot=<file>"),
    ("url_emu_robot_without_imu", ["--port", "avrsim://?robot=slippery"], "robot=, imu_seed=, imu_noise_ug= and calibration= need imu=1"),
]


def invoke(*args, env=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env=dict({"SNAILCTL_PORT": None, **(env or {})}))


def one_line_error(result, code, fragment):
    """The run failed with `code` and said exactly one line, `Error: ...fragment...`, nothing else."""
    assert result.exit_code == code, (result.exit_code, result.output)
    assert isinstance(result.exception, SystemExit), result.exception   # handled, no traceback
    assert "Traceback" not in result.output
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("Error: ") and lines[0].endswith((".", "?", "?)")), lines[0]
    assert fragment in lines[0], lines[0]


def _device_args(command):
    return {"run": ["--port", SIM], "run_dry": ["--dry-run"], "save": ["--autorun", "--port", SIM]}[command]


def _command(command):
    return ["run"] if command == "run_dry" else [command]


DEVICE_COMMANDS = ["run", "run_dry", "save"]
ALL_COMMANDS = DEVICE_COMMANDS + ["predict", "sweep"]


def _gait_rows():
    for rid, options, fragment in GAIT_ROWS:
        for command in ALL_COMMANDS:
            if command == "sweep" and options[0] == "--phase" and len(options) == 2:
                fragment_here = "this command goes through every phase: leave --phase out."
            elif command == "sweep" and "--speed" in options and "--phase" not in options:
                fragment_here = "this command goes through every phase: leave --speed out."
            else:
                fragment_here = fragment
            yield pytest.param(command, options, fragment_here, id=f"{command}-{rid}")


@pytest.mark.parametrize("command, options, fragment", list(_gait_rows()))
def test_bad_gait_input_exits_2_before_any_port_opens(sims, command, options, fragment):
    extra = _device_args(command) if command in DEVICE_COMMANDS else []
    one_line_error(invoke(*_command(command), *extra, *options), 2, fragment)
    assert sims() == []


def _device_rows():
    for rid, options, fragment in LIMIT_ROWS + CYCLES_ROWS + PORT_USAGE_ROWS:
        for command in DEVICE_COMMANDS:
            if not (command == "run_dry" and options[0] == "--port"):   # --dry-run picks the port itself
                yield pytest.param(command, options, fragment, id=f"{command}-{rid}")


@pytest.mark.parametrize("command, options, fragment", list(_device_rows()))
def test_bad_run_and_save_input_exits_2_before_any_port_opens(sims, command, options, fragment):
    args = _device_args(command)
    if options[0] == "--port":
        args = [a for a in args if a not in ("--port", SIM)]
    one_line_error(invoke(*_command(command), *args, *options), 2, fragment)
    assert sims() == []


@pytest.mark.parametrize("rid, options, fragment", SAVE_ROWS, ids=[r[0] for r in SAVE_ROWS])
def test_bad_save_input_exits_2_before_any_port_opens(sims, rid, options, fragment):
    one_line_error(invoke("save", "--port", SIM, *options), 2, fragment)
    assert sims() == []


def test_good_input_does_open_the_simulated_board(sims):
    """The control: the registry the rows above find empty sees a board when the input is good."""
    assert invoke("save", "--port", SIM).exit_code == 0
    (sim,) = sims()
    assert sim.received_bytes() != b""


def _calibration_rows():
    for rid, text, fragment in CALIBRATION_ROWS:
        for command in ("run", "save", "calibration"):
            if not (command == "calibration" and "servo would need" in fragment):  # it prints any valid one
                yield pytest.param(command, text, fragment, id=f"{command}-{rid}")


@pytest.mark.parametrize("command, text, fragment", list(_calibration_rows()))
@pytest.mark.parametrize("via", ["option", "env"])
def test_bad_calibration_exits_2_before_any_port_opens(sims, tmp_path, command, text, fragment, via):
    path = tmp_path / "missing.toml"
    if text is not None:
        path = tmp_path / "cal.toml"
        path.write_text(text)
    extra = [] if command == "calibration" else ["--port", SIM]
    if via == "option":
        result = invoke(command, *extra, "--calibration", path)
    else:
        result = invoke(command, *extra, env={"SNAILCTL_CALIBRATION": str(path)})
    one_line_error(result, 2, fragment)
    assert str(path) in result.stderr or "servo would need" in fragment
    assert sims() == []


@pytest.mark.parametrize("command", ["predict", "sweep"])
@pytest.mark.parametrize("rid, options, fragment", FRICTION_ROWS, ids=[r[0] for r in FRICTION_ROWS])
def test_bad_friction_exits_2(command, rid, options, fragment):
    one_line_error(invoke(command, *options), 2, fragment)


@pytest.mark.parametrize("rid, options, fragment", SWEEP_ROWS, ids=[r[0] for r in SWEEP_ROWS])
def test_bad_sweep_points_exit_2(rid, options, fragment):
    one_line_error(invoke("sweep", *options), 2, fragment)


def test_an_unknown_command_exits_2():
    one_line_error(invoke("frobnicate"), 2, "No such command 'frobnicate'.")


# Where a refused value came from: the core's error carries its field, the handler names the option or variable.
NAMING_ROWS = [
    (["run", "--dry-run", "--cycles", "0"], {},
     "Error: the number of cycles must be a whole number from 1 to 4294967295, not 0 (--cycles)."),
    (["run", "--dry-run"], {"SNAILCTL_CYCLES": "0"},
     "Error: the number of cycles must be a whole number from 1 to 4294967295, not 0 (from $SNAILCTL_CYCLES)."),
    (["predict", "--period", "0"], {}, "Error: the period must be above 0 s, not 0 s (--period)."),
    (["predict"], {"SNAILCTL_PERIOD": "-1"}, "Error: the period must be above 0 s, not -1 s (from $SNAILCTL_PERIOD)."),
    (["predict", "--phase", "T/0"], {}, "Error: cannot read the phase 'T/0' (division by zero): write it like T/2, "
     "3T/4, 0.5T, 1.25*T, T, or a time like 2.5s, 2.5 or 500ms (--phase)."),
    (["sweep", "--points", "0"], {}, "Error: the number of points must be from 1 to 1000, not 0 (--points)."),
    (["predict", "--model", "dynamic", "--servo-speed", "-1"], {},
     "Error: the servo speed must be a number from 0.001 to 100000 mm/s, not -1.0 (--servo-speed)."),
    (["sweep", "--over", "period", "--periods", "1,0"], {},
     "Error: the periods must be 1 to 1000 finite numbers of seconds above 0, not '1,0' (--periods)."),
    # a sentence that names its option already gets no second mention
    (["save", "--port", SIM, "--autorun", "--cycles", "0"], {}, "Error: the number of cycles must be a whole number "
     "from 1 to 4294967295, not 0 (leave --cycles out to play until power-off)."),
    # a default is not a value the user gave: the collision is the offset's field, left at its default, so no name
    (["predict", "--amplitude", "120"], {},
     "Error: the offset (113 mm) must exceed the amplitude (120 mm), or the feet would collide."),
]


@pytest.mark.parametrize("args, env, line", NAMING_ROWS, ids=[f"{r[0][0]}-{i}" for i, r in enumerate(NAMING_ROWS)])
def test_a_refused_value_names_its_option_or_variable(sims, args, env, line):
    result = invoke(*args, env=env)
    assert result.exit_code == 2 and result.stderr.splitlines() == [line], result.stderr
    assert sims() == []


# Device problems: exit 1, one sentence saying what is wrong with the port.
DEVICE_COMMAND_LINES = [["run"], ["save"], ["status"], ["forget"], ["info"], ["stop"], ["release"]]


@pytest.mark.parametrize("command", DEVICE_COMMAND_LINES, ids=lambda c: c[0])
def test_a_port_that_does_not_exist(command):
    one_line_error(invoke(*command, "--port", "/dev/ttyNOPE0"), 1,
                   "there is no serial port /dev/ttyNOPE0: is the board plugged in? (`snailctl ports` lists them).")


@pytest.mark.parametrize("path, fragment", [
    ("/dev/null", "/dev/null is not a serial port: choose the board's port"),
    ("/tmp", "cannot open /tmp: Is a directory."),
])
def test_a_port_that_is_not_a_serial_port(path, fragment):
    one_line_error(invoke("status", "--port", path), 1, fragment)


@pytest.fixture
def pty():
    """(slave path, master fd) of a real pseudo-terminal; the test decides what its other end does."""
    master, slave = os.openpty()
    yield os.ttyname(slave), master
    os.close(master)
    os.close(slave)


@pytest.mark.parametrize("command", [["run"], ["save"], ["status"]], ids=lambda c: c[0])
def test_a_busy_port(pty, command):
    path, _ = pty
    holder = os.open(path, os.O_RDWR | os.O_NOCTTY)
    fcntl.flock(holder, fcntl.LOCK_EX | fcntl.LOCK_NB)    # what pyserial's exclusive=True does
    try:
        one_line_error(invoke(*command, "--port", path), 1,
                       f"{path} is busy: another program (a serial monitor, another snailctl) has it open.")
    finally:
        os.close(holder)


class OtherEnd(threading.Thread):
    """The far end of a pty: answers every frame it receives with `answer(frame)` bytes."""

    def __init__(self, master, answer):
        super().__init__(daemon=True)
        self.master, self.answer, self.received, self.sent = master, answer, bytearray(), 0
        self.stopped = threading.Event()

    def run(self):
        decoder = FrameDecoder()
        os.set_blocking(self.master, False)
        while not self.stopped.wait(0.005):
            try:
                data = os.read(self.master, 256)
            except (BlockingIOError, OSError):
                continue
            self.received += data
            for frame in decoder.feed(data):
                self.sent += os.write(self.master, self.answer(frame))


def _garbage(frame):
    return bytes([0x55, 0xAA, 0x13, 0x37]) * 8


def _another_device(frame):
    """A valid frame answering IDENTIFY, as a board of another protocol would: the wrong magic."""
    payload = bytes([Status.OK]) + (0xDEADBEEF).to_bytes(4, "little") + bytes(18)
    return encode_frame(frame.seq, frame.msg | 0x80, payload)


@pytest.mark.parametrize("answer, fragment", [
    (None, "within 3 s: is it an UNO running snailfw (`snailctl flash`)?"),
    (_garbage, "bytes but no snailfw frames: another sketch, or another baud rate?"),
    (_another_device, "is not a snail board running snailfw (it did not identify itself with the magic number"),
], ids=["silent", "garbage", "another_device"])
def test_a_port_that_is_not_our_board(pty, answer, fragment):
    path, master = pty
    end = OtherEnd(master, answer) if answer else None
    if end:
        end.start()
    try:
        result = invoke("status", "--port", path)
    finally:
        if end:
            end.stopped.set()
            end.join()
    one_line_error(result, 1, fragment)
    if answer is None:
        assert "no answer from a board on " + path in result.stderr
    else:
        assert end.received.startswith(encode_frame(0, 1))   # it was asked who it is
    if answer is _garbage:    # as many bytes as reached it in 3 s of polls: some, and no more than were sent
        heard = int(re.search(r"within 3 s: got (\d+) bytes but", result.stderr).group(1))
        assert 0 < heard <= end.sent


@pytest.mark.parametrize("how", ["serial_exception", "permission_error"])
def test_a_port_without_permission_gets_the_dialout_hint(monkeypatch, how):
    path = "/dev/ttyACM0"
    if how == "serial_exception":   # what serialposix.Serial.open raises for EACCES
        def denied(self):
            raise serial.SerialException(errno.EACCES, f"could not open port {self.port}: "
                                         f"[Errno 13] Permission denied: '{self.port}'")
        monkeypatch.setattr(serial.Serial, "open", denied)
    else:
        def denied(url, *args, **kwargs):
            raise PermissionError(errno.EACCES, "Permission denied", url)
        monkeypatch.setattr(serial, "serial_for_url", denied)
    for command in (["run", "--phase", "T/2"], ["save", "--autorun"], ["status"]):
        one_line_error(invoke(*command, "--port", path), 1,
                       f"permission denied on {path}: add yourself to the dialout group "
                       "(`sudo usermod -aG dialout $USER`, then log in again).")


def test_auto_without_an_uno(monkeypatch):
    monkeypatch.setattr(ports, "list_ports", lambda: [])
    one_line_error(invoke("run", "--port", "auto"), 1,
                   "no Arduino UNO found on USB (seen: no serial ports at all): plug it in or choose a port with --port.")


def test_a_board_that_never_boots(sims):
    one_line_error(invoke("save", "--port", "snailsim://?boot_ms=9000"), 1,
                   "no answer from a board on snailsim://?boot_ms=9000 within 3 s")
    (sim,) = sims()
    assert sim.board.eeprom.bytes_written == 0
