"""The two devices the conformance suite holds to one behaviour: snailsim:// and snailfw in simavr."""
import pathlib

import pytest
import serial

from snailctl import ports  # noqa: F401  (registers the snailctl URL handlers with pyserial)
from snailctl import protocol_defs as P
from snailctl.client import Device
from snailctl.codec import FrameDecoder, encode_frame
from snailctl.messages import pack_request, unpack_reply

ROOT = pathlib.Path(__file__).resolve().parents[2]
ELF = ROOT / "build" / "firmware" / "snailfw.elf"
HARNESS = ROOT / "build" / "emulator" / "avrsim"
URLS = {"snailsim": "snailsim://", "avrsim": f"avrsim://{ELF}"}


class Board:
    """An open device with raw-frame access, for tests that must see exactly what crosses the link."""

    def __init__(self, kind, port):
        self.kind = kind
        self.port = port
        self.dev = Device(port)
        self.info = self.dev.connect()
        self.decoder = FrameDecoder()
        self.seq = 0x40
        self._mark = 0

    def next_seq(self):
        self.seq = (self.seq + 1) & 0xFF
        return self.seq

    def send(self, data):
        self.port.write(data)

    def frames(self, want=1, timeout_s=0.3):
        """The frames the device sends within timeout_s of device time (stops early at `want`)."""
        out, waited = [], 0.0
        self.port.timeout = 0.02
        while len(out) < want and waited < timeout_s:
            data = self.port.read(256)
            if not data:
                waited += 0.02
            out += self.decoder.feed(data)
        return out

    def raw(self, msg, payload=b"", seq=None):
        """Send one frame; its single reply frame (asserts exactly one arrives)."""
        seq = self.next_seq() if seq is None else seq
        self.send(encode_frame(seq, msg, payload))
        replies = self.frames()
        assert len(replies) == 1, f"{self.kind}: expected one reply to msg {msg}, got {replies}"
        return replies[0]

    def call(self, msg, **fields):
        """(status, fields) of one request sent as a raw frame."""
        reply = self.raw(msg, pack_request(msg, **fields))
        assert reply.crc_ok and reply.msg == msg | P.REPLY_FLAG
        return unpack_reply(msg, reply.payload)

    def status(self):
        return self.dev.status()

    def sleep(self, seconds):
        self.port.sleep(seconds)

    def mark_pulses(self, start_follows=False):
        """Forget the pulses seen so far (snailsim forgets them itself at each START)."""
        if self.kind == "avrsim":
            self.port.clear_pulses()
        else:
            self._mark = 0 if start_follows else len(self.port.pulses())

    def pulses(self):
        """[(ch0, ch1)] ticks of each frame: since the last START (snailsim) or since mark_pulses() (avrsim,
        measured on the pins and rounded to 0.5 us ticks)."""
        if self.kind == "avrsim":
            return [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in self.port.pulses()]
        return [tuple(int(x) for x in row) for row in self.port.pulses()[self._mark:]]


def align(measured, predicted, held=None, max_lag=3):
    """The lag L with measured[i + L] == predicted[i] for every predicted frame (frames after START).

    L = -1 on the emulator from IDLE: simavr applies an OCR write at once, one frame earlier than the
    hardware, so the frame in which the outputs switch on shows no pulse and the next one already
    shows the second setpoint. L >= 0: frames of the previous (held) pulses precede START's first."""
    predicted = [tuple(int(x) for x in p) for p in predicted]
    measured = [tuple(p) for p in measured]
    for lag in range(-1, max_lag + 1):
        skip = max(0, -lag)
        if measured[lag + skip:lag + len(predicted)] == predicted[skip:] and len(measured) >= lag + len(predicted):
            assert all(p == tuple(held or (0, 0)) for p in measured[:max(lag, 0)]), measured[:lag]
            return lag
    first_bad = next((i for i, (m, p) in enumerate(zip(measured, predicted)) if m != p), None)
    raise AssertionError(f"pulses differ from the prediction (first at frame {first_bad}): "
                         f"measured {measured[:6]}..., predicted {predicted[:6]}...")


def open_board(kind, eeprom=None):
    """The open port of a fresh (just powered-up) device; `eeprom`: its EEPROM image file."""
    if kind == "avrsim":
        assert ELF.exists(), f"{ELF} is missing: run `make firmware`"
        assert HARNESS.exists(), f"{HARNESS} is missing: run `make harness`"
    url = URLS[kind] + (f"?eeprom={eeprom}" if eeprom else "")
    return serial.serial_for_url(url, baudrate=P.BAUD, timeout=0.2)


@pytest.fixture(params=["snailsim", "avrsim"])
def board(request):
    port = open_board(request.param)
    try:
        yield Board(request.param, port)
    finally:
        port.close()
