"""The physical robot: each foot's moving mass, normal load and friction coefficients, from a TOML file.

    [[foot]]                      # foot 1 (tail), then foot 2 (middle), then foot 3 (head)
    mass_kg = 0.10                # the mass that moves with this foot
    load_n = 0.98                 # optional: the normal load, default mass_kg * 9.81
    mu_forward = 0.30             # kinetic coefficient sliding toward the head
    mu_backward = 0.30            # kinetic coefficient sliding toward the tail
    mu_static_forward = 0.35      # optional, default the kinetic value; never below it
    mu_static_backward = 0.35
    [servos]                      # optional: the dynamic model's servos, for both (else the calibration's)
    max_mm_s = 200.0              # the fastest a servo moves its foot
    jitter_us = 0.0               # its pulse-to-position jitter, +-us
    backlash_mm = 0.0             # the play of its gears and rack, mm (what `snailctl fit` writes here)

Without a file the robot is the paper's (Robot.paper): equal loads, isotropic friction, no mass, no
static-kinetic difference. A foot's friction forces in N are load_n * mu (kinetic_n, static_n).
load() reads the given path, or a shipped robot by its name (`slippery`, `anchored`: the files in this package's
`robots/` folder, which `snailctl robots` lists), or returns None (the paper's robot); the CLI's --robot also
reads $SNAILCTL_ROBOT.
"""
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np

from snailctl.errors import UsageError
from snailctl.textfile import read_toml

GRAVITY_M_S2 = 9.81
FILE_BYTES_MAX = 64 * 1024
REQUIRED = ("mass_kg", "mu_forward", "mu_backward")
OPTIONAL = ("load_n", "mu_static_forward", "mu_static_backward")
# The [servos] table: the dynamic model's servo keys, bounded as a calibration bounds them
# (snailctl.table.calibration: MAX_MM_S_MAX, JITTER_US_MAX, BACKLASH_MM_MAX; a test holds them equal).
SERVO_BOUNDS = {"max_mm_s": (0.0, 100_000.0, False), "jitter_us": (0.0, 1000.0, True),
                "backlash_mm": (0.0, 100.0, True)}    # (low, high, low allowed)


@dataclass(frozen=True)
class Foot:
    """One foot: moving mass (kg), normal load (N), kinetic and static coefficients toward head / tail."""

    mass_kg: float
    load_n: float
    mu_forward: float
    mu_backward: float
    mu_static_forward: float
    mu_static_backward: float


@dataclass(frozen=True)
class Robot:
    """N feet in a chain, tail first; foot i and i+1 are joined by the actuated length L_i."""

    feet: tuple
    source: str = "the paper's robot"
    servos: dict = field(default_factory=dict, hash=False)   # [servos]: max_mm_s, jitter_us, backlash_mm given

    @classmethod
    def paper(cls, friction_n=1.0, feet=3):
        """The paper's robot: massless, equal isotropic kinetic friction friction_n (N) on every foot."""
        foot = Foot(0.0, float(friction_n), 1.0, 1.0, 1.0, 1.0)
        return cls((foot,) * feet)

    def _array(self, name):
        return np.array([getattr(f, name) for f in self.feet], dtype=float)

    @property
    def masses_kg(self):
        return self._array("mass_kg")

    def kinetic_n(self):
        """(forward, backward) kinetic friction force in N of each foot, arrays of N."""
        loads = self._array("load_n")
        return loads * self._array("mu_forward"), loads * self._array("mu_backward")

    def static_n(self):
        """(forward, backward) static friction threshold in N of each foot."""
        loads = self._array("load_n")
        return loads * self._array("mu_static_forward"), loads * self._array("mu_static_backward")

    def as_dict(self):
        return {"source": self.source, "feet": [dict(vars(f)) for f in self.feet], "servos": dict(self.servos)}


def _foot(where, number, table):
    if not isinstance(table, dict):
        raise UsageError(f"{where}: foot {number} must be a [[foot]] table of {', '.join(REQUIRED)}.")
    unknown = sorted(set(table) - set(REQUIRED) - set(OPTIONAL))
    if unknown:
        raise UsageError(f"{where}: foot {number} has an unknown key {unknown[0]!r} "
                         f"(keys: {', '.join(REQUIRED + OPTIONAL)}).")
    values = {}
    for key in REQUIRED + OPTIONAL:
        if key not in table:
            if key in REQUIRED:
                raise UsageError(f"{where}: foot {number} is missing the key {key!r}.")
            continue
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or value < 0 or value > 1e6:
            shown = f"{value:g}" if isinstance(value, float) else repr(value)[:40]
            raise UsageError(f"{where}: foot {number} {key} must be a finite number from 0 to 1e6, not {shown}.")
        values[key] = float(value)
    values.setdefault("load_n", values["mass_kg"] * GRAVITY_M_S2)
    for way in ("forward", "backward"):
        kinetic, static = f"mu_{way}", f"mu_static_{way}"
        values.setdefault(static, values[kinetic])
        if values[static] < values[kinetic]:
            raise UsageError(f"{where}: foot {number} {static} ({values[static]:g}) must not be below "
                             f"{kinetic} ({values[kinetic]:g}).")
    return Foot(**values)


