"""Measures snailfw in the emulator: Timer1 ISR cycles, stack high-water mark, upload time, emulator speed.

Needs `make firmware harness` done (builds nothing). Opens avrsim://<elf>?isr_stats=1&stack_paint=1,
connects, uploads the default cosine-line phi = T/2 table, plays one cycle to its end while asking
STATUS every few seconds, and prints the figures (or `--json`).

    .venv/bin/python bench/hil_bench.py [--elf build/firmware/snailfw.elf] [--json]

The ISR figures cover every TIMER1_OVF_vect of the session (boot, upload, ramp, the cycle, after):
CPU cycles from the vector taken to the end of RETI plus the 4-cycle interrupt response; the
4 cycles of a wake-up from sleep are not counted. The stack figure is the lowest SRAM byte below
RAMEND that lost the 0xA5 paint laid above .bss before the first instruction.
"""
import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import serial

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import defs as P

ROOT = Path(__file__).resolve().parents[1]
HARNESS = ROOT / "build" / "emulator" / "snail-emu"
DEFAULT_ELF = ROOT / "build" / "firmware" / "snailfw.elf"
CPU_HZ = 16_000_000
FRAME_CYCLES = P.FRAME_US * CPU_HZ // 1_000_000
RAM_BYTES = 2048
HW_BITS_PER_BYTE = 10       # 8N1 on the hardware UART
SIMAVR_BITS_PER_BYTE = 11   # simavr paces a byte as 11 bits
STATUS_EVERY_S = 3.0
CYCLE_LIMIT_S = 40.0


class BenchError(Exception):
    """A missing prerequisite or an unexpected device answer, as one sentence."""


def wire_s(nbytes, bits_per_byte):
    return nbytes * bits_per_byte / P.BAUD


