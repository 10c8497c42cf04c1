"""Tables the conformance tests upload: the default gait and small hand-made ones."""
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire.table import Table


def gait_table(waveform="cosine-line", period_s=10.0, phase_s=None):
    gait = Gait(waveform, period_s=period_s, phase_s=period_s / 2 if phase_s is None else phase_s)
    return build.build_table(gait, calibration.DEFAULT)


def hand_table(ch0, ch1, cycle_frames=8.0, ramp=20, lo=(1000, 1000), hi=(5000, 5000), home=(3000, 3000)):
    """A table from sample values given in ticks (stored in 1/8 tick), cycle_frames long."""
    n = len(ch0)
    return Table(step=round((n << 24) / cycle_frames), ramp_ticks=ramp, min_ticks=tuple(lo),
                 max_ticks=tuple(hi), home_ticks=tuple(home),
                 ch0=tuple(8 * v for v in ch0), ch1=tuple(8 * v for v in ch1))


# Two different small tables: A plays first, B is what a failed upload tries to replace it with.
TABLE_A = hand_table([3000, 3400, 3000, 2600], [2000, 2200, 2400, 2200], cycle_frames=10)
TABLE_B = hand_table([2500] * 40, [3500] * 40, cycle_frames=40)
