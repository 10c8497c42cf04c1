"""Conformance, playback against the schedules themselves: every frame a board plays is the closed form of
Table I (or the gait file's knots) through the calibration, within a tick (tests.support.schedules), an oracle
that shares nothing with the Player twin snailsim:// plays with and the host predicts with. Two cycles, so the
wrap from one to the next is played too; the end of the run is test_playback's."""
import pytest

import snailctl
from tests.support import schedules
from tests.support.paths import ROOT

FRAME_S = 0.02
CAL = snailctl.DEFAULT_CALIBRATION
FASTEST = ROOT / "docs" / "gaits" / "fastest.csv"


def play(board, table, cycles):
    """Upload, START `cycles` cycles from power-up, wait for them; the pulses measured from START."""
    board.dev.upload(table)
    board.mark_pulses()
    board.dev.start(cycles)
    frames = schedules.ramp_frames_from(table, table.home_ticks) + schedules.playing_frames(table, cycles) + 10
    board.sleep(frames * FRAME_S)
    return board.pulses()


@pytest.mark.parametrize("waveform, period_s, phase_of_t", [
    ("cosine-line", 2.0, 0.5), ("cosine-line", 2.0, 0.75), ("cosine-line", 2.0, 1.0), ("cosine", 2.0, 0.25),
    ("cosine-line", 0.92, 0.5)])
def test_a_built_in_gait_plays_its_closed_form(board, waveform, period_s, phase_of_t):
    gait = snailctl.Gait(waveform, period_s=period_s, phase_s=phase_of_t * period_s)
    table = snailctl.build_table(gait, CAL)
    measured = play(board, table, 2)
    exact = schedules.schedule_ticks(CAL, schedules.table_i_lengths_mm(waveform, period_s, gait.amplitude_mm,
                                                                      gait.offset_mm, gait.phase_s))
    assert schedules.differences(measured, board.lag(), table, exact, 2) == []


def test_a_gait_file_plays_its_knots(board):
    table = snailctl.build_table(snailctl.load_gait(str(FASTEST)), CAL)
    measured = play(board, table, 2)
    exact = schedules.schedule_ticks(CAL, schedules.knot_lengths_mm(schedules.read_knot_csv(FASTEST)))
    assert schedules.differences(measured, board.lag(), table, exact, 2) == []


def test_the_oracle_sees_a_frame_out_of_place(board):
    """A board one frame late, or a gait a frame out of phase, is caught: the closed form is a check that can fail."""
    gait = snailctl.Gait("cosine-line", period_s=2.0, phase_s=1.0)
    table = snailctl.build_table(gait, CAL)
    measured = play(board, table, 1)
    exact = schedules.schedule_ticks(CAL, schedules.table_i_lengths_mm("cosine-line", 2.0, 29.0, 113.0, 1.0))
    assert schedules.differences(measured, board.lag(), table, exact, 1) == []
    assert len(schedules.differences(measured, board.lag() + 1, table, exact, 1)) > 50
    late_head = schedules.schedule_ticks(CAL, schedules.table_i_lengths_mm("cosine-line", 2.0, 29.0, 113.0, 1.02))
    assert len(schedules.differences(measured, board.lag(), table, late_head, 1)) > 50
