"""Conformance, link faults: garbage, bit flips, dropped bytes, duplicated and truncated frames, damaged
replies, a host that vanishes mid-frame. The device keeps answering, counts what happened, never lets
a damaged upload replace the table in use, and its pulses stay inside the limits; the host recovers by
retransmission or stops with a sentence. These uploads are stop-and-wait, so each count is exact; the
windowed upload under the same faults is test_window.py."""
import pytest

from snailctl.board.client import BoardClient
from snailctl.errors import BoardError
from snailctl.table import build
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import FRAME_S, Msg, State

from tests.support.boards import align
from tests.support.faults import FaultyLink
from tests.support.tables import TABLE_A, gait_table


def within_limits(pulses, table):
    return all(table.min_ticks[0] <= a <= table.max_ticks[0] and table.min_ticks[1] <= b <= table.max_ticks[1]
               for a, b in pulses)


def faulty_device(board, **faults):
    link = FaultyLink(board.port, seed=7, **faults)
    dev = BoardClient(link, name=board.kind, observer=board.observer)
    link.enabled = False  # IDENTIFY is never a duplicate: damage starts after it
    dev.connect()
    link.enabled = True
    return link, dev


def play_through(board, dev, link, table, window_bytes=0):
    """Upload over the damaged link (stop-and-wait unless window_bytes), play one cycle, then read the
    device's counters undamaged."""
    before = board.status()
    assert dev.upload(table, window_bytes=window_bytes) == table.crc32
    board.mark_pulses()
    dev.start(1)
    board.sleep((build.ramp_frames(table) + table.cycle_frames + 5) * FRAME_S)
    link.enabled = False
    after = board.status()
    assert after["table_crc32"] == table.crc32 and after["state"] == State.HOLD
    assert within_limits(board.pulses(), table)
    return {k: after[k] - before[k] for k in ("crc_errors", "resyncs", "duplicates")}


@pytest.mark.parametrize("kind", ["flip", "drop", "truncate"])
def test_each_damaged_frame_is_counted_once_and_retransmitted(board, kind):
    link, dev = faulty_device(board, kind=kind, p=0.3)
    table = gait_table()
    counts = play_through(board, dev, link, table)
    assert link.damaged >= 3
    errors = counts["crc_errors"] + counts["resyncs"]
    if kind == "flip":   # a flip to 0x00 splits a frame in two
        assert link.damaged <= errors <= 2 * link.damaged
    else:
        assert errors == link.damaged
    # A truncated frame is only ended by the retransmission's leading delimiter, so its NAK comes
    # late and the host sends once more: the device answers that extra copy from its cache.
    assert dev.link.retransmits == link.damaged + counts["duplicates"]
    if kind != "truncate":
        assert counts["duplicates"] == 0


def test_garbage_between_frames(board):
    link, dev = faulty_device(board, kind="garbage", p=0.5)
    counts = play_through(board, dev, link, gait_table())
    assert link.damaged >= 3
    assert counts["crc_errors"] + counts["resyncs"] >= 1
    assert dev.link.retransmits <= link.damaged


def test_duplicated_frames_are_answered_but_not_executed(board):
    link, dev = faulty_device(board, kind="duplicate", p=0.4)
    counts = play_through(board, dev, link, gait_table())
    assert link.damaged >= 3 and counts["duplicates"] == link.damaged
    assert counts["crc_errors"] == counts["resyncs"] == 0


def test_damaged_replies_are_retransmitted_and_answered_from_the_cache(board):
    link, dev = faulty_device(board, p_back=0.03)
    counts = play_through(board, dev, link, gait_table())
    assert link.damaged_back >= 3 and dev.link.retransmits >= 1
    assert counts["duplicates"] >= 1  # a request whose reply was lost was not executed twice


def test_a_damaged_upload_never_replaces_the_table_in_use(board):
    board.dev.upload(TABLE_A)
    link, dev = faulty_device(board, kind="flip", p=1.0)
    with pytest.raises(BoardError, match="lost the link to the board on .* after 4 tries"):
        BoardClient(link, name=board.kind, observer=board.observer, tries=4).upload(gait_table(), window_bytes=0)
    link.enabled = False
    s = board.status()
    assert s["table_crc32"] == TABLE_A.crc32 and s["crc_errors"] + s["resyncs"] >= 4


def test_a_host_that_vanishes_mid_frame(board):
    table = gait_table(period_s=2.0)
    board.dev.upload(table)
    board.mark_pulses()
    board.dev.start(0)
    board.send(encode_frame(0x77, Msg.STOP)[:5])   # the host dies half-way through a STOP
    cycle_frames = int(table.cycle_frames)
    board.sleep((build.ramp_frames(table) + 2 * cycle_frames) * FRAME_S)
    predicted = build.predicted_pulses(table, build.ramp_frames(table) + 2 * cycle_frames - 5)
    align(board.pulses(), predicted, board.lag())    # playback went on undisturbed
    dev = BoardClient(board.port, name=board.kind, observer=board.observer)        # a new host comes
    dev.connect()
    s = dev.status()
    assert s["state"] == State.RUN and s["cycles_done"] >= 1
    dev.stop()
    assert dev.status()["state"] == State.HOLD
