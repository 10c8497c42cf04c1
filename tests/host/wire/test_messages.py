"""Tests for snailctl.wire.messages: payloads follow the generated FIELDS table, for every message."""
import struct

import pytest

from snailctl.wire import messages
from snailctl.wire import defs as P
from snailctl.wire.defs import FIELDS, Msg, Status

from tests.support.vectors import records

SAMPLE = {"u8": 0xA5, "u16": 0xBEEF, "u32": 0x12345678, "i16": -0x1234, "i32": -0x12345678}


def _values(fields, rest=b"\x01\x02\x03"):
    return {name: (bytes(range(1, size + 1)) if size else rest) if kind == "bytes" else SAMPLE[kind]
            for name, kind, size, _ in fields}


@pytest.mark.parametrize("msg", list(Msg))
def test_request_round_trip(msg):
    fields = FIELDS[msg][0]
    values = _values(fields)
    payload = messages.pack_request(msg, **values)
    assert messages.unpack_request(msg, payload) == values
    variable = any(size is None for _, _, size, _ in fields)
    assert len(payload) == messages.fixed_size(fields) + (3 if variable else 0)


@pytest.mark.parametrize("msg", list(Msg))
def test_reply_round_trip_ok_and_error(msg):
    fields = FIELDS[msg][1]
    values = _values(fields)
    payload = messages.pack_reply(msg, Status.OK, **values)
    assert payload[0] == Status.OK
    assert messages.unpack_reply(msg, payload) == (Status.OK, values)
    always = {f[0] for f in fields if f[3]}
    err = messages.pack_reply(msg, Status.BUSY, **values)
    assert messages.unpack_reply(msg, err) == (Status.BUSY, {k: v for k, v in values.items() if k in always})


def test_layout_is_little_endian_in_field_order():
    payload = messages.pack_request(Msg.BEGIN, table_crc32=0x11223344, header=bytes(range(20)))
    assert payload == struct.pack("<I", 0x11223344) + bytes(range(20))
    status = messages.pack_reply(Msg.STATUS, Status.OK, **_values(FIELDS[Msg.STATUS][1]))
    assert len(status) == 1 + 37   # state .. boot (30 bytes), imu, slip_events, slip_um
    assert messages.pack_reply(Msg.COMMIT, Status.CRC_MISMATCH, table_crc32=7) == b"\x09\x07\x00\x00\x00"


def test_bad_lengths_are_refused():
    with pytest.raises(messages.BadLength):
        messages.unpack_request(Msg.START, b"\x01\x00\x00")
    with pytest.raises(messages.BadLength):
        messages.unpack_request(Msg.STOP, b"\x00")
    with pytest.raises(messages.BadLength):
        messages.unpack_request(Msg.CHUNK, b"\x00")
    assert messages.unpack_request(Msg.CHUNK, b"\x02\x00") == {"index": 2, "data": b""}
    with pytest.raises(messages.BadLength):
        messages.unpack_reply(Msg.IDENTIFY, b"\x00" + bytes(22))
    with pytest.raises(messages.BadLength):
        messages.unpack_reply(Msg.STOP, b"")
    with pytest.raises(ValueError):
        messages.unpack_reply(Msg.STOP, b"\xee")  # no such status


def test_unread_requests_get_their_status_alone():
    assert messages.pack_reply(Msg.COMMIT, Status.BAD_LENGTH, table_crc32=7) == bytes([Status.BAD_LENGTH])
    assert messages.unpack_reply(Msg.COMMIT, bytes([Status.UNKNOWN_MSG])) == (Status.UNKNOWN_MSG, {})
    assert messages.unpack_reply(Msg.COMMIT, b"\x06\x00\x00\x00\x00") == (Status.NO_UPLOAD, {"table_crc32": 0})


def test_reply_ids_and_nak():
    assert messages.reply_msg(Msg.IDENTIFY) == 0x81
    assert messages.NAK == 0xFF
    assert messages.nak_payload() == bytes([Status.BAD_CRC])


def test_frames_vec_has_a_request_and_reply_of_every_message():
    frames = {r["name"]: r for _, r in records("frames.vec", "frame")}
    for msg in Msg:
        name = msg.name.lower()
        if msg == Msg.TEST_HANG:  # a test build hangs on it without a reply; other builds refuse it
            req, rep = frames["test_hang_request"], frames["test_hang_reply_unknown"]
            assert req["seq"] == rep["seq"] and bytes.fromhex(rep["payload"]) == bytes([Status.UNKNOWN_MSG])
            continue
        req, rep = frames[f"{name}_request"], frames[f"{name}_reply"]
        assert int(req["msg"]) == msg and int(rep["msg"]) == msg | P.REPLY_FLAG
        assert req["seq"] == rep["seq"]
        messages.unpack_request(msg, bytes.fromhex(req["payload"]))
        status, _ = messages.unpack_reply(msg, bytes.fromhex(rep["payload"]))
        assert status == Status.OK
    assert int(frames["nak"]["msg"]) == 0xFF and frames["nak"]["payload"] == "01"
    _, ident = messages.unpack_reply(Msg.IDENTIFY, bytes.fromhex(frames["identify_reply"]["payload"]))
    assert ident["magic"] == P.MAGIC and ident["proto_version"] == P.VERSION
    begin = messages.unpack_request(Msg.BEGIN, bytes.fromhex(frames["begin_request"]["payload"]))
    assert begin["header"][:2] == bytes([P.TABLE_FORMAT, P.TABLE_SAMPLES_MAX])


def test_save_may_leave_its_feedback_byte_off_and_unpacks_without_it():
    """SAVE's optional last field (OPTIONAL): 5 bytes without it (as hosts before it send), 6 with it; a 5-byte
    payload unpacks without the field, and 4 or 7 bytes are refused."""
    short = messages.pack_request(Msg.SAVE, autorun=1, cycles=7)
    full = messages.pack_request(Msg.SAVE, autorun=1, cycles=7, feedback=1)
    assert short == b"\x01\x07\x00\x00\x00" and full == short + b"\x01"
    assert messages.unpack_request(Msg.SAVE, short) == {"autorun": 1, "cycles": 7}
    assert messages.unpack_request(Msg.SAVE, full) == {"autorun": 1, "cycles": 7, "feedback": 1}
    for bad in (short[:4], full + b"\x00"):
        with pytest.raises(messages.BadLength):
            messages.unpack_request(Msg.SAVE, bad)
