"""Measures the time from opening an emulated UNO's port to snailfw's IDENTIFY reply, with optiboot and the
reset on open, and without (an UNO with its auto-reset cut; the bare chip).

Needs `make firmware harness` done (builds nothing). Emulated seconds come from avrsim:// in stepped mode
(deterministic: the reset's 65 ms hold, optiboot's LED flashes, its 16 ms watchdog exit, snailfw's boot,
the 0.2 s polls); wall seconds from `snail-emu --uno --realtime` behind a plain pty, opened `--opens` times.

    .venv/bin/python bench/uno_connect.py [--opens 10] [--json]
"""
import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import serial

from snailctl.board import ports  # noqa: F401  (registers the URL handlers)
from snailctl.board.client import BoardClient
from snailctl.wire import defs as P

ROOT = Path(__file__).resolve().parents[1]
ELF = ROOT / "build" / "firmware" / "snailfw.elf"
EMU = ROOT / "build" / "emulator" / "snail-emu"


def emulated_s(query):
    port = serial.serial_for_url(f"avrsim://{ELF}?emu={EMU}{query}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        BoardClient(port, observer=port.observer).connect()
        boots = [e for e in port.resets() if e.__class__.__name__ == "Boot"]
        return port.emulated_seconds(), (boots[0].cycle / 16e6 if boots else None)
    finally:
        port.close()


def wall_s(opens, *flags):
    proc = subprocess.Popen([str(EMU), "--uno", "--realtime", *flags, str(ELF)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        pty = proc.stdout.readline().split()[1]
        times = []
        for _ in range(opens):
            started = time.monotonic()
            with serial.Serial(pty, P.BAUD, timeout=P.REPLY_TIMEOUT_S) as port:
                BoardClient(port).connect()
                times.append(time.monotonic() - started)
            time.sleep(0.1)
        return times
    finally:
        proc.stdin.close()
        proc.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--opens", type=int, default=10)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    for path in (ELF, EMU):
        if not path.exists():
            sys.exit(f"{path} is missing: run `make firmware harness`")
    uno_s, app_s = emulated_s("&board=uno")
    cut_s, _ = emulated_s("&board=uno&reset_on_open=0")
    bare_s, _ = emulated_s("")
    wall = wall_s(args.opens)
    wall_cut = wall_s(args.opens, "--no-reset-on-open")
    out = {"uno_open_to_identify_emulated_s": round(uno_s, 4), "uno_bootloader_left_emulated_s": round(app_s, 4),
           "uno_no_reset_open_to_identify_emulated_s": round(cut_s, 4),
           "bare_open_to_identify_emulated_s": round(bare_s, 4),
           "uno_open_to_identify_wall_s": [round(min(wall), 3), round(statistics.median(wall), 3), round(max(wall), 3)],
           "uno_no_reset_open_to_identify_wall_s": [round(min(wall_cut), 3), round(statistics.median(wall_cut), 3),
                                                    round(max(wall_cut), 3)],
           "opens": args.opens}
    if args.json:
        print(json.dumps(out))
        return
    print(f"UNO (optiboot, reset on open): open -> IDENTIFY {uno_s:.3f} s emulated "
          f"(the bootloader left at {app_s:.3f} s); wall over {args.opens} opens: min {min(wall):.3f} s, "
          f"median {statistics.median(wall):.3f} s, max {max(wall):.3f} s")
    print(f"UNO without auto-reset: open -> IDENTIFY {cut_s:.3f} s emulated; wall: min {min(wall_cut):.3f} s, "
          f"median {statistics.median(wall_cut):.3f} s, max {max(wall_cut):.3f} s")
    print(f"bare chip (no UNO mode): open -> IDENTIFY {bare_s:.3f} s emulated")


if __name__ == "__main__":
    main()
