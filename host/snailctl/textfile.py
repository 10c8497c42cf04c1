"""Reading the small text files a user gives (calibration, robot, gait): capped, UTF-8, one sentence if not; and
the bound on every path a user gives (check_path), read or written.
"""
import os

from snailctl.errors import UsageError

PATH_BYTES_MAX = 4095   # Linux's PATH_MAX (4096 bytes with the closing NUL): the longest path open() takes
NAME_BYTES_MAX = 255    # NAME_MAX: the longest name of one file or folder in a path (ext4, tmpfs, btrfs, XFS)


def toml():
    """tomllib (tomli on Python 3.10), imported when a TOML file is read rather than when a command starts."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    return tomllib


def _size(n):
    return f"{n // (1024 * 1024)} MiB" if n >= 1024 * 1024 else f"{n // 1024} KiB"


def shown_path(path, chars=60):
    """A path for a sentence: whole when short, else its start and its end around an ellipsis."""
    text = str(path)
    return text if len(text) <= chars else f"{text[:chars * 2 // 3]}...{text[-(chars // 3):]}"


def check_path(path, what, field=None, error=None):
    """`path` (str or os.PathLike) if a file can have it: not empty, no NUL character, at most PATH_BYTES_MAX
    bytes and every name in it at most NAME_BYTES_MAX bytes (as the file system encodes it); else `error` (a
    UsageError class, default UsageError) with one sentence naming the `what` ("calibration file") and `field`.
    The bound is checked before the file is opened, so a path no file can have is bad input (exit 2), not an
    error of the operating system's."""
    error = error or UsageError
    try:
        raw = os.fsencode(path)
    except (TypeError, UnicodeError):
        raise error(f"the {what} must be a path, not {shown_path(repr(path))}.", field) from None
    if not raw:
        raise error(f"the {what} path is empty.", field)
    if b"\0" in raw:
        raise error(f"the {what} path {shown_path(repr(os.fsdecode(raw)))} holds a NUL character.", field)
    if len(raw) > PATH_BYTES_MAX:
        raise error(f"the {what} path {shown_path(os.fsdecode(raw))} is {len(raw)} bytes long: a path is at most "
                    f"{PATH_BYTES_MAX} bytes.", field)
    longest = max(raw.split(b"/"), key=len)
    if len(longest) > NAME_BYTES_MAX:
        raise error(f"the {what} path {shown_path(os.fsdecode(raw))} has a name of {len(longest)} bytes: a file's "
                    f"or folder's name is at most {NAME_BYTES_MAX} bytes.", field)
    return path


def csv_error(source, line, error):
    """The sentence for a csv.Error `error` on `line` of `source`: a cell over csv's field limit, or what csv
    says."""
    import csv
    if "field limit" in str(error):
        return f"{source}, line {line}: a cell is over {csv.field_size_limit()} characters, csv's limit."
    return f"{source}, line {line}: {str(error).rstrip('.')}."


def read_text(path, what, max_bytes, error, field=None):
    """The text of the `what` file (e.g. "calibration file") at `path`, read up to max_bytes; `error` (a
    UsageError class) with one sentence when its path is out of bounds (check_path, naming `field`), it cannot
    be read, is larger, or is not UTF-8."""
    check_path(path, what, field, error)
    try:
        with open(path, "rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as e:
        raise error(f"cannot read the {what} {path}: {e.strerror or e}.") from None
    if len(raw) > max_bytes:
        raise error(f"the {what} {path} is over {_size(max_bytes)}: is it the right file?")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"the {what} {path} is not UTF-8 text (byte {e.start}).") from None


def read_toml(path, what, max_bytes, error, field=None):
    """The parsed TOML of the `what` file at `path` (read_text's checks, then one sentence if it is not TOML)."""
    return loads_toml(read_text(path, what, max_bytes, error, field), f"the {what} {path}", error)


NESTING_MAX = 100   # arrays and inline tables within each other; a snailctl file nests 3 at most


def loads_toml(text, source, error):
    """The parsed TOML of `text`; `error` with one sentence naming `source` ("the robot file r.toml") if it is
    not TOML or nests deeper than NESTING_MAX (tomllib recurses once a level: far deeper is a RecursionError)."""
    tomllib = toml()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"{source} is not valid TOML: {e}.") from None
    except RecursionError:
        data = None
    if data is None or _depth(data) > NESTING_MAX:
        raise error(f"{source} nests arrays or tables too deeply: at most {NESTING_MAX} levels.")
    return data


def _depth(value):
    """How many arrays and tables `value` (parsed TOML) nests, itself included."""
    if isinstance(value, dict):
        return 1 + max(map(_depth, value.values()), default=0)
    if isinstance(value, list):
        return 1 + max(map(_depth, value), default=0)
    return 0
