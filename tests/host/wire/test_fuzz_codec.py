"""Property tests of snailctl.wire.codec's FrameDecoder on arbitrary bytes, against a reference decoder.

The reference reads PROTOCOL.md's framing rules a second way: split the stream at every 0x00,
drop segments of more than 62 bytes, COBS-decode the rest on its own, check CRC-16 with binascii.
"""
import binascii
import struct

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from snailctl.wire import defs as P
from snailctl.wire.codec import Frame, FrameDecoder, encode_frame

SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Streams rich in delimiters and in frame-like bytes, not only uniform noise.
frames = st.builds(encode_frame, st.integers(0, 255), st.integers(0, 255), st.binary(max_size=P.PAYLOAD_MAX))
pieces = st.one_of(st.binary(max_size=80), frames, st.just(b"\x00"),
                   frames.map(lambda w: w[:-1]),                                # cut short
                   st.tuples(frames, st.integers(1, 62), st.integers(1, 255)).map(
                       lambda t: t[0][:t[1]] + bytes([t[0][t[1]] ^ t[2] or 1]) + t[0][t[1] + 1:]
                       if t[1] < len(t[0]) - 1 else t[0]))                     # one byte changed
streams = st.lists(pieces, max_size=12).map(b"".join)


def crc16(data):
    return binascii.crc_hqx(bytes(data), 0xFFFF)


def ref_cobs_decode(enc):
    out, i = bytearray(), 0
    while i < len(enc):
        code = enc[i]
        if code == 0 or i + code > len(enc):
            return None
        out += enc[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(enc):
            out.append(0)
    return bytes(out)


def reference(stream):
    """(frames, crc_errors, resyncs) the firmware's receiver would produce for `stream`."""
    *complete, tail = stream.split(b"\x00")
    out, crc_errors, resyncs = [], 0, int(len(tail) > 62)
    for seg in complete:
        if not seg:
            continue
        if len(seg) > 62:
            resyncs += 1
            continue
        raw = ref_cobs_decode(seg)
        if raw is None or len(raw) < 4:
            resyncs += 1
            continue
        ok = crc16(raw[:-2]) == struct.unpack("<H", raw[-2:])[0]
        crc_errors += not ok
        out.append(Frame(raw[0], raw[1], raw[2:-2], ok))
    return out, crc_errors, resyncs


@SETTINGS
@given(streams, st.lists(st.integers(1, 70), max_size=20))
def test_decoder_matches_reference_however_the_bytes_arrive(stream, cuts):
    dec = FrameDecoder()
    got, i = [], 0
    for n in cuts + [len(stream)]:
        got += dec.feed(stream[i:i + n])  # never raises, whatever the bytes
        i += n
    want, crc_errors, resyncs = reference(stream)
    assert got == want
    assert (dec.frames, dec.crc_errors, dec.resyncs) == (len(want) - crc_errors, crc_errors, resyncs)


@SETTINGS
@given(st.binary(max_size=600))
def test_uniform_noise_never_yields_a_frame_with_a_wrong_crc(noise):
    for f in FrameDecoder().feed(noise):
        assert 0 <= f.seq <= 255 and 0 <= f.msg <= 255 and len(f.payload) <= P.PAYLOAD_MAX
        if f.crc_ok:
            assert noise.find(encode_frame(f.seq, f.msg, f.payload)[1:]) >= 0  # its exact bytes came in


@SETTINGS
@given(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=P.PAYLOAD_MAX))
def test_encode_frame_round_trips(seq, msg, payload):
    wire = encode_frame(seq, msg, payload)
    assert len(wire) <= P.FRAME_WIRE_MAX
    assert wire[0] == 0 and wire[-1] == 0 and 0 not in wire[1:-1]
    assert FrameDecoder().feed(wire) == [Frame(seq, msg, payload, True)]


@given(st.binary(min_size=P.PAYLOAD_MAX + 1, max_size=P.PAYLOAD_MAX + 40))
@settings(max_examples=20, deadline=None)
def test_encode_frame_refuses_a_payload_too_long(payload):
    with pytest.raises(ValueError):
        encode_frame(0, 1, payload)


@SETTINGS
@given(streams, st.integers(0, 255), st.integers(0, 255), st.binary(max_size=P.PAYLOAD_MAX))
def test_any_garbage_then_a_frame_yields_that_frame(garbage, seq, msg, payload):
    dec = FrameDecoder()
    dec.feed(garbage)
    got = dec.feed(encode_frame(seq, msg, payload))  # its leading 0x00 may end a garbage frame
    assert got[-1] == Frame(seq, msg, payload, True) and len(got) <= 2
    assert FrameDecoder().feed(garbage + encode_frame(seq, msg, payload))[-1] == got[-1]
