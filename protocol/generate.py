#!/usr/bin/env python3
"""Generate everything that follows from the protocol: the firmware header, the host constants and the
PROTOCOL.md tables from snailproto.toml, then the golden vectors (protocol/vectors/*.vec) from snailctl.

    .venv/bin/python protocol/generate.py          # write the generated files (`make generate`)
    .venv/bin/python protocol/generate.py --check  # exit 1 if any is stale (`make generate-check`)

Before writing anything it checks every relation between the definition's values (the frame period is
frame_ticks ticks of the timer's prescaled clock, raw frames fit COBS and the wire, two tables fit the RAM
budget and one the EEPROM, ...) and stops with one sentence when one does not hold.

The vectors are made with the checkout's own snailctl (host/), after its constants are written, so
it needs snailctl's dependencies (numpy): the project's .venv has them.
"""
import pathlib
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
DEFINITION = ROOT / "protocol" / "snailproto.toml"
HEADER = ROOT / "firmware" / "snailfw" / "protocol.h"
PYTHON = ROOT / "host" / "snailctl" / "wire" / "defs.py"
VECTORS = ROOT / "protocol" / "vectors"
SPEC = ROOT / "protocol" / "PROTOCOL.md"
BEGIN_MARK = "<!-- BEGIN GENERATED: protocol/generate.py -->"
END_MARK = "<!-- END GENERATED -->"

SIZES = {"u8": 1, "u16": 2, "u32": 4, "i16": 2, "i32": 4}
STRUCT = {"u8": "B", "u16": "H", "u32": "I", "i16": "h", "i32": "i"}


def load():
    with open(DEFINITION, "rb") as f:
        return tomllib.load(f)


def field_size(field):
    if field["type"] == "bytes":
        return field.get("size")  # None: variable, the rest of the payload
    return SIZES[field["type"]]


def layout(fields):
    """[(name, type, offset, size or None)] for a field list."""
    out, offset = [], 0
    for f in fields:
        size = field_size(f)
        out.append((f["name"], f["type"], offset, size))
        offset = offset + size if size is not None else None
    return out


def fixed_size(fields):
    """Bytes of the fixed part of a field list (a trailing variable `bytes` adds nothing)."""
    return sum(field_size(f) or 0 for f in fields)


def derived(d):
    """The values that follow from the definition, named as the generated files name them."""
    p, t, e = d["protocol"], d["table"], d["eeprom"]
    table_bytes_max = t["header_size"] + 2 * t["channels"] * t["samples_max"]   # u16 samples
    record_size = fixed_size(e["record"])
    feedback = next(m for m in d["message"] if m["name"] == "FEEDBACK")
    block = fixed_size(feedback["request"]) + 2   # FEEDBACK's request payload and its CRC-16
    return {
        "table_bytes_max": table_bytes_max,
        "eeprom_record_size": record_size,
        "eeprom_feedback_block_size": block,
        # SAVE's writes at most (PROTOCOL.md): the magic cleared, the table, the feedback block, bytes 1.. of the
        # record, the magic.
        "eeprom_save_writes_max": 1 + table_bytes_max + block + (record_size - 1) + 1,
    }


class DefinitionError(Exception):
    """A relation between the definition's values does not hold: str() says which, in one sentence."""


