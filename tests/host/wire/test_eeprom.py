"""Tests for snailctl.wire.eeprom: the EEPROM record's bytes, SAVE's write order, and power cuts after every write."""
import random
import struct
import zlib

import pytest

from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import eeprom as wire_eeprom
from snailctl.wire import defs as P
from snailctl.wire.codec import crc16
from snailctl.wire.defs import Boot
from golden.eeprom_images import image, small_table


@pytest.fixture(scope="module")
def big():
    """The largest table: 120 samples, 500 bytes (the record then spans bytes 0..515)."""
    return build.build_table(Gait("cosine-line"), calibration.DEFAULT)


def saved(table, autorun=False, cycles=0, old=wire_eeprom.ERASED):
    return wire_eeprom.apply(old, wire_eeprom.save_writes(old, table, autorun, cycles))


def test_record_layout_follows_the_generated_struct(big):
    rec = wire_eeprom.record_bytes(big, True, 12345)
    data = big.to_bytes()
    assert len(rec) == 16 + len(data) == 516 and rec[16:] == data
    fields = dict(zip(P.EEPROM_RECORD_FIELDS, struct.unpack_from(P.EEPROM_RECORD_STRUCT, rec)))
    assert fields == {"magic": 0x5E, "version": 1, "flags": 1, "reserved": 0, "cycles": 12345,
                      "length": 500, "table_crc32": zlib.crc32(data), "record_crc16": crc16(rec[:14])}
    assert wire_eeprom.record_bytes(big, False, 0)[2] == 0


def test_a_saved_record_boots_loaded_or_autorun(big):
    assert wire_eeprom.boot(wire_eeprom.ERASED) == (Boot.NONE, None, False, 0)
    loaded = wire_eeprom.boot(saved(big))
    assert loaded.boot == Boot.LOADED and loaded.table == big and loaded.saved_crc32 == big.crc32
    auto = wire_eeprom.boot(saved(big, True, 7))
    assert (auto.boot, auto.autorun, auto.cycles, auto.table) == (Boot.AUTORUN, True, 7, big)


def test_write_order_clear_table_head_magic(big):
    writes = wire_eeprom.save_writes(saved(small_table()), big, True, 0)
    addresses = [a for a, _ in writes]
    assert writes[0] == (0, wire_eeprom.CLEARED) and writes[-1] == (0, wire_eeprom.MAGIC)
    middle = addresses[1:-1]
    table_part = [a for a in middle if a >= 16]
    head_part = [a for a in middle if a < 16]
    assert middle == table_part + head_part                    # the whole table before bytes 1..15
    assert table_part == sorted(table_part) and head_part == sorted(head_part)
    assert 0 not in middle and len(set(addresses[1:-1])) == len(middle)


def test_unchanged_bytes_are_not_rewritten(big):
    first = saved(big, True, 0)
    assert wire_eeprom.save_writes(first, big, True, 0) == [(0, wire_eeprom.CLEARED), (0, wire_eeprom.MAGIC)]
    flags_only = wire_eeprom.save_writes(first, big, False, 0)
    new = wire_eeprom.record_bytes(big, False, 0)
    changed = [a for a in range(1, 16) if new[a] != first[a]]
    assert 2 in changed and set(changed) <= {2, 14, 15}
    assert flags_only == [(0, wire_eeprom.CLEARED)] + [(a, new[a]) for a in changed] + [(0, wire_eeprom.MAGIC)]
    assert all(first[a] != v for a, v in wire_eeprom.save_writes(first, small_table(), False, 0)[1:-1])
    on_erased = wire_eeprom.save_writes(wire_eeprom.ERASED, big, False, 0)
    record = wire_eeprom.record_bytes(big, False, 0)
    assert len(on_erased) == sum(1 for b in record[1:] if b != 0xFF) + 1  # the magic, not the clear


def test_forget_clears_the_magic_once(big):
    img = saved(big)
    assert wire_eeprom.forget_writes(img) == [(0, wire_eeprom.CLEARED)]
    gone = wire_eeprom.apply(img, wire_eeprom.forget_writes(img))
    assert wire_eeprom.boot(gone).boot == Boot.NONE and wire_eeprom.forget_writes(gone) == []
    assert wire_eeprom.boot(saved(big, old=gone)).table == big  # the same record again: only the magic changes


