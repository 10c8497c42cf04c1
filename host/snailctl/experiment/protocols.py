"""Experiment protocols: the paper's section IV as built-in names, or a TOML file; every trial planned up front.

A protocol is one waveform, a list of periods T, a list of phases phi and the cycles per trial; its
trials are every (period, phase) pair, periods outer. In place of a waveform a protocol may give a
gait file (`gait = "fastest.toml"`, relative to the protocol's folder, or the knots as an inline table):
then each period is the cycle the knots are played over (default: the file's own) and each phase is
L2's further delay (T the cycle; default 0). `phases = N` means N equidistant phases over
the whole cycle, both ends included: k * cycle / (N - 1). That is the paper's Fig. 9: 9 phases of
pure cosine over T and 13 of cosine-line over 3T/2 are both steps of T/8 (Fig. 6 runs 0 to 3T/2 too).
plan() checks every trial (gait, calibration limits, cycles) before anything is sent.
"""
import math
import os
from dataclasses import dataclass, field
from fractions import Fraction

from snailctl.errors import SnailError, UsageError
from snailctl.gait import gaitfile
from snailctl.gait.phase import parse_phase
from snailctl.gait.schedule import WAVEFORMS, Gait, cycle_of
from snailctl.model import quasistatic
from snailctl.table import build

from snailctl.textfile import read_toml, shown_path

FILE_BYTES_MAX = 1024 * 1024   # a protocol is a few lines; an inline gait of knots some KiB
PHASES_MAX = 1000              # phases of a protocol: a count or a list, at most this many
PERIODS_MAX = 100              # periods of a protocol's list
TRIALS_MAX = 1000              # periods x phases: every trial is planned (a table built) before the first plays
SEGMENTS_MAX = 2_000_000       # a gait file's trials x the segments of its polyline: about 15 s of planning
NAME_CHARS_MAX = 200
KEYS = ("name", "waveform", "periods_s", "phases", "cycles", "amplitude_mm", "offset_mm", "gait")


@dataclass(frozen=True)
class Protocol:
    """What to run: one waveform at each period and phase, `cycles` cycles per trial."""

    name: str
    waveform: str
    periods_s: tuple
    phases: object            # an int (equidistant over the cycle) or a tuple of phase texts / seconds
    cycles: int = 2
    amplitude_mm: float = 29.0
    offset_mm: float = 113.0
    knot_gait: object = None  # a snailctl.gait.knots.KnotGait in place of the waveform (waveform "file")

    def as_dict(self):
        phases = self.phases if isinstance(self.phases, int) else list(self.phases)
        if self.knot_gait is not None:
            return {"name": self.name, "gait": _knots_table(self.knot_gait), "periods_s": list(self.periods_s),
                    "phases": phases, "cycles": self.cycles}
        return {"name": self.name, "waveform": self.waveform, "periods_s": list(self.periods_s),
                "phases": phases, "cycles": self.cycles, "amplitude_mm": self.amplitude_mm,
                "offset_mm": self.offset_mm}


def _knots_table(gait):
    d = gait.as_dict()
    return {k: d[k] for k in gaitfile.TOML_KEYS}


# Section IV: Fig. 7 (pure cosine at T/4 and 3T/4), Fig. 8 (cosine-line at T/2, 3T/4, T), both at the
# T = 10 s of Table I's plots; Fig. 9 (9 and 13 equidistant phases, each at T = 10 s and 5 s).
BUILT_IN = {
    "fig7": Protocol("Fig. 7: pure cosine foot trajectories", "cosine", (10.0,), ("T/4", "3T/4")),
    "fig8": Protocol("Fig. 8: cosine-line foot trajectories", "cosine-line", (10.0,), ("T/2", "3T/4", "T")),
    "fig9-cosine": Protocol("Fig. 9(a): pure cosine phase sweep", "cosine", (10.0, 5.0), 9),
    "fig9-cosine-line": Protocol("Fig. 9(b): cosine-line phase sweep", "cosine-line", (10.0, 5.0), 13),
}


