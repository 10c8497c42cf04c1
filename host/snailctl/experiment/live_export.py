"""A live session out of the notebook: CSV (one row a frame), JSON (the session, its frames and commands) and MCAP
(the `mcap` package, the `record` extra: Foxglove Studio replays it), each from live_record.session().

MCAP: one JSON channel a kind of message, each with its JSON Schema: `/snail/frame` (the board's state, pulses,
feet and what plays, one message a 20 ms frame), `/snail/command` (a command and its outcome), stamped with the
board's clock (log_time, ns) so a replay runs at the board's pace.
"""
import json

from snailctl.experiment import export
from snailctl.experiment.live_record import FRAME_KEYS

FRAME_SCHEMA = {"type": "object", "title": "snailctl live frame",
                "properties": {k: {"type": ["string"] if k == "state" else ["number", "null"]} for k in FRAME_KEYS}}
COMMAND_SCHEMA = {"type": "object", "title": "snailctl live command",
                  "properties": {"board_time_s": {"type": "number"}, "method": {"type": "string"},
                                 "params": {}, "outcome": {"type": "object"}}}
TOPICS = {"frame": "/snail/frame", "command": "/snail/command"}


def csv_text(frames):
    """The frames as CSV, one row a frame: the notebook export's writer (a header, empty for a null)."""
    return export.text(frames, [(k, None) for k in FRAME_KEYS], "csv")


def document(row, frames, events):
    return {"session": dict(row), "frames": frames, "commands": events}


def _ns(board_time_s):
    return max(0, round((board_time_s or 0.0) * 1e9))


def write_mcap(path, row, frames, events):
    """Write the session as MCAP to `path` (a file name); the messages written."""
    from mcap.writer import Writer
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="snailctl")
        channels = {}
        for kind, schema in (("frame", FRAME_SCHEMA), ("command", COMMAND_SCHEMA)):
            schema_id = writer.register_schema(name=f"snailctl.{kind}", encoding="jsonschema",
                                               data=json.dumps(schema).encode())
            channels[kind] = writer.register_channel(topic=TOPICS[kind], message_encoding="json", schema_id=schema_id,
                                                     metadata={"port": str(row["port"]), "session": str(row["id"])})
        messages = sorted([(_ns(f["board_time_s"]), "frame", f) for f in frames]
                          + [(_ns(e["board_time_s"]), "command", e) for e in events], key=lambda m: m[0])
        for seq, (ns, kind, doc) in enumerate(messages):
            writer.add_message(channel_id=channels[kind], log_time=ns, publish_time=ns, sequence=seq,
                               data=json.dumps(doc, allow_nan=False).encode())
        writer.finish()
    return len(messages)
