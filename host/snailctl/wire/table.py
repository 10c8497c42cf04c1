"""The firmware's waveform table: its fields, its bytes and its CRC-32 (layout in protocol/PROTOCOL.md)."""
import struct
import zlib
from dataclasses import dataclass

from snailctl.wire import defs as P
from snailctl.wire.defs import Status


@dataclass(frozen=True)
class Table:
    """One two-channel table: header fields plus N samples per channel in 1/8 tick."""

    step: int
    ramp_ticks: int
    min_ticks: tuple
    max_ticks: tuple
    home_ticks: tuple
    ch0: tuple
    ch1: tuple

    @property
    def samples(self):
        return len(self.ch0)

    @property
    def wrap(self):
        """The phase accumulator's range: one cycle is wrap / step frames."""
        return self.samples << P.TABLE_PHASE_FRAC_BITS

    @property
    def cycle_frames(self):
        return self.wrap / self.step

    def header_bytes(self):
        return struct.pack(
            P.TABLE_HEADER_STRUCT, P.TABLE_FORMAT, self.samples, self.step, self.ramp_ticks,
            self.min_ticks[0], self.max_ticks[0], self.home_ticks[0],
            self.min_ticks[1], self.max_ticks[1], self.home_ticks[1])

    def body_bytes(self):
        return struct.pack(f"<{2 * self.samples}H", *self.ch0, *self.ch1)

    def to_bytes(self):
        return self.header_bytes() + self.body_bytes()

    @property
    def crc32(self):
        return zlib.crc32(self.to_bytes()) & 0xFFFFFFFF

    def chunks(self):
        """The body cut into CHUNK payload data, chunk_data_max bytes each but the last."""
        body = self.body_bytes()
        n = P.CHUNK_DATA_MAX
        return [body[i:i + n] for i in range(0, len(body), n)]

    @classmethod
    def from_bytes(cls, data):
        """Parse a whole table (header + body); raises ValueError on a bad size or header."""
        header = parse_header(data[:P.TABLE_HEADER_SIZE])
        status = check_header(header)
        if status != Status.OK:
            raise ValueError(f"invalid table header: {status.name}")
        n = header["samples"]
        if len(data) != P.TABLE_HEADER_SIZE + 4 * n:
            raise ValueError(f"a table of {n} samples has {P.TABLE_HEADER_SIZE + 4 * n} bytes, not {len(data)}")
        values = struct.unpack_from(f"<{2 * n}H", data, P.TABLE_HEADER_SIZE)
        return cls.from_header(header, values[:n], values[n:])

    @classmethod
    def from_header(cls, header, ch0, ch1):
        return cls(
            step=header["step"], ramp_ticks=header["ramp_ticks"],
            min_ticks=(header["ch0_min_ticks"], header["ch1_min_ticks"]),
            max_ticks=(header["ch0_max_ticks"], header["ch1_max_ticks"]),
            home_ticks=(header["ch0_home_ticks"], header["ch1_home_ticks"]),
            ch0=tuple(ch0), ch1=tuple(ch1))


def parse_header(data):
    """The header's fields as a dict, by the names in snailproto.toml."""
    if len(data) != P.TABLE_HEADER_SIZE:
        raise ValueError(f"a table header has {P.TABLE_HEADER_SIZE} bytes, not {len(data)}")
    return dict(zip(P.TABLE_HEADER_FIELDS, struct.unpack(P.TABLE_HEADER_STRUCT, data)))


def body_size(samples):
    return 4 * samples


def chunk_count(samples):
    return -(-body_size(samples) // P.CHUNK_DATA_MAX)


def step_min(samples):
    """The smallest step: the cycle may last at most cycle_frames_max frames."""
    return -(-(samples << P.TABLE_PHASE_FRAC_BITS) // P.TABLE_CYCLE_FRAMES_MAX)


def step_max(samples):
    """The largest step: a cycle lasts at least two frames."""
    return (samples << P.TABLE_PHASE_FRAC_BITS) // 2


def check_header(h):
    """The status BEGIN answers for this header: OK, BAD_HEADER or BAD_LIMITS (as the firmware does)."""
    n = h["samples"]
    if h["format"] != P.TABLE_FORMAT or not P.TABLE_SAMPLES_MIN <= n <= P.TABLE_SAMPLES_MAX:
        return Status.BAD_HEADER
    if not step_min(n) <= h["step"] <= step_max(n):
        return Status.BAD_HEADER
    if not P.TABLE_RAMP_MIN <= h["ramp_ticks"] <= P.TABLE_RAMP_MAX:
        return Status.BAD_HEADER
    for ch in (0, 1):
        lo, hi, home = (h[f"ch{ch}_{k}_ticks"] for k in ("min", "max", "home"))
        if not P.TABLE_PULSE_MIN_TICKS <= lo <= home <= hi <= P.TABLE_PULSE_MAX_TICKS:
            return Status.BAD_LIMITS
    return Status.OK


def check_samples(table):
    """The status COMMIT answers for samples: OK, or BAD_SAMPLES if one exceeds sample_max."""
    if max(max(table.ch0), max(table.ch1)) > P.TABLE_SAMPLE_MAX:
        return Status.BAD_SAMPLES
    return Status.OK


def check_live(table, step, delay, slew):
    """The status LIVE answers for a change of the table in use's playback: NO_TABLE without one, BAD_LIVE unless
    step_min <= step <= step_max, delay < wrap and 1 <= slew < wrap, else OK (as the firmware does)."""
    if table is None:
        return Status.NO_TABLE
    n = table.samples
    wrap = n << P.TABLE_PHASE_FRAC_BITS
    if not step_min(n) <= step <= step_max(n) or not 0 <= delay < wrap or not 1 <= slew < wrap:
        return Status.BAD_LIVE
    return Status.OK
