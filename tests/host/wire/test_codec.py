"""Tests for snailctl.wire.codec: CRCs, COBS, frames and the stream decoder, against frames.vec too."""
import pytest
from hypothesis import given, strategies as st

from snailctl.wire import codec
from snailctl.wire.codec import Frame, FrameDecoder, cobs_decode, cobs_encode, encode_frame
from snailctl.wire import defs as P

from tests.support.vectors import records


def test_crc_check_values():
    assert codec.crc16(b"123456789") == 0x29B1
    assert codec.crc16(b"") == 0xFFFF
    assert codec.crc32(b"123456789") == 0xCBF43926


@pytest.mark.parametrize("raw,enc", [
    (b"", b"\x01"), (b"\x00", b"\x01\x01"), (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"), (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
    (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255)) + b"\x01"),
])
def test_cobs_known_encodings(raw, enc):
    assert cobs_encode(raw) == enc
    assert cobs_decode(enc) == raw


@given(st.binary(max_size=300))
def test_cobs_round_trip_has_no_zero(raw):
    enc = cobs_encode(raw)
    assert 0 not in enc
    assert len(enc) <= len(raw) + 1 + len(raw) // 254
    assert cobs_decode(enc) == raw


@pytest.mark.parametrize("enc", [b"\x05\x11\x22", b"\x00", b"\x03\x11\x00", b"\xde\xad\xbe\xef"])
def test_cobs_rejects_invalid(enc):
    assert cobs_decode(enc) is None


def test_frame_layout_and_limits():
    wire = encode_frame(7, 0x05, b"\x01\x00\x00\x00")
    raw = cobs_decode(wire[1:-1])
    assert wire[0] == 0 and wire[-1] == 0 and 0 not in wire[1:-1]
    assert raw[:2] == b"\x07\x05" and raw[2:6] == b"\x01\x00\x00\x00"
    assert int.from_bytes(raw[6:], "little") == codec.crc16(raw[:6])
    assert len(encode_frame(0, 3, bytes(P.PAYLOAD_MAX))) == P.FRAME_WIRE_MAX
    with pytest.raises(ValueError):
        encode_frame(0, 3, bytes(P.PAYLOAD_MAX + 1))


@given(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=P.PAYLOAD_MAX), st.integers(1, 9))
def test_decoder_round_trip_in_any_split(seq, msg, payload, step):
    wire = encode_frame(seq, msg, payload) * 2
    dec = FrameDecoder()
    got = []
    for i in range(0, len(wire), step):
        got += dec.feed(wire[i:i + step])
    assert got == [Frame(seq, msg, payload, True)] * 2
    assert (dec.frames, dec.crc_errors, dec.resyncs) == (2, 0, 0)


def test_decoder_counts_like_the_firmware():
    dec = FrameDecoder()
    good = encode_frame(1, 7)
    assert dec.feed(b"\x00\x00\x00") == []                        # empty frames: nothing counted
    assert dec.feed(b"\x00" + b"\x55" * 63 + b"\x00" + good) == [Frame(1, 7, b"", True)]
    assert dec.resyncs == 1                                      # 63 bytes without a delimiter
    assert dec.feed(b"\x00" + b"\x55" * 62 + b"\x00") == []      # 62 bytes: a frame, bad COBS
    assert dec.resyncs == 2
    assert dec.feed(b"\x00\x03\x01\x02\x00") == [] and dec.resyncs == 3   # decodes to 2 bytes: too short
    bad = bytearray(good)
    bad[2] ^= 0x10
    (frame,) = dec.feed(bytes(bad))
    assert not frame.crc_ok and frame.seq == bad[2] and dec.crc_errors == 1
    assert (dec.frames, dec.resyncs) == (1, 3)


def test_frames_vec_checks_match_the_codec():
    for _, r in records("frames.vec", "crc16"):
        assert codec.crc16(bytes.fromhex(r["data"])) == int(r["value"], 16)
    for _, r in records("frames.vec", "crc32"):
        assert codec.crc32(bytes.fromhex(r["data"])) == int(r["value"], 16)
    cobs = records("frames.vec", "cobs")
    assert len(cobs) >= 5
    for _, r in cobs:
        raw, enc = bytes.fromhex(r["raw"]), bytes.fromhex(r["enc"])
        assert cobs_encode(raw) == enc and cobs_decode(enc) == raw


def test_frames_vec_frames_and_streams_decode():
    frames = {r["name"]: r for _, r in records("frames.vec", "frame")}
    for name, r in frames.items():
        wire = bytes.fromhex(r["wire"])
        assert len(wire) <= P.FRAME_WIRE_MAX, name
        assert encode_frame(int(r["seq"]), int(r["msg"]), bytes.fromhex(r["payload"])) == wire, name
    streams = records("frames.vec", "stream")
    assert {r["name"] for _, r in streams} >= {
        "garbage_then_frame", "corrupt_then_good", "overlong_then_good", "back_to_back"}
    for _, r in streams:
        dec = FrameDecoder()
        got = [f for f in dec.feed(bytes.fromhex(r["wire"])) if f.crc_ok]
        want = [frames[n] for n in r["frames"].split(",")]
        assert [(f.seq, f.msg, f.payload.hex()) for f in got] == [
            (int(w["seq"]), int(w["msg"]), w["payload"]) for w in want], r["name"]
        assert (dec.crc_errors, dec.resyncs) == (int(r["crc_errors"]), int(r["resyncs"])), r["name"]
