"""The simulated device's link layer: frames in, one reply frame out, with the firmware's counters.

A frame with a bad CRC gets a NAK; a valid frame with the (seq, msg) of the last executed one is a
duplicate, answered from the reply cache without executing it; IDENTIFY is never a duplicate and
forgets the cache. Counters wrap at 65536 when reported (STATUS does the wrapping). A request
that hangs the device (TEST_HANG with test hooks) gets no reply and sets `hung`.
"""
from snailctl.wire import messages
from snailctl.wire.codec import FrameDecoder, encode_frame
from snailctl.wire.defs import Msg
from snailctl.simboard.device import HANG, Dispatcher


class Link:
    """Receives bytes, returns the reply bytes to send; owns the dispatcher and the reply cache."""

    def __init__(self, player, build_id=0, eeprom=None, test_hooks=False, imu_found=False):
        self.decoder = FrameDecoder()
        self.dispatcher = Dispatcher(player, self, build_id, eeprom, test_hooks, imu_found)
        self.hung = False
        self.frames_ok = 0
        self.duplicates = 0
        self._cache = None  # (seq, msg, reply wire bytes) of the last executed frame

    @property
    def crc_errors(self):
        return self.decoder.crc_errors

    @property
    def resyncs(self):
        return self.decoder.resyncs

    def receive(self, data):
        """Feed received bytes; return the wire bytes of the replies they call for."""
        out = bytearray()
        for frame in self.decoder.feed(data):
            if not self.hung:
                out += self._answer(frame)
        return bytes(out)

    def _answer(self, frame):
        if not frame.crc_ok:
            return encode_frame(frame.seq, messages.NAK, messages.nak_payload())
        cache = self._cache
        if frame.msg != Msg.IDENTIFY and cache and cache[:2] == (frame.seq, frame.msg):
            self.duplicates += 1
            return cache[2]
        self.frames_ok += 1
        status, values = self.dispatcher.handle(frame.msg, frame.payload)
        if status is HANG:
            self.hung = True
            return b""
        try:
            payload = messages.pack_reply(frame.msg, status, **values)
        except ValueError:
            payload = bytes([int(status)])  # a message this device does not know: status alone
        wire = encode_frame(frame.seq, messages.reply_msg(frame.msg), payload)
        self._cache = None if frame.msg == Msg.IDENTIFY else (frame.seq, frame.msg, wire)
        return wire
