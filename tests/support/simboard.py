"""Test helpers for snailsim://: talk to a simulated board frame by frame, and see every one a test opened."""
import contextlib

import serial

from snailctl.board import ports  # noqa: F401  (registers the snailsim:// handler)
from snailctl.urlhandler import protocol_snailsim
from snailctl.wire import defs as P
from snailctl.wire import messages
from snailctl.wire.codec import FrameDecoder, encode_frame


def open_sim(options="", boot=True):
    """An open snailsim:// port, past its boot delay unless boot=False."""
    url = "snailsim://" + (f"?{options}" if options else "")
    port = serial.serial_for_url(url, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    if boot:
        port.sleep(0.5)
    return port


class Raw:
    """Frame-level access to a simulated board: send(seq, msg, payload) -> the reply frames."""

    def __init__(self, port):
        self.port = port
        self.decoder = FrameDecoder()

    def send_wire(self, wire):
        self.port.write(wire)
        out = []
        while True:
            data = self.port.read(256)
            if not data:
                return out
            out += self.decoder.feed(data)

    def send(self, seq, msg, payload=b""):
        return self.send_wire(encode_frame(seq, msg, payload))

    def ask(self, seq, msg, **fields):
        """(status, reply fields) of one request that must get exactly one reply."""
        (frame,) = self.send(seq, msg, messages.pack_request(msg, **fields))
        assert frame.crc_ok and frame.seq == seq and frame.msg == messages.reply_msg(msg)
        return messages.unpack_reply(msg, frame.payload)


@contextlib.contextmanager
def recording_opens(monkeypatch):
    """Yield a callable returning every snailsim:// port opened meanwhile (open or closed since)."""
    opened = []
    original = protocol_snailsim.Serial.open

    def open_and_record(self):
        original(self)
        opened.append(self)

    monkeypatch.setattr(protocol_snailsim.Serial, "open", open_and_record)
    yield lambda: list(opened)