@dataclass
class TrialPlan:
    """One planned trial: its place in the protocol, the phase as written and in seconds, the checked plan."""

    index: int
    phase_label: str
    phase_s: float            # as planned, in [0, cycle] (the gait itself wraps cycle to 0)
    plan: build.Plan = field(repr=False)
    prediction: object = field(repr=False, default=None)   # the quasi-static model's, for the paper's robot

    @property
    def gait(self):
        return self.plan.gait


def _bad(where, what):
    return UsageError(f"{where}: {what}.")


def _positive(where, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < math.inf:
        raise _bad(where, f"{key} must be a number above 0, not {value!r}")
    return float(value)


def _number(where, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _bad(where, f"{key} must be a number, not {value!r}")
    return float(value)


def _gait_file(data, where, folder):
    """The KnotGait of a protocol's `gait` key: a path (relative to `folder`) or an inline table of knots."""
    for key in ("waveform", "amplitude_mm", "offset_mm"):
        if key in data:
            raise _bad(where, f"the gait file gives the whole gait: leave {key} out")
    value = data["gait"]
    if isinstance(value, str):
        path = value if folder is None or os.path.isabs(value) else os.path.join(folder, value)
        return gaitfile.load(path)
    if isinstance(value, dict):
        return gaitfile.parse_dict(value, f"{where}'s gait")
    raise _bad(where, f"gait must be a gait file's path or a table of knots, not {value!r}")


def from_dict(data, where="protocol", folder=None):
    """The Protocol for parsed TOML data; UsageError naming the key for anything wrong."""
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise _bad(where, f"unknown key {unknown[0]!r} (use {', '.join(KEYS)})")
    if "gait" in data:
        knot_gait = _gait_file(data, where, folder)
        data = dict(data, waveform="cosine-line", periods_s=data.get("periods_s", knot_gait.cycle_s),
                    phases=data.get("phases", ["0"]))
    else:
        knot_gait = None
    for key in ("waveform", "periods_s", "phases"):
        if key not in data:
            raise _bad(where, f"the key {key!r} is missing")
    waveform = data["waveform"]
    if waveform not in WAVEFORMS:
        raise _bad(where, f"waveform must be one of {', '.join(WAVEFORMS)}, not {waveform!r}")
    periods = data["periods_s"]
    periods = [periods] if isinstance(periods, (int, float)) and not isinstance(periods, bool) else periods
    if not isinstance(periods, list) or not periods:
        raise _bad(where, "periods_s must be a number or a non-empty list of numbers")
    if len(periods) > PERIODS_MAX:
        raise _bad(where, f"periods_s lists {len(periods)} periods: at most {PERIODS_MAX}")
    periods = tuple(_positive(where, "periods_s", p) for p in periods)
    phases = data["phases"]
    if isinstance(phases, int) and not isinstance(phases, bool):
        if not 1 <= phases <= PHASES_MAX:
            raise _bad(where, f"phases must be a count from 1 to {PHASES_MAX} or a list, not {phases}")
    elif isinstance(phases, list) and len(phases) > PHASES_MAX:
        raise _bad(where, f"phases lists {len(phases)} phases: at most {PHASES_MAX}")
    elif isinstance(phases, list) and phases and all(
            isinstance(p, (str, int, float)) and not isinstance(p, bool) for p in phases):
        phases = tuple(phases)
        for p in phases:
            if isinstance(p, str):
                try:
                    parse_phase(p, 1.0)
                except UsageError as e:
                    raise _bad(where, str(e).rstrip(".")) from None
    else:
        raise _bad(where, 'phases must be a count or a non-empty list such as ["T/4", "3T/4", "2.5s"]')
    cycles = data.get("cycles", 2)
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= 1000:
        raise _bad(where, f"cycles must be a whole number from 1 to 1000, not {cycles!r}")
    trials = len(periods) * (phases if isinstance(phases, int) else len(phases))
    if trials > TRIALS_MAX:
        raise _bad(where, f"{len(periods)} periods times {trials // len(periods)} phases is {trials} trials: a protocol "
                          f"has at most {TRIALS_MAX}")
    if knot_gait is not None:
        segments = len(knot_gait.polyline()[0]) - 1
        if trials * segments > SEGMENTS_MAX:
            raise _bad(where, f"{trials} trials of a gait of {segments} segments (its polyline) are {trials * segments} "
                              f"segments to plan: at most {SEGMENTS_MAX}, so at most {max(1, SEGMENTS_MAX // segments)} "
                              "trials")
    name = data.get("name", where)
    if not isinstance(name, str):
        raise _bad(where, f"name must be text, not {shown_path(repr(name))}")
    if len(name) > NAME_CHARS_MAX:
        raise _bad(where, f"name is {len(name)} characters long: at most {NAME_CHARS_MAX}")
    if knot_gait is not None:
        return Protocol(name, "file", periods, phases, cycles, knot_gait=knot_gait)
    return Protocol(name, waveform, periods, phases, cycles,
                    _number(where, "amplitude_mm", data.get("amplitude_mm", 29.0)),
                    _number(where, "offset_mm", data.get("offset_mm", 113.0)))


def load(name_or_path):
    """A built-in protocol by name (fig7, fig8, fig9-cosine, fig9-cosine-line), else a TOML file's."""
    if name_or_path in BUILT_IN:
        return BUILT_IN[name_or_path]
    if not str(name_or_path).endswith(".toml"):
        raise UsageError(f"unknown protocol {shown_path(repr(name_or_path))}: use one of {', '.join(BUILT_IN)} or a "
                         ".toml file.")
    data = read_toml(name_or_path, "protocol file", FILE_BYTES_MAX, UsageError)
    return from_dict(data, where=str(name_or_path), folder=os.path.dirname(str(name_or_path)))


def _fraction_label(fraction):
    """`3T/8`, `T/2`, `T`, `0` for a multiple of T."""
    if fraction == 0:
        return "0"
    k = "" if fraction.numerator == 1 else str(fraction.numerator)
    return f"{k}T" if fraction.denominator == 1 else f"{k}T/{fraction.denominator}"


def phases_of(protocol, period_s):
    """[(label, phase_s)] for one period: the listed phases, or N equidistant ones over [0, cycle]."""
    if not isinstance(protocol.phases, int):
        out = []
        for p in protocol.phases:
            if isinstance(p, str):
                out.append((p, parse_phase(p, period_s)))
            else:
                out.append((f"{p:g}s", float(p)))
        return out
    n = protocol.phases
    cycle_in_t = Fraction(1 if protocol.knot_gait is not None else cycle_of(protocol.waveform, 1.0)).limit_denominator(8)
    steps = [Fraction(0)] if n == 1 else [cycle_in_t * k / (n - 1) for k in range(n)]
    return [(_fraction_label(f), float(f) * period_s) for f in steps]


def _gait(protocol, period_s, phase_s):
    if protocol.knot_gait is None:
        return Gait(protocol.waveform, period_s=period_s, amplitude_mm=protocol.amplitude_mm,
                    offset_mm=protocol.offset_mm, phase_s=phase_s)
    gait = protocol.knot_gait
    gait = gait if period_s == gait.cycle_s else gait.with_cycle(period_s)
    return gait.shifted(phase_s) if math.fmod(phase_s, period_s) else gait


def plan(protocol, calibration):
    """Every trial of the protocol, checked (UsageError naming the trial): nothing is sent."""
    trials = []
    for period_s in protocol.periods_s:
        for label, phase_s in phases_of(protocol, period_s):
            where = f"trial {len(trials) + 1} ({protocol.waveform}, T = {period_s:g} s, phi = {label})"
            try:
                gait = _gait(protocol, period_s, phase_s)
                the_plan = build.make_plan(gait, calibration, protocol.cycles)
            except SnailError as e:
                raise UsageError(f"{where}: {str(e).rstrip('.')}.") from None
            trials.append(TrialPlan(len(trials), label, phase_s, the_plan, quasistatic.predict(gait)))
    return trials
