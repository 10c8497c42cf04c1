"""EEPROM images pass between the simulated board and the real firmware (in simavr) byte for byte.

Each side saves a table into a raw 1024-byte image file; the other side boots from it. The images are
the ones snailctl.wire.eeprom computes. Needs `make firmware harness`.
"""
import pytest

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import eeprom as wire_eeprom
from snailctl.wire.defs import Boot, State
from tests.support.paths import ELF, EMU, require

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

SIDES = {"snailsim": "snailsim://?eeprom={}", "avrsim": f"avrsim://{ELF}?eeprom={{}}"}


def connect(side, image):
    if side == "avrsim":
        require(ELF, "firmware")
        require(EMU, "harness")
    port = ports.open_port(SIDES[side].format(image)).serial
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    return port, dev


@pytest.fixture(scope="module")
def tables():
    cal = calibration.DEFAULT
    return (build.build_table(Gait("cosine", period_s=8.0, phase_s=2.0), cal, samples=120, ramp_ticks=35),
            build.build_table(Gait("cosine-line", period_s=5.0, phase_s=2.5), cal))


@pytest.mark.parametrize("writer, reader", [("snailsim", "avrsim"), ("avrsim", "snailsim")])
def test_an_image_saved_by_one_side_boots_on_the_other(tmp_path, tables, writer, reader):
    first, second = tables
    image = tmp_path / "eeprom.bin"
    expected = wire_eeprom.ERASED
    for table, autorun, cycles in ((first, True, 3), (second, False, 0)):  # the second over the first
        port, dev = connect(writer, image)
        dev.stop()                      # the first table autoruns at the second power-up
        dev.upload(table)
        assert dev.save(autorun, cycles) == table.crc32
        port.close()
        expected = wire_eeprom.apply(expected, wire_eeprom.save_writes(expected, table, autorun, cycles))
        assert image.read_bytes() == expected
        port, dev = connect(reader, image)
        st = dev.status()
        port.close()
        boot = Boot.AUTORUN if autorun else Boot.LOADED
        assert (st["boot"], st["table_crc32"], st["saved_crc32"], st["autorun"]) == (
            boot, table.crc32, table.crc32, int(autorun))
        assert st["state"] in ((State.RAMP, State.RUN) if autorun else (State.IDLE,))


@pytest.mark.parametrize("reader", ["snailsim", "avrsim"])
def test_a_forgotten_or_corrupt_image_boots_the_same_on_both(tmp_path, tables, reader):
    table = tables[0]
    image = tmp_path / "eeprom.bin"
    good = wire_eeprom.apply(wire_eeprom.ERASED, wire_eeprom.save_writes(wire_eeprom.ERASED, table, True, 0))
    cases = [(wire_eeprom.apply(good, wire_eeprom.forget_writes(good)), Boot.NONE),
             (wire_eeprom.apply(good, [(wire_eeprom.TABLE_OFFSET + 40, good[wire_eeprom.TABLE_OFFSET + 40] ^ 1)]), Boot.CORRUPT),
             (wire_eeprom.apply(good, [(1, 2)]), Boot.CORRUPT)]
    for data, boot in cases:
        image.write_bytes(data)
        port, dev = connect(reader, image)
        st = dev.status()
        port.close()
        assert (st["boot"], st["table_crc32"], st["saved_crc32"], st["state"]) == (boot, 0, 0, State.IDLE)
