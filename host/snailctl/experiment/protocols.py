"""Experiment protocols: the paper's section IV as built-in names, or a TOML file; every trial planned up front.

A protocol is one waveform, a list of periods T, a list of phases phi and the cycles per trial; its
trials are every (period, phase) pair, periods outer. In place of a waveform a protocol may give a
gait file (`gait = "fastest.toml"`, relative to the protocol's folder, or the knots as an inline table):
then each period is the cycle the knots are played over (default: the file's own) and each phase is
L2's further delay (T the cycle; default 0). `phases = N` means N equidistant phases over
the whole cycle, both ends included: k * cycle / (N - 1). That is the paper's Fig. 9: 9 phases of
pure cosine over T and 13 of cosine-line over 3T/2 are both steps of T/8 (Fig. 6 runs 0 to 3T/2 too).
plan() checks every trial (gait, calibration limits, cycles) before anything is sent.

A statistician's protocol repeats every (period, phase) condition `repeats` times and plays the trials
`order = "listed"` (repeat outer, then period, then phase: the whole design once, then again) or
`order = "random"`, shuffled by `seed` (drawn and recorded when the file gives none, so that --resume plays
the same order). `blocks = "period"` keeps each period's trials together (the periods as listed, each
period's repeats and phases in their order, or shuffled within the block). A trial's place in the order
played is its index; the notebook records it and the trial's repeat.
"""
import math
import os
import random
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
REPEATS_MAX = 100              # repeats of each condition (the trials, repeats included, are at most TRIALS_MAX)
SEED_MAX = 2 ** 32 - 1
ORDERS = ("listed", "random")
BLOCKS = ("none", "period")
KEYS = ("name", "waveform", "periods_s", "phases", "cycles", "amplitude_mm", "offset_mm", "gait", "repeats", "order",
        "seed", "blocks", "ignore_speed_limit")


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
    repeats: int = 1          # each (period, phase) condition this many times
    order: str = "listed"     # or "random" (shuffled by seed)
    seed: int = None          # the shuffle's seed (random order only)
    blocks: str = "none"      # or "period": each period's trials together
    ignore_speed_limit: bool = False   # play gaits faster than the calibration's servos follow (to see what happens)

    def _design(self):
        """The keys of the design beyond the conditions, only where they differ from the default (an older
        snailctl's protocol_json stays as it was)."""
        out = {}
        if self.repeats != 1:
            out["repeats"] = self.repeats
        if self.order != "listed":
            out.update(order=self.order, seed=self.seed)
        if self.blocks != "none":
            out["blocks"] = self.blocks
        if self.ignore_speed_limit:
            out["ignore_speed_limit"] = True
        return out

    def as_dict(self):
        phases = self.phases if isinstance(self.phases, int) else list(self.phases)
        if self.knot_gait is not None:
            return {"name": self.name, "gait": _knots_table(self.knot_gait), "periods_s": list(self.periods_s),
                    "phases": phases, "cycles": self.cycles, **self._design()}
        return {"name": self.name, "waveform": self.waveform, "periods_s": list(self.periods_s),
                "phases": phases, "cycles": self.cycles, "amplitude_mm": self.amplitude_mm,
                "offset_mm": self.offset_mm, **self._design()}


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

    index: int                # the trial's place in the order played, from 0
    phase_label: str
    phase_s: float            # as planned, in [0, cycle] (the gait itself wraps cycle to 0)
    plan: build.Plan = field(repr=False)
    prediction: object = field(repr=False, default=None)   # the quasi-static model's, for the paper's robot
    repeat: int = 1           # which repeat of its condition, from 1
    condition: int = 0        # its (period, phase) condition's place in the listed design, from 0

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
    repeats, order, seed, blocks = _design(data, where)
    conditions = len(periods) * (phases if isinstance(phases, int) else len(phases))
    trials = conditions * repeats
    if trials > TRIALS_MAX:
        times = f" times {repeats} repeats" if repeats > 1 else ""
        phases_n = conditions // len(periods)
        raise _bad(where, f"{len(periods)} periods times {phases_n} phases{times} is {trials} trials: a protocol has "
                          f"at most {TRIALS_MAX}")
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
    ignore = data.get("ignore_speed_limit", False)
    if not isinstance(ignore, bool):
        raise _bad(where, f"ignore_speed_limit must be true or false, not {shown_path(repr(ignore))}")
    design = {"repeats": repeats, "order": order, "seed": seed, "blocks": blocks, "ignore_speed_limit": ignore}
    if knot_gait is not None:
        return Protocol(name, "file", periods, phases, cycles, knot_gait=knot_gait, **design)
    return Protocol(name, waveform, periods, phases, cycles,
                    _number(where, "amplitude_mm", data.get("amplitude_mm", 29.0)),
                    _number(where, "offset_mm", data.get("offset_mm", 113.0)), **design)


