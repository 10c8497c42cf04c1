"""The parameters `snailctl fit` can fit: robot-file keys (shared by every foot, or one foot's) and the
servos' calibration keys; their start values, their bounds, the robot and servos for a set of values,
and the robot and calibration files that carry the result.

A name is a robot key (mass_kg, load_n, mu_forward, mu_backward, mu_static_forward, mu_static_backward)
for every foot at once (one value: every foot gets it), `footN.KEY` for foot N alone, or a servo key
(max_mm_s, jitter_us, backlash_mm), one value for both servos as the dynamic model takes them. A key the
start robot file leaves out keeps its default while fitting (load_n follows mass_kg, a static coefficient
its kinetic one); a static coefficient the file gives is never below its kinetic one (raised to it).
"""
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.model import dynamic
from snailctl.model import robot as robots
from snailctl.table import calibration as calib
from snailctl.textfile import check_path

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ROBOT_KEYS = robots.REQUIRED + robots.OPTIONAL
SERVO_KEYS = calib.OPTIONAL_KEYS                       # max_mm_s, jitter_us, backlash_mm
DEFAULT_PARAMS = ("mu_forward", "mu_backward")
BOUNDS = {"mass_kg": (0.0, 1e6), "load_n": (0.0, 1e6), "max_mm_s": (1e-3, calib.MAX_MM_S_MAX),
          "jitter_us": (0.0, calib.JITTER_US_MAX), "backlash_mm": (0.0, calib.BACKLASH_MM_MAX)}
MU_BOUNDS = (1e-6, 1e6)
# The size of a typical change of each value: the fit's scale (its first steps are about this large).
SCALES = {"mass_kg": 0.1, "load_n": 1.0, "max_mm_s": 50.0, "jitter_us": 1.0, "backlash_mm": 0.5}
MU_SCALE = 0.05
# The paper's robot as a robot file (snailctl.model.robot.Robot.paper): massless, 1 N of load, mu = 1.
PAPERS_FOOT = {"mass_kg": 0.0, "load_n": 1.0, "mu_forward": 1.0, "mu_backward": 1.0}


@dataclass(frozen=True)
class Param:
    """One fitted value: its name as given, the key it sets, the foot (1-based; None: every foot or a servo
    parameter) and whether it is a robot or a servo parameter."""

    name: str
    key: str
    foot: int = None

    @property
    def kind(self):
        return "servo" if self.key in SERVO_KEYS else "robot"

    @property
    def bounds(self):
        return BOUNDS.get(self.key, MU_BOUNDS)

    @property
    def scale(self):
        return SCALES.get(self.key, MU_SCALE)


def from_names(names, feet=3):
    """The Params of parameter names ('mu_backward', 'foot2.mass_kg', 'jitter_us'); UsageError if bad."""
    names = list(names)
    if not names:
        raise UsageError("name at least one parameter to fit (--params mu_backward,jitter_us,...).", "params")
    params = []
    for name in names:
        foot, _, key = name.rpartition(".")
        number = None
        if foot:
            digits = foot[4:] if foot.startswith("foot") else ""
            number = int(digits) if digits.isdigit() else None
            if number is None or not 1 <= number <= feet or key not in ROBOT_KEYS:
                raise UsageError(f"unknown parameter {name!r}: footN.KEY takes N from 1 to {feet} and a robot key "
                                 f"({', '.join(ROBOT_KEYS)}).", "params")
        elif key not in ROBOT_KEYS + SERVO_KEYS:
            raise UsageError(f"unknown parameter {name!r}: use robot keys ({', '.join(ROBOT_KEYS)}, each also as "
                             f"foot1.KEY ... foot{feet}.KEY) or servo keys ({', '.join(SERVO_KEYS)}).", "params")
        for other in params:
            if other.key == key and (other.foot is None or number is None or other.foot == number):
                raise UsageError(f"{name!r} and {other.name!r} set the same value: name it once.", "params")
        params.append(Param(name, key, number))
    return params


