#!/usr/bin/env python3
"""Print what an experiment costs and how close the boards come to the model: wall time, board time,
the board's |device - predicted| per trial, and the notebook's size.

    .venv/bin/python bench/experiment_runs.py [build/firmware/snailfw.elf]
"""
import os
import sys
import tempfile
import time

from snailctl.experiment import notebook, protocols, runner
from snailctl.table import calibration
from snailctl.wire.defs import FRAME_S


def measure(name, url, book):
    proto = protocols.load(name)
    board_s = sum(t.plan.frames_total for t in protocols.plan(proto, calibration.DEFAULT)) * FRAME_S
    t0 = time.perf_counter()
    outcome = runner.run(book, proto, calibration.DEFAULT, url)
    wall_s = time.perf_counter() - t0
    errors = [abs(t.device_mm - t.predicted_mm) for t in outcome.trials]
    print(f"{name:<17} {url:<40} {len(outcome.trials):3} trials  board {board_s:7.1f} s  wall {wall_s:6.2f} s "
          f"({board_s / wall_s:6.0f}x)  |device - predicted| max {max(errors):.3f} mm, "
          f"mean {sum(errors) / len(errors):.3f} mm")


def main():
    elf = sys.argv[1] if len(sys.argv) > 1 else "build/firmware/snailfw.elf"
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "nb.sqlite")
        with notebook.Notebook(path) as book:
            for name in protocols.BUILT_IN:
                measure(name, "snailsim://", book)
            if os.path.exists(elf):
                for name in ("fig7", "fig8"):
                    measure(name, f"avrsim://{elf}", book)
            else:
                print(f"(no {elf}: `make firmware` for the avrsim:// rows)")
            trials = len(book.trials())
        print(f"notebook: {trials} trials in {os.path.getsize(path)} bytes "
              f"({os.path.getsize(path) / trials:.0f} bytes a trial)")


if __name__ == "__main__":
    main()
