"""Message payloads of the snailfw protocol, packed and unpacked from the generated FIELDS table.

A request payload is its request fields; a reply payload is a status byte, then the reply fields
when the status is OK (fields marked `always` are sent with any other status but BAD_LENGTH and
UNKNOWN_MSG: a request the device could not read gets its status alone, as the firmware does). A request
may leave off the fields OPTIONAL names at its end (SAVE's feedback): packed without them when they are not
given, unpacked without them when the payload ends before them.
The NAK is msg 0xFF with status BAD_CRC and nothing else.
"""
import struct

from snailctl.wire import defs as P
from snailctl.wire.defs import FIELDS, OPTIONAL, Msg, Status

NAK = P.NAK_MSG | P.REPLY_FLAG
_STRUCT = {"u8": "B", "u16": "H", "u32": "I", "i16": "h", "i32": "i"}


class BadLength(ValueError):
    """A payload whose length does not fit its message's fields."""


def reply_msg(msg):
    """The msg id of the reply to request `msg`."""
    return (msg | P.REPLY_FLAG) & 0xFF


def fixed_size(fields):
    """Bytes of a field list's fixed part (a trailing rest-of-payload `bytes` adds nothing)."""
    return sum(size or 0 for _, _, size, _ in fields)


def _pack(fields, values, optional=()):
    out = bytearray()
    for name, kind, size, _ in fields:
        if name in optional and name not in values:   # an optional field at the end, left off
            break
        value = values[name]
        if kind == "bytes":
            value = bytes(value)
            if size is not None and len(value) != size:
                raise ValueError(f"field {name} takes {size} bytes, not {len(value)}")
            out += value
        else:
            out += struct.pack("<" + _STRUCT[kind], value)
    return bytes(out)


def _unpack(fields, data, optional=()):
    variable = any(size is None for _, _, size, _ in fields)
    need = fixed_size(fields)
    if optional and len(data) < need:   # the optional fields at the end may be left off, all of them or none
        fields = [f for f in fields if f[0] not in optional]
        need = fixed_size(fields)
    if len(data) < need or (not variable and len(data) != need):
        raise BadLength(f"{len(data)} bytes where {need} were expected")
    out, offset = {}, 0
    for name, kind, size, _ in fields:
        if kind == "bytes":
            end = len(data) if size is None else offset + size
            out[name] = bytes(data[offset:end])
            offset = end
        else:
            (out[name],) = struct.unpack_from("<" + _STRUCT[kind], data, offset)
            offset += size
    return out


def pack_request(msg, **values):
    """The request payload of `msg` from its field values."""
    return _pack(FIELDS[Msg(msg)][0], values, OPTIONAL.get(Msg(msg), ()))


def unpack_request(msg, payload):
    """The request fields of `msg` as a dict; BadLength if the payload does not fit them."""
    return _unpack(FIELDS[Msg(msg)][0], payload, OPTIONAL.get(Msg(msg), ()))


UNREAD = (Status.BAD_LENGTH, Status.UNKNOWN_MSG)


def reply_fields(msg, status):
    """The reply fields sent with `status`: all with OK, none for an unread request, else the `always` ones."""
    if status in UNREAD:
        return []
    fields = FIELDS[Msg(msg)][1]
    return fields if status == Status.OK else [f for f in fields if f[3]]


def pack_reply(msg, status, **values):
    """A reply payload: the status byte, then the fields that go with that status."""
    return bytes([int(status)]) + _pack(reply_fields(msg, status), values)


def unpack_reply(msg, payload):
    """(Status, fields dict) of a reply to `msg`; BadLength or ValueError if it does not parse."""
    if not payload:
        raise BadLength("a reply holds at least its status byte")
    status = Status(payload[0])
    return status, _unpack(reply_fields(msg, status), payload[1:])


def nak_payload():
    """The payload of a NAK: status BAD_CRC alone."""
    return bytes([Status.BAD_CRC])
