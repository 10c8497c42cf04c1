"""The one exception tree of snailctl; the CLI turns each into an exit code and a sentence."""


class SnailError(Exception):
    """Base of every error snailctl reports to the user. str() is one sentence."""

    exit_code = 1


class UsageError(SnailError):
    """Bad input from the user (phase, period, calibration, limits): nothing was sent. Exit 2."""

    exit_code = 2


class LimitError(UsageError):
    """A planned schedule leaves a channel's calibrated limits."""


class CalibrationError(UsageError):
    """A calibration file that cannot be read, parsed or validated."""


class DeviceError(SnailError):
    """The board is missing, busy, forbidden, the wrong device, or the link was lost. Exit 1."""


class ProtocolError(DeviceError):
    """The device answered, but not as the protocol says (bad status, wrong version, bad CRC)."""
