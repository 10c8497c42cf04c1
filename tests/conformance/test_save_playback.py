"""Conformance, SAVE while playing: the pulses go on frame by frame exactly as without the SAVE.

On the simulated board the SAVE keeps the main loop busy for its 2 s of EEPROM writes; in simavr the
writes are instant (the 2 s case of the firmware is tests/firmware/test_next_frame.cpp, on a fake
EEPROM with 3.3 ms writes)."""
from snailctl.table import build
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S, Msg, State, Status

from tests.support.boards import align
from tests.support.tables import gait_table


def test_playback_during_a_save_is_the_playback_without_it(board):
    table = gait_table(period_s=4.0)
    frames = build.ramp_frames(table) + int(table.cycle_frames) + 20
    board.dev.upload(table)
    board.mark_pulses()
    board.dev.start(0)
    board.sleep(1.0)                       # into the ramp, then RUN, with a SAVE in the middle
    assert board.dev.request(Msg.SAVE, autorun=1, cycles=0, timeout_s=4.0)[0] == Status.OK
    board.sleep(frames * FRAME_S - 1.0)
    measured = board.pulses()
    align(measured, build.predicted_pulses(table, frames - 10), board.lag())
    s = board.status()
    assert (s["state"], s["saved_crc32"], s["faults"]) == (State.RUN, table.crc32, 0)
