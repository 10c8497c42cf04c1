"""Options shared by snailctl's commands; values are checked by the core, not here.

Every option also reads the environment variable named after it, the same for every command:
--phase reads SNAILCTL_PHASE, --port SNAILCTL_PORT, --cycles SNAILCTL_CYCLES; `--help` shows each.
A value that came from the environment is remembered, so that the error handler can name the
variable when the core refuses it.
"""
import functools

import click
from click.core import ParameterSource

from snailctl.errors import UsageError
from snailctl.gait.waveforms import WAVEFORMS

AUTO_PORT = "auto"   # snailctl.board.ports.AUTO (a test holds them equal): importing ports would load pyserial

ENV_PREFIX = "SNAILCTL_"
FROM_ENV = "snailctl.from_env"   # ctx.meta key: {parameter name: environment variable}


def env_name(option_name):
    """The environment variable of an option: --dry-run -> SNAILCTL_DRY_RUN."""
    return ENV_PREFIX + option_name.lstrip("-").upper().replace("-", "_")


def _note_source(ctx, param, value):
    if ctx.get_parameter_source(param.name) is ParameterSource.ENVIRONMENT:
        ctx.meta.setdefault(FROM_ENV, {})[param.name] = param.envvar
    return value


class SnailOption(click.Option):
    """An option whose error hint names its environment variable only when the value came from it."""

    def get_error_hint(self, ctx):
        hint = " / ".join(f"'{x}'" for x in self.opts)
        if ctx is not None and ctx.get_parameter_source(self.name) is ParameterSource.ENVIRONMENT:
            hint += f" (from ${self.envvar})"
        return hint


def option(name, *args, **kwargs):
    """click.option with the option's own SNAILCTL_* variable, shown in --help."""
    kwargs.setdefault("envvar", env_name(name))
    kwargs.setdefault("show_envvar", True)
    kwargs.setdefault("callback", _note_source)
    kwargs.setdefault("cls", SnailOption)
    return click.option(name, *args, **kwargs)


def env_source(ctx, parameter):
    """The environment variable that gave `parameter` its value in this invocation, or None."""
    return ctx.meta.get(FROM_ENV, {}).get(parameter)


_GAIT_PARAMETERS = (("waveform", "waveform"), ("period", "period_s"), ("phase", "phase_text"),
                    ("amplitude", "amplitude_mm"), ("offset", "offset_mm"))


def _gait_options(fn, with_phase):
    options = [
        option("--waveform", type=click.Choice(WAVEFORMS), default="cosine-line", show_default=True,
               help="Actuation schedule: cosine-line (cycle 3T/2) or pure cosine (cycle T)."),
        option("--period", "period_s", default="10", show_default=True, metavar="S",
               help="Period T: seconds, as 10, 10s or 500ms."),
        option("--phase", "phase_text", default="T/2", show_default=True, metavar="PHI",
               help="Phase of L2 behind L1: T/2, 3T/4, 0.5T, 1.25*T, or a time: 2.5s, 2.5, 500ms."),
        option("--amplitude", "amplitude_mm", default="29", show_default=True, metavar="MM",
               help="Amplitude A in mm."),
        option("--offset", "offset_mm", default="113", show_default=True, metavar="MM",
               help="Offset B (mean foot distance) in mm."),
        option("--gait", "gait_path", default=None, metavar="FILE",
               help="A gait file (TOML or CSV: L1, L2 at knots over one cycle, docs/gaits.md) in place of "
                    "the options above."),
    ]
    if with_phase is None:  # optional: the command decides what no phase means
        options[2] = option("--phase", "phase_text", default=None, metavar="PHI",
                            help="Phase of L2 behind L1 (T/2, 3T/4, 2.5s), where the command takes one.")
    elif not with_phase:  # accepted only to say why it does not belong here
        options[2] = click.option("--phase", "phase_text", default=None, hidden=True)

    @functools.wraps(fn)
    def wrapper(waveform, period_s, amplitude_mm, offset_mm, phase_text, gait_path, **kwargs):
        if with_phase is False and phase_text is not None:
            raise UsageError("this command goes through every phase: leave --phase out.")
        gait_args = dict(waveform=waveform, period_s=period_s, phase_text=phase_text,
                         amplitude_mm=amplitude_mm, offset_mm=offset_mm)
        if gait_path is not None:
            ctx = click.get_current_context()
            given = tuple(f"--{name}" for name, param in _GAIT_PARAMETERS if ctx.get_parameter_source(param)
                          in (ParameterSource.COMMANDLINE, ParameterSource.ENVIRONMENT))
            gait_args.update(gait_path=gait_path, given=given)
        return fn(gait_args=gait_args, **kwargs)

    for opt in reversed(options):
        wrapper = opt(wrapper)
    return wrapper


def gait_options(fn):
    """--waveform, --period, --phase, --amplitude, --offset, --gait; the command gets `gait_args`
    (unvalidated; with --gait also gait_path and `given`, the other gait options set)."""
    return _gait_options(fn, with_phase=True)


def gait_options_without_phase(fn):
    """The gait options but --phase, for commands that go through every phase (gait_args phase_text None)."""
    return _gait_options(fn, with_phase=False)


def gait_options_optional_phase(fn):
    """The gait options with --phase optional (gait_args phase_text None when left out)."""
    return _gait_options(fn, with_phase=None)


def make_gait(gait_args):
    """The validated gait for the gait options: a Gait, or the KnotGait of --gait (UsageError if bad)."""
    from snailctl.gait import gaitfile
    return gaitfile.from_args(gait_args)


calibration_option = option(
    "--calibration", "calibration_path", metavar="FILE", default=None,
    help="Calibration TOML file ([tail] and [head]); default: built in (`snailctl calibration` shows it).")

port_option = option(
    "--port", "port_url", metavar="URL", default=AUTO_PORT, show_default=True,
    help="Serial port or pyserial URL: /dev/ttyACM0, COM3, snailsim://, avrsim://..., or auto (find the UNO).")

speed_limit_option = option(
    "--ignore-speed-limit", is_flag=True,
    help="Play a gait faster than the calibration's servo speed (max_mm_s) allows, to see what the servos do.")

friction_option = option(
    "--friction-n", "friction_n", type=float, default=1.0, show_default=True, metavar="N",
    help="Kinetic friction on each moving foot, in N (scales Pa).")

json_option = option("--json", "as_json", is_flag=True, help="Print JSON instead of text (docs/json.md).")
