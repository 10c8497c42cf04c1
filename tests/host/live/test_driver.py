"""Tests for snailctl.live.driver on snailsim://: forward then backward without leaving RUN, every pulse within the
limits and the servos' ticks a frame, the model's speed walked, refusals that send nothing, virtual time."""
import dataclasses

import numpy as np
import pytest

from snailctl.board.session import connected
from snailctl.errors import LimitError, UsageError
from snailctl.gait.schedule import Gait
from snailctl.live.driver import Driver
from snailctl.table import live
from snailctl.table.calibration import DEFAULT as CALIBRATION
from snailctl.wire.defs import FRAME_S

T, A = 10.0, 29.0
VA = 4 * A / (3 * T)    # the paper's fastest, forward at T/2 and backward at T


@pytest.fixture
def driven():
    with connected("snailsim://", CALIBRATION) as board:
        driver = Driver(board, Gait("cosine-line", T, A, 113.0), CALIBRATION, poll_s=0.1)
        states = []
        driver.subscribe(states.append)
        yield board, driver, states


def _x2(state):
    return state["feet_mm"][1]


def test_forward_then_backward_never_leaves_run_and_never_outruns_the_servos(driven):
    board, driver, states = driven
    board.observer.clear_pulses()
    driver.set_phase(T / 2)
    driver.wait(30.0)
    middle = len(states)
    driver.set_phase(T)
    driver.wait(30.0)
    driver.stop()
    names = [s["state"] for s in states]
    first_run = names.index("RUN")
    assert names[:first_run] == ["IDLE", "RAMP"] and names[-1] == "HOLD"
    assert set(names[first_run:-1]) == {"RUN"}                   # no HOLD, no RAMP between the two gaits
    pulses = board.observer.pulses()
    table = driver.table
    for ch in (0, 1):
        assert np.abs(np.diff(pulses[:, ch])).max() <= live.ticks_per_frame_max(CALIBRATION, ch)
        assert table.min_ticks[ch] <= pulses[:, ch].min() and pulses[:, ch].max() <= table.max_ticks[ch]
    # forward at +4A/3T, then backward as fast: the simulated feet over 30 s (two cycles) from a poll within 0.1 s
    # of the start of RUN and of the change (the feet move at most 2 pi A / T = 18 mm/s: 2 mm of the 116 mm)
    run, turn, end = states[first_run], states[middle], states[-1]
    assert (_x2(turn) - _x2(run)) / (turn["t_s"] - run["t_s"]) == pytest.approx(VA, rel=0.05)
    assert (_x2(end) - _x2(turn)) / (end["t_s"] - turn["t_s"]) == pytest.approx(-VA, rel=0.05)
    assert states[middle]["target_phase_s"] == pytest.approx(T, abs=1e-5)
    assert end["phase_T"] == pytest.approx(1.0, abs=1e-6)


def test_wait_is_the_boards_clock(driven):
    board, driver, _ = driven
    driver.set_phase(T / 2)
    before = board.observer.clock_s()
    driver.wait(12.5)
    waited = board.observer.clock_s() - before
    assert 12.5 <= waited <= 12.5 + 0.01        # and the last poll: STATUS and LIVE_STATUS, 76 bytes at 115200 baud


def test_a_speed_is_the_models_phase(driven):
    _, driver, _ = driven
    state = driver.set_speed(-2.0)
    driver.wait(2.0)
    state = driver.state()
    assert state["state"] == "RUN" and state["speed_mm_s"] == pytest.approx(-2.0, abs=1e-4)
    assert 0.5 < state["phase_T"] < 1.0


def test_a_period_change_keeps_the_phase_in_periods_and_runs_on(driven):
    board, driver, states = driven
    driver.set_phase(0.75 * T)
    driver.wait(3.0)
    driver.set_period(5.0)
    driver.wait(3.0)
    state = driver.state()
    assert state["state"] == "RUN" and state["period_s"] == pytest.approx(5.0, rel=1e-6)
    assert state["phase_T"] == pytest.approx(0.75, abs=1e-6)
    assert [s["state"] for s in states].count("RAMP") == 1


def _sent(board):
    return board.link.frames


def test_a_period_the_servos_cannot_follow_is_refused_before_anything_is_sent(driven):
    board, driver, _ = driven
    driver.set_phase(T / 2)
    before, live_before = _sent(board), board.live_status()
    sent = _sent(board) - before     # the LIVE_STATUS just asked
    with pytest.raises(LimitError, match="faster than its 200 mm/s limit"):
        driver.set_period(0.5)
    assert _sent(board) - before == sent and board.live_status() == dict(live_before, pos=board.live_status()["pos"])


def test_a_phase_the_head_servo_has_no_room_to_slew_to_is_refused():
    slow = dataclasses.replace(CALIBRATION, channels=tuple(dataclasses.replace(c, max_mm_s=19.0)
                                                           for c in CALIBRATION.channels))
    with connected("snailsim://", slow) as board:
        driver = Driver(board, Gait("cosine-line", T, A, 113.0), slow)
        driver.set_phase(T / 2)                  # 18.2 mm/s at T = 10 s: playable, but no room to slew
        driver.wait(2.0)
        before = board.link.frames
        with pytest.raises(LimitError) as e:
            driver.set_phase(T)
        assert str(e.value) == ("the head servo has no speed to spare at T = 10 s to move the phase while it walks "
                                "(its 19 mm/s are all taken): use a longer period, or stop it first.")
        assert board.link.frames - before == 2   # STATUS and LIVE_STATUS, no LIVE
        driver.stop()
        driver.set_phase(T)                      # from a stop the delay is set at once and the ramp starts it
        driver.wait(3.0)
        assert driver.state()["state"] == "RUN" and driver.state()["phase_T"] == pytest.approx(1.0)


def test_subscribers_hear_changes_until_they_unsubscribe(driven):
    _, driver, states = driven
    heard = []
    unsubscribe = driver.subscribe(heard.append)
    assert heard == [states[-1]]
    driver.set_phase(T / 2)
    unsubscribe()
    driver.stop()
    assert [s["state"] for s in heard] == ["IDLE", "RAMP"] and states[-1]["state"] == "HOLD"


@pytest.mark.parametrize("call, arg", [("set_phase", float("nan")), ("set_period", float("inf")),
                                       ("set_period", 0.001), ("set_speed", 50.0)])
def test_bad_values_are_refused(driven, call, arg):
    board, driver, _ = driven
    with pytest.raises(UsageError):
        getattr(driver, call)(arg)
    assert driver.table is None                  # nothing was uploaded
