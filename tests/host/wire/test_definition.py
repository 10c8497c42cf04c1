"""Tests for protocol/generate.py's checks: every derived relation of snailproto.toml holds, and a definition that
breaks one stops generation with a sentence naming the values."""
import copy
import subprocess
import sys

import pytest

import generate
from snailctl.wire import defs as P
from tests.support.paths import ROOT


@pytest.fixture(scope="module")
def definition():
    return generate.load()


def test_the_definition_holds_and_its_derived_values_are_generated(definition):
    v = generate.check(definition)
    assert v["table_bytes_max"] == P.TABLE_BYTES_MAX == P.TABLE_HEADER_SIZE + 4 * P.TABLE_SAMPLES_MAX
    assert v["eeprom_save_writes_max"] == P.EEPROM_SAVE_WRITES_MAX == 542    # PROTOCOL.md's "up to 517 byte writes ... 25 more with the feedback block"
    assert P.FRAME_S == P.FRAME_TICKS * P.TICK_NS / 1e9 == 0.02
    assert P.TICK_NS == P.TIMER1_PRESCALER * 1e9 / P.F_CPU_HZ


def _broken(definition, section, key, value):
    d = copy.deepcopy(definition)
    d[section][key] = value
    return d


@pytest.mark.parametrize("section, key, value, sentence", [
    ("protocol", "timer1_prescaler", 64, "protocol.tick_ns (500) must be timer1_prescaler / f_cpu_hz (64 / 16000000 Hz "
     "= 4000 ns)."),
    ("protocol", "frame_us", 25000,
     "protocol.frame_us (25000) must be frame_ticks x tick_ns (40000 x 500 ns = 20000 us)."),
    ("protocol", "frame_ticks", 70000, "protocol.frame_us (20000) must be frame_ticks x tick_ns"),
    ("protocol", "payload_max", 60, "protocol.raw_max (61) must be seq + msg + payload_max + crc16 (64)."),
    ("protocol", "reply_timeout_ms", 5, "protocol.reply_timeout_ms (5) must outlast a whole request and its reply"),
    ("table", "samples_max", 160, "two tables of table.samples_max (160) samples x 2 channels (1320 bytes: in use and "
     "staging) must fit table.ram_budget_bytes (1200)."),
    ("table", "samples_max", 300, "must satisfy 2 <= min <= max and fit the header's u8 samples field."),
    ("table", "sample_max", 50000, "table.sample_max (50000) must be pulse_max_ticks x sample_units_per_tick (40000)"),
    ("table", "header_size", 22, "table.header_size (22) must be the size of the table.header fields (20)."),
    ("eeprom", "size", 512, "the largest table (500 bytes at eeprom.table_offset 16, and the feedback block's 25) must fit "
                            "the EEPROM (512 bytes)."),
    ("eeprom", "table_offset", 8, "the EEPROM record (16 bytes) must end before eeprom.table_offset (8)."),
])
def test_a_broken_relation_is_one_sentence(definition, section, key, value, sentence):
    with pytest.raises(generate.DefinitionError) as e:
        generate.check(_broken(definition, section, key, value))
    message = str(e.value)
    assert message.startswith("protocol/snailproto.toml: ") and sentence in message and message.endswith(".")


def test_a_fault_bit_beyond_the_u8_is_refused(definition):
    d = copy.deepcopy(definition)
    d["fault"].append({"name": "NINTH", "bit": 8, "text": "x"})
    with pytest.raises(generate.DefinitionError, match="the fault bits must be distinct and fit STATUS's u8 faults"):
        generate.check(d)


def test_generation_stops_with_the_sentence(tmp_path):
    broken = tmp_path / "snailproto.toml"
    text = (ROOT / "protocol" / "snailproto.toml").read_text()
    broken.write_text(text.replace("frame_us = 20000", "frame_us = 21000"))
    code = (f"import sys, pathlib; sys.path.insert(0, {str(ROOT / 'protocol')!r}); import generate; "
            f"generate.DEFINITION = pathlib.Path({str(broken)!r}); generate.ROOT = pathlib.Path({str(tmp_path)!r}); "
            "sys.exit(generate.main(['--check']))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and done.stdout == ""
    assert done.stderr == ("snailproto.toml: protocol.frame_us (21000) must be frame_ticks x tick_ns "
                           "(40000 x 500 ns = 20000 us).\n")
