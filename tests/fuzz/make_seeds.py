"""Writes the seed corpus of the fuzz_device target from the golden vectors (protocol/vectors/).

Seeds speak the input grammar described at the top of tests/fuzz/fuzz_device.cpp: wire records
and byte streams of frames.vec as RAW bytes, and each table of tables.vec uploaded both as the
exact UART bytes (encode_frame) and as an UPLOAD op, then STARTed, ticked and STOPped.
Run: .venv/bin/python tests/fuzz/make_seeds.py [OUT_DIR]   (default tests/fuzz/corpus)
"""
import struct
import sys
from pathlib import Path

from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Msg
from snailctl.wire.table import Table

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "protocol" / "vectors"
RAW, FRAME, TICK, UPLOAD, CMD = 0x00, 0x20, 0x40, 0x60, 0x80
WINDOW = 0xA4
POWER, POWER_WATCHDOG, CUT, POKE = 0xA0, 0xA1, 0xA2, 0xA3
IDENTIFY, COMMIT, START_K, STOP, STATUS, START_ENDLESS, RESEND, START_U32 = range(8)
VALID_HEADER, CAP_SAMPLES = 8, 16


def records(name):
    """[(kind, {key: value})] of a .vec file."""
    out = []
    for line in (VECTORS / name).read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            head, *pairs = line.split()
            out.append((head, dict(p.split("=", 1) for p in pairs)))
    return out


def raw(data):
    """RAW ops feeding `data` to the UART as it is."""
    out = bytearray()
    for i in range(0, len(data), 255):
        part = data[i:i + 255]
        out += bytes([RAW, len(part)]) + part
    return bytes(out)


