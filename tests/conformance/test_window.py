"""Conformance, the windowed upload: go-back-N within PROTOCOL.md's window under lost, duplicated,
reordered and damaged frames; the same table bytes whatever the window; a host that floods the board.

The host keeps its oldest unanswered CHUNK plus up to window_bytes more in flight; the device takes
chunks in order only (the next index, or a repeat of the last), so an OK acknowledges every chunk up
to it and anything else sends the window again from the oldest unanswered chunk."""
import pytest

from snailctl.board.client import BoardClient
from snailctl.table import build
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import FRAME_S, Fault, Msg, State

from tests.support.boards import align
from tests.support.faults import FaultyLink
from tests.support.tables import TABLE_A, gait_table


def faulty_device(board, **faults):
    link = FaultyLink(board.port, seed=11, **faults)
    dev = BoardClient(link, name=board.kind, observer=board.observer)
    link.enabled = False
    dev.connect()
    link.enabled = True
    return link, dev


def plays_exactly(board, dev, table):
    """START the table in use, play a cycle: bit for bit the prediction from power-up's home."""
    board.mark_pulses()
    dev.start(1)
    frames = build.ramp_frames(table) + int(table.cycle_frames) + 10
    board.sleep(frames * FRAME_S)
    align(board.pulses(), build.predicted_pulses(table, frames - 5, cycles=1), board.lag())


@pytest.mark.parametrize("kind, p", [("lose", 0.25), ("duplicate", 0.4), ("reorder", 0.4), ("flip", 0.3),
                                     ("drop", 0.3), ("truncate", 0.3), ("garbage", 0.5)])
def test_faults_inside_the_window_leave_the_table_intact(board, kind, p):
    link, dev = faulty_device(board, kind=kind, p=p)
    table = gait_table()
    assert dev.upload(table) == table.crc32
    link.enabled = False
    assert link.damaged >= 2
    s = board.status()
    assert s["table_crc32"] == table.crc32
    if kind in ("lose", "reorder", "flip", "drop", "truncate"):
        assert dev.link.go_backs >= 1       # the window was sent again from its oldest chunk
    if kind == "duplicate":
        assert s["duplicates"] >= 1
    plays_exactly(board, dev, table)


def test_damaged_replies_inside_the_window(board):
    link, dev = faulty_device(board, p_back=0.03)
    table = gait_table()
    assert dev.upload(table) == table.crc32
    link.enabled = False
    assert link.damaged_back >= 1 and board.status()["table_crc32"] == table.crc32


@pytest.mark.parametrize("window_bytes", [0, P.WINDOW_BYTES, 2 * P.WINDOW_BYTES])
def test_the_same_table_bytes_whatever_the_window(board, window_bytes):
    table = gait_table(period_s=4.0)
    board.dev.upload(TABLE_A)
    dev = BoardClient(board.port, name=board.kind, observer=board.observer)
    dev.connect()
    assert dev.upload(table, window_bytes=window_bytes) == table.crc32
    assert dev.link.frames == 3 + len(table.chunks()) and dev.link.retransmits == 0  # IDENTIFY, BEGIN, COMMIT
    plays_exactly(board, dev, table)


def test_a_host_that_floods_the_board_does_not_disturb_playback(board):
    table = gait_table(period_s=2.0)
    board.dev.upload(table)
    board.mark_pulses()
    board.dev.start(0)
    flood = b"".join(encode_frame(k & 0xFF, Msg.STATUS) for k in range(2000))
    for at in range(0, len(flood), 600):      # 2,000 STATUS requests, never waiting for a reply
        board.send(flood[at:at + 600])
        board.port.read(4096)
    frames = build.ramp_frames(table) + 2 * int(table.cycle_frames)
    board.sleep(frames * FRAME_S)
    board.port.read(1 << 20)
    align(board.pulses(), build.predicted_pulses(table, frames - 5), board.lag())   # playback went on exactly
    dev = BoardClient(board.port, name=board.kind, observer=board.observer)
    dev.connect()                               # the link recovers with IDENTIFY
    s = dev.status()
    assert s["state"] == State.RUN and s["faults"] & ~Fault.RX_OVERFLOW == 0