def _previous_images(big):
    rng = random.Random(5)
    garbage = bytes(rng.randrange(256) for _ in range(wire_eeprom.SIZE))
    half = wire_eeprom.save_writes(saved(small_table()), big, True, 3)
    return {
        "erased": wire_eeprom.ERASED,
        "small": saved(small_table(), True, 9),
        "big": saved(big),
        "same_as_new": saved(small_table(ch0=(26000, 24000))),
        "forgotten": wire_eeprom.apply(saved(big), [(0, wire_eeprom.CLEARED)]),
        "garbage": garbage,
        "garbage_with_magic": bytes([wire_eeprom.MAGIC]) + garbage[1:],
        "cut_half_way": wire_eeprom.apply(saved(small_table()), half[:len(half) // 2]),
    }


@pytest.mark.parametrize("new", ["small_other", "big"])
@pytest.mark.parametrize("old_name", [
    "erased", "small", "big", "same_as_new", "forgotten", "garbage", "garbage_with_magic", "cut_half_way"])
def test_a_power_cut_after_any_write_leaves_the_previous_table_or_none(big, old_name, new):
    old = _previous_images(big)[old_name]
    table = big if new == "big" else small_table(ch0=(26000, 24000))
    before = wire_eeprom.boot(old)
    writes = wire_eeprom.save_writes(old, table, True, 5)
    img = bytearray(old)
    for k, (address, value) in enumerate(writes):
        verdict = wire_eeprom.boot(bytes(img))
        if k == 0:
            assert verdict == before
        else:
            assert verdict.boot == Boot.NONE, f"after write {k} of {len(writes)}"
        img[address] = value
    assert wire_eeprom.boot(bytes(img)) == (Boot.AUTORUN, table, True, 5)


def test_forget_then_a_cut_save_boots_nothing(big):
    img = wire_eeprom.apply(saved(big), [(0, wire_eeprom.CLEARED)])
    writes = wire_eeprom.save_writes(img, small_table(), False, 0)
    assert writes[0][0] != 0   # the magic is already clear: not written again
    for k in range(len(writes)):
        assert wire_eeprom.boot(wire_eeprom.apply(img, writes[:k])).boot == Boot.NONE


@pytest.mark.parametrize("name, corrupt", [
    ("bad version", lambda t: image(t, version=2)),
    ("record crc", lambda t: wire_eeprom.apply(image(t), [(5, 0x01)])),
    ("table crc", lambda t: wire_eeprom.apply(image(t), [(wire_eeprom.TABLE_OFFSET + 21, t[21] ^ 0x40)])),
    ("table crc field", lambda t: image(t, table_crc32=zlib.crc32(t) ^ 1)),
    ("length + 1", lambda t: image(t, length=len(t) + 1)),
    ("length - 4", lambda t: image(t, length=len(t) - 4)),
    ("length past the end", lambda t: image(t[:1] + bytes([251]) + t[2:], length=20 + 4 * 251)),
    ("format 2", lambda t: image(bytes([2]) + t[1:])),
    ("one sample", lambda t: image(bytes([1, 1]) + t[2:22], length=24)),
    ("ramp 0", lambda t: image(small_table(ramp_ticks=0).to_bytes())),
    ("ramp 51", lambda t: image(small_table(ramp_ticks=51).to_bytes())),
    ("step 0", lambda t: image(small_table(step=0).to_bytes())),
    ("home below min", lambda t: image(small_table(home_ticks=(1500, 3000)).to_bytes())),
    ("max above 5000", lambda t: image(small_table(max_ticks=(4400, 5001)).to_bytes())),
    ("sample 40001", lambda t: image(small_table(ch1=(23000, 40001)).to_bytes())),
])
def test_a_record_failing_any_check_boots_corrupt(name, corrupt):
    good = small_table().to_bytes()
    assert wire_eeprom.boot(image(good)).boot == Boot.LOADED
    verdict = wire_eeprom.boot(corrupt(good))
    assert verdict == (Boot.CORRUPT, None, False, 0), name
    assert verdict.saved_crc32 == 0


def test_a_magic_of_another_value_is_no_record():
    for magic in (0x00, 0x5D, 0x5F, 0xFF):
        assert wire_eeprom.boot(image(small_table().to_bytes(), magic=magic)).boot == Boot.NONE


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError):
        wire_eeprom.boot(bytes(1023))
    with pytest.raises(ValueError):
        wire_eeprom.save_writes(wire_eeprom.ERASED, small_table(), True, 2 ** 32)


FEEDBACK = bytes(range(1, 24))   # 23 request bytes; the record keeps them whatever they say


def test_a_record_keeping_the_feedback_is_the_old_record_with_version_2_and_the_block_after_the_table():
    t = small_table()
    data = t.to_bytes()
    plain, kept = wire_eeprom.record_bytes(t, True, 3), wire_eeprom.record_bytes(t, True, 3, FEEDBACK)
    assert plain[1] == 1 and kept[1] == 2 and kept[2:14] == plain[2:14]
    assert kept[16:16 + len(data)] == data
    assert kept[16 + len(data):] == FEEDBACK + struct.pack("<H", crc16(FEEDBACK))   # CRC-16/CCITT-FALSE, LE
    img = saved(t, True, 3)
    fed = wire_eeprom.apply(wire_eeprom.ERASED, wire_eeprom.save_writes(wire_eeprom.ERASED, t, True, 3, FEEDBACK))
    assert wire_eeprom.boot(fed) == wire_eeprom.boot(img) and wire_eeprom.boot(img).boot == Boot.AUTORUN
    assert wire_eeprom.saved_feedback(fed) == FEEDBACK and wire_eeprom.saved_feedback(img) is None
    at = 16 + len(data)
    for broken in ([(at, FEEDBACK[0] ^ 1)], [(at + 23, 0)], [(1, 3)]):
        assert wire_eeprom.boot(wire_eeprom.apply(fed, broken)).boot == Boot.CORRUPT, broken
    # the writes: the table, the block, then bytes 1..15, then the magic
    writes = wire_eeprom.save_writes(wire_eeprom.ERASED, t, True, 3, FEEDBACK)
    addresses = [a for a, _ in writes]
    assert addresses[-1] == 0 and max(addresses) == at + 24 and addresses.index(at + 24) < addresses.index(1)
