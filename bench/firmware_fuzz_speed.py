#!/usr/bin/env python3
"""Print the fuzzer's speed: executions per wall second and per CPU second of the libFuzzer target
(build/fuzz/fuzz_device, `make fuzz` builds it) over a fixed number of runs from the committed corpus,
seed 1, into a scratch corpus. The CPU figure is the one that does not depend on the machine's load.

    .venv/bin/python bench/firmware_fuzz_speed.py [--runs N] [--bin PATH]
"""
import argparse
import pathlib
import re
import resource
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def measure(binary, runs):
    with tempfile.TemporaryDirectory() as scratch:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.monotonic()
        done = subprocess.run([str(binary), f"-runs={runs}", "-seed=1", "-max_len=4096", "-timeout=10",
                               f"-dict={ROOT / 'tests/fuzz/fuzz_device.dict'}", "-print_final_stats=1",
                               scratch, str(ROOT / "tests/fuzz/corpus")], capture_output=True, text=True)
        wall = time.monotonic() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"firmware_fuzz_speed: the fuzzer failed:\n{done.stderr[-2000:]}")
    executed = int(re.search(r"stat::number_of_executed_units:\s*(\d+)", done.stderr).group(1))
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return executed, wall, cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=50_000)
    parser.add_argument("--bin", type=pathlib.Path, default=ROOT / "build/fuzz/fuzz_device")
    args = parser.parse_args(argv)
    if not args.bin.exists():
        sys.exit(f"firmware_fuzz_speed: {args.bin} is missing: run `make fuzz-smoke` first")
    executed, wall, cpu = measure(args.bin, args.runs)
    print(f"fuzz  {executed} executions in {wall:.1f} s wall, {cpu:.1f} s CPU: "
          f"{executed / wall:.0f} exec/s wall, {executed / cpu:.0f} exec per CPU second")
    return 0


if __name__ == "__main__":
    sys.exit(main())
