"""Options shared by snailctl's commands; values are checked by the core, not here.

Every option also reads the environment variable named after it, the same for every command:
--phase reads SNAILCTL_PHASE, --port SNAILCTL_PORT, --cycles SNAILCTL_CYCLES; `--help` shows each.
Where each value came from (the option or its variable) is remembered, so that the error handler can
name it when the core refuses the value.
"""
import functools

import click
from click.core import ParameterSource

from snailctl.cli import parse
from snailctl.errors import UsageError
from snailctl.gait.waveforms import WAVEFORMS

AUTO_PORT = "auto"   # snailctl.board.ports.AUTO (a test holds them equal): importing ports would load pyserial

ENV_PREFIX = "SNAILCTL_"
SOURCES = "snailctl.sources"   # ctx.meta key: {parameter name: "--option" or "$SNAILCTL_VARIABLE" it came from}


def env_name(option_name):
    """The environment variable of an option: --dry-run -> SNAILCTL_DRY_RUN."""
    return ENV_PREFIX + option_name.lstrip("-").upper().replace("-", "_")


def _note_source(ctx, param, value):
    source = ctx.get_parameter_source(param.name)
    if source is ParameterSource.ENVIRONMENT:
        ctx.meta.setdefault(SOURCES, {})[param.name] = f"${param.envvar}"
    elif source is ParameterSource.COMMANDLINE:
        ctx.meta.setdefault(SOURCES, {})[param.name] = max(param.opts, key=len)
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


def source_of(ctx, parameter):
    """Where `parameter` got its value in this invocation: "--option", "$SNAILCTL_VARIABLE", or None (its
    default, or no such option)."""
    return ctx.meta.get(SOURCES, {}).get(parameter)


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
    speed = option("--speed", "speed_text", default=None, metavar="MM_S",
                   help="In place of --phase: the mean speed to walk at, mm/s (-3 backward); the model's phase "
                        "for it between T/2 and T.")
    if not with_phase and with_phase is not None:
        speed = click.option("--speed", "speed_text", default=None, hidden=True)
    options.insert(3, speed)
    if with_phase is None:  # optional: the command decides what no phase means
        options[2] = option("--phase", "phase_text", default=None, metavar="PHI",
                            help="Phase of L2 behind L1 (T/2, 3T/4, 2.5s), where the command takes one.")
    elif not with_phase:  # accepted only to say why it does not belong here
        options[2] = click.option("--phase", "phase_text", default=None, hidden=True)

    @functools.wraps(fn)
    def wrapper(waveform, period_s, amplitude_mm, offset_mm, phase_text, speed_text, gait_path, **kwargs):
        if with_phase is False and (phase_text is not None or speed_text is not None):
            raise UsageError(f"this command goes through every phase: leave {'--phase' if speed_text is None else '--speed'} out.")
        gait_args = dict(waveform=waveform, period_s=period_s, phase_text=phase_text,
                         amplitude_mm=amplitude_mm, offset_mm=offset_mm)
        if speed_text is not None:
            ctx = click.get_current_context()
            if ctx.get_parameter_source("phase_text") in (ParameterSource.COMMANDLINE, ParameterSource.ENVIRONMENT):
                raise UsageError("--speed picks the phase: give --phase or --speed, not both.")
            gait_args.update(speed_text=speed_text, phase_text=None)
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


def make_gait(gait_args, period_s=None, phys=None):
    """The validated gait of the gait options: the KnotGait of --gait, else the built-in Gait of the others (with
    the period `period_s` in place of --period's when given, the phase text then taken relative to it; with
    --speed, the phase at which the model `phys` (default: the paper's robot) walks at that speed);
    UsageError if a value is bad or --gait comes with another gait option."""
    from snailctl.gait.phase import parse_phase
    from snailctl.gait.schedule import Gait
    path = gait_args.get("gait_path")
    if path is not None:
        given = gait_args.get("given") or ()
        if given:
            raise UsageError(f"the gait file {path} gives the whole gait: leave {given[0]} out.")
        if gait_args.get("speed_text") is not None:
            raise UsageError("--speed picks the phase of a built-in waveform: a gait file gives its own L2, "
                             "leave --speed out.", "target_speed_mm_s")
        from snailctl.gait import gaitfile
        return gaitfile.load(path)
    waveform = gait_args.get("waveform", "cosine-line")
    if period_s is None:
        period_s = parse.seconds(gait_args.get("period_s", 10.0), "period", "period_s")
    amplitude_mm = parse.number(gait_args.get("amplitude_mm", 29.0), "amplitude", "amplitude_mm")
    offset_mm = parse.number(gait_args.get("offset_mm", 113.0), "offset", "offset_mm")
    gait = Gait(waveform, period_s, amplitude_mm, offset_mm)   # every value checked but the phase
    if gait_args.get("speed_text") is not None:
        from snailctl.model import predictions, speed
        mm_s = parse.speed(gait_args["speed_text"], "speed", "target_speed_mm_s")
        phase_s = speed.phase_for_speed(gait, mm_s, phys or predictions.Physics())
        return Gait(waveform, gait.period_s, gait.amplitude_mm, gait.offset_mm, phase_s)
    phase_text = gait_args.get("phase_text")
    if phase_text is None:
        return gait
    return Gait(waveform, gait.period_s, gait.amplitude_mm, gait.offset_mm, parse_phase(phase_text, gait.period_s))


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


def feedback_options(f):
    """--feedback, --slip-target, --slip-event and --robot (the host's robot, for the body's predicted motion)."""
    for decorator in reversed((
            option("--feedback", "feedback", type=click.Choice(["slip", "detect"]), default=None,
                   help="With the board's accelerometer: `slip` walks as fast as the floor allows without slipping "
                        "(the board adapts its speed every cycle), `detect` only counts the slips (docs/feedback.md)."),
            option("--slip-target", "slip_target_mm", type=float, default=0.15, show_default=True, metavar="MM",
                   help="--feedback slip: the slip a cycle to aim at."),
            option("--slip-event", "slip_event_mm", type=float, default=3.0, show_default=True, metavar="MM",
                   help="--feedback: a cycle short by more than this counts as a slip."),
            option("--robot", "robot_path", metavar="FILE", default=None,
                   help="--feedback: the robot (a file or a shipped name: `snailctl robots`) whose feet's friction "
                        "order predicts when the body moves; default: the paper's."))):
        f = decorator(f)
    return f


def json_text(doc):
    """A --json document as its text, strict JSON (json_out.dumps: no NaN or Infinity; json is imported for --json
    only)."""
    from snailctl.cli import json_out
    return json_out.dumps(doc)
