"""Frame codec of the snailfw link: CRC-16, COBS and the stream decoder (framing in protocol/PROTOCOL.md).

Both ends use it: the host client and the simulated device decode with the same FrameDecoder, whose
counters (resyncs, crc_errors) mirror the firmware's receiver.
"""
import binascii
import struct
import zlib
from dataclasses import dataclass

from snailctl.wire import defs as P

ENCODED_MAX = P.FRAME_WIRE_MAX - 2  # COBS bytes between the two delimiters
RAW_MIN = 4                         # seq, msg, crc16


def crc16(data, crc=0xFFFF):
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection): b'123456789' -> 0x29B1.
    The standard library's binascii.crc_hqx is this very CRC; the golden vectors check it."""
    return binascii.crc_hqx(bytes(data), crc)


def crc32(data):
    """CRC-32/ISO-HDLC, the table checksum (zlib's): b'123456789' -> 0xCBF43926."""
    return zlib.crc32(bytes(data)) & 0xFFFFFFFF


def cobs_encode(raw):
    """COBS-encode raw bytes: the result holds no 0x00 (delimiters not included)."""
    out = bytearray([0])
    code_at, code = 0, 1
    for byte in raw:
        if byte == 0:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
        else:
            out.append(byte)
            code += 1
            if code == 0xFF:
                out[code_at] = code
                code_at, code = len(out), 1
                out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(enc):
    """Decode COBS bytes (no delimiters); None if the encoding is invalid (a zero or a block past the end)."""
    out = bytearray()
    i, n = 0, len(enc)
    while i < n:
        code = enc[i]
        if code == 0 or i + code > n:
            return None
        block = enc[i + 1:i + code]
        if 0 in block:
            return None
        out += block
        i += code
        if code < 0xFF and i < n:
            out.append(0)
    return bytes(out)


def encode_frame(seq, msg, payload=b""):
    """The wire bytes of one frame: 00 | COBS(seq msg payload crc16-LE) | 00."""
    body = bytes([seq & 0xFF, msg & 0xFF]) + bytes(payload)
    if len(body) + 2 > P.RAW_MAX:
        raise ValueError(f"a frame carries at most {P.PAYLOAD_MAX} payload bytes, not {len(payload)}")
    raw = body + struct.pack("<H", crc16(body))
    return b"\x00" + cobs_encode(raw) + b"\x00"


@dataclass(frozen=True)
class Frame:
    """One decoded frame; crc_ok False means it decoded but failed its CRC-16 (answer it with a NAK)."""

    seq: int
    msg: int
    payload: bytes
    crc_ok: bool


class FrameDecoder:
    """Byte-stream receiver with the firmware's rules: frames end at 0x00, at most 62 COBS bytes.

    Counters: `frames` (decoded with a good CRC), `crc_errors` (decoded, bad CRC), `resyncs`
    (dropped: more than 62 bytes without a delimiter, invalid COBS, or fewer than 4 bytes decoded).
    Empty frames (two delimiters in a row) are ignored and counted nowhere.
    """

    def __init__(self):
        self._buf = bytearray()
        self._discarding = False
        self.frames = 0
        self.crc_errors = 0
        self.resyncs = 0

    def reset(self):
        """Forget a partly received frame (the counters stay)."""
        self._buf.clear()
        self._discarding = False

    def feed(self, data):
        """Take received bytes; return the frames they completed, bad-CRC ones included, in order."""
        out = []
        for byte in data:
            if byte == P.DELIMITER:
                if not self._discarding and self._buf:
                    frame = self._finish(bytes(self._buf))
                    if frame is not None:
                        out.append(frame)
                self._buf.clear()
                self._discarding = False
            elif not self._discarding:
                if len(self._buf) == ENCODED_MAX:
                    self.resyncs += 1
                    self._buf.clear()
                    self._discarding = True
                else:
                    self._buf.append(byte)
        return out

    def _finish(self, enc):
        raw = cobs_decode(enc)
        if raw is None or len(raw) < RAW_MIN:
            self.resyncs += 1
            return None
        body, (crc,) = raw[:-2], struct.unpack("<H", raw[-2:])
        ok = crc16(body) == crc
        if ok:
            self.frames += 1
        else:
            self.crc_errors += 1
        return Frame(body[0], body[1], bytes(body[2:]), ok)