def static_ram(elf):
    """(data, bss) bytes of the ELF, from avr-size."""
    try:
        out = subprocess.run(["avr-size", str(elf)], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        raise BenchError(f"avr-size could not read {elf}: {e}") from None
    _text, data, bss = (int(v) for v in out.splitlines()[1].split()[:3])
    return data, bss


def upload(port, dev, table, window_bytes=P.WINDOW_BYTES, key="upload"):
    """One upload (BEGIN, the CHUNKs with `window_bytes` in flight beyond the oldest, COMMIT), timed in
    emulated seconds, and the bytes each way."""
    e0, (out0, in0) = port.emulated_seconds(), port.wire_bytes()
    crc = dev.upload(table, window_bytes=window_bytes)
    e1, (out1, in1) = port.emulated_seconds(), port.wire_bytes()
    if crc != table.crc32:
        raise BenchError(f"the firmware committed CRC-32 0x{crc:08x}, not 0x{table.crc32:08x}")
    return {f"{key}_s": e1 - e0, f"{key}_host_bytes": out1 - out0, f"{key}_device_bytes": in1 - in0,
            "table_bytes": len(table.to_bytes()), "chunks": len(table.chunks())}


def play_one_cycle(port, dev, table):
    """START 1 and STATUS every few emulated seconds until the cycle's last frame, then until
    cycles_done = 1; the cycle's emulated and wall time."""
    frame_s = P.FRAME_US / 1e6
    end_s = (build.ramp_frames(table) + math.ceil(table.cycle_frames) + 1) * frame_s
    e0, w0 = port.emulated_seconds(), time.monotonic()
    dev.start(1)
    requests = 0
    while True:
        elapsed = port.emulated_seconds() - e0
        if elapsed >= CYCLE_LIMIT_S:
            raise BenchError(f"the cycle did not end within {CYCLE_LIMIT_S:g} s emulated")
        port.sleep(min(STATUS_EVERY_S, max(frame_s, end_s - elapsed)))
        st = dev.status()
        requests += 1
        if st["cycles_done"] >= 1:
            break
    return {"cycle_emulated_s": port.emulated_seconds() - e0, "cycle_wall_s": time.monotonic() - w0,
            "status_requests": requests, "status_faults": st["faults"], "ramp_frames": build.ramp_frames(table),
            "cycle_frames": table.cycle_frames}


def measure(elf):
    if not HARNESS.exists():
        raise BenchError(f"the emulator {HARNESS} is missing: run `make harness` first.")
    if not elf.exists():
        raise BenchError(f"the firmware {elf} is missing: run `make firmware` first.")
    table = build.build_table(Gait("cosine-line", phase_s=5.0), calibration.DEFAULT)
    data, bss = static_ram(elf)
    w0 = time.monotonic()
    port = serial.serial_for_url(f"avrsim://{elf}?isr_stats=1&stack_paint=1&emu={HARNESS}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        r = upload(port, dev, table, window_bytes=0, key="upload_stop_and_wait")
        r.update(upload(port, dev, table))
        r.update(play_one_cycle(port, dev, table))
        r.update(port.stats())
    finally:
        port.close()
    r["session_wall_s"] = time.monotonic() - w0
    frame_bytes = r["upload_host_bytes"] + r["upload_device_bytes"]
    r.update(
        firmware=str(elf), data_bytes=data, bss_bytes=bss,
        ram_used_bytes=data + bss + r["stack_used_bytes"],
        isr_max_frame_pct=100.0 * r["isr_max_cycles"] / FRAME_CYCLES,
        isr_mean_frame_pct=100.0 * r["isr_mean_cycles"] / FRAME_CYCLES,
        table_wire_hw_s=wire_s(r["table_bytes"], HW_BITS_PER_BYTE),
        frames_wire_hw_s=wire_s(frame_bytes, HW_BITS_PER_BYTE),
        frames_wire_simavr_s=wire_s(frame_bytes, SIMAVR_BITS_PER_BYTE),
        host_wire_hw_s=wire_s(r["upload_host_bytes"], HW_BITS_PER_BYTE),
        host_wire_simavr_s=wire_s(r["upload_host_bytes"], SIMAVR_BITS_PER_BYTE),
        session_speed=r["emulated_s"] / r["session_wall_s"],
        cycle_speed=r["cycle_emulated_s"] / r["cycle_wall_s"])
    return r


def rows(r):
    return [
        ("Timer1 ISR worst", f"{r['isr_max_cycles']} cycles", f"{r['isr_max_frame_pct']:.3f} % of a {FRAME_CYCLES}-cycle frame"),
        ("Timer1 ISR mean", f"{r['isr_mean_cycles']:.1f} cycles", f"{r['isr_mean_frame_pct']:.3f} % of the frame"),
        ("Timer1 ISR min", f"{r['isr_min_cycles']} cycles", f"over {r['isr_count']} interrupts ({r['emulated_s']:.2f} s emulated)"),
        ("stack high-water", f"{r['stack_used_bytes']} B", f"{r['stack_free_bytes']} B never touched"),
        ("RAM used", f"{r['ram_used_bytes']} B", f"of {RAM_BYTES}: data {r['data_bytes']} + bss {r['bss_bytes']} + stack {r['stack_used_bytes']}"),
        ("table upload, stop-and-wait", f"{r['upload_stop_and_wait_s']:.4f} s",
         f"{r['chunks']} chunks, {r['upload_stop_and_wait_host_bytes']} B out + {r['upload_stop_and_wait_device_bytes']} B in"),
        ("table upload, windowed", f"{r['upload_s']:.4f} s",
         f"window {P.WINDOW_BYTES} B beyond the oldest chunk, {r['upload_host_bytes']} B out + {r['upload_device_bytes']} B in"),
        ("upload / host bytes' wire time", f"{r['upload_s'] / r['host_wire_simavr_s']:.3f} x",
         f"{r['host_wire_simavr_s']:.4f} s: simavr paces 11 bits a byte (10 on hardware: {r['host_wire_hw_s']:.4f} s, "
         f"stop-and-wait {r['upload_stop_and_wait_s'] / r['host_wire_simavr_s']:.3f} x)"),
        ("wire limit (table)", f"{r['table_wire_hw_s']:.3f} s", f"{r['table_bytes']} table bytes x 10 bits at {P.BAUD}"),
        ("wire limit (frames)", f"{r['frames_wire_hw_s']:.3f} s", f"hardware, 10 bits; simavr's 11 bits: {r['frames_wire_simavr_s']:.3f} s"),

        ("emulator, session", f"{r['session_speed']:.1f} x", f"emulated s per wall s ({r['emulated_s']:.2f} s in {r['session_wall_s']:.2f} s)"),
        ("emulator, cycle", f"{r['cycle_speed']:.1f} x",
         f"{r['cycle_emulated_s']:.2f} s emulated ({r['ramp_frames']} ramp + {r['cycle_frames']:.0f} frames), "
         f"{r['status_requests']} STATUS during it"),
        ("cycle wall time", f"{r['cycle_wall_s']:.2f} s", "START to cycles_done = 1"),
    ]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elf", type=Path, default=DEFAULT_ELF, help="firmware ELF (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = parser.parse_args(argv)
    try:
        r = measure(args.elf.resolve())
    except (BenchError, serial.SerialException) as e:
        print(f"hil_bench: {e}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(r, indent=2, sort_keys=True))
        return 0
    table = rows(r)
    w0, w1 = max(len(a) for a, _, _ in table), max(len(b) for _, b, _ in table)
    print(f"snailfw in simavr: {r['firmware']}")
    for name, value, note in table:
        print(f"  {name:<{w0}}  {value:>{w1}}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