def _design(data, where):
    """(repeats, order, seed, blocks) of a protocol's data, checked; a random order without a seed gets one drawn
    here, so that the notebook's copy of the protocol plays the same order again."""
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= REPEATS_MAX:
        raise _bad(where, f"repeats must be a whole number from 1 to {REPEATS_MAX}, not {repeats!r}")
    order = data.get("order", "listed")
    if order not in ORDERS:
        raise _bad(where, f"order must be one of {', '.join(ORDERS)}, not {shown_path(repr(order))}")
    seed = data.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX):
        raise _bad(where, f"seed must be a whole number from 0 to {SEED_MAX}, not {shown_path(repr(seed))}")
    if order == "listed" and seed is not None:
        raise _bad(where, 'seed shuffles the trials of order = "random": leave it out, or give the order')
    if order == "random" and seed is None:
        seed = random.SystemRandom().randrange(SEED_MAX + 1)
    blocks = data.get("blocks", "none")
    if blocks not in BLOCKS:
        raise _bad(where, f"blocks must be one of {', '.join(BLOCKS)}, not {shown_path(repr(blocks))}")
    return repeats, order, seed, blocks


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


def conditions(protocol):
    """[(period_s, phase label, phase_s)]: the protocol's conditions in the listed design, periods outer."""
    return [(period_s, label, phase_s) for period_s in protocol.periods_s
            for label, phase_s in phases_of(protocol, period_s)]


def order_played(protocol):
    """[(condition index, repeat from 1)] in the order the trials play (the module's docstring says how)."""
    listed = list(range(len(conditions(protocol))))
    periods = [c[0] for c in conditions(protocol)]
    if protocol.blocks == "period":
        blocks = [[(k, r) for r in range(1, protocol.repeats + 1) for k in listed if periods[k] == period_s]
                  for period_s in dict.fromkeys(periods)]
    else:
        blocks = [[(k, r) for r in range(1, protocol.repeats + 1) for k in listed]]
    if protocol.order == "random":
        shuffle = random.Random(protocol.seed).shuffle
        for block in blocks:
            shuffle(block)
    played, seen = [], {}
    for k, _ in (trial for block in blocks for trial in block):   # a condition's repeats count in the order played
        seen[k] = seen.get(k, 0) + 1
        played.append((k, seen[k]))
    return played


def plan(protocol, calibration):
    """Every trial of the protocol, in the order played, checked (UsageError naming the trial): nothing is sent.
    A condition repeated is planned once: its repeats share the plan and the prediction."""
    listed = conditions(protocol)
    planned = {}
    trials = []
    for k, repeat in order_played(protocol):
        period_s, label, phase_s = listed[k]
        if k not in planned:
            where = f"trial {len(trials) + 1} ({protocol.waveform}, T = {period_s:g} s, phi = {label})"
            try:
                gait = _gait(protocol, period_s, phase_s)
                planned[k] = (build.make_plan(gait, calibration, protocol.cycles,
                                              ignore_speed_limit=protocol.ignore_speed_limit),
                              quasistatic.predict(gait))
            except SnailError as e:
                raise UsageError(f"{where}: {str(e).rstrip('.')}.") from None
        the_plan, prediction = planned[k]
        trials.append(TrialPlan(len(trials), label, phase_s, the_plan, prediction, repeat, k))
    return trials


def without_speed_limit(protocol):
    """The protocol, its gaits played even where faster than the servos follow (experiment run
    --ignore-speed-limit; the notebook keeps it, so that --resume plays the same)."""
    import dataclasses
    return dataclasses.replace(protocol, ignore_speed_limit=True)


def summary(name, protocol):
    """A protocol in a few numbers, for `experiment list` and `show` (docs/json.md)."""
    phases = protocol.phases if isinstance(protocol.phases, int) else len(protocol.phases)
    return {"name": name, "title": protocol.name, "waveform": protocol.waveform,
            "periods_s": list(protocol.periods_s), "phases": phases, "cycles": protocol.cycles,
            "repeats": protocol.repeats, "order": protocol.order, "seed": protocol.seed, "blocks": protocol.blocks,
            "trials_planned": len(conditions(protocol)) * protocol.repeats}


def trial_summary(trial):
    """One planned trial, for `experiment show`: its place in the order played (from 1), repeat, gait and the
    quasi-static prediction of the paper's robot."""
    g, pred = trial.gait, trial.prediction
    return {"order": trial.index + 1, "repeat": trial.repeat, "waveform": g.waveform, "period_s": g.period_s,
            "phase": trial.phase_label, "phase_s": trial.phase_s, "phase_T": trial.phase_s / g.period_s,
            "cycle_s": g.cycle_s, "cycles": trial.plan.cycles, "predicted_mm": pred.net_mm_per_cycle * trial.plan.cycles,
            "predicted_va_mm_s": pred.va_mm_s}
