"""Bench: worst |played pulse - exact pulse| in ticks of the table builder, over the paper's gaits."""
import math
import sys

import numpy as np

from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build


def worst_error(gait, samples=144):
    """The largest |pulse - exact| (ticks) over one cycle of RUN frames, both channels."""
    cal = calibration.DEFAULT
    table = build.build_table(gait, cal, samples=samples)
    ramp = build.ramp_frames(table)
    count = math.ceil(table.cycle_frames) + 1
    pulses = build.predicted_pulses(table, ramp + count)[ramp:]
    exact = np.stack(build.exact_ticks(gait, cal, build.run_phases(table, count) * gait.cycle_s), axis=1)
    return float(np.abs(pulses - exact).max())


def main(argv):
    rng = np.random.default_rng(int(argv[1]) if len(argv) > 1 else 1)
    for waveform in ("cosine-line", "cosine"):
        grid = max(worst_error(Gait(waveform, T, phase_s=q * T))
                   for T in (2.0, 3.7, 5.0, 10.0, 20.0) for q in (0, 0.25, 0.5, 0.75, 1.0, 1.25))
        free = max(worst_error(Gait(waveform, T, phase_s=rng.uniform(0, 1.5 * T)))
                   for T in (2.0, 3.7, 5.0, 10.0, 20.0) for _ in range(4))
        print(f"{waveform}: worst |pulse error| {grid:.3f} ticks at the paper's phases, "
              f"{free:.3f} ticks at 20 random phases (N = 144)")


if __name__ == "__main__":
    main(sys.argv)