@dataclass
class Start:
    """Where a fit starts: the robot file's [[foot]] tables as written (keys left out stay out), the robot
    they make, its source, the calibration the experiment ran with, and the dynamic model's jitter seed."""

    tables: list
    robot: object
    source: str
    calibration: object
    seed: int = 0

    def servo_values(self):
        """{max_mm_s, jitter_us, backlash_mm} as the dynamic model takes them: the robot file's [servos], else
        from the calibration, the slower and the shakier servo of the two."""
        channels = self.calibration.channels
        values = {"max_mm_s": min(c.max_mm_s for c in channels), "jitter_us": max(c.jitter_us for c in channels),
                  "backlash_mm": max(c.backlash_mm for c in channels)}
        return dict(values, **self.robot.servos)

    def servos_for(self, params, values):
        """The fitted robot file's [servos] table: the start file's, with the fitted servo keys set."""
        table = dict(self.robot.servos)
        table.update({p.key: float(v) for p, v in zip(params, values) if p.kind == "servo"})
        return table

    def value(self, param):
        """The start value of a parameter (a shared robot key: its mean over the feet)."""
        if param.kind == "servo":
            return self.servo_values()[param.key]
        values = [getattr(f, param.key) for f in self.robot.feet]
        if param.foot:
            return values[param.foot - 1]
        return values[0] if len(set(values)) == 1 else sum(values) / len(values)

    def tables_for(self, params, values):
        """The [[foot]] tables with the parameters set (what the fitted robot file holds)."""
        tables = [dict(t) for t in self.tables]
        for p, v in zip(params, values):
            if p.kind == "robot":
                for i in ([p.foot - 1] if p.foot else range(len(tables))):
                    tables[i][p.key] = float(v)
        for table in tables:
            for way in ("forward", "backward"):
                kinetic, static = f"mu_{way}", f"mu_static_{way}"
                if static in table and table[static] < table[kinetic]:
                    table[static] = table[kinetic]
        return tables

    def physics(self, params, values):
        """(Robot, dynamic.Servos) for the values of `params`."""
        robot = robots.from_dict({"foot": self.tables_for(params, values), "servos": self.robot.servos},
                                 where=self.source, feet=3)
        servo = dict(self.servo_values())
        servo.update({p.key: float(v) for p, v in zip(params, values) if p.kind == "servo"})
        servos = dynamic.Servos.from_pulses(self.calibration, servo["max_mm_s"], servo["jitter_us"],
                                            servo["backlash_mm"], self.seed)
        return robot, servos


def start(robot_path, calibration, seed=0):
    """The Start for a robot file (None: the paper's robot) and the experiment's calibration."""
    if robot_path is None:
        tables = [dict(PAPERS_FOOT) for _ in range(3)]
        servos = {}
        source = "the paper's robot"
    else:
        robots.load(robot_path)          # every check, with its sentence
        with open(robot_path, "rb") as f:
            data = tomllib.load(f)
        tables = [dict(t) for t in data["foot"]]
        servos = dict(data.get("servos", {}))
        source = str(robot_path)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise UsageError(f"the seed must be a whole number, not {seed!r}.", "seed")
    robot = robots.from_dict({"foot": tables, "servos": servos}, where=source, feet=3)
    return Start(tables, robot, source, calibration, seed)


def _toml_number(value):
    return repr(float(value))


def robot_toml(tables, comment, servos=None):
    """A robot file's text for [[foot]] tables (keys in the robot file's order) and a [servos] table (the dynamic
    model's servo keys: a fitted backlash_mm lands here), `comment` on top."""
    lines = [f"# {line}" for line in comment.splitlines()]
    names = ("tail", "middle", "head") if len(tables) == 3 else ()
    for i, table in enumerate(tables):
        where = f"  # foot {i + 1}" + (f" ({names[i]})" if names else "")
        lines += ["", "[[foot]]" + where] + [f"{k} = {_toml_number(table[k])}" for k in ROBOT_KEYS if k in table]
    if servos:
        lines += ["", "[servos]  # the dynamic model's, for both servos (over the calibration's)"]
        lines += [f"{k} = {_toml_number(servos[k])}" for k in SERVO_KEYS if k in servos]
    return "\n".join(lines) + "\n"


def calibration_toml(calibration, servo_values, comment):
    """A calibration file's text: `calibration` with the servo keys of `servo_values` set on both servos."""
    lines = [f"# {line}" for line in comment.splitlines()]
    for channel in calibration.channels:
        values = dict(vars(channel), **servo_values)
        lines += ["", f"[{channel.name}]", f"pin = {channel.pin}"]
        lines += [f"{k} = {_toml_number(values[k])}" for k in calib.KEYS + calib.OPTIONAL_KEYS]
    return "\n".join(lines) + "\n"


OUTPUTS = (("output_path", "robot file"), ("calibration_out", "calibration file"))


def check_outputs(**paths):
    """The fit's output paths (output_path, calibration_out: None when not asked for) within textfile.check_path's
    bounds, checked before the fit runs; UsageError naming the option otherwise."""
    for field, what in OUTPUTS:
        if paths.get(field) is not None:
            check_path(paths[field], what, field)


def write(path, text, what, field=None):
    """Write a file the fit made; UsageError (one sentence, naming `field`) if it cannot be written."""
    check_path(path, what, field)
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as e:
        raise UsageError(f"cannot write the {what} {path}: {e.strerror or e}.") from None

