"""Conformance, limits: from START on no pulse leaves the limits of the table in use, ramp included.

A START from servos held outside the new table's limits is refused (HELD_OUTSIDE) and the pulses
stay held; RELEASE stops the pulses (the power-up state), and the next START ramps from home. The
CLI case: two runs on a board that is not reset in between (a host keeping its port open).
"""
import json

import pytest
from click.testing import CliRunner

from snailctl.board import ports, session
from snailctl.cli.app import cli
from snailctl.errors import BoardError
from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S, Fault, Msg, State, Status

from tests.support.boards import align
from tests.support.tables import hand_table

WIDE = hand_table([4800, 4800], [1200, 1200], ramp=50)
NARROW = hand_table([2100, 2500], [2300, 2250], ramp=25, lo=(2000, 2200), hi=(2600, 2400), home=(2300, 2300))


def hold_at_the_wide_tables_setpoint(board):
    board.dev.upload(WIDE)
    board.dev.start(0)
    board.sleep(2.0)
    board.dev.stop()
    s = board.status()
    assert (s["state"], s["ch0_ticks"], s["ch1_ticks"]) == (State.HOLD, 4800, 1200)


def after_release(board, pulses):
    """The pulses measured since a RELEASE and a START, without simavr's stale first frame.

    Timer1 lets go of the pins at the frame's TOP, just as the next pulse rises. The hardware then
    drives the pin from PORTB, low (a rise of a few interrupt cycles, microseconds, no servo
    pulse); simavr leaves it at its last level, high, so the first frame measured there after the
    START spans the whole time since the RELEASE: tens of thousands of ticks, no pulse either."""
    if board.kind == "avrsim" and pulses and max(pulses[0]) > P.FRAME_TICKS:
        return pulses[1:]
    return pulses


def within(pulses, table):
    return all(table.min_ticks[0] <= a <= table.max_ticks[0] and table.min_ticks[1] <= b <= table.max_ticks[1]
               for a, b in pulses)


def test_start_from_pulses_held_outside_the_new_limits_is_refused_and_holds(board):
    hold_at_the_wide_tables_setpoint(board)
    board.dev.upload(NARROW)   # COMMIT in HOLD: the table in use is now NARROW
    board.mark_pulses()
    assert board.call(Msg.START, cycles=0)[0] == Status.HELD_OUTSIDE
    board.sleep(0.5)
    s = board.status()
    assert (s["state"], s["ch0_ticks"], s["ch1_ticks"], s["table_crc32"]) == (State.HOLD, 4800, 1200, NARROW.crc32)
    assert set(board.pulses()) == {(4800, 1200)}   # held, never a ramp out of NARROW's limits


def test_release_stops_the_pulses_and_the_next_start_ramps_from_home(board):
    hold_at_the_wide_tables_setpoint(board)
    board.dev.upload(NARROW)
    assert board.call(Msg.RELEASE)[0] == Status.OK
    s = board.status()
    assert (s["state"], s["ch0_ticks"], s["ch1_ticks"]) == (State.IDLE, 0, 0)
    board.sleep(0.2)
    board.mark_pulses()
    board.sleep(0.3)
    assert board.pulses() == []   # limp: no pulses, as after power-up
    board.dev.start(0)
    frames = build.ramp_frames(NARROW) + 40
    board.sleep(frames * FRAME_S)
    measured = after_release(board, board.pulses())
    align(measured, build.predicted_pulses(NARROW, frames - 5), board.lag())  # from home, as after power-up
    assert measured and within(measured, NARROW)
    assert board.status()["faults"] & Fault.CLAMPED == 0


def test_release_from_run_and_from_ramp(board):
    board.dev.upload(WIDE)
    board.dev.start(0)
    board.sleep(0.1)
    assert board.status()["state"] == State.RAMP
    board.dev.release()
    assert board.status()["state"] == State.IDLE
    board.dev.start(0)
    board.sleep(2.0)
    assert board.status()["state"] == State.RUN
    board.dev.release()
    s = board.status()
    assert (s["state"], s["ch0_ticks"]) == (State.IDLE, 0)
    assert board.call(Msg.RELEASE)[0] == Status.OK   # IDLE stays IDLE


