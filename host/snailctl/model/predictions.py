"""One entry for predict and sweep: which model (quasi-static or dynamic), which robot, which servos,
and the sweeps over phase or period; every value checked here, with one sentence when bad."""
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.gait import gaitfile
from snailctl.gait.schedule import Gait
from snailctl.model import dynamic, quasistatic as model
from snailctl.model import robot as robots
from snailctl.table import calibration as calib

DEFAULT_PERIODS = "0.5,1,2,5,10"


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
    servos = dynamic.servos_for(model_name, calib.load(calibration_path), speed_mm_s, jitter_us, backlash_mm, seed)
    return Physics(robot, friction_n, servos)


def predict(gait, phys=Physics()):
    """The Prediction of `gait` under `phys`."""
    if phys.servos is None:
        return model.predict(gait, phys.friction_n, phys.robot)
    return dynamic.predict(gait, phys.robot, phys.friction_n, phys.servos)


def sweep_phases(gait_args, points, phys=Physics(), periods_text=None):
    """(gait, predictions at `points` phases) for the gait options without a phase (a gait file: L2 delayed
    by k * cycle / points beyond the file's own timing)."""
    if gait_args.get("phase_text") is not None:
        raise UsageError("this command goes through every phase: leave --phase out.")
    if periods_text is not None:
        raise UsageError("--periods belongs to sweep --over period.")
    gait = gaitfile.from_args(gait_args)
    if phys.servos is None:
        return gait, model.sweep(gait, points, phys.friction_n, phys.robot)
    return gait, dynamic.sweep(gait, points, phys.robot, phys.friction_n, phys.servos)


def sweep_periods(gait_args, periods_text=None, phys=Physics(), check=None):
    """(gaits, predictions) at each period of `periods_text` ('0.5,1,2'), the phase text (default T/2)
    taken relative to each period (a gait file: its knots played over each period as the cycle); `check(gaits)` may refuse them (the servos' speed) before any is predicted."""
    periods = model.periods_from_text(DEFAULT_PERIODS if periods_text is None else periods_text)
    if gait_args.get("gait_path") is not None:   # a gait file: each period is its cycle
        gait = gaitfile.from_args(gait_args)
        gaits = [gait.with_cycle(period_s) for period_s in periods]
    else:
        args = {k: gait_args.get(k) for k in gaitfile.GAIT_ARGS}
        args["phase_text"] = args["phase_text"] or "T/2"
        gaits = [Gait.from_text(**dict(args, period_s=period_s)) for period_s in periods]
    if check is not None:
        check(gaits)
    return gaits, [predict(g, phys) for g in gaits]
