#!/usr/bin/env python3
"""`make bench`'s table: every measured figure of the project beside its limit, each measured in this run
beside its own reference where it has one, printed and written to build/bench.json as a list of rows
{"figure", "measured", "unit", "limit", "ratio"} (ratio = measured / limit; for a floor, limit / measured:
below 1 is within the budget either way).

    .venv/bin/python bench/report.py     (after `make firmware harness fuzz-build`; `make bench` does it)
"""
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
SNAILCTL = Path(PY).with_name("snailctl")
ELF = ROOT / "build" / "firmware" / "snailfw.elf"
FUZZ_BIN = ROOT / "build" / "fuzz" / "fuzz_device"
OUT = ROOT / "build" / "bench.json"
P_SAMPLE_HZ = 200   # protocol/snailproto.toml feedback.sample_hz


def sh(*args, **kwargs):
    done = subprocess.run([str(a) for a in args], cwd=ROOT, capture_output=True, text=True, **kwargs)
    if done.returncode != 0:
        sys.exit(f"bench/report.py: {' '.join(map(str, args))} failed:\n{done.stdout[-1500:]}{done.stderr[-1500:]}")
    return done.stdout


def row(figure, measured, unit, limit, floor=False):
    """A row; `floor`: the limit is a least value (a speed), so the ratio is limit / measured."""
    ratio = (limit / measured if floor else measured / limit) if measured else float("inf")
    return {"figure": figure, "measured": measured, "unit": unit, "limit": limit, "ratio": round(ratio, 4)}


def best_wall_s(args, runs=5, env=None):
    best = None
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([str(a) for a in args], cwd=ROOT, capture_output=True, check=True, env=env)
        best = min(best or 1e9, time.perf_counter() - t0)
    return best


def firmware_rows():
    text = sh("make", "-s", "--no-print-directory", "bench-firmware")
    flash, flash_max, ram, ram_max = map(int, re.search(
        r"flash (\d+) bytes \(budget (\d+)\), data\+bss (\d+) bytes \(budget (\d+)\)", text).groups())
    isr = int(re.search(r"isr_worst_cycles (\d+)", text).group(1))
    refill = int(re.search(r"refill_worst_cycles (\d+)", text).group(1))
    commit = int(re.search(r"commit_worst_cycles (\d+)", text).group(1))
    return [row("flash (snailfw.elf, text + data)", flash, "bytes", flash_max),
            row("RAM (data + bss)", ram, "bytes", ram_max),
            row("Timer1 interrupt, worst case", isr, "cycles", 400),
            row("frame refill in the main loop, worst case (vs a frame)", refill, "cycles", 320_000),
            row("COMMIT of a 500-byte table, against one CHUNK's wire time", commit / 16_000, "ms", 62 * 10 / 115.2)]


def imu_rows():
    """The frame interrupt while the MPU-6050 is read (the firmware in simavr), and a read's bus time against the
    5 ms between reads."""
    v = dict(line.split() for line in sh(PY, "bench/firmware_imu.py").splitlines())
    return [row("Timer1 interrupt, worst case, sensor read at 200 Hz (avrsim)", int(v["isr_sensor_max"]), "cycles", 400),
            row("Timer1 interrupt, mean, sensor read (avrsim)", float(v["isr_sensor_mean"]), "cycles", 400),
            row("one sensor read on the TWI, START to STOP (simavr's timing), vs 5 ms", float(v["twi_read_mean"]) / 16,
                "us", 5000),
            # feedback.sample_hz within 1 %: the 3 s window's ends fall between reads
            row("sensor reads a second (feedback.sample_hz, 200, within 1 %)", float(v["reads_per_s"]), "1/s",
                0.99 * P_SAMPLE_HZ, floor=True)]


def emulator_rows():
    hil = json.loads(sh(PY, "bench/hil_bench.py", "--json", "--elf", ELF))
    return [row("stack high-water (SRAM above .bss)", hil["stack_used_bytes"], "bytes", 512),
            row("table upload, phi = T/2, vs 1.15 x wire time (emulated: 11 bits a byte)", hil["upload_s"], "s",
                1.15 * hil["host_wire_simavr_s"]),
            row("table upload vs 1.15 x wire time at 10 bits a byte (hardware's)", hil["upload_s"], "s",
                1.15 * hil["host_wire_hw_s"])]


def fuzz_rows():
    text = sh(PY, "bench/firmware_fuzz_speed.py", "--bin", FUZZ_BIN)
    wall, cpu = map(float, re.search(r"(\d+) exec/s wall, (\d+) exec per CPU second", text).groups())
    return [row("libFuzzer executions per CPU second", cpu, "exec/s", 5000, floor=True)]


def host_rows():
    rows = json.loads(sh(PY, "bench/snailsim_speed.py").splitlines()[-1])
    out = [row(r["figure"], r["measured"], r["unit"], r["limit"], floor="real time" in r["unit"]) for r in rows]
    env = dict(os.environ, SNAILCTL_EMU=str(ROOT / "build" / "emulator" / "snail-emu"))
    args = [SNAILCTL, "run", "--port", f"avrsim://{ELF}", "--cycles", "4", "--period", "5", "--json"]
    played = json.loads(subprocess.run([str(a) for a in args], cwd=ROOT, capture_output=True, text=True,
                                       env=env, check=True).stdout)["duration_s"]
    wall = best_wall_s(args, runs=3, env=env)
    out.append(row("avrsim:// 4 cycles at T = 5 s, CLI whole process", played / wall, "x real time",
                   500, floor=True))
    return out


def live_rows():
    rows = json.loads(sh(PY, "bench/live_bench.py").splitlines()[-1])   # snailsim:// (make bench-live adds avrsim://)
    return [row(r["figure"], r["measured"], r["unit"], r["limit"]) for r in rows]


def video_rows():
    rows = json.loads(sh(PY, "bench/video_speed.py").splitlines()[-1])
    return [row(r["figure"], r["measured"], r["unit"], r["limit"]) for r in rows]


def main():
    rows = firmware_rows() + imu_rows() + emulator_rows() + fuzz_rows() + host_rows() + video_rows() + live_rows()
    width = max(len(r["figure"]) for r in rows)
    print(f"{'figure':<{width}}  {'measured':>12}  {'unit':<12} {'limit':>10}  ratio")
    for r in rows:
        mark = "" if r["ratio"] <= 1 else "  over"
        print(f"{r['figure']:<{width}}  {r['measured']:12.4g}  {r['unit']:<12} {r['limit']:10.4g}  {r['ratio']:.3f}{mark}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(rows, indent=1) + "\n")
    print(f"written to {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
