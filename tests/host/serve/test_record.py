"""A live session in the notebook (snailctl.serve.record, experiment.live_record) and out of it as CSV, JSON and
MCAP, read back with the mcap package's own reader."""
import csv
import io
import json

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.experiment import live_record, notebook
from snailctl.serve.record import SessionRecorder
from snailctl.table import calibration

GAIT = {"waveform": "cosine-line", "period_s": 2.0}


def recorded_session(bench, path, frames=120):
    """Record `frames` frames of `bench` walking forward then an emergency stop; (recorder, states seen)."""
    recorder = SessionRecorder(path, "serve", "snailsim://", GAIT, calibration.DEFAULT, bench.board.info)
    seen = []
    bench.listeners += [recorder.on_bench, lambda kind, fields: seen.append((kind, dict(fields)))]
    bench.submit("motion.set_speed", bench.motion.set_speed, 5.0).result()
    for _ in range(frames):
        bench.tick()
    bench.emergency_stop()
    for _ in range(5):
        bench.tick()
    recorder.close()
    return recorder, seen


def test_every_frame_and_command_is_in_the_notebook(bench, tmp_path):
    recorder, seen = recorded_session(bench, tmp_path / "nb.sqlite")
    assert recorder.error is None
    with notebook.open_notebook(tmp_path / "nb.sqlite") as book:
        row, frames, events = live_record.session(book, recorder.session_id)
    states = [fields for kind, fields in seen if kind == "frame"]
    assert row["frames"] == len(frames) == len(states) == 125 and row["frames_dropped"] == 0
    assert row["finished_at"] is not None
    assert [f["board_time_s"] for f in frames] == [s["board_time_s"] for s in states]
    assert [f["x2_mm"] for f in frames] == [s["feet_mm"][1] for s in states]
    assert [(f["tail_us"], f["head_us"]) for f in frames] == [tuple(s["pulses_us"] or (None, None)) for s in states]
    assert [e["method"] for e in events] == ["motion.set_speed", "emergency_stop"]
    assert events[0]["params"] == [5.0] and events[1]["outcome"]["state"] == "HOLD"


def test_the_session_exports_to_mcap_that_the_mcap_reader_reads_back(bench, tmp_path):
    from mcap.reader import make_reader
    recorder, seen = recorded_session(bench, tmp_path / "nb.sqlite")
    out = tmp_path / "s.mcap"
    done = CliRunner().invoke(cli, ["notebook", "export-session", str(recorder.session_id), "--format", "mcap",
                                    "-o", str(out), "--notebook", str(tmp_path / "nb.sqlite")])
    assert done.exit_code == 0, done.output
    with open(out, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(channel.topic, message.log_time, json.loads(message.data))
                    for _, channel, message in reader.iter_messages()]
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(topics) == {"/snail/frame", "/snail/command"}
    assert {summary.schemas[c.schema_id].encoding for c in topics.values()} == {"jsonschema"}
    states = [fields for kind, fields in seen if kind == "frame"]
    frames = [doc for topic, _, doc in messages if topic == "/snail/frame"]
    assert [f["board_time_s"] for f in frames] == [s["board_time_s"] for s in states]
    assert [t for _, t, _ in messages] == sorted(t for _, t, _ in messages)       # in the board's time order
    assert [doc["method"] for topic, _, doc in messages if topic == "/snail/command"] == [
        "motion.set_speed", "emergency_stop"]
    assert messages[-1][1] == round(states[-1]["board_time_s"] * 1e9)


def test_the_session_exports_to_csv_and_json(bench, tmp_path):
    recorder, seen = recorded_session(bench, tmp_path / "nb.sqlite", frames=20)
    book = ["--notebook", str(tmp_path / "nb.sqlite")]
    as_csv = CliRunner().invoke(cli, ["notebook", "export-session", "1", *book])
    rows = list(csv.DictReader(io.StringIO(as_csv.output)))
    assert len(rows) == 25 and rows[0].keys() == set(live_record.FRAME_KEYS)
    as_json = json.loads(CliRunner().invoke(cli, ["notebook", "export-session", "1", "--format", "json", *book]).output)
    assert len(as_json["frames"]) == 25 and as_json["session"]["kind"] == "serve"
    listed = json.loads(CliRunner().invoke(cli, ["notebook", "sessions", "--json", *book]).output)
    assert [s["id"] for s in listed] == [1]
    missing = CliRunner().invoke(cli, ["notebook", "export-session", "7", *book])
    assert missing.exit_code == 2 and "has no live session 7" in missing.output
    binary = CliRunner().invoke(cli, ["notebook", "export-session", "1", "--format", "mcap", *book])
    assert binary.exit_code == 2 and "MCAP is binary: give the file to write with -o FILE" in binary.output


def test_a_notebook_that_cannot_take_the_session_refuses_before_the_board_moves(bench, tmp_path):
    (tmp_path / "folder").mkdir()
    frames = bench.board.status()["frames_ok"]
    with pytest.raises(notebook.UsageError, match="is a folder, not a file"):
        SessionRecorder(tmp_path / "folder", "serve", "snailsim://", GAIT, calibration.DEFAULT, {})
    assert bench.board.status()["frames_ok"] == frames + 1