def _servos(where, table):
    """The [servos] table's values, checked: {key: float} of the keys it gives."""
    if not isinstance(table, dict):
        raise UsageError(f"{where}: servos must be a [servos] table of {', '.join(SERVO_BOUNDS)}.")
    unknown = sorted(set(table) - set(SERVO_BOUNDS))
    if unknown:
        raise UsageError(f"{where}: [servos] has an unknown key {unknown[0]!r} (keys: {', '.join(SERVO_BOUNDS)}).")
    values = {}
    for key, value in table.items():
        low, high, low_allowed = SERVO_BOUNDS[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or not (low <= value if low_allowed else low < value) or value > high:
            shown = f"{value:g}" if isinstance(value, float) else repr(value)[:40]
            span = f"from {low:g} to {high:g}" if low_allowed else f"above {low:g} and at most {high:g}"
            raise UsageError(f"{where}: servos.{key} must be a finite number {span}, not {shown}.")
        values[key] = float(value)
    return values


def from_dict(data, where="robot", feet=None):
    """The Robot for parsed TOML ({'foot': [{...}, ...]}); `feet` the number required (None: 2 or more)."""
    unknown = sorted(set(data) - {"foot", "servos"})
    if unknown:
        raise UsageError(f"{where}: unknown key {unknown[0]!r} (a robot file has [[foot]] tables and a [servos] "
                         "table).")
    tables = data.get("foot", [])
    if not isinstance(tables, list):
        raise UsageError(f"{where}: the feet must be [[foot]] tables, tail first.")
    wanted = f"{feet}" if feet else "2 or more"
    if (feet and len(tables) != feet) or len(tables) < 2:
        raise UsageError(f"{where}: the robot needs {wanted} [[foot]] tables, tail first, not {len(tables)}.")
    robot = Robot(tuple(_foot(where, i + 1, t) for i, t in enumerate(tables)), source=str(where),
                  servos=_servos(where, data.get("servos", {})))
    forward, backward = robot.kinetic_n()
    if forward.sum() <= 0 or backward.sum() <= 0:
        raise UsageError(f"{where}: some foot needs a load and friction in each direction, "
                         "or nothing holds the robot.")
    return robot


def to_toml(robot):
    """A robot file's text for `robot` (every foot's keys, and its [servos]), as from_dict reads it back."""
    lines = [f"# {robot.source}"]
    for foot in robot.feet:
        lines.append("[[foot]]")
        lines += [f"{k} = {v!r}" for k, v in vars(foot).items()]
    if robot.servos:
        lines.append("[servos]")
        lines += [f"{k} = {float(v)!r}" for k, v in robot.servos.items()]
    return "\n".join(lines) + "\n"


def shipped():
    """{name: path} of the robot files this package ships (its `robots/` folder), sorted by name."""
    import importlib.resources
    folder = importlib.resources.files("snailctl.model") / "robots"
    return {p.name[:-len(".toml")]: str(p) for p in sorted(folder.iterdir(), key=lambda p: p.name)
            if p.name.endswith(".toml")}


def description(path):
    """The comment lines a shipped robot file opens with, as one line."""
    lines = []
    for line in pathlib.Path(path).read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def resolve(path_or_name):
    """The file a --robot value names: a shipped robot's name (no folder, no .toml) is its file in the package;
    anything else is a path. UsageError for a bare word that names neither."""
    text = str(path_or_name)
    if any(c in text for c in "/\\."):
        return text
    robots = shipped()
    if text in robots:
        return robots[text]
    import os
    if os.path.exists(text):
        return text
    raise UsageError(f"there is no robot {text!r}: give a robot file (.toml) or one of the shipped robots "
                     f"({', '.join(robots)}; `snailctl robots` lists them).", "robot_path")


def load(path=None, feet=3):
    """The Robot from `path` (or a shipped robot's name), or None (the paper's robot) for None; UsageError if
    bad. A shipped robot's source is its name."""
    if path is None:
        return None
    where = resolve(path)
    data = read_toml(where, "robot file", FILE_BYTES_MAX, UsageError, "robot_path")
    return from_dict(data, where=str(path), feet=feet)
