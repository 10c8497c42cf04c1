"""The one exception tree of snailctl, and the only place exit codes live.

Every error a user can meet is a SnailError whose str() is one sentence; the CLI's one handler
prints it as `Error: <sentence>` and exits with its exit_code. Nothing is sent to a board once a
UsageError is raised: input is checked before a port is opened.
"""
import signal

EXIT_OK = 0
EXIT_BOARD = 1          # the board is missing, busy, forbidden, the wrong one, or the link failed; the notebook
                        # cannot be used (busy, read-only, full, damaged)
EXIT_USAGE = 2          # bad input: options, files, URLs (click's own usage errors too)
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT), as a shell reports it
EXIT_TERMINATED = 143   # SIGTERM (128 + 15); SIGHUP 129, SIGQUIT 131: 128 + the signal's number


class SnailError(Exception):
    """Base of every error snailctl reports to the user. str() is one sentence."""

    exit_code = EXIT_BOARD


class UsageError(SnailError):
    """Bad input from the user (phase, period, calibration, limits, port URL): nothing was sent. Exit 2.

    `field` names the value at fault where there is one (a Gait field such as "period_s", or "cycles",
    "friction_n", "points"), so that a front end can say where the value came from."""

    exit_code = EXIT_USAGE

    def __init__(self, message, field=None):
        super().__init__(message)
        self.field = field


class LimitError(UsageError):
    """A planned schedule leaves a channel's calibrated limits."""


class CalibrationError(UsageError):
    """A calibration file that cannot be read, parsed or validated."""


class BoardError(SnailError):
    """The board is missing, busy, forbidden, the wrong board, or the link was lost. Exit 1."""

    exit_code = EXIT_BOARD


class ProtocolError(BoardError):
    """The board answered, but not as the protocol says (bad status, wrong version, bad CRC)."""


class CameraError(SnailError):
    """A real camera (an OpenCV device or stream) that cannot be opened, or stopped giving pictures. Exit 1."""

    exit_code = EXIT_BOARD


class NotebookError(SnailError):
    """The lab notebook cannot be used: busy, read-only, out of space, or damaged. Exit 1.

    `reason` says why as a clause ("the disk is full"), for a sentence that names what was not written."""

    exit_code = EXIT_BOARD

    def __init__(self, message, reason=None):
        super().__init__(message)
        self.reason = reason or message.rstrip(".")


class NotebookUnwritable(NotebookError):
    """The notebook cannot be written (or read) now: locked past the busy timeout, read-only, out of space."""


class NotebookDamaged(NotebookError):
    """The notebook's file is damaged: a page, a table, its schema version or a stored value is not what
    snailctl wrote."""


class Terminated(KeyboardInterrupt):
    """A terminating signal arrived (SIGTERM, SIGHUP, SIGQUIT: the CLI turns each into this): handled as Ctrl-C
    is, so the board stops, then exit 128 + the signal's number (143 for SIGTERM)."""

    def __init__(self, signum=signal.SIGTERM):
        super().__init__(signum)
        self.signum = int(signum)


def stopped_by(interrupt):
    """What a KeyboardInterrupt (or Terminated) stands for, as a sentence names it: "Ctrl-C" or "SIGTERM"."""
    return signal.Signals(interrupt.signum).name if isinstance(interrupt, Terminated) else "Ctrl-C"


def exit_code_stopped_by(what):
    """The exit code after a stop by `what` (stopped_by's words): 130 for Ctrl-C, 128 + the signal otherwise."""
    return EXIT_INTERRUPTED if what == "Ctrl-C" else 128 + signal.Signals[what].value
