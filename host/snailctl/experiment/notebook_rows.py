"""What a value the notebook stores must be, checked as it leaves the file: the type its column declares,
a finite number, strict JSON (no NaN, no Infinity) in a `_json` column, and for the columns the commands
decode, the thing they decode to (a gait, a protocol, a calibration, three feet). Standard library only;
the decoders load the core when they run.

A problem is a clause that names the row and the column ("trial 3's gait_json is not JSON (...)"), for
the notebook's one sentence ("the notebook F is damaged: <problem>; ...").
"""
import json
import math

from snailctl.errors import SnailError

NUMBER_TYPES = (int, float)


def _reject_constant(name):
    raise ValueError(f"{name} is not a number JSON allows")


def _finite_float(text):
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text} is beyond what a number holds")
    return value


def loads(text):
    """Strict JSON: NaN, Infinity and numbers too large to hold are refused (ValueError)."""
    return json.loads(text, parse_constant=_reject_constant, parse_float=_finite_float)


def finite_or_none(value):
    """`value` with every float that is not finite turned into None (for JSON that must stay strict)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value


def dumps(value):
    """JSON text for a `_json` column or a kept write: strict, a value that is not finite stored as null."""
    return json.dumps(finite_or_none(value), allow_nan=False)


def _name(value):
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def value_problem(where, column, declared, notnull, value):
    """What is wrong with one stored value (a clause), or None. `declared` is the column's SQL type."""
    what = f"{where}'s {column}"
    if value is None:
        return f"{what} is empty (null)" if notnull else None
    if declared == "INTEGER":
        if not isinstance(value, int):
            return f"{what} is {_name(value)}, not a whole number"
    elif declared == "REAL":
        if not isinstance(value, NUMBER_TYPES):
            return f"{what} is {_name(value)}, not a number"
        if not math.isfinite(value):
            return f"{what} is {value}, not a finite number"
    elif declared == "TEXT":
        if not isinstance(value, str):
            return f"{what} is {_name(value)}, not text"
        if column.endswith("_json"):
            try:
                loads(value)
            except ValueError as e:
                return f"{what} is not JSON ({_first_line(e)})"
    return None


def _first_line(e):
    return str(e).splitlines()[0] if str(e) else type(e).__name__


def row_problem(where, columns, row):
    """The first problem of a row ({column: value}) against `columns` ([(name, declared, notnull)]), or None.
    A column the row lacks is a problem of the schema, found when the notebook opens."""
    for name, declared, notnull in columns:
        if name in row:
            problem = value_problem(where, name, declared, notnull, row[name])
            if problem:
                return problem
    return None


def _gait(data):
    from snailctl.gait import gaitfile
    if not isinstance(data, dict):
        raise ValueError("not a JSON object")
    return gaitfile.from_json(data)


def _feet(data):
    if data is None:
        return None
    if not (isinstance(data, list) and len(data) == 3
            and all(isinstance(x, NUMBER_TYPES) and not isinstance(x, bool) for x in data)):
        raise ValueError("not a list of three numbers of mm")
    return data


def _object(data):
    if not isinstance(data, dict):
        raise ValueError("not a JSON object")
    return data


def _protocol(data, where):
    from snailctl.experiment import protocols
    if not isinstance(data, dict):
        raise ValueError("not a JSON object")
    return protocols.from_dict(data, where=where)


def calibration(data, where="the notebook's calibration"):
    """The Calibration of a calibration_json's parsed data (as a Calibration's as_dict() wrote it)."""
    from snailctl.table import calibration as calib
    channels = _object(data)["channels"]
    if not isinstance(channels, list) or not all(isinstance(c, dict) and "name" in c for c in channels):
        raise ValueError("its channels are not a list of named tables")
    return calib.from_dict({c["name"]: {k: v for k, v in c.items() if k not in ("name", "pin")} for c in channels},
                           where=where)


# {column: (what it decodes to, the decoder)}: the columns a command decodes; every other `_json` column
# needs only to be strict JSON.
DECODERS = {
    "gait_json": ("a gait", lambda data, where: _gait(data)),
    "protocol_json": ("a protocol", _protocol),
    "calibration_json": ("a calibration", calibration),
    "predicted_feet_json": ("three feet", lambda data, where: _feet(data)),
    "device_feet_json": ("three feet", lambda data, where: _feet(data)),
    "run_json": ("a run", lambda data, where: _object(data)),
    "columns_json": ("a trajectory's columns", lambda data, where: _object(data)),
}


def decode(where, column, text):
    """(the decoded value, None), or (None, the problem) for a `_json` column's text."""
    if text is None:
        if column == "device_feet_json":
            return None, None
        return None, f"{where}'s {column} is empty (null)"
    try:
        data = loads(text)
    except (TypeError, ValueError) as e:
        return None, f"{where}'s {column} is not JSON ({_first_line(e)})"
    if column not in DECODERS:
        return data, None
    what, decoder = DECODERS[column]
    try:
        return decoder(data, where), None
    except (SnailError, TypeError, ValueError, KeyError, AttributeError, IndexError) as e:
        return None, f"{where}'s {column} is not {what} ({_first_line(e)})"
