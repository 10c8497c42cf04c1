"""A seeded fault injector between the host and a device: it damages, loses or reorders frames on their
way to the device and flips bytes on their way back, and counts what it did, so tests can hold the
device's counters to it."""
import random


def _cobs_span(frame):
    """Indices of a frame's COBS bytes (between its two delimiters)."""
    return range(1, len(frame) - 1)


def garbage(frame, rng):
    """Random bytes (zeros included) before the frame."""
    return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 90))) + frame


def flip(frame, rng):
    """One bit flipped in one COBS byte."""
    out = bytearray(frame)
    i = rng.choice(_cobs_span(frame))
    out[i] ^= 1 << rng.randrange(8)
    return bytes(out)


def drop(frame, rng):
    """One COBS byte left out."""
    i = rng.choice(_cobs_span(frame))
    return frame[:i] + frame[i + 1:]


def duplicate(frame, rng):
    """The frame sent twice."""
    return frame + frame


def truncate(frame, rng):
    """The frame cut short: the next frame's leading delimiter ends it."""
    return frame[:rng.randrange(2, len(frame) - 1)]


def lose(frame, rng):
    """The whole frame lost."""
    return b""


REORDER = object()   # the frame is held back and sent after the next one (FaultyLink does it)

KINDS = {"garbage": garbage, "flip": flip, "drop": drop, "duplicate": duplicate, "truncate": truncate,
         "lose": lose, "reorder": REORDER}


class FaultyLink:
    """Wraps an open port. Each frame the host writes is damaged by `kind` with probability `p`;
    each byte the device sends is flipped with probability `p_back`. `damaged` counts damaged
    frames, `damaged_back` damaged reply bytes."""

    _OWN = {"port", "rng", "kind", "p", "p_back", "damaged", "damaged_back", "enabled", "held"}

    def __init__(self, port, seed, kind=None, p=0.0, p_back=0.0):
        self.port = port
        self.rng = random.Random(seed)
        self.kind = KINDS[kind] if kind else None
        self.p = p
        self.p_back = p_back
        self.damaged = 0
        self.damaged_back = 0
        self.enabled = True
        self.held = None      # a frame held back by "reorder"

    def write(self, data):
        n = len(data)
        if self.enabled and self.kind and self.held is None and self.rng.random() < self.p:
            self.damaged += 1
            if self.kind is REORDER:
                self.held = bytes(data)
                return n
            data = self.kind(bytes(data), self.rng)
        self.port.write(data)
        if self.held is not None:
            self.port.write(self.held)
            self.held = None
        return n

    def read(self, size=1):
        data = bytearray(self.port.read(size))
        if self.enabled and self.p_back:
            for i in range(len(data)):
                if self.rng.random() < self.p_back:
                    data[i] ^= 1 << self.rng.randrange(8)
                    self.damaged_back += 1
        return bytes(data)

    def __getattr__(self, name):
        return getattr(self.port, name)

    def __setattr__(self, name, value):
        if name in self._OWN:
            object.__setattr__(self, name, value)
        else:
            setattr(self.port, name, value)
