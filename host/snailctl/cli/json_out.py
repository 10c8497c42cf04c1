"""The --json documents of snailctl's commands, one schema each (docs/json.md states them; a test checks
every command's output against it). Conventions: CRC-32s and build ids are 8 lowercase hex digits,
states, boot codes and faults are names, pulses are in microseconds (`_us`), a value that does not
apply is null, never left out. Every document goes out through dumps(): strict JSON, never NaN or Infinity.
"""
import json
import math

from snailctl.errors import SnailError
from snailctl.wire import defs as P
from snailctl.wire.defs import Boot, Fault, Imu, State


def _not_finite(doc, where=""):
    """Where the first number in `doc` that is not finite is, and what it is ("trials[0].measured_mm is inf")."""
    if isinstance(doc, float) and not math.isfinite(doc):
        return f"{where or 'value'} is {doc}"
    if isinstance(doc, dict):
        items = ((f"{where}.{k}" if where else str(k), v) for k, v in doc.items())
    elif isinstance(doc, (list, tuple)):
        items = ((f"{where}[{i}]", v) for i, v in enumerate(doc))
    else:
        return None
    return next((found for found in (_not_finite(v, w) for w, v in items) if found), None)


def dumps(doc):
    """The JSON text of a command's document: strict JSON. A number that is not finite is refused in one sentence
    (SnailError, exit 1) and nothing is printed: JSON has no NaN or Infinity, and a reader would choke on them."""
    try:
        return json.dumps(doc, allow_nan=False)
    except ValueError:
        raise SnailError(f"the JSON output's {_not_finite(doc)}, not a finite number, which JSON cannot hold: "
                         "nothing is printed.") from None


def hex32(value):
    return f"{int(value):08x}"


def _name(enum, code):
    try:
        return enum(code).name
    except ValueError:
        return f"UNKNOWN_{int(code)}"


def fault_names(bits):
    """The names of the fault bits set, unknown bits as BIT<n>."""
    known = [f.name for f in Fault if bits & f]
    unknown = [f"BIT{i}" for i in range(8) if bits & (1 << i) and not any(f == 1 << i for f in Fault)]
    return known + unknown


def gait(g):
    """A built-in gait, or one from a file (waveform "file", amplitude and offset null, gait_file its path)."""
    from_file = g.waveform == "file"
    return {"waveform": g.waveform, "period_s": g.period_s, "phase_s": g.phase_s, "amplitude_mm": g.amplitude_mm,
            "offset_mm": g.offset_mm, "cycle_s": g.cycle_s, "gait_file": g.source if from_file else None}


def _prediction(p):
    slip = getattr(p, "slip_mm_per_cycle", None)
    return {"phase_s": p.phase_s, "phase_T": p.phase_s / p.period_s, "net_mm_per_cycle": p.net_mm_per_cycle,
            "va_mm_s": p.va_mm_s, "pa_mw": p.pa_mw, "feet_mm_per_cycle": list(p.feet_mm_per_cycle),
            "slip_mm_per_cycle": None if slip is None else [float(x) for x in slip]}


def _model(preds):
    return getattr(preds[0], "model", "quasi-static") if preds else "quasi-static"


def predict(g, pred, friction_n):
    return {"gait": gait(g), "model": _model([pred]), "friction_n": friction_n, **_prediction(pred)}


def sweep(g, preds, friction_n):
    """N phases of one gait: the gait without its phase, a point a phase."""
    return {"over": "phase", "gait": {k: v for k, v in gait(g).items() if k != "phase_s"}, "model": _model(preds),
            "friction_n": friction_n, "points": [dict(_prediction(p), period_s=p.period_s, cycle_s=p.cycle_s)
                                                 for p in preds]}


def period_sweep(gaits, preds, friction_n):
    """One phase at several periods: the gait without its period (and cycle), a point a period."""
    g = {k: v for k, v in gait(gaits[0]).items() if k not in ("period_s", "cycle_s", "phase_s")}
    return {"over": "period", "gait": g, "model": _model(preds), "friction_n": friction_n,
            "points": [dict(_prediction(p), period_s=p.period_s, cycle_s=p.cycle_s) for p in preds]}


def run(g, record, motion):
    """A run: what the board did (board.session.RunRecord) and its motion (model.measure.Motion)."""
    r, m = record, motion
    return {"port": r.port, "gait": gait(g), "cycles": r.cycles_done, "cycles_requested": r.cycles,
            "duration_s": r.duration_s, "predicted_mm": m.predicted_mm, "predicted_mm_s": m.predicted_mm_s,
            "simulated_mm": m.simulated_mm,
            "simulated_feet_mm": None if m.simulated_feet_mm is None else list(m.simulated_feet_mm),
            "measured_mm": m.measured_mm,
            "measured_feet_mm": None if m.measured_feet_mm is None else list(m.measured_feet_mm),
            "table_crc32": hex32(r.table_crc32), "faults": fault_names(r.faults), "interrupted": r.interrupted,
            "terminated": r.terminated, "autorun": r.autorun,
            "board_state": None if r.board_state is None else _name(State, r.board_state),
            "build_id": None if r.build_id is None else hex32(r.build_id), "link": r.link,
            **({} if r.feedback is None else {"feedback": dict(r.feedback), "feedback_cycles": [
                c.as_dict() for c in r.feedback_cycles]})}


def save(g, result):
    r = result
    return {"port": r.port, "gait": gait(g), "saved_crc32": hex32(r.table_crc32), "autorun": r.autorun,
            "cycles": r.cycles, "table_bytes": r.table_bytes, "feedback": r.feedback, "link": r.link}


def _pulse_us(ticks):
    return None if not ticks else ticks * P.TICK_NS / 1000


def status(fields):
    f = fields
    return {"port": f["port"], "state": _name(State, f["state"]), "faults": fault_names(f["faults"]),
            "cycles_done": f["cycles_done"], "frame_in_cycle": f["frame_in_cycle"],
            "tail_pulse_us": _pulse_us(f["ch0_ticks"]), "head_pulse_us": _pulse_us(f["ch1_ticks"]),
            "table_crc32": hex32(f["table_crc32"]) if f["table_crc32"] else None,
            "saved_crc32": hex32(f["saved_crc32"]) if f["saved_crc32"] else None,
            "autorun": bool(f["autorun"]), "boot": _name(Boot, f["boot"]), "imu": _name(Imu, f["imu"]),
            "slip_events": f["slip_events"], "slip_mm": f["slip_um"] / 1000,
            "link": {k: f[k] for k in ("frames_ok", "crc_errors", "resyncs", "duplicates")}}


def info(fields):
    f = fields
    return {"port": f["port"], "magic": hex32(f["magic"]), "proto_version": f["proto_version"],
            "build_id": hex32(f["build_id"]), "table_capacity": f["table_capacity"],
            "table_max_bytes": f["table_max_bytes"], "tick_ns": f["tick_ns"], "frame_us": f["frame_us"],
            "baud": f["baud"], "chunk_data_max": f["chunk_data_max"], "channels": f["channels"],
            "accelerometer": bool(f["sensors"] & 1)}


def calibration(cal, source):
    return {"source": source, **cal.as_dict()}


def ports(infos):
    return [p.as_dict() for p in infos]
