"""RELEASE on the real firmware in simavr: the pins let go only once the pulse in progress has ended.

The frame interrupt comes at TOP, one tick before BOTTOM sets both pins high, so a RELEASE that
disconnected the outputs there cut that frame's pulses to a runt of the interrupt's own cycles
(2.125 us on D9 and D10 at every RELEASE). Now the frame in which a RELEASE takes effect plays its
pulses to their compare match (the last frame's widths once more) and only then lets go of each pin.
1,000 RELEASEs, at seeded emulated times spread over the whole frame, from RUN and from HOLD: every
pulse measured is within the table's limits, the last frame before the pins fall silent repeats the
one before it exactly (simavr shows an OCR1x write in the frame it is made, so the release frame
holds the last widths written), and no pulse follows.

They need `make firmware harness`.
"""
import random
from dataclasses import dataclass, field

import serial

from snailctl.board import ports  # noqa: F401  (registers avrsim://)
from snailctl.board.client import BoardClient
from snailctl.urlhandler.protocol_avrsim import CPU_HZ
from snailctl.wire import defs as P

from tests.support.paths import ELF, EMU, require
from tests.support.tables import hand_table

FRAME_S = P.FRAME_US / 1e6
FRAME_CYCLES = P.FRAME_US * CPU_HZ // 1_000_000
PHASE_BINS = 20   # 1 ms bins over the 20 ms frame
# A new pulse every frame on both channels (one sample a frame), starting at home: RUN after one ramp frame.
ZIGZAG = hand_table([2000, 4000, 2600, 3400], [3000, 2200, 3800, 2400], cycle_frames=4, ramp=50,
                    lo=(2000, 2200), hi=(4000, 3800), home=(2000, 3000))


@dataclass
class Outcome:
    releases: int = 0
    frames: int = 0
    runts: int = 0             # pulses shorter than the table's minimum (or longer than its maximum)
    cut_short: int = 0         # release frames that are not the last frame's pulses once more
    after_release: int = 0     # frames that started after the pins had let go
    late: int = 0              # frames that started more than two frames after RELEASE was answered
    phase_bins: list = field(default_factory=lambda: [0] * PHASE_BINS)
    examples: list = field(default_factory=list)


def _pulses(frames):
    """Each frame's (D9, D10) high times in whole ticks (edges are stamped +-1 cycle)."""
    return [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in frames]


def release_outcomes(elf, releases, seed, table=ZIGZAG):
    """Plays `table` and RELEASEs it `releases` times (START, RUN or RUN then STOP for seeded, emulated
    durations, RELEASE), measuring every frame on D9/D10; what was seen, counted."""
    require(EMU, "harness")
    rng = random.Random(seed)
    out = Outcome()
    port = serial.serial_for_url(f"avrsim://{elf}?emu={EMU}", baudrate=P.BAUD, timeout=0.2)
    try:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        dev.upload(table)
        for _ in range(releases):
            port.clear_pulses()
            dev.start(0)
            port.sleep(round(rng.uniform(4 * FRAME_S, 12 * FRAME_S), 6))
            if rng.random() < 0.5:
                dev.stop()                                       # HOLD
                port.sleep(round(rng.uniform(0, 4 * FRAME_S), 6))
            released_cycle = round(port.emulated_seconds() * CPU_HZ)
            dev.release()
            answered_cycle = round(port.emulated_seconds() * CPU_HZ)
            port.sleep(4 * FRAME_S)                              # the release frame ends and is reported
            frames = port.frames()
            port.sleep(2 * FRAME_S)
            later = port.frames()[len(frames):]
            out.releases += 1
            out.frames += len(frames)
            out.after_release += len(later)
            out.phase_bins[(released_cycle - frames[0].start_cycle) % FRAME_CYCLES * PHASE_BINS // FRAME_CYCLES] += 1
            out.late += sum(f.start_cycle > answered_cycle + 2 * FRAME_CYCLES for f in frames)
            pulses = _pulses(frames)
            bad = [p for p in pulses for ch, ticks in enumerate(p)
                   if not table.min_ticks[ch] <= ticks <= table.max_ticks[ch]]
            out.runts += len(bad)
            cut = len(pulses) < 2 or pulses[-1] != pulses[-2]
            out.cut_short += cut
            if (bad or cut or later) and len(out.examples) < 5:
                out.examples.append(pulses[-3:] + _pulses(later))
    finally:
        port.close()
    return out


def test_no_release_cuts_a_pulse_short():
    require(ELF, "firmware")
    out = release_outcomes(ELF, 1000, seed=18)
    assert out.releases == 1000 and out.frames > 6000
    assert (out.runts, out.cut_short, out.after_release, out.late) == (0, 0, 0, 0), out.examples
    assert min(out.phase_bins) >= 25, out.phase_bins   # RELEASE came at every point of the frame
