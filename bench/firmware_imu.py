#!/usr/bin/env python3
"""The Timer1 frame interrupt while snailfw reads its MPU-6050, and the bus time of a read: the real firmware in
simavr (avrsim://...?imu=1&isr_stats=1, snail-emu's virtual sensor), 3 s of playback with the slip detector on,
beside the same run without a sensor. Prints `key value` lines (bench/report.py reads them):

    isr_sensor_min/mean/max     cycles of TIMER1_OVF_vect with the sensor read (4-cycle response included)
    isr_plain_max               the same without a sensor
    twi_read_mean/max           cycles from START to STOP of a transaction on the bus (simavr's TWI timing)
    reads_per_s                 sensor reads a second
"""
import sys
from pathlib import Path

import serial

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from snailctl.board import ports  # noqa: E402,F401
from snailctl.board.client import BoardClient  # noqa: E402
from snailctl.wire import defs as P  # noqa: E402
from tests.support.tables import hand_table  # noqa: E402

ELF = ROOT / "build" / "firmware" / "snailfw.elf"
EMU = ROOT / "build" / "emulator" / "snail-emu"
TABLE = hand_table([3000, 3100, 3200, 3100], [2600, 2700, 2800, 2700], cycle_frames=20, ramp=50, home=(3000, 2600))


def played(query, seconds=3.0):
    port = serial.serial_for_url(f"avrsim://{ELF}?emu={EMU}&isr_stats=1{query}", baudrate=P.BAUD, timeout=0.2)
    try:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        dev.upload(TABLE)
        if query:
            dev.feedback(P.FB_MODE_DETECT, window_start=0x4000, window_end=0x8000, travel_um=5000, event_um=100)
        before = port.stats()
        dev.start(0)
        port.sleep(seconds)
        after = port.stats()
        reads = dev.feedback_status()["samples"] if query else 0
        return before, after, reads
    finally:
        port.close()


def main():
    before, sensor, reads = played("&imu=1")
    _, plain, _ = played("")
    seconds = sensor["emulated_s"] - before["emulated_s"]
    print(f"isr_sensor_min {sensor['isr_min_cycles']}")
    print(f"isr_sensor_mean {sensor['isr_mean_cycles']}")
    print(f"isr_sensor_max {sensor['isr_max_cycles']}")
    print(f"isr_plain_max {plain['isr_max_cycles']}")
    print(f"twi_read_mean {sensor['twi_mean_cycles']}")
    print(f"twi_read_max {sensor['twi_max_cycles']}")
    print(f"reads_per_s {(sensor['twi_transactions'] - before['twi_transactions']) / seconds:.1f}")
    print(f"reads_total {reads}")


if __name__ == "__main__":
    main()
