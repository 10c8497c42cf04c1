"""Conformance, link layer: identify, counters, resynchronisation, CRC errors, duplicates, bad frames."""
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.messages import NAK
from snailctl.wire.defs import Msg, Status


def test_identify_reports_the_protocol_constants(board):
    info = board.dev.identify()
    assert info["magic"] == P.MAGIC and info["proto_version"] == P.VERSION
    assert info["table_capacity"] == P.TABLE_SAMPLES_MAX
    assert info["table_max_bytes"] == P.TABLE_HEADER_SIZE + 4 * P.TABLE_SAMPLES_MAX
    assert (info["tick_ns"], info["frame_us"], info["baud"]) == (P.TICK_NS, P.FRAME_US, P.BAUD)
    assert (info["chunk_data_max"], info["channels"]) == (P.CHUNK_DATA_MAX, P.TABLE_CHANNELS)


def test_power_up_state_is_idle_without_pulses(board):
    s = board.status()
    assert (s["state"], s["ch0_ticks"], s["ch1_ticks"], s["table_crc32"]) == (P.State.IDLE, 0, 0, 0)
    assert (s["crc_errors"], s["resyncs"], s["duplicates"]) == (0, 0, 0)


def test_frames_ok_counts_each_executed_frame(board):
    first = board.status()["frames_ok"]
    board.call(Msg.STOP)
    board.call(Msg.STATUS)
    assert board.status()["frames_ok"] == first + 3


def test_crc_error_is_nakked_and_counted(board):
    wire = bytearray(encode_frame(0x21, Msg.STATUS))
    wire[-2] ^= 0x01  # a bit of the CRC (COBS-encoded bytes stay non-zero)
    board.send(bytes(wire))
    (nak,) = board.frames()
    assert nak.crc_ok and nak.msg == NAK and nak.seq == 0x21 and nak.payload == bytes([Status.BAD_CRC])
    assert board.status()["crc_errors"] == 1


def test_resync_after_long_garbage(board):
    board.send(bytes(range(1, 200)))  # 199 bytes without a delimiter: one overlong frame
    status, fields = board.call(Msg.STATUS)
    assert status == Status.OK and fields["resyncs"] == 1 and fields["crc_errors"] == 0


def test_resync_after_short_garbage_and_bad_cobs(board):
    board.send(b"\x05\x01\x00")        # COBS code 5 with one byte: invalid encoding
    board.send(b"\x02\x09\x00")        # decodes to 1 byte: too short
    status, fields = board.call(Msg.STATUS)
    assert status == Status.OK and fields["resyncs"] == 2
    assert board.frames(timeout_s=0.05) == []  # garbage is never answered


def test_empty_frames_are_ignored(board):
    board.send(b"\x00" * 20)
    status, fields = board.call(Msg.STATUS)
    assert (fields["resyncs"], fields["crc_errors"]) == (0, 0)


def test_duplicate_is_answered_from_the_cache_and_not_executed(board):
    wire = encode_frame(0x33, Msg.STATUS)
    board.send(wire)
    (first,) = board.frames()
    board.sleep(0.1)
    board.send(wire)
    (second,) = board.frames()
    assert second == first  # the cached reply: its frames_ok did not move
    assert board.status()["duplicates"] == 1


def test_identify_is_never_a_duplicate(board):
    wire = encode_frame(0x34, Msg.IDENTIFY)
    board.send(wire)
    board.send(wire)
    assert len(board.frames(want=2)) == 2
    assert board.status()["duplicates"] == 0


def test_unknown_message_and_bad_lengths(board):
    assert board.raw(0x55).payload == bytes([Status.UNKNOWN_MSG])
    assert board.raw(Msg.STATUS, b"\x01").payload == bytes([Status.BAD_LENGTH])
    assert board.raw(Msg.START, b"\x01\x00").payload == bytes([Status.BAD_LENGTH])
    assert board.raw(Msg.BEGIN, bytes(10)).payload == bytes([Status.BAD_LENGTH])
    assert board.raw(Msg.CHUNK, b"\x00\x00").payload == bytes([Status.BAD_LENGTH])  # length before state
    assert board.status()["state"] == P.State.IDLE


def test_a_reply_fits_the_receive_buffer(board):
    board.send(encode_frame(0x35, Msg.STATUS))
    board.port.timeout = 0.3
    data = board.port.read(P.FRAME_WIRE_MAX + 1)
    assert len(data) <= P.FRAME_WIRE_MAX and data[-1] == 0