def ticks(frames):
    """TICK ops for exactly `frames` player frames."""
    out = bytearray()
    for index, scale in ((3, 64), (2, 16), (1, 4), (0, 1)):
        while frames >= scale:
            k = min(frames // scale, 256)
            out += bytes([TICK | index, k - 1])
            frames -= k * scale
    return bytes(out)


def cmd(which, arg=b""):
    return bytes([CMD | which]) + arg


class Session:
    """Wire frames with consecutive seqs, as a host would send them."""

    def __init__(self, seq=0):
        self.seq = seq

    def frame(self, msg, payload=b""):
        wire = encode_frame(self.seq, msg, payload)
        self.seq = (self.seq + 1) & 0xFF
        return raw(wire)

    def upload(self, table, crc=None):
        out = self.frame(Msg.BEGIN, struct.pack("<I", table.crc32 if crc is None else crc) + table.header_bytes())
        for index, data in enumerate(table.chunks()):
            out += self.frame(Msg.CHUNK, struct.pack("<H", index) + data)
        return out + self.frame(Msg.COMMIT)


def cycle_frames(table):
    return -(-table.wrap // table.step)


def seeds():
    out = {}
    for kind, f in records("frames.vec"):
        if kind in ("frame", "stream"):
            out[f"{kind}-{f['name']}"] = raw(bytes.fromhex(f["wire"]))
    tables = {f["name"]: Table.from_bytes(bytes.fromhex(f["bytes"]))
              for kind, f in records("tables.vec") if kind == "table"}
    for name, t in tables.items():
        s = Session()
        n = min(cycle_frames(t), 3000) + 60
        out[f"run-{name}"] = (s.upload(t) + s.frame(Msg.START, struct.pack("<I", 1)) + ticks(n)
                              + s.frame(Msg.STATUS) + s.frame(Msg.STOP) + s.frame(Msg.STATUS))
        out[f"upload-op-{name}"] = (bytes([UPLOAD]) + t.to_bytes() + cmd(START_ENDLESS) + ticks(200)
                                    + cmd(STOP) + cmd(STATUS))
    a, b = tables["cosine_line_t10_half"], tables["clamp_n4"]
    s = Session(250)  # seqs wrap past 255
    out["busy-commit-then-swap"] = (s.upload(a) + s.frame(Msg.START, bytes(4)) + ticks(100) + s.upload(b)
                                    + s.frame(Msg.STOP) + s.frame(Msg.COMMIT) + s.upload(b)
                                    + s.frame(Msg.START, struct.pack("<I", 2)) + ticks(400) + s.frame(Msg.STATUS))
    s = Session()
    out["bad-crc-upload-keeps-table"] = (s.upload(a) + s.upload(b, crc=b.crc32 ^ 1) + s.frame(Msg.START, bytes(4))
                                         + ticks(50) + s.frame(Msg.STATUS))
    s = Session()
    retry = s.frame(Msg.CHUNK, struct.pack("<H", 0) + b.chunks()[0])
    out["duplicates-and-naks"] = (s.frame(Msg.IDENTIFY) + s.frame(Msg.BEGIN, struct.pack("<I", b.crc32) + b.header_bytes())
                                  + retry + retry + cmd(RESEND) + raw(b"\x00\x05\xff\x07\x07\x6e\x00")
                                  + s.frame(Msg.COMMIT) + cmd(STATUS) + cmd(START_K, b"\x03") + ticks(5000))
    out["ops-valid-upload"] = (bytes([UPLOAD | VALID_HEADER | CAP_SAMPLES]) + bytes(range(20)) + bytes(range(255)) * 2
                               + cmd(START_U32, b"\x02\x00\x00\x00") + bytes([TICK | 3, 20]) + cmd(STATUS))
    out["ops-frames"] = (bytes([FRAME, 9, Msg.STATUS, 0, FRAME | 2, 9, Msg.STATUS, 0, FRAME | 1, 10, 0x7F, 3, 1, 2, 3])
                         + bytes([0xA5, 0xFF, 0xC0]) + raw(b"\x55" * 70) + bytes([FRAME, 11, Msg.IDENTIFY, 0]))
    # The start-ramp hole: hold far outside a narrow table's limits, commit it, START (HELD_OUTSIDE),
    # RELEASE, START again from home.
    wide = tables["big_ramp"]
    narrow = Table(step=b.step, ramp_ticks=5, min_ticks=(2900, 2900), max_ticks=(3100, 3100),
                   home_ticks=(3000, 3000), ch0=b.ch0, ch1=b.ch1)
    s = Session()
    out["held-outside-then-release"] = (s.upload(wide) + s.frame(Msg.START, bytes(4)) + ticks(120)
                                        + s.frame(Msg.STOP) + s.upload(narrow) + s.frame(Msg.START, bytes(4))
                                        + ticks(500) + s.frame(Msg.STATUS) + s.frame(Msg.RELEASE) + ticks(3)
                                        + s.frame(Msg.START, bytes(4)) + ticks(500) + s.frame(Msg.STATUS))
    # Live changes: a new step and a slewed delay while it runs, one set at once in HOLD, one refused.
    s = Session()
    live = lambda step, delay, slew: s.frame(Msg.LIVE, struct.pack("<III", step, delay, slew))  # noqa: E731
    out["live-while-running"] = (s.upload(a) + s.frame(Msg.START, bytes(4)) + ticks(200)
                                 + live(a.step * 2, a.wrap // 3, a.step) + ticks(300) + s.frame(Msg.LIVE_STATUS)
                                 + live(a.step, a.wrap - 1, 1 << 20) + ticks(50) + s.frame(Msg.STOP)
                                 + live(a.step, a.wrap // 2, 7) + s.frame(Msg.LIVE_STATUS)
                                 + live(0, a.wrap, 0) + s.frame(Msg.START, struct.pack("<I", 1)) + ticks(1200)
                                 + s.frame(Msg.STATUS) + s.upload(b) + s.frame(Msg.LIVE_STATUS))
    # The windowed upload with every fate in the window: delivered, lost, duplicated, held back.
    w = tables["cosine_line_t10_half"].to_bytes()
    out["window-faults"] = (bytes([WINDOW]) + w + bytes([0, 1, 2, 3, 0, 0, 3, 1] * 8) + cmd(START_ENDLESS)
                            + ticks(300) + cmd(STATUS))
    s = Session()
    save = s.upload(a) + s.frame(Msg.SAVE, struct.pack("<BI", 1, 1)) + s.frame(Msg.STATUS)
    out["save-autorun-reboot"] = save + bytes([POWER]) + ticks(900) + s.frame(Msg.STATUS)
    out["save-forget-watchdog"] = (save + s.frame(Msg.FORGET) + bytes([POWER_WATCHDOG]) + s.frame(Msg.STATUS)
                                   + s.frame(Msg.SAVE, struct.pack("<BI", 2, 0)))
    out["save-then-poke-boot"] = save + bytes([POKE, 40, 0, 0x10, POWER]) + s.frame(Msg.STATUS)
    for k in (0, 1, 300, 1000):  # the power fails while the second table is being saved
        out[f"save-power-cut-{k}"] = (save + bytes([CUT]) + struct.pack("<H", k) + s.upload(b)
                                      + s.frame(Msg.SAVE, struct.pack("<BI", 0, 0)) + s.frame(Msg.STATUS))
    return out


def main(argv):
    dest = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parent / "corpus"
    dest.mkdir(parents=True, exist_ok=True)
    for name, data in sorted(seeds().items()):
        assert len(data) <= 4096, (name, len(data))
        (dest / f"seed-{name}").write_bytes(data)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
