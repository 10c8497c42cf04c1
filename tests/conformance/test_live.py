"""Conformance, live changes (LIVE, LIVE_STATUS): refusals and their statuses, the delay set at once outside RUN and
played bit-exact from START, a new step and a slewed delay while RUN (the board never leaves RUN, every pulse within
the limits and the servo's ticks a frame, then the Player twin's pulses exactly), and COMMIT giving the table's own."""
from snailctl.table import build, live
from snailctl.table.calibration import DEFAULT as CALIBRATION
from snailctl.table.player import Player
from snailctl.wire.defs import FRAME_S, Msg, State, Status
from snailctl.wire.table import step_max, step_min

from tests.support.boards import align
from tests.support.tables import TABLE_A, gait_table


def _live(board, step, delay, slew):
    return board.call(Msg.LIVE, step=step, delay=delay, slew=slew)[0]


def _live_status(board):
    status, fields = board.call(Msg.LIVE_STATUS)
    assert status == Status.OK
    return fields


def test_live_without_a_table_is_no_table(board):
    assert _live(board, 1 << 24, 0, 1) == Status.NO_TABLE


def test_out_of_range_changes_are_bad_live_and_change_nothing(board):
    t = TABLE_A
    board.dev.upload(t)
    before = _live_status(board)
    assert (before["step"], before["delay"], before["delay_target"], before["slew"]) == (t.step, 0, 0, 0)
    n, wrap = t.samples, t.wrap
    for step, delay, slew in ((step_min(n) - 1, 0, 1), (step_max(n) + 1, 0, 1), (t.step, wrap, 1),
                              (t.step, 0, 0), (t.step, 0, wrap), (0, 0, 1)):
        assert _live(board, step, delay, slew) == Status.BAD_LIVE, (step, delay, slew)
    assert _live_status(board) == before
    assert _live(board, step_min(n), wrap - 1, wrap - 1) == Status.OK   # the bounds themselves
    assert _live(board, step_max(n), 0, 1) == Status.OK


def _twin(table, step, delay, slew, frames, cycles=0):
    p = Player()
    p.load(table)
    p.live(step, delay, slew)
    p.start(cycles)
    return [p.tick() for _ in range(frames)]


def test_a_delay_set_before_start_plays_bit_exact_from_start(board):
    table = gait_table(phase_s=0.0)                       # the head as the tail: the delay alone is the phase
    step = build.table_step(7.5, table.samples)           # T = 5 s
    delay = live.delay_of(2.5, 7.5, table)                # phi = T/2
    board.dev.upload(table)
    assert _live(board, step, delay, 12345) == Status.OK
    ls = _live_status(board)
    assert (ls["step"], ls["delay"], ls["delay_target"], ls["slew"]) == (step, delay, delay, 12345)
    board.mark_pulses()
    board.dev.start(1)
    frames = build.ramp_frames(table) + int(7.5 / FRAME_S) + 10
    board.sleep(frames * FRAME_S)
    predicted = _twin(table, step, delay, 12345, frames - 5, cycles=1)
    align(board.pulses(), predicted, board.lag())
    # and that is the gait with the phase baked into the table: the same pulses, within a tick
    baked = build.predicted_pulses(gait_table(period_s=5.0, phase_s=2.5), frames - 5, cycles=1)
    assert max(abs(a - b) for p, q in zip(predicted, baked) for a, b in zip(p, q)) <= 1
    assert board.status()["state"] == State.HOLD


def test_a_change_while_running_keeps_running_and_is_slewed(board):
    table = gait_table(phase_s=0.0)
    board.dev.upload(table)
    start_delay = live.delay_of(5.0, 15.0, table)         # T/2 of T = 10 s
    assert _live(board, table.step, start_delay, 1) == Status.OK
    board.dev.start(0)
    board.sleep(2.0)
    assert board.status()["state"] == State.RUN
    step = build.table_step(12.0, table.samples)          # T = 8 s
    delay = live.delay_of(10.0, 15.0, table)               # T of T = 10 s: 2/3 of the cycle, through 3T/4
    slew = live.slew_max(table, CALIBRATION, step)
    assert slew >= 1
    board.mark_pulses()
    assert _live(board, step, delay, slew) == Status.OK
    states = []
    for _ in range(6):
        board.sleep(0.25)
        states.append(board.status()["state"])
    assert states == [State.RUN] * 6
    measured = board.pulses()
    ls = _live_status(board)
    assert (ls["step"], ls["delay"], ls["delay_target"], ls["slew"]) == (step, delay, delay, slew)
    frames_to_slew = -(-(delay - start_delay) // slew)
    assert len(measured) > frames_to_slew + 10
    for ch in (0, 1):
        steps = [abs(a[ch] - b[ch]) for a, b in zip(measured, measured[1:])]
        assert max(steps) <= live.ticks_per_frame_max(CALIBRATION, ch)
        assert all(table.min_ticks[ch] <= p[ch] <= table.max_ticks[ch] for p in measured)
    # from here on the board plays what the twin plays from the state LIVE_STATUS reports
    twin = Player()
    twin.load(table)
    twin.live(step, delay, slew)
    twin.state, twin.pos, twin.known = State.RUN, ls["pos"], True
    predicted = [twin.tick() for _ in range(120)]
    board.mark_pulses()
    board.sleep(100 * FRAME_S)
    after = board.pulses()   # from a frame or two before the one LIVE_STATUS's pos plays (the frames in flight) on
    assert any(after[k:k + 80] == predicted[:80] for k in range(4)), (after[:6], predicted[:4])


def test_commit_gives_the_table_its_own_step_and_no_delay(board):
    board.dev.upload(TABLE_A)
    assert _live(board, TABLE_A.step * 2, TABLE_A.wrap // 2, 3) == Status.OK
    board.dev.upload(TABLE_A)
    ls = _live_status(board)
    assert (ls["step"], ls["delay"], ls["delay_target"], ls["slew"]) == (TABLE_A.step, 0, 0, 0)
