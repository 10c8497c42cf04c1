"""Tests for snailctl.board.ports: URL handlers, UNO discovery by USB id, OS errors as sentences."""
import errno
import os

import pytest
import serial
import serial.tools.list_ports
from serial.tools.list_ports_common import ListPortInfo

from snailctl.board import ports
from snailctl.errors import BoardError, UsageError
from snailctl.table import calibration
from snailctl.urlhandler.protocol_snailsim import Serial as SnailsimSerial


def fake_port(device, vid=None, pid=None, description="n/a"):
    info = ListPortInfo(device, skip_link_detection=True)
    info.vid, info.pid, info.description = vid, pid, description
    return info


@pytest.fixture
def comports(monkeypatch):
    seen = []
    monkeypatch.setattr(serial.tools.list_ports, "comports", lambda *a, **k: list(seen))
    return seen


def test_snailsim_handler_is_registered():
    assert "snailctl.urlhandler" in serial.protocol_handler_packages
    port = serial.serial_for_url("snailsim://")
    assert isinstance(port, SnailsimSerial) and port.is_open


CAL = calibration.from_dict({
    "tail": {"mm0": 100, "us0": 1400, "us_per_mm": 10, "min_us": 900, "max_us": 2100},
    "head": {"mm0": 100, "us0": 1600, "us_per_mm": -10, "min_us": 900, "max_us": 2100}})


def test_open_port_sets_baud_and_builds_the_simulated_servos_with_the_calibration():
    port = ports.open_port("snailsim://", CAL)
    assert port.serial.baudrate == 115200
    assert port.serial.board.calibration is CAL
    assert port.observer.feet_mm() == pytest.approx((-100.0, 0.0, 100.0))
    assert not hasattr(port.observer, "set_calibration") and not hasattr(port.serial, "set_calibration")
    assert ports.open_port("snailsim://").serial.board.calibration is calibration.DEFAULT


def test_a_snailsim_url_names_its_own_calibration_and_it_wins(tmp_path):
    robot, bad = tmp_path / "robot.toml", tmp_path / "bad.toml"
    robot.write_text("[tail]\nmm0 = 100\nus0 = 1400\nus_per_mm = 10\nmin_us = 900\nmax_us = 2100\n"
                     "[head]\nmm0 = 100\nus0 = 1600\nus_per_mm = -10\nmin_us = 900\nmax_us = 2100\n")
    port = ports.open_port(f"snailsim://?calibration={robot}", calibration.DEFAULT)
    assert port.serial.board.calibration == CAL           # the simulated robot's, not the host's
    bad.write_text("[tail]\nmm0 = 1\n")
    with pytest.raises(UsageError) as e:
        ports.open_port(f"snailsim://?calibration={bad}")
    assert str(e.value) == f"cannot open snailsim://?calibration={bad}: {bad}: the [head] table is missing."


def test_list_ports_marks_unos(comports):
    comports += [fake_port("/dev/ttyS0"), fake_port("/dev/ttyACM0", 0x2341, 0x0043, "Arduino Uno"),
                 fake_port("/dev/ttyUSB0", 0x1A86, 0x7523, "USB Serial"), fake_port("/dev/ttyUSB1", 0x0403, 0x6001),
                 fake_port("/dev/ttyUSB2", 0x10C4, 0xEA60), fake_port("/dev/ttyACM1", 0x2341, 0x0001),
                 fake_port("/dev/ttyACM2", 0x2A03, 0x0043), fake_port("/dev/ttyUSB3", 0x067B, 0x2303)]
    infos = ports.list_ports()
    assert [(p.device, p.likely_uno, p.board) for p in infos] == [
        ("/dev/ttyACM0", True, "Arduino UNO R3"), ("/dev/ttyACM1", True, "Arduino UNO"),
        ("/dev/ttyACM2", True, "Arduino UNO R3 (arduino.org)"), ("/dev/ttyS0", False, ""),
        ("/dev/ttyUSB0", True, "UNO R3 clone (CH340)"),
        ("/dev/ttyUSB1", True, "UNO R3 clone or USB-serial adapter (FTDI FT232R)"),
        ("/dev/ttyUSB2", True, "UNO R3 clone or USB-serial adapter (CP210x)"), ("/dev/ttyUSB3", False, "")]
    assert infos[0].usb_id == "2341:0043"


@pytest.mark.parametrize("vid,pid", list(ports.UNO_USB_IDS))
def test_auto_finds_the_one_uno(comports, vid, pid):
    comports += [fake_port("/dev/ttyS0"), fake_port("/dev/ttyACM3", vid, pid)]
    assert ports.resolve("auto") == "/dev/ttyACM3"


