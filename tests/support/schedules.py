"""The pulses a board must play, worked out here apart from snailctl.gait (schedule, build, player): the closed
forms of the paper's Table I (or a gait file's knots, joined linearly) through the calibration's linear map,
sampled at the phase the protocol's accumulator gives each frame. The conformance suite's oracle for playback,
independent of the Player twin that both snailsim:// and the host's predictions use.

A played frame is held to the exact pulse within 1 tick (0.5 us): the rounding to whole ticks (0.5), the
samples' 1/8 tick, and the linear interpolation's error the table builder's pre-correction leaves (0.72 tick
at most for the built-in gaits at T = 10 s).
"""
import math

from snailctl.wire import defs as P

TOLERANCE_TICKS = 1.0
TICKS_PER_US = 1000 / P.TICK_NS


def table_i_lengths_mm(waveform, period_s, amplitude_mm, offset_mm, phase_s):
    """t -> (L1, L2) of Table I: cosine-line L1 = A cos(2 pi t / T) + B for t mod 3T/2 below T, then A + B until
    3T/2; pure cosine L1 = A cos(2 pi t / T) + B; L2(t) = L1(t - phi)."""
    cycle_s = 1.5 * period_s if waveform == "cosine-line" else period_s

    def l1(t):
        u = t % cycle_s
        if waveform == "cosine-line" and u >= period_s:
            return amplitude_mm + offset_mm
        return amplitude_mm * math.cos(2 * math.pi * u / period_s) + offset_mm
    return cycle_s, lambda t: (l1(t), l1(t - phase_s))


def knot_lengths_mm(rows):
    """t -> (L1, L2) of knots (t_s, L1_mm, L2_mm) over one cycle, joined linearly, the last row closing it."""
    cycle_s = rows[-1][0]

    def lengths(t):
        u = t % cycle_s
        for (t0, *a), (t1, *b) in zip(rows, rows[1:]):
            if t0 <= u <= t1:
                f = (u - t0) / (t1 - t0)
                return tuple(x + f * (y - x) for x, y in zip(a, b))
        raise ValueError(u)
    return cycle_s, lengths


def read_knot_csv(path):
    """The rows of a gait CSV (`# ...` comments, a header t_s,L1_mm,L2_mm) as floats."""
    lines = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    assert lines[0] == "t_s,L1_mm,L2_mm", lines[0]
    return [tuple(float(x) for x in line.split(",")) for line in lines[1:]]


def through(calibration, lengths):
    """t -> exact (ch0, ch1) ticks: us = us0 + us_per_mm * (L - mm0) for each servo, 2 ticks a us."""
    def ticks(t):
        return tuple(TICKS_PER_US * (c.us0 + c.us_per_mm * (length - c.mm0))
                     for c, length in zip(calibration.channels, lengths(t)))
    return ticks


def schedule_ticks(calibration, cycle_and_lengths):
    """fraction of the cycle -> exact ticks, for (cycle_s, t -> lengths)."""
    cycle_s, lengths = cycle_and_lengths
    at = through(calibration, lengths)
    return lambda fraction: at(fraction * cycle_s)


def sample_ticks(table):
    """fraction of the cycle -> exact ticks of a table's own samples joined linearly (PROTOCOL.md), clamped to
    its limits: the schedule of a hand-made table."""
    n = table.samples

    def ticks(fraction):
        pos = fraction * n
        i = int(pos)
        f = pos - i
        out = []
        for ch, samples in enumerate((table.ch0, table.ch1)):
            v = (samples[i] * (1 - f) + samples[(i + 1) % n] * f) / P.TABLE_SAMPLE_UNITS_PER_TICK
            out.append(min(max(v, table.min_ticks[ch]), table.max_ticks[ch]))
        return tuple(out)
    return ticks


def ramp_frames_from(table, start):
    """The frames START spends ramping from `start` pulses to the table's first sample (clamped), at least 1."""
    half = P.TABLE_SAMPLE_UNITS_PER_TICK // 2   # the player rounds half a tick up (Python's round() to even would not)
    first = [min(max((s[0] + half) // P.TABLE_SAMPLE_UNITS_PER_TICK, lo), hi)
             for s, lo, hi in zip((table.ch0, table.ch1), table.min_ticks, table.max_ticks)]
    return max(1, *(math.ceil(abs(f - s) / table.ramp_ticks) for f, s in zip(first, start)))


def playing_frames(table, cycles):
    """The frames that play `cycles` cycles: k = 0, 1, ... while the phase accumulator k * step is below
    cycles * wrap (what follows, the end of the run, is not a playing frame)."""
    return -(-cycles * table.wrap // table.step)


def differences(measured, lag, table, expected_at, cycles, start=None, tolerance_ticks=TOLERANCE_TICKS):
    """The playing frames (after the ramp from `start`, home by default) whose measured pulses (from just
    before START, the board's lag) differ from expected_at(phase fraction) by more than the tolerance."""
    first = lag + ramp_frames_from(table, table.home_ticks if start is None else start)
    frames = playing_frames(table, cycles)
    assert len(measured) >= first + frames, f"{len(measured)} frames measured, {first + frames} wanted"
    out = []
    for k in range(frames):
        fraction = (k * table.step % table.wrap) / table.wrap
        exact = expected_at(fraction)
        played = measured[first + k]
        if any(abs(p - e) > tolerance_ticks + 1e-9 for p, e in zip(played, exact)):   # float rounding aside
            out.append(f"frame {k} of the cycle (phase {fraction:.4f}): played {tuple(played)}, exact "
                       f"({exact[0]:.2f}, {exact[1]:.2f})")
    return out
