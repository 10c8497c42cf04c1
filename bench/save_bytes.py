"""EEPROM wear and SAVE time: bytes a SAVE writes (unchanged bytes skipped) and its time at 3.3 ms a byte.

Run: .venv/bin/python bench/save_bytes.py   (pure computation with snailctl.wire.eeprom, then the same SAVEs
timed on the simulated board's virtual clock).
"""
from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import defs as P
from snailctl.wire import eeprom as wire_eeprom


def main():
    cal = calibration.DEFAULT
    steps = [
        ("the default gait on an erased EEPROM", build.build_table(Gait("cosine-line"), cal), True, 0),
        ("the same gait again", build.build_table(Gait("cosine-line"), cal), True, 0),
        ("the same gait, autorun off", build.build_table(Gait("cosine-line"), cal), False, 0),
        ("phase 3T/4 instead of T/2", build.build_table(Gait("cosine-line", phase_s=7.5), cal), False, 0),
        ("a 24-sample cosine table", build.build_table(Gait("cosine", 6.0, phase_s=1.5), cal, samples=24), True, 5),
    ]
    image = wire_eeprom.ERASED
    port = ports.open_port("snailsim://").serial
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    print(f"{'SAVE of':<40} {'bytes':>6} {'computed s':>11} {'sim s':>7}")
    for name, table, autorun, cycles in steps:
        writes = wire_eeprom.save_writes(image, table, autorun, cycles)
        image = wire_eeprom.apply(image, writes)
        dev.upload(table)
        t0 = port.clock_s
        dev.save(autorun, cycles)
        print(f"{name:<40} {len(writes):>6} {len(writes) * P.EEPROM_BYTE_WRITE_S:>11.3f} {port.clock_s - t0:>7.3f}")
    print(f"FORGET: {len(wire_eeprom.forget_writes(image))} byte")
    port.close()


if __name__ == "__main__":
    main()
