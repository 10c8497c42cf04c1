"""Tests for protocol/vectors: the committed files are fresh, and their run records are the player's output."""
import zlib

import pytest

import golden
from snailctl.table import build
from snailctl.table.player import run_pulses
from snailctl.wire.defs import State, Status
from snailctl.wire.table import Table, check_header, check_samples, parse_header
from tests.support.vectors import VECTOR_DIR


def _records(text):
    out = []
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        kind, *pairs = line.split(" ")
        out.append((kind, dict(p.split("=", 1) for p in pairs)))
    return out


@pytest.fixture(scope="module")
def generated():
    return golden.files()


def test_committed_vector_files_are_fresh(generated):
    for name, text in generated.items():
        path = VECTOR_DIR / name
        assert path.exists(), f"{path} is missing: run `make generate`"
        assert path.read_text() == text, f"{path} is stale: run `make generate`"


def test_tables_vec_is_small_and_well_formed():
    text = (VECTOR_DIR / "tables.vec").read_text()
    assert len(text.encode()) < 200_000
    kinds = {kind for kind, _ in _records(text)}
    assert kinds == {"table", "run", "refused", "live"}


def _tables(text):
    tables = {}
    for kind, r in _records(text):
        if kind == "table":
            data = bytes.fromhex(r["bytes"])
            assert int(r["crc32"], 16) == zlib.crc32(data)
            assert check_header(parse_header(data[:20])) == Status.OK
            table = Table.from_bytes(data)
            assert check_samples(table) == Status.OK and table.to_bytes() == data
            tables[r["name"]] = table
    return tables


def test_run_records_are_the_players_output():
    text = (VECTOR_DIR / "tables.vec").read_text()
    tables = _tables(text)
    runs = [r for kind, r in _records(text) if kind == "run"]
    assert len(runs) >= 8
    for r in runs:
        table = tables[r["table"]]
        held = None if r["from"] == "home" else tuple(int(v) for v in r["from"].split(","))
        frames, cycles = int(r["frames"]), int(r["cycles"])
        out, player = run_pulses(table, frames, cycles=cycles, held=held)
        assert [int(v) for v in r["ch0"].split(",")] == [p[0] for p in out], r["name"]
        assert [int(v) for v in r["ch1"].split(",")] == [p[1] for p in out], r["name"]
        assert int(r["state"]) == player.state


def test_the_vectors_cover_the_edge_cases():
    text = (VECTOR_DIR / "tables.vec").read_text()
    tables = _tables(text)
    runs = {r["name"]: r for kind, r in _records(text) if kind == "run"}
    assert any(r["cycles"] == "1" and int(r["state"]) == State.HOLD and r["from"] == "home" for r in runs.values())
    assert {"cosine_line_t10_half", "cosine_line_t3p7_3q", "cosine_t5_quarter"} <= set(tables)
    for name, r in runs.items():
        table = tables[r["table"]]
        held = None if r["from"] == "home" else tuple(int(v) for v in r["from"].split(","))
        assert int(r["frames"]) > build.ramp_frames(table, held) + table.cycle_frames or r["cycles"] != "0", name
    clamp = tables["clamp_n4"]
    ch0 = [int(v) for v in runs["clamp_home"]["ch0"].split(",")]
    ch1 = [int(v) for v in runs["clamp_home"]["ch1"].split(",")]
    assert min(clamp.ch0) < 8 * clamp.min_ticks[0] and max(clamp.ch0) > 8 * clamp.max_ticks[0]
    assert {clamp.min_ticks[0], clamp.max_ticks[0]} <= set(ch0)
    assert {clamp.min_ticks[1], clamp.max_ticks[1]} <= set(ch1)
    assert build.first_setpoint(tables["home_first"]) == tables["home_first"].home_ticks
    assert build.ramp_frames(tables["home_first"]) == 1
    assert tables["big_ramp"].ramp_ticks == 50 and build.ramp_frames(tables["big_ramp"]) > 50


def test_refused_records_are_the_players_refusals():
    text = (VECTOR_DIR / "tables.vec").read_text()
    tables = _tables(text)
    refused = [r for kind, r in _records(text) if kind == "refused"]
    assert len(refused) >= 3
    for r in refused:
        table = tables[r["table"]]
        held = tuple(int(v) for v in r["from"].split(","))
        assert int(r["status"]) == Status.HELD_OUTSIDE
        assert any(not table.min_ticks[ch] <= held[ch] <= table.max_ticks[ch] for ch in (0, 1)), r["name"]
        with pytest.raises(ValueError):
            run_pulses(table, 5, held=held)
    # every run record from held pulses starts within the limits (the ramp never leaves them)
    for kind, r in _records(text):
        if kind == "run" and r["from"] != "home":
            held, table = [int(v) for v in r["from"].split(",")], tables[r["table"]]
            assert all(table.min_ticks[ch] <= held[ch] <= table.max_ticks[ch] for ch in (0, 1)), r["name"]


def test_live_records_play_the_head_delay_behind():
    """Independently of the Player's state machine: once RUN plays at a constant step and delay (set before START),
    frame k of RUN shows the tail at phase k * step and the head at k * step - delay, modulo the cycle."""
    from snailctl.table.build import ramp_frames
    from snailctl.table.player import pulse_at
    text = (VECTOR_DIR / "tables.vec").read_text()
    tables = _tables(text)
    lives = {r["name"]: r for kind, r in _records(text) if kind == "live"}
    assert len(lives) >= 3
    r = lives["set_before_start"]
    (at, step, delay, slew), = [tuple(int(v) for v in c.split(":")) for c in r["changes"].split(",")]
    table = tables[r["table"]]
    ch0, ch1 = ([int(v) for v in r[key].split(",")] for key in ("ch0", "ch1"))
    clamp = lambda ch, v: min(max(v, table.min_ticks[ch]), table.max_ticks[ch])   # noqa: E731
    first = next(k for k in range(len(ch0)) if (ch0[k], ch1[k]) == (clamp(0, pulse_at(table.ch0, 0)),
                                                               clamp(1, pulse_at(table.ch1, table.wrap - delay))))
    for k in range(first + 1, len(ch0)):
        pos = (k - first - 1) * step % table.wrap
        assert ch0[k] == clamp(0, pulse_at(table.ch0, pos)), k
        assert ch1[k] == clamp(1, pulse_at(table.ch1, (pos - delay) % table.wrap)), k
    assert first >= ramp_frames(table) - 1
