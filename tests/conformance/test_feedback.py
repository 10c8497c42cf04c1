"""Conformance, the accelerometer and the slip feedback (PROTOCOL.md, "Slip detection and feedback"): IDENTIFY.sensors
and STATUS.imu with and without a sensor, FEEDBACK's refusals in the order PROTOCOL.md gives them (mode off always
OK, then NO_IMU, NO_TABLE, BAD_FEEDBACK for each range it lists, the bounds themselves OK), and a refusal changing
nothing FEEDBACK_STATUS shows. Each board also with a sensor: avrsim's `imu=1` (snail-emu's virtual MPU-6050),
snailsim's `imu=1`."""
import contextlib

import pytest
import serial

from snailctl.wire import defs as P
from snailctl.wire.defs import Imu, Msg, Status
from snailctl.wire.table import step_max, step_min

from tests.support.boards import URLS, Board
from tests.support.tables import TABLE_A

# A request every check accepts: detect, a window over the second quarter of the cycle, 5 mm of travel.
GOOD = dict(mode=P.FB_MODE_DETECT, window_start=0x4000, window_end=0x8000, travel_um=5000, event_um=500,
            target_um=0, gain=0, step_min=0, step_max=0)


@contextlib.contextmanager
def board_with_sensor(kind):
    """The conformance board `kind` with a sensor on its bus (the URL's imu=1), at rest."""
    url = URLS[kind] + ("&" if "?" in URLS[kind] else "?") + "imu=1"
    port = serial.serial_for_url(url, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        yield Board(kind, port)
    finally:
        port.close()


def _feedback(board, **changes):
    return board.call(Msg.FEEDBACK, **{**GOOD, **changes})[0]


def _feedback_status(board):
    status, fields = board.call(Msg.FEEDBACK_STATUS)
    assert status == Status.OK
    return fields


def test_without_a_sensor_identify_and_status_say_none_and_feedback_is_no_imu(board):
    assert board.info["sensors"] == 0
    assert board.status()["imu"] == Imu.NONE
    board.dev.upload(TABLE_A)
    for mode in (P.FB_MODE_DETECT, P.FB_MODE_ADAPT, P.FB_MODE_ADAPT + 1):
        assert _feedback(board, mode=mode) == Status.NO_IMU, mode
    fs = _feedback_status(board)
    assert (fs["mode"], fs["imu"], fs["samples"], fs["cycles"]) == (0, Imu.NONE, 0, 0)
    assert fs["step"] == TABLE_A.step


def test_mode_off_is_always_ok_whatever_the_rest_says(board):
    junk = dict(window_start=7, window_end=7, travel_um=0, event_um=0, step_min=1, step_max=0)
    assert _feedback(board, mode=P.FB_MODE_OFF, **junk) == Status.OK   # no sensor, no table
    with board_with_sensor(board.kind) as b:
        assert _feedback(b, mode=P.FB_MODE_OFF, **junk) == Status.OK
        assert _feedback_status(b)["mode"] == P.FB_MODE_OFF


def test_with_a_sensor_identify_and_status_say_so_and_it_is_read(board):
    with board_with_sensor(board.kind) as b:
        assert b.info["sensors"] == 1
        assert b.status()["imu"] == Imu.OK
        first = _feedback_status(b)["samples"]
        b.sleep(0.5)
        fs = _feedback_status(b)
        assert fs["imu"] == Imu.OK and fs["mode"] == P.FB_MODE_OFF
        # 200 reads a second (feedback.sample_hz); the two replies' own time and their frames' edges: +-8 reads
        assert abs(fs["samples"] - first - 0.5 * P.FB_SAMPLE_HZ) <= 8, (first, fs)
        assert fs["accel"] == 0   # at rest: the rail's axis feels nothing


def test_feedback_refusals_in_order_and_each_range_is_bad_feedback(board):
    with board_with_sensor(board.kind) as b:
        assert _feedback(b) == Status.NO_TABLE
        b.dev.upload(TABLE_A)
        n = TABLE_A.samples
        adapt = dict(mode=P.FB_MODE_ADAPT, gain=1000, step_min=step_min(n), step_max=step_max(n))
        before = _feedback_status(b)
        bad = [dict(mode=P.FB_MODE_ADAPT + 1), dict(window_end=GOOD["window_start"]), dict(travel_um=0),
               dict(travel_um=P.FB_TRAVEL_MAX_UM + 1), dict(travel_um=-P.FB_TRAVEL_MAX_UM - 1), dict(event_um=0),
               {**adapt, "step_min": step_min(n) - 1}, {**adapt, "step_max": step_max(n) + 1},
               {**adapt, "step_min": step_max(n), "step_max": step_max(n) - 1}, {**adapt, "step_min": 0}]
        for changes in bad:
            assert _feedback(b, **changes) == Status.BAD_FEEDBACK, changes
        after = _feedback_status(b)
        assert after["mode"] == before["mode"] == P.FB_MODE_OFF
        # the bounds themselves, and a window that wraps, and a travel backward
        for changes in (dict(travel_um=P.FB_TRAVEL_MAX_UM), dict(travel_um=-P.FB_TRAVEL_MAX_UM), dict(event_um=1),
                        dict(window_start=0xF000, window_end=0x1000), adapt, {**adapt, "step_max": step_min(n)}):
            assert _feedback(b, **changes) == Status.OK, changes
        assert _feedback_status(b)["mode"] == P.FB_MODE_ADAPT
        # detect ignores the step range
        assert _feedback(b, step_min=0, step_max=0) == Status.OK
        assert _feedback_status(b)["mode"] == P.FB_MODE_DETECT


@pytest.mark.parametrize("mode", [P.FB_MODE_DETECT, P.FB_MODE_ADAPT])
def test_start_clears_the_slip_counters(board, mode):
    with board_with_sensor(board.kind) as b:
        b.dev.upload(TABLE_A)
        n = TABLE_A.samples
        assert _feedback(b, mode=mode, gain=0, step_min=step_min(n), step_max=step_max(n)) == Status.OK
        b.dev.start(0)
        st, fs = b.status(), _feedback_status(b)
        assert (st["slip_events"], st["slip_um"], fs["cycles"], fs["slip_events"], fs["slip_um"]) == (0, 0, 0, 0, 0)
        assert fs["mode"] == mode and fs["step"] == TABLE_A.step