def test_auto_with_none_or_several(comports):
    with pytest.raises(BoardError) as e:
        ports.resolve("auto")
    assert str(e.value) == ("no Arduino UNO found on USB (seen: no serial ports at all): "
                            "plug it in or choose a port with --port")
    comports += [fake_port("/dev/ttyS0"), fake_port("/dev/ttyUSB1", 0x067B, 0x2303)]
    with pytest.raises(BoardError) as e:
        ports.resolve("auto")
    assert str(e.value) == ("no Arduino UNO found on USB (seen: /dev/ttyS0 (no USB id), "
                            "/dev/ttyUSB1 (067B:2303)): plug it in or choose a port with --port")
    comports += [fake_port("/dev/ttyACM0", 0x2341, 0x0043), fake_port("/dev/ttyUSB2", 0x1A86, 0x7523)]
    with pytest.raises(BoardError) as e:
        ports.open_port("auto")
    assert str(e.value) == ("several boards look like an UNO (/dev/ttyACM0 (Arduino UNO R3), "
                            "/dev/ttyUSB2 (UNO R3 clone (CH340))): choose one with --port")


def test_no_such_port():
    with pytest.raises(BoardError) as e:
        ports.open_port("/dev/ttyNOPE0")
    assert str(e.value) == "there is no serial port /dev/ttyNOPE0: is the board plugged in? (`snailctl ports` lists them)"


def test_busy_port_on_a_real_pty():
    master, slave = os.openpty()
    try:
        path = os.ttyname(slave)
        first = ports.open_port(path)
        with pytest.raises(BoardError) as e:
            ports.open_port(path)
        assert str(e.value) == f"{path} is busy: another program (a serial monitor, another snailctl) has it open"
        first.close()
    finally:
        os.close(master)
        os.close(slave)


def test_os_errors_map_to_sentences():
    denied = ports.open_error("/dev/ttyACM0", serial.SerialException(errno.EACCES, "could not open port"))
    assert isinstance(denied, BoardError)
    assert str(denied) == ("permission denied on /dev/ttyACM0: add yourself to the dialout group "
                           "(`sudo usermod -aG dialout $USER`, then log in again)")
    win = ports.open_error("COM3", serial.SerialException("could not open port 'COM3': PermissionError(13, 'Access is denied.')"))
    assert str(win).startswith("permission denied on COM3")
    busy = ports.open_error("/dev/ttyACM0", serial.SerialException(errno.EBUSY, "Device or resource busy"))
    assert "is busy" in str(busy)
    other = ports.open_error("/dev/ttyACM0", serial.SerialException(errno.EIO, "could not open port"))
    assert str(other) == "cannot open /dev/ttyACM0: Input/output error"
    plain = ports.open_error("/dev/ttyACM0", serial.SerialException("something odd."))
    assert str(plain) == "cannot open /dev/ttyACM0: something odd"


def test_bad_urls_are_usage_errors():
    with pytest.raises(UsageError) as e:
        ports.open_port("foo://bar")
    assert str(e.value) == "cannot open the port 'foo://bar': invalid URL, protocol 'foo' not known."
    with pytest.raises(UsageError) as e:
        ports.open_port("snailsim://?bogus=1")
    assert str(e.value).startswith("cannot open snailsim://?bogus=1: unknown snailsim:// option 'bogus'")
    with pytest.raises(UsageError) as e:    # the same mistake is a usage error on every scheme
        ports.open_port("avrsim://?bogus=1")
    assert str(e.value).startswith("cannot open avrsim://?bogus=1: avrsim:// does not understand the option bogus='1'")


def test_ports_show_what_list_ports_v_shows_and_which_auto_takes(comports):
    from snailctl.cli import render
    uno = fake_port("/dev/ttyACM0", 0x2341, 0x0043, "Arduino Uno")
    uno.manufacturer, uno.serial_number, uno.location = "Arduino (www.arduino.cc)", "85734323", "1-1.2:1.0"
    comports.extend([fake_port("/dev/ttyS0", None, None, "n/a"), uno])
    infos = ports.list_ports()
    assert [(p.device, p.auto) for p in infos] == [("/dev/ttyACM0", True), ("/dev/ttyS0", False)]
    assert render.ports(infos).splitlines() == [
        "/dev/ttyACM0: Arduino Uno  <- Arduino UNO R3, the one --port auto takes",
        "    USB id 2341:0043, manufacturer Arduino (www.arduino.cc), serial number 85734323, at 1-1.2:1.0",
        "/dev/ttyS0: no USB device (a built-in or virtual serial port)"]
    comports.append(fake_port("/dev/ttyUSB0", 0x1A86, 0x7523, "USB Serial"))
    infos = ports.list_ports()
    assert not any(p.auto for p in infos)
    assert render.ports(infos).endswith("several ports look like an UNO: --port auto takes none, choose one with --port")
