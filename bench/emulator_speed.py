"""Prints the emulator's speed (simulated seconds per wall second) for each firmware ELF given:
free-running, stepped in 100 ms grants (port.sleep) and stepped in 1 ms grants (like read waits).

    python bench/emulator_speed.py build/emulator/selftest.elf build/firmware/snailfw.elf
"""
import sys
import time

import serial

from snailctl import urlhandler

urlhandler.register()

FREE_WALL_S = 2.0


def free_speed(elf):
    with serial.serial_for_url(f"avrsim://{elf}?mode=free") as port:
        t0, e0 = time.monotonic(), port.emulated_seconds()
        time.sleep(FREE_WALL_S)
        t1, e1 = time.monotonic(), port.emulated_seconds()
    return (e1 - e0) / (t1 - t0)


def stepped_speed(elf, grant_s, total_s):
    with serial.serial_for_url(f"avrsim://{elf}", timeout=0) as port:
        t0 = time.monotonic()
        for _ in range(round(total_s / grant_s)):
            port.sleep(grant_s)
        wall = time.monotonic() - t0
        return port.emulated_seconds() / wall


def main(elfs):
    print(f"{'firmware':<40} {'free':>10} {'stepped 100ms':>14} {'stepped 1ms':>12}  (simulated s per wall s)")
    for elf in elfs:
        free = free_speed(elf)
        coarse = stepped_speed(elf, 0.1, min(20.0, 2.0 * free))
        fine = stepped_speed(elf, 0.001, 1.0)
        print(f"{elf:<40} {free:>10.1f} {coarse:>14.1f} {fine:>12.1f}")
        print(f"{'':<40} one 15 s gait cycle takes {15.0 / coarse:.2f} s of wall time stepped")


if __name__ == "__main__":
    main(sys.argv[1:] or ["build/emulator/selftest.elf"])
