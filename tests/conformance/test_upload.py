"""Conformance, uploads: a good upload commits; a corrupt, cut-off or invalid one never replaces the table in use."""
import struct

import pytest

from snailctl.wire import defs as P
from snailctl.wire.defs import Msg, State, Status
from snailctl.wire.table import Table

from tests.support.tables import TABLE_A, TABLE_B, gait_table


def upload_raw(board, table, declared_crc=None, chunks=None):
    """BEGIN, the first `chunks` chunks (all by default); the BEGIN reply fields."""
    status, begun = board.call(Msg.BEGIN, table_crc32=table.crc32 if declared_crc is None else declared_crc,
                               header=table.header_bytes())
    assert status == Status.OK
    for index, data in enumerate(table.chunks()[:chunks]):
        assert board.call(Msg.CHUNK, index=index, data=data)[0] == Status.OK
    return begun


def test_upload_of_the_default_table(board):
    table = gait_table()
    assert board.dev.upload(table) == table.crc32
    s = board.status()
    assert s["table_crc32"] == table.crc32 and s["state"] == State.IDLE


def test_begin_answers_the_chunk_count(board):
    begun = upload_raw(board, gait_table(), chunks=0)
    assert begun["chunks"] == -(-4 * P.TABLE_SAMPLES_MAX // P.CHUNK_DATA_MAX)


def test_commit_with_a_wrong_crc_keeps_the_table_in_use(board):
    board.dev.upload(TABLE_A)
    upload_raw(board, TABLE_B, declared_crc=TABLE_B.crc32 ^ 1)
    status, fields = board.call(Msg.COMMIT)
    assert status == Status.CRC_MISMATCH and fields["table_crc32"] == TABLE_B.crc32
    assert board.status()["table_crc32"] == TABLE_A.crc32
    assert board.call(Msg.COMMIT)[0] == Status.NO_UPLOAD  # a failed COMMIT ends the upload


def test_an_upload_cut_off_half_way_is_not_playable(board):
    board.dev.upload(TABLE_A)
    upload_raw(board, TABLE_B, chunks=len(TABLE_B.chunks()) // 2)
    status, fields = board.call(Msg.COMMIT)
    assert status == Status.INCOMPLETE
    assert board.status()["table_crc32"] == TABLE_A.crc32
    board.dev.start(1)
    board.sleep(1.0)
    assert board.status()["table_crc32"] == TABLE_A.crc32


def test_a_new_begin_abandons_the_previous_upload(board):
    upload_raw(board, TABLE_B, chunks=1)
    upload_raw(board, TABLE_A, chunks=0)
    assert board.call(Msg.CHUNK, index=1, data=TABLE_A.chunks()[0])[0] == Status.BAD_CHUNK
    assert board.call(Msg.COMMIT)[0] == Status.INCOMPLETE
    assert board.status()["table_crc32"] == 0
    assert board.call(Msg.START, cycles=1)[0] == Status.NO_TABLE


def test_chunks_out_of_order_or_of_the_wrong_size(board):
    table = gait_table()
    chunks = table.chunks()
    upload_raw(board, table, chunks=1)
    assert board.call(Msg.CHUNK, index=0, data=chunks[0])[0] == Status.OK       # a repeat is accepted
    assert board.call(Msg.CHUNK, index=2, data=chunks[2])[0] == Status.BAD_CHUNK
    assert board.call(Msg.CHUNK, index=1, data=chunks[1][:-1])[0] == Status.BAD_CHUNK
    assert board.call(Msg.CHUNK, index=len(chunks), data=chunks[-1])[0] == Status.BAD_CHUNK
    for index in range(1, len(chunks)):
        assert board.call(Msg.CHUNK, index=index, data=chunks[index])[0] == Status.OK
    assert board.call(Msg.COMMIT) == (Status.OK, {"table_crc32": table.crc32})


def test_chunk_and_commit_without_begin(board):
    assert board.call(Msg.CHUNK, index=0, data=b"\x01" * 48)[0] == Status.NO_UPLOAD
    assert board.call(Msg.COMMIT)[0] == Status.NO_UPLOAD


def header_with(**changes):
    fields = dict(zip(P.TABLE_HEADER_FIELDS, struct.unpack(P.TABLE_HEADER_STRUCT, TABLE_A.header_bytes())))
    fields.update(changes)
    return struct.pack(P.TABLE_HEADER_STRUCT, *(fields[k] for k in P.TABLE_HEADER_FIELDS))


@pytest.mark.parametrize("changes, expected", [
    ({"format": 2}, Status.BAD_HEADER),
    ({"samples": 1}, Status.BAD_HEADER),
    ({"samples": P.TABLE_SAMPLES_MAX + 1}, Status.BAD_HEADER),
    ({"step": 0}, Status.BAD_HEADER),
    ({"step": (4 << 24) // 2 + 1}, Status.BAD_HEADER),
    ({"step": -(-(4 << 24) // 65535) - 1}, Status.BAD_HEADER),
    ({"ramp_ticks": 0}, Status.BAD_HEADER),
    ({"ramp_ticks": P.TABLE_RAMP_MAX + 1}, Status.BAD_HEADER),
    ({"ch0_min_ticks": 999}, Status.BAD_LIMITS),
    ({"ch1_max_ticks": 5001}, Status.BAD_LIMITS),
    ({"ch0_home_ticks": 999, "ch0_min_ticks": 999}, Status.BAD_LIMITS),
    ({"ch1_home_ticks": 5000, "ch1_max_ticks": 4000}, Status.BAD_LIMITS),
    ({"ch0_min_ticks": 4000, "ch0_max_ticks": 3000, "ch0_home_ticks": 3500}, Status.BAD_LIMITS),
    ({"step": (4 << 24) // 2}, Status.OK),
    ({"step": -(-(4 << 24) // 65535)}, Status.OK),
])
def test_begin_validates_the_header(board, changes, expected):
    status, _ = board.call(Msg.BEGIN, table_crc32=0, header=header_with(**changes))
    assert status == expected


def test_a_sample_above_the_largest_pulse_is_refused(board):
    board.dev.upload(TABLE_A)
    bad = Table(TABLE_A.step, TABLE_A.ramp_ticks, TABLE_A.min_ticks, TABLE_A.max_ticks, TABLE_A.home_ticks,
                TABLE_A.ch0[:3] + (P.TABLE_SAMPLE_MAX + 1,), TABLE_A.ch1)
    upload_raw(board, bad)
    assert board.call(Msg.COMMIT)[0] == Status.BAD_SAMPLES
    assert board.status()["table_crc32"] == TABLE_A.crc32


def test_commit_while_playing_is_busy(board):
    board.dev.upload(TABLE_A)
    board.dev.start(0)
    upload_raw(board, TABLE_B)  # BEGIN and CHUNK are allowed while playing
    assert board.call(Msg.COMMIT)[0] == Status.BUSY
    assert board.status()["table_crc32"] == TABLE_A.crc32
    assert board.call(Msg.START, cycles=0)[0] == Status.BUSY
    board.dev.stop()
    board.dev.upload(TABLE_B)
    assert board.status()["table_crc32"] == TABLE_B.crc32
