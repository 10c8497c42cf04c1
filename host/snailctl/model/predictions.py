"""One entry for predict and sweep: which model (quasi-static or dynamic), which robot, which servos,
and the sweeps over phase or period; every value checked here, with one sentence when bad."""
import math
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.gait.schedule import check_period
from snailctl.textfile import shown_path
from snailctl.model import quasistatic as model
from snailctl.model import robot as robots
from snailctl.table import calibration as calib

MODELS = ("quasi-static", "dynamic")


def servos_for(model_name, calibration, speed_mm_s=None, jitter_us=None, backlash_mm=None, seed=None,
               robot_servos=None):
    """The Servos of the dynamic model from the CLI's values (None: default), or None for the quasi-static
    model, which refuses them (UsageError). A value the CLI leaves out comes from the robot file's [servos]
    (`robot_servos`), else from the calibration."""
    given = [name for name, value in (("--servo-speed", speed_mm_s), ("--jitter-us", jitter_us),
                                      ("--backlash-mm", backlash_mm), ("--seed", seed)) if value is not None]
    if model_name not in MODELS:
        raise UsageError(f"unknown model {model_name!r}: use one of {', '.join(MODELS)}.", "model_name")
    if model_name == "quasi-static":
        if given:
            raise UsageError(f"{given[0]} belongs to the dynamic model: add --model dynamic.")
        return None
    # The calibration's servos, the slower and the shakier of the two, unless the CLI gives its own values.
    channels = calibration.channels
    own = robot_servos or {}
    speed = own.get("max_mm_s", min(c.max_mm_s for c in channels)) if speed_mm_s is None else speed_mm_s
    jitter = own.get("jitter_us", max(c.jitter_us for c in channels)) if jitter_us is None else jitter_us
    backlash = own.get("backlash_mm", max(c.backlash_mm for c in channels)) if backlash_mm is None else backlash_mm
    from snailctl.model import dynamic
    return dynamic.Servos.from_pulses(calibration, speed, jitter, backlash, seed or 0)


DEFAULT_PERIODS_S = (0.5, 1.0, 2.0, 5.0, 10.0)
PERIODS_MAX = 1000


@dataclass(frozen=True)
class Physics:
    """What a prediction assumes: robot (None: the paper's), friction_n (paper's robot only), servos
    (None: the quasi-static model, else the dynamic model's Servos)."""

    robot: object = None
    friction_n: float = None
    servos: object = None

    @property
    def model_name(self):
        return "quasi-static" if self.servos is None else "dynamic"

    @property
    def is_papers(self):
        """The paper's model and robot, as every figure before robot files."""
        return self.robot is None and self.servos is None


def physics(robot_path=None, friction_n=None, model_name="quasi-static", calibration_path=None,
            speed_mm_s=None, jitter_us=None, backlash_mm=None, seed=None):
    """The checked Physics for the CLI's options (a robot file from its path, else the paper's robot)."""
    robot = robots.load(robot_path)
    model.robot_for(robot, friction_n)  # refuses --friction-n with a robot file
    servos = servos_for(model_name, calib.load(calibration_path), speed_mm_s, jitter_us, backlash_mm, seed,
                        robot.servos if robot is not None else None)
    return Physics(robot, friction_n, servos)


def predict(gait, phys=Physics()):
    """The Prediction of `gait` under `phys`."""
    if phys.servos is None:
        return model.predict(gait, phys.friction_n, phys.robot)
    from snailctl.model import dynamic   # numpy work of its own: only for the dynamic model
    return dynamic.predict(gait, phys.robot, phys.friction_n, phys.servos)


def sweep_phases(gait, points, phys=Physics(), progress=None):
    """The predictions at `points` phases k * cycle / points of `gait` (a gait file: L2 delayed by k * cycle /
    points beyond the file's own timing). progress(done, total): the dynamic model's steps."""
    if phys.servos is None:
        return model.sweep(gait, points, phys.friction_n, phys.robot)
    from snailctl.model import dynamic
    return dynamic.sweep(gait, points, phys.robot, phys.friction_n, phys.servos, progress=progress)


def check_periods(periods_s, written=None, waveform=None):
    """The periods of a period sweep: 1 to PERIODS_MAX finite numbers of seconds above 0, each (given the
    `waveform`, "file" for a gait file's cycle) one whose cycle the board plays (schedule.check_period); else
    UsageError quoting them as `written` (the text they were read from) when given."""
    periods = tuple(periods_s)
    if not 1 <= len(periods) <= PERIODS_MAX or not all(
            isinstance(p, (int, float)) and not isinstance(p, bool) and 0 < p < math.inf for p in periods):
        shown = repr(written) if written is not None else ", ".join(map(repr, periods)) or "none"
        raise UsageError(f"the periods must be 1 to {PERIODS_MAX} finite numbers of seconds above 0, not "
                         f"{shown_path(shown)}.", "periods")
    if waveform is not None:
        for p in periods:
            check_period(float(p), waveform, "period" if waveform != "file" else "cycle", "periods")
    return tuple(float(p) for p in periods)


def sweep_periods(gaits, phys=Physics(), progress=None, done=None):
    """The prediction of each gait of a period sweep (one a period of check_periods), each also appended to
    `done` as it is found (what a Ctrl-C keeps); progress(gaits done, gaits) after each (the dynamic model's)."""
    done = [] if done is None else done
    for k, g in enumerate(gaits):
        done.append(predict(g, phys))
        if progress is not None and phys.servos is not None:
            progress(k + 1, len(gaits))
    return done
