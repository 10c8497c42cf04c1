#!/usr/bin/env python3
"""Print how fast the simulated board runs: wall time of dry runs, and link figures under injected faults.

    .venv/bin/python bench/snailsim_dry_run.py
"""
import time

from snailctl.board import session
from snailctl.gait.phase import parse_phase
from snailctl.gait.schedule import Gait
from snailctl.model import measure
from snailctl.table import build, calibration

URLS = ["snailsim://", "snailsim://?seed=1&drop=0.01&corrupt=0.01"]


def main():
    for waveform, phase, cycles in (("cosine-line", "T/2", 1), ("cosine-line", "T/2", 10), ("cosine", "T/4", 1)):
        gait = Gait(waveform, 10.0, phase_s=parse_phase(phase, 10.0))
        the_plan = build.make_plan(gait, calibration.DEFAULT, cycles)
        for url in URLS:
            t0 = time.perf_counter()
            with session.connected(url, the_plan.calibration) as board:
                result = session.run(board, the_plan)
            wall_s = time.perf_counter() - t0
            motion = measure.run_motion(the_plan, result)
            link = result.link
            print(f"{waveform:<11} phi={phase:<4} cycles={cycles:<3} {url:<44} "
                  f"played {result.duration_s:7.2f} s in {wall_s * 1000:6.1f} ms wall "
                  f"({result.duration_s / wall_s:7.0f}x)  D_sim={motion.simulated_mm:+8.2f} mm "
                  f"D_pred={motion.predicted_mm:+8.2f} mm  frames={link['frames']} "
                  f"retransmits={link['retransmits']} crc_errors={link['crc_errors']}")


if __name__ == "__main__":
    main()
