"""Conformance, playback: exact pulses (the Player twin's, and the schedule's within a tick), the ramp at start,
clamping, stop, cycles, no pulses before start."""
import snailctl
from snailctl.table import build
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S, Fault, State

from tests.support import schedules
from tests.support.boards import align
from tests.support.tables import TABLE_A, gait_table, hand_table


def play(board, table, cycles, frames, held=None):
    """Upload, START, wait `frames` frames; (measured pulses, predicted pulses from START)."""
    board.dev.upload(table)
    board.mark_pulses()
    board.dev.start(cycles)
    board.sleep(frames * FRAME_S)
    predicted = [tuple(p) for p in build.predicted_pulses(table, frames - 5, cycles=cycles, held=held)]
    return board.pulses(), predicted


def test_no_pulses_until_started(board):
    board.dev.upload(TABLE_A)
    board.sleep(0.5)
    assert board.pulses() == [] and board.status()["ch0_ticks"] == 0


def test_one_cycle_of_the_default_gait_is_bit_exact(board):
    table = gait_table()
    frames = build.ramp_frames(table) + int(table.cycle_frames) + 20
    measured, predicted = play(board, table, 1, frames)
    align(measured, predicted, board.lag())
    exact = schedules.schedule_ticks(snailctl.DEFAULT_CALIBRATION,
                                     schedules.table_i_lengths_mm("cosine-line", 10.0, 29.0, 113.0, 5.0))
    assert schedules.differences(measured, board.lag(), table, exact, 1) == []   # and the schedule's, within a tick
    s = board.status()
    assert (s["state"], s["cycles_done"], s["faults"]) == (State.HOLD, 1, 0)
    assert (s["ch0_ticks"], s["ch1_ticks"]) == predicted[-1]


def test_the_ramp_from_power_up_is_bounded(board):
    table = hand_table([4500, 4500], [1500, 1500], ramp=7, home=(3000, 3000))
    measured, predicted = play(board, table, 0, 230)
    lag = align(measured, predicted, board.lag())
    ramp = measured[max(lag, 0):]
    frames_in = 1 + max(lag, 0) - lag  # frames since START up to ramp[0]: 1, or 2 when simavr hid the first
    assert abs(ramp[0][0] - 3000) == 7 * frames_in and abs(ramp[0][1] - 3000) == 7 * frames_in
    steps = [max(abs(a[0] - b[0]), abs(a[1] - b[1])) for a, b in zip(ramp, ramp[1:])]
    assert max(steps) == 7
    assert ramp[-1] == (4500, 1500)
    assert board.status()["state"] == State.RUN


def test_a_restart_ramps_from_the_held_position(board):
    table = hand_table([4000, 4000], [2000, 2000], ramp=50, home=(3000, 3000))
    play(board, table, 1, 40)
    held = (board.status()["ch0_ticks"], board.status()["ch1_ticks"])
    assert held == (4000, 2000)
    other = hand_table([2000, 2000], [4000, 4000], ramp=25)
    measured, predicted = play(board, other, 0, 120, held=held)
    lag = align(measured, predicted, board.lag(held), held=held)
    assert lag >= 0 and measured[lag] == (4000 - 25, 2000 + 25)


def test_clamping_at_the_limits(board):
    table = hand_table([900, 3000, 4800, 2500], [5000, 1000, 1000, 3000], cycle_frames=20,
                       lo=(1600, 1500), hi=(4400, 4500), home=(3000, 3000))
    measured, predicted = play(board, table, 0, 200)
    align(measured, predicted, board.lag())
    whole_cycles = (200 - 10 - schedules.ramp_frames_from(table, table.home_ticks)) // 20
    assert schedules.differences(measured, board.lag(), table, schedules.sample_ticks(table), whole_cycles) == []
    assert all(1600 <= a <= 4400 and 1500 <= b <= 4500 for a, b in measured)
    assert {a for a, _ in measured} >= {1600, 4400} and {b for _, b in measured} >= {1500, 4500}
    assert board.status()["faults"] & Fault.CLAMPED


def test_stop_holds_the_current_pulses(board):
    table = gait_table(period_s=2.0)
    board.dev.upload(table)
    board.dev.start(0)
    board.sleep(1.3)
    board.dev.stop()
    s = board.status()
    assert s["state"] == State.HOLD
    board.mark_pulses()
    board.sleep(0.5)
    later = board.status()
    held = (s["ch0_ticks"], s["ch1_ticks"])
    assert (later["ch0_ticks"], later["ch1_ticks"]) == held
    # The player runs one frame ahead of the pins: the frame in flight may still show, then the held one.
    pulses = board.pulses()
    assert set(pulses[1:]) == {held} and len(pulses) >= 20


def test_cycles_are_counted_and_a_cycle_need_not_be_whole_frames(board):
    table = gait_table(period_s=3.7)   # a 5.55 s cycle: 277.5 frames
    board.dev.upload(table)
    board.dev.start(2)
    ramp = build.ramp_frames(table)
    board.sleep((ramp + 300) * FRAME_S)
    s = board.status()
    assert (s["state"], s["cycles_done"]) == (State.RUN, 1)
    assert s["frame_in_cycle"] in range(300 - 278 - 3, 300 - 277 + 3)
    board.sleep(300 * FRAME_S)
    s = board.status()
    assert (s["state"], s["cycles_done"]) == (State.HOLD, 2)


def test_start_without_a_table(board):
    from snailctl.wire.defs import Msg, Status
    assert board.call(Msg.START, cycles=1)[0] == Status.NO_TABLE
    assert board.status()["state"] == State.IDLE
