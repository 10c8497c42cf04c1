#!/usr/bin/env python3
"""Print the link-fault matrix of docs/reliability.md: each fault on both devices, what the device counted,
what the host did, and whether the table in use and the pulses came through intact.

    .venv/bin/python bench/fault_matrix.py   (after `make firmware harness`)
"""
import pathlib
import sys

import serial

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from snailctl.board import ports  # noqa: E402,F401  (registers the URL handlers)
from snailctl.board.client import BoardClient  # noqa: E402
from snailctl.table import build  # noqa: E402
from snailctl.wire.defs import State  # noqa: E402
from tests.support.boards import URLS  # noqa: E402
from tests.support.faults import FaultyLink  # noqa: E402
from tests.support.tables import gait_table  # noqa: E402
from snailctl.wire import defs as P  # noqa: E402
FAULTS = [("garbage", {"kind": "garbage", "p": 0.5}), ("bit flip", {"kind": "flip", "p": 0.3}),
          ("dropped byte", {"kind": "drop", "p": 0.3}), ("duplicated frame", {"kind": "duplicate", "p": 0.4}),
          ("truncated frame", {"kind": "truncate", "p": 0.3}), ("lost frame", {"kind": "lose", "p": 0.25}),
          ("reordered frames", {"kind": "reorder", "p": 0.4}), ("damaged replies", {"p_back": 0.03})]
WINDOWS = [("stop-and-wait", 0), ("windowed", P.WINDOW_BYTES)]


def one(url, faults, seed, window_bytes):
    port = serial.serial_for_url(url, timeout=P.REPLY_TIMEOUT_S)
    try:
        link = FaultyLink(port, seed=seed, **faults)
        link.enabled = False
        dev = BoardClient(link, observer=port.observer)
        dev.connect()
        table = gait_table()
        link.enabled = True
        ok = dev.upload(table, window_bytes=window_bytes) == table.crc32
        dev.start(1)
        port.observer.sleep((build.ramp_frames(table) + table.cycle_frames + 5) * P.FRAME_S)
        link.enabled = False
        s = dev.status()
        pulses = [tuple(p) for p in port.observer.pulses()]
        inside = all(table.min_ticks[0] <= a <= table.max_ticks[0] and table.min_ticks[1] <= b <= table.max_ticks[1]
                     for a, b in pulses)
        played = ok and s["table_crc32"] == table.crc32 and s["state"] == State.HOLD and s["cycles_done"] == 1
        return [link.damaged + link.damaged_back, s["crc_errors"], s["resyncs"], s["duplicates"],
                dev.link.retransmits, dev.link.go_backs, "yes" if played and inside else "NO"]
    finally:
        port.close()


def main():
    head = ["fault", "upload", "device", "damaged", "crc err", "resyncs", "dups", "retransmits", "go-backs",
            "played, in limits"]
    rows = [[name, mode, kind] + one(url, faults, 7, window) for name, faults in FAULTS for mode, window in WINDOWS
            for kind, url in URLS.items()]
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for r in [head] + rows:
        print("  ".join(str(v).ljust(w) for v, w in zip(r, widths)))


if __name__ == "__main__":
    main()
