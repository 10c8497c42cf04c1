"""Reading the small text files a user gives (calibration, robot, gait): capped, UTF-8, one sentence if not."""


def toml():
    """tomllib (tomli on Python 3.10), imported when a TOML file is read rather than when a command starts."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    return tomllib


def _size(n):
    return f"{n // (1024 * 1024)} MiB" if n >= 1024 * 1024 else f"{n // 1024} KiB"


def read_text(path, what, max_bytes, error):
    """The text of the `what` file (e.g. "calibration file") at `path`, read up to max_bytes; `error` (a
    UsageError class) with one sentence when it cannot be read, is larger, or is not UTF-8."""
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


def read_toml(path, what, max_bytes, error):
    """The parsed TOML of the `what` file at `path` (read_text's checks, then one sentence if it is not TOML)."""
    text = read_text(path, what, max_bytes, error)
    tomllib = toml()
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"the {what} {path} is not valid TOML: {e}.") from None
