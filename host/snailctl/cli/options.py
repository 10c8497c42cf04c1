"""Options shared by snailctl's commands (gait, calibration, port, json); values are checked by the core."""
import functools

import click

from snailctl.board import ports
from snailctl.errors import UsageError
from snailctl.gait import calibration as calib
from snailctl.gait.schedule import WAVEFORMS, Gait


def _gait_options(fn, with_phase):
    options = [
        click.option("--waveform", type=click.Choice(WAVEFORMS), default="cosine-line", show_default=True,
                     help="Actuation schedule: cosine-line (cycle 3T/2) or pure cosine (cycle T)."),
        click.option("--period", "period_s", default="10", show_default=True, metavar="S",
                     help="Period T in seconds."),
        click.option("--phase", "phase_text", default="T/2", show_default=True, metavar="PHI",
                     help="Phase of L2 behind L1: T/2, 3T/4, 0.5T, 1.25*T, 2.5s or 2.5 (seconds)."),
        click.option("--amplitude", "amplitude_mm", default="29", show_default=True, metavar="MM",
                     help="Amplitude A in mm."),
        click.option("--offset", "offset_mm", default="113", show_default=True, metavar="MM",
                     help="Offset B (mean foot distance) in mm."),
    ]
    if with_phase is None:  # optional: the command decides what no phase means
        options[2] = click.option("--phase", "phase_text", default=None, metavar="PHI",
                                  help="Phase of L2 behind L1 (T/2, 3T/4, 2.5s), where the command takes one.")
    elif not with_phase:  # accepted only to say why it does not belong here
        options[2] = click.option("--phase", "phase_text", default=None, hidden=True)

    @functools.wraps(fn)
    def wrapper(waveform, period_s, amplitude_mm, offset_mm, phase_text, **kwargs):
        if with_phase is False and phase_text is not None:
            raise UsageError("this command goes through every phase: leave --phase out.")
        gait_args = dict(waveform=waveform, period_s=period_s, phase_text=phase_text,
                         amplitude_mm=amplitude_mm, offset_mm=offset_mm)
        return fn(gait_args=gait_args, **kwargs)

    for option in reversed(options):
        wrapper = option(wrapper)
    return wrapper


def gait_options(fn):
    """--waveform, --period, --phase, --amplitude, --offset; the command gets `gait_args` (unvalidated)."""
    return _gait_options(fn, with_phase=True)


def gait_options_without_phase(fn):
    """The gait options but --phase, for commands that go through every phase (gait_args phase_text None)."""
    return _gait_options(fn, with_phase=False)


def gait_options_optional_phase(fn):
    """The gait options with --phase optional (gait_args phase_text None when left out)."""
    return _gait_options(fn, with_phase=None)


def make_gait(gait_args):
    """The validated Gait for the gait options (UsageError for bad values)."""
    return Gait.from_text(**gait_args)


calibration_option = click.option(
    "--calibration", "calibration_path", metavar="FILE", envvar=calib.ENV_VAR, default=None,
    help="Calibration TOML file ([tail] and [head]); default: $SNAILCTL_CALIBRATION, else built-in.")

port_option = click.option(
    "--port", "port_url", metavar="URL", envvar="SNAILCTL_PORT", default=ports.AUTO, show_default=True,
    help="Serial port or pyserial URL: /dev/ttyACM0, COM3, snailsim://, avrsim://..., or auto (find the UNO).")

json_option = click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