def check(d):
    """Every relation the firmware and the host rely on between the definition's values; DefinitionError (one
    sentence naming the values) for the first that does not hold."""
    p, t, e = d["protocol"], d["table"], d["eeprom"]
    v = derived(d)
    header = {f["name"]: f for f in t["header"]}

    def bits(typ):
        return 8 * SIZES[typ]

    cobs_max = p["raw_max"] + -(-p["raw_max"] // 254) + 2   # COBS adds a byte per 254 and the frame two 0x00
    relations = [
        (p["tick_ns"] * p["f_cpu_hz"] == p["timer1_prescaler"] * 10**9,
         f"protocol.tick_ns ({p['tick_ns']}) must be timer1_prescaler / f_cpu_hz "
         f"({p['timer1_prescaler']} / {p['f_cpu_hz']} Hz = {p['timer1_prescaler'] * 1e9 / p['f_cpu_hz']:g} ns)"),
        (p["frame_ticks"] * p["tick_ns"] == p["frame_us"] * 1000,
         f"protocol.frame_us ({p['frame_us']}) must be frame_ticks x tick_ns "
         f"({p['frame_ticks']} x {p['tick_ns']} ns = {p['frame_ticks'] * p['tick_ns'] / 1000:g} us)"),
        (0 < p["frame_ticks"] - 1 <= 0xFFFF,
         f"protocol.frame_ticks ({p['frame_ticks']}) must leave Timer1's TOP (ICR1 = frame_ticks - 1) within 16 bits"),
        (p["raw_max"] == 2 + p["payload_max"] + 2,
         f"protocol.raw_max ({p['raw_max']}) must be seq + msg + payload_max + crc16 ({p['payload_max'] + 4})"),
        (cobs_max == p["frame_wire_max"],
         f"protocol.frame_wire_max ({p['frame_wire_max']}) must be raw_max COBS-encoded between two delimiters "
         f"({cobs_max})"),
        (p["window_bytes"] >= p["frame_wire_max"],
         f"protocol.window_bytes ({p['window_bytes']}) must hold a whole frame ({p['frame_wire_max']} bytes)"),
        (p["chunk_data_max"] + 2 <= p["payload_max"],
         f"protocol.chunk_data_max ({p['chunk_data_max']}) and CHUNK's u16 index must fit payload_max "
         f"({p['payload_max']})"),
        (2 * p["frame_wire_max"] * 10 * 1000 < p["reply_timeout_ms"] * p["baud"],
         f"protocol.reply_timeout_ms ({p['reply_timeout_ms']}) must outlast a whole request and its reply on the "
         f"wire ({2 * p['frame_wire_max'] * 10 * 1000 / p['baud']:.1f} ms at {p['baud']} baud)"),
        (fixed_size(t["header"]) == t["header_size"],
         f"table.header_size ({t['header_size']}) must be the size of the table.header fields "
         f"({fixed_size(t['header'])})"),
        (2 <= t["samples_min"] <= t["samples_max"] < 2 ** bits(header["samples"]["type"]),
         f"table.samples_min ({t['samples_min']}) and samples_max ({t['samples_max']}) must satisfy 2 <= min <= max "
         f"and fit the header's {header['samples']['type']} samples field"),
        (t["samples_max"] << t["phase_frac_bits"] < 2 ** bits(header["step"]["type"]),
         f"table.samples_max << phase_frac_bits ({t['samples_max'] << t['phase_frac_bits']}) must fit the "
         f"{header['step']['type']} phase accumulator"),
        (t["sample_max"] == t["pulse_max_ticks"] * t["sample_units_per_tick"] < 2 ** 16,
         f"table.sample_max ({t['sample_max']}) must be pulse_max_ticks x sample_units_per_tick "
         f"({t['pulse_max_ticks'] * t['sample_units_per_tick']}) and fit a u16 sample"),
        (0 < t["pulse_min_ticks"] < t["pulse_max_ticks"] < p["frame_ticks"],
         f"table.pulse_min_ticks ({t['pulse_min_ticks']}) and pulse_max_ticks ({t['pulse_max_ticks']}) must be "
         f"ordered and shorter than a frame ({p['frame_ticks']} ticks)"),
        (1 <= t["ramp_min"] <= t["ramp_max"] < 2 ** bits(header["ramp_ticks"]["type"]),
         f"table.ramp_min ({t['ramp_min']}) and ramp_max ({t['ramp_max']}) must be ordered, from 1, within "
         f"the header's {header['ramp_ticks']['type']}"),
        (t["cycle_frames_max"] < 2 ** 16,
         f"table.cycle_frames_max ({t['cycle_frames_max']}) must fit STATUS's u16 frame_in_cycle"),
        (2 * v["table_bytes_max"] <= t["ram_budget_bytes"],
         f"two tables of table.samples_max ({t['samples_max']}) samples x {t['channels']} channels "
         f"({2 * v['table_bytes_max']} bytes: in use and staging) must fit table.ram_budget_bytes "
         f"({t['ram_budget_bytes']})"),
        (v["table_bytes_max"] < 2 ** 16,
         f"the largest table ({v['table_bytes_max']} bytes) must fit IDENTIFY's u16 table_max_bytes"),
        (v["eeprom_record_size"] <= e["table_offset"],
         f"the EEPROM record ({v['eeprom_record_size']} bytes) must end before eeprom.table_offset "
         f"({e['table_offset']})"),
        (e["table_offset"] + v["table_bytes_max"] <= e["size"],
         f"the largest table ({v['table_bytes_max']} bytes at eeprom.table_offset {e['table_offset']}, and the "
         f"feedback block's {v['eeprom_feedback_block_size']}) must fit "
         f"the EEPROM ({e['size']} bytes)"),
    ]
    ids = [m["id"] for m in d["message"]] + [p["nak_msg"]]
    relations += [
        (len(set(ids)) == len(ids) and all(0 <= i < p["reply_flag"] for i in ids),
         f"every message id and protocol.nak_msg must be distinct and below reply_flag (0x{p['reply_flag']:02X})"),
        (all(fixed_size(m["request"]) <= p["payload_max"] and 1 + fixed_size(m["reply"]) <= p["payload_max"]
             for m in d["message"]),
         f"every request payload, and every reply's status byte and payload, must fit payload_max "
         f"({p['payload_max']})"),
        (fixed_size([f for f in next(m for m in d["message"] if m["name"] == "BEGIN")["request"]
                     if f["name"] == "header"]) == t["header_size"],
         f"BEGIN's header field must be table.header_size ({t['header_size']}) bytes"),
    ]
    for kind in ("status", "state", "boot", "imu"):
        codes = [s["code"] for s in d[kind]]
        relations.append((len(set(codes)) == len(codes) and all(0 <= c < 256 for c in codes),
                          f"the {kind} codes must be distinct and fit a u8"))
    fault_bits = [s["bit"] for s in d["fault"]]
    relations.append((len(set(fault_bits)) == len(fault_bits) and all(0 <= b < 8 for b in fault_bits),
                      "the fault bits must be distinct and fit STATUS's u8 faults"))
    for holds, sentence in relations:
        if not holds:
            raise DefinitionError(f"{DEFINITION.relative_to(ROOT)}: {sentence}.")
    return v


def c_header(d):
    p, t, v = d["protocol"], d["table"], derived(d)
    lines = [
        "// snailfw wire protocol constants. GENERATED by protocol/generate.py from",
        "// protocol/snailproto.toml: do not edit; run `make generate`.",
        "#ifndef SNAILFW_PROTOCOL_H",
        "#define SNAILFW_PROTOCOL_H",
        "",
        "#include <stdint.h>",
        "",
    ]

    def define(name, value):
        lines.append(f"#define {name} {value}")

    define("SNAIL_PROTO_VERSION", p["version"])
    define("SNAIL_MAGIC", f"0x{p['magic']:08X}UL")
    for key in ("baud", "f_cpu_hz", "timer1_prescaler", "tick_ns", "frame_us", "frame_ticks", "reply_timeout_ms"):
        define(f"SNAIL_{key.upper()}", f"{p[key]}UL" if p[key] > 32767 else p[key])
    for key in ("frame_wire_max", "raw_max", "payload_max", "chunk_data_max", "window_bytes"):
        define(f"SNAIL_{key.upper()}", p[key])
    define("SNAIL_REPLY_FLAG", f"0x{p['reply_flag']:02X}")
    define("SNAIL_MSG_NAK", f"0x{p['nak_msg']:02X}")
    define("SNAIL_DELIMITER", f"0x{p['delimiter']:02X}")
    lines.append("")
    for key, value in t.items():
        if isinstance(value, int):
            define(f"SNAIL_TABLE_{key.upper()}", f"{value}UL" if value > 32767 else value)
    define("SNAIL_TABLE_BYTES_MAX", f"{v['table_bytes_max']}  // header_size + 2 * channels * samples_max")
    lines.append("")
    lines.append("// Table header field offsets (bytes from the start of the table).")
    for name, typ, offset, size in layout(t["header"]):
        define(f"SNAIL_HDR_{name.upper()}", f"{offset}  // {typ}")
    lines.append("")
    lines.append("// Message ids (a reply is id | SNAIL_REPLY_FLAG).")
    for m in d["message"]:
        define(f"SNAIL_MSG_{m['name']}", f"0x{m['id']:02X}")
    lines.append("")
    lines.append("// Status codes: the first byte of every reply's payload.")
    for s in d["status"]:
        define(f"SNAIL_ST_{s['name']}", s["code"])
    lines.append("")
    lines.append("// Player states.")
    for s in d["state"]:
        define(f"SNAIL_STATE_{s['name']}", s["code"])
    lines.append("")
    lines.append("// Boot codes in STATUS.boot.")
    for s in d["boot"]:
        define(f"SNAIL_BOOT_{s['name']}", s["code"])
    lines.append("")
    lines.append("// Sensor states in STATUS.imu.")
    for s in d["imu"]:
        define(f"SNAIL_IMU_{s['name']}", s["code"])
    lines.append("")
    lines.append("// The slip detector and the feedback (PROTOCOL.md, \"Slip detection and feedback\").")
    for key, value in d["feedback"].items():
        if isinstance(value, int):
            define(f"SNAIL_FB_{key.upper()}", f"{value}UL" if value > 32767 else value)
    lines.append("")
    lines.append("// The EEPROM record of the saved table: offsets in bytes.")
    e = d["eeprom"]
    for key in ("size", "magic", "version", "version_feedback", "table_offset", "byte_write_us"):
        define(f"SNAIL_EEPROM_{key.upper()}", f"0x{e[key]:02X}" if key == "magic" else e[key])
    for name, typ, offset, size in layout(e["record"]):
        define(f"SNAIL_EEPROM_REC_{name.upper()}", f"{offset}  // {typ}")
    define("SNAIL_EEPROM_RECORD_SIZE", v["eeprom_record_size"])
    define("SNAIL_EEPROM_FEEDBACK_BLOCK_SIZE", f"{v['eeprom_feedback_block_size']}  // after the table: FEEDBACK's payload, CRC-16")
    define("SNAIL_EEPROM_SAVE_WRITES_MAX", f"{v['eeprom_save_writes_max']}  // byte writes of a SAVE at most")
    lines.append("")
    lines.append("// Fault bits in STATUS.faults.")
    for s in d["fault"]:
        define(f"SNAIL_FAULT_{s['name']}", f"(1u << {s['bit']})")
    lines.append("")
    lines.append("// Payload layouts: offsets and sizes in bytes (request payload; reply after the status byte).")
    for m in d["message"]:
        for kind in ("request", "reply"):
            fields = m[kind]
            base = f"SNAIL_{m['name']}_{'REQ' if kind == 'request' else 'REP'}"
            define(f"{base}_SIZE", fixed_size(fields))
            if any(f.get("optional") for f in fields):   # the size without the optional fields at its end
                define(f"{base}_SIZE_MIN", fixed_size([f for f in fields if not f.get("optional")]))
            for name, typ, offset, size in layout(fields):
                define(f"{base}_{name.upper()}", f"{offset}  // {typ}{'' if size else ', rest of payload'}")
    lines += ["", "#endif  // SNAILFW_PROTOCOL_H", ""]
    return "\n".join(lines)


def py_module(d):
    p, t, v = d["protocol"], d["table"], derived(d)
    out = [
        '"""snailfw wire protocol constants. GENERATED by protocol/generate.py from protocol/snailproto.toml.',
        "",
        "Do not edit; run `make generate`.",
        '"""',
        "from enum import IntEnum",
        "",
    ]
    for key, value in p.items():
        if isinstance(value, int):
            out.append(f"{key.upper()} = {value:#x}" if key in ("magic", "reply_flag", "nak_msg") else f"{key.upper()} = {value}")
    out.append("")
    for key, value in t.items():
        if isinstance(value, int):
            out.append(f"TABLE_{key.upper()} = {value}")
    e = d["eeprom"]
    for key in ("size", "magic", "version", "version_feedback", "table_offset", "byte_write_us"):
        out.append(f"EEPROM_{key.upper()} = {e[key]:#x}" if key == "magic" else f"EEPROM_{key.upper()} = {e[key]}")
    for key, value in d["feedback"].items():
        out.append(f"FB_{key.upper()} = {value}")
    out.append(f"EEPROM_RECORD_FIELDS = {tuple(f['name'] for f in e['record'])!r}")
    out.append(f"EEPROM_RECORD_STRUCT = '<{''.join(STRUCT[f['type']] for f in e['record'])}'")
    hdr = t["header"]
    out.append(f"TABLE_HEADER_FIELDS = {tuple(f['name'] for f in hdr)!r}")
    out.append(f"TABLE_HEADER_STRUCT = '<{''.join(STRUCT[f['type']] for f in hdr)}'")
    out.append("")
    out.append("# Derived values (protocol/generate.py checks every relation between them): the only definitions.")
    out.append(f"TABLE_BYTES_MAX = {v['table_bytes_max']}   # header_size + 2 * channels * samples_max")
    out.append(f"EEPROM_RECORD_SIZE = {v['eeprom_record_size']}")
    out.append(f"EEPROM_FEEDBACK_BLOCK_SIZE = {v['eeprom_feedback_block_size']}   # after the table: FEEDBACK's payload, CRC-16")
    out.append(f"EEPROM_SAVE_WRITES_MAX = {v['eeprom_save_writes_max']}   # byte writes of a SAVE at most")
    out.append("FRAME_S = FRAME_US / 1e6")
    out.append("TICKS_PER_US = 1000 / TICK_NS")
    out.append("REPLY_TIMEOUT_S = REPLY_TIMEOUT_MS / 1e3")
    out.append("EEPROM_BYTE_WRITE_S = EEPROM_BYTE_WRITE_US / 1e6")
    out.append("")

    def enum(cls, items, key):
        out.append(f"class {cls}(IntEnum):")
        for s in items:
            out.append(f"    {s['name']} = {s[key]}")
        out.append("")
        out.append("")

    out.append("")
    enum("Msg", d["message"], "id")
    enum("Status", d["status"], "code")
    enum("State", d["state"], "code")
    enum("Boot", d["boot"], "code")
    enum("Imu", d["imu"], "code")
    out.append("class Fault(IntEnum):")
    for s in d["fault"]:
        out.append(f"    {s['name']} = {1 << s['bit']}")
    out += ["", ""]
    out.append("STATUS_TEXT = {")
    for s in d["status"]:
        out.append(f"    Status.{s['name']}: {s['text']!r},")
    out.append("}")
    out.append("STATE_TEXT = {")
    for s in d["state"]:
        out.append(f"    State.{s['name']}: {s['text']!r},")
    out.append("}")
    out.append("BOOT_TEXT = {")
    for s in d["boot"]:
        out.append(f"    Boot.{s['name']}: {s['text']!r},")
    out.append("}")
    out.append("IMU_TEXT = {")
    for s in d["imu"]:
        out.append(f"    Imu.{s['name']}: {s['text']!r},")
    out.append("}")
    out.append("FAULT_TEXT = {")
    for s in d["fault"]:
        out.append(f"    Fault.{s['name']}: {s['text']!r},")
    out.append("}")
    out.append("")
    out.append("# Per message: (request fields, reply fields); a field is (name, type, size or None, always).")
    out.append("# Type 'bytes' with size None takes the rest of the payload.")
    out.append("FIELDS = {")
    for m in d["message"]:
        def fl(fields):
            return [(f["name"], f["type"], field_size(f), bool(f.get("always", False))) for f in fields]
        out.append(f"    Msg.{m['name']}: ({fl(m['request'])!r}, {fl(m['reply'])!r}),")
    out.append("}")
    out.append("# Request fields a request may leave off its end (absent: not unpacked; the device takes 0).")
    optional = {m["name"]: tuple(f["name"] for f in m["request"] if f.get("optional")) for m in d["message"]}
    out.append("OPTIONAL = {" + ", ".join(f"Msg.{k}: {v!r}" for k, v in optional.items() if v) + "}")
    out.append("")
    return "\n".join(out)


def md_tables(d):
    p, t = d["protocol"], d["table"]
    out = [BEGIN_MARK, "", "## Constants", "", "| name | value |", "|---|---|"]
    for key, value in p.items():
        out.append(f"| `{key}` | {value:#x} |" if isinstance(value, int) and key in ("magic", "reply_flag", "nak_msg")
                   else f"| `{key}` | {value} |")
    for key, value in t.items():
        if not isinstance(value, list):
            out.append(f"| `table.{key}` | {value} |")
    for key, value in derived(d).items():
        out.append(f"| {key} (derived) | {value} |")
    out += ["", "## Table header", "", "| offset | field | type | unit | meaning |", "|---|---|---|---|---|"]
    for f, (name, typ, offset, size) in zip(t["header"], layout(t["header"])):
        out.append(f"| {offset} | `{name}` | {typ} | {f.get('unit', '')} | {f.get('doc', '')} |")
    out += ["", "## Messages", ""]
    for m in d["message"]:
        out += [f"### {m['name']} (0x{m['id']:02X}, reply 0x{m['id'] | p['reply_flag']:02X})", "", m["doc"], ""]
        for kind in ("request", "reply"):
            fields = m[kind]
            title = "Request payload" if kind == "request" else "Reply payload after the status byte"
            if not fields:
                out += [f"{title}: empty.", ""]
                continue
            out += [f"{title} ({fixed_size(fields)} bytes fixed):", "",
                    "| offset | field | type | unit | meaning |", "|---|---|---|---|---|"]
            for f, (name, typ, offset, size) in zip(fields, layout(fields)):
                typ_text = typ if size or typ != "bytes" else "bytes (rest)"
                if typ == "bytes" and size:
                    typ_text = f"bytes[{size}]"
                doc = f.get("doc", "") + (" (sent with every status but BAD_LENGTH and UNKNOWN_MSG)" if f.get("always") else "")
                doc += " (optional: a request may end before it)" if f.get("optional") else ""
                out.append(f"| {offset} | `{name}` | {typ_text} | {f.get('unit', '')} | {doc} |")
            out.append("")
    out += ["## Status codes", "", "| code | name | meaning |", "|---|---|---|"]
    out += [f"| {s['code']} | `{s['name']}` | {s['text']} |" for s in d["status"]]
    out += ["", "## States", "", "| code | name | meaning |", "|---|---|---|"]
    out += [f"| {s['code']} | `{s['name']}` | {s['text']} |" for s in d["state"]]
    out += ["", "## Boot codes", "", "| code | name | meaning |", "|---|---|---|"]
    out += [f"| {s['code']} | `{s['name']}` | {s['text']} |" for s in d["boot"]]
    out += ["", "## Sensor states (STATUS.imu)", "", "| code | name | meaning |", "|---|---|---|"]
    out += [f"| {s['code']} | `{s['name']}` | {s['text']} |" for s in d["imu"]]
    out += ["", "## Slip detection and feedback constants", "", "| name | value | meaning |", "|---|---|---|"]
    out += [f"| `feedback.{k}` | {v} | {d['feedback_doc'].get(k, '')} |" for k, v in d["feedback"].items()]
    e = d["eeprom"]
    out += ["", "## The EEPROM record", "",
            f"{e['size']} bytes; magic 0x{e['magic']:02X}, version {e['version']} (version {e['version_feedback']}: the "
            f"feedback block follows the table), the table at byte "
            f"{e['table_offset']}, {e['byte_write_us'] / 1000:g} ms a byte write. Write order: {e['write_order']}.", "",
            "| offset | field | type | unit | meaning |", "|---|---|---|---|---|"]
    for f, (name, typ, offset, size) in zip(e["record"], layout(e["record"])):
        out.append(f"| {offset} | `{name}` | {typ} | {f.get('unit', '')} | {f.get('doc', '')} |")
    out += ["", "## Fault bits", "", "| bit | name | meaning |", "|---|---|---|"]
    out += [f"| {s['bit']} | `{s['name']}` | {s['text']} |" for s in d["fault"]]
    out += ["", END_MARK]
    return "\n".join(out)


def spec_text(d):
    text = SPEC.read_text()
    head, sep, rest = text.partition(BEGIN_MARK)
    if not sep:
        raise SystemExit(f"{SPEC}: missing the marker {BEGIN_MARK!r}")
    _, sep, tail = rest.partition(END_MARK)
    if not sep:
        raise SystemExit(f"{SPEC}: missing the marker {END_MARK!r}")
    return head + md_tables(d) + tail


def outputs():
    d = load()
    check(d)
    return {HEADER: c_header(d), PYTHON: py_module(d), SPEC: spec_text(d)}


def vector_outputs():
    """{path: text} of the golden vectors, made by the checkout's snailctl (imported only now, so that
    it sees the constants just written)."""
    sys.path[:0] = [str(ROOT / "host"), str(ROOT / "protocol")]
    import golden
    return {VECTORS / name: text for name, text in golden.files().items()}


def main(argv):
    check_only = "--check" in argv
    stale = []
    try:
        code = outputs()
    except DefinitionError as e:
        print(e, file=sys.stderr)
        return 1
    if not check_only:
        write_changed(code)
    for path, text in {**code, **vector_outputs()}.items():
        current = path.read_text() if path.exists() else None
        if current == text:
            continue
        if check_only:
            stale.append(path.relative_to(ROOT))
        else:
            write_changed({path: text})
    if stale:
        print("stale generated files (run `make generate`): " + ", ".join(map(str, stale)), file=sys.stderr)
        return 1
    return 0


def write_changed(files):
    """Write each file whose text differs from `files`' and say so."""
    for path, text in files.items():
        if path.exists() and path.read_text() == text:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