def test_start_from_pulses_held_on_the_limits_ramps_within_them(board):
    edge = hand_table([2000, 2000], [2400, 2400], ramp=50, lo=(1000, 1000), hi=(5000, 5000))
    board.dev.upload(edge)
    board.dev.start(0)
    board.sleep(2.0)
    board.dev.stop()
    board.dev.upload(NARROW)
    board.mark_pulses()
    board.dev.start(0)
    frames = build.ramp_frames(NARROW, (2000, 2400)) + 40
    board.sleep(frames * FRAME_S)
    measured = board.pulses()
    held = (2000, 2400)
    align(measured, build.predicted_pulses(NARROW, frames - 5, held=held), board.lag(held), held=held)
    assert within(measured, NARROW)


NARROW_CALIBRATION = """
[tail]
mm0 = 113.0
us0 = 1500.0
us_per_mm = 6.0
min_us = 1300.0
max_us = 1700.0

[head]
mm0 = 113.0
us0 = 1500.0
us_per_mm = -6.0
min_us = 1300.0
max_us = 1700.0
"""


class _KeptOpen(ports.OpenPort):
    def close(self):
        pass   # the host keeps its port open: the board is not reset between commands


def test_two_runs_on_a_board_that_is_not_reset_never_leave_the_second_calibrations_limits(
        board, monkeypatch, tmp_path):
    monkeypatch.setattr(session.ports, "open_port", lambda url, calibration=None: _KeptOpen(
        board.port, "the kept port", board.observer))   # the simulated servos keep the calibration they had
    narrow = tmp_path / "narrow.toml"
    narrow.write_text(NARROW_CALIBRATION)
    runner = CliRunner()
    first = runner.invoke(cli, ["run", "--json", "--port", "kept"])
    assert first.exit_code == 0, first.output
    held = board.status()
    assert held["state"] == State.HOLD and not 2600 <= held["ch0_ticks"] <= 3400   # 2080 us: outside

    board.mark_pulses()
    second = runner.invoke(cli, ["run", "--json", "--port", "kept", "--calibration", str(narrow)])
    assert second.exit_code == 1
    error = json.loads(second.stdout)["error"]          # --json: the error is a JSON object too
    assert error.endswith(
        "so the table was not sent: `snailctl release --port the kept port` lets them go limp (the next run "
        "ramps from the calibration's centre), or use a calibration whose limits include them.")
    assert "outside this calibration's limits (1300-1700 us tail, 1300-1700 us head)" in error
    board.sleep(0.5)
    s = board.status()
    assert (s["state"], s["table_crc32"]) == (State.HOLD, held["table_crc32"])   # nothing was sent
    assert set(board.pulses()) == {(held["ch0_ticks"], held["ch1_ticks"])}

    released = runner.invoke(cli, ["release", "--json", "--port", "kept"])
    assert released.exit_code == 0 and json.loads(released.output)["state"] == "IDLE"
    board.mark_pulses()
    third = runner.invoke(cli, ["run", "--json", "--port", "kept", "--calibration", str(narrow)])
    assert third.exit_code == 0, third.output
    measured = after_release(board, board.pulses())
    assert len(measured) > 700 and all(2600 <= a <= 3400 and 2600 <= b <= 3400 for a, b in measured)
    assert json.loads(third.output)["faults"] == []


def test_the_session_refuses_before_it_uploads(board):
    hold_at_the_wide_tables_setpoint(board)
    board.dev.name = "the kept port"
    plan = build.make_plan(Gait("cosine-line"), calibration.DEFAULT, 1)
    with pytest.raises(BoardError) as e:
        session.run(board.dev, plan)
    assert str(e.value).startswith("the servos on the kept port hold at 2400 us (tail) and 600 us (head), "
                                   "outside this calibration's limits (800-2200 us tail, 800-2200 us head)")
    assert board.status()["table_crc32"] == WIDE.crc32
