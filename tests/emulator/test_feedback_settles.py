"""The issue's proof on the firmware itself: snailfw in simavr with the virtual MPU-6050 fed by the body model
(avrsim://...?imu=1&robot=FILE), a floor whose friction the host is not told, run --feedback slip --cycles 40 from
T = 1.3 s: the board's own detector and controller settle the period within 10 % of the fastest period at which that
robot does not slip, found independently by a sweep of the dynamic model (snailctl.model.slip on the robot file), and
slip there less than 1 % of the travel (measured: 1.332 s against 1.376 s, 0.27 %; imu_seeds 1 and 2 gave 1.314 and
1.367 s). Time is the emulator's: the run is deterministic whatever the machine's load."""
import json
import statistics

from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.gait.schedule import Gait
from snailctl.model import robot as robots
from snailctl.model import slip
from snailctl.table import calibration
from tests.support.paths import ELF, EMU, require, use_checkout_emulator

A, B = 29.0, 113.0
FLOOR = 0.8


def test_the_firmware_settles_within_ten_percent_of_the_fastest_period_without_slip(tmp_path):
    require(ELF, "firmware")
    require(EMU, "harness")
    use_checkout_emulator()
    floor_file = tmp_path / "floor.toml"
    floor_file.write_text(robots.to_toml(slip.friction_scaled(robots.load("slippery"), FLOOR)))
    fastest = slip.fastest_without_slip(Gait("cosine-line", 1.0, A, B, 0.5), robots.load(str(floor_file)), 0.9, 2.0)
    result = CliRunner().invoke(cli, [
        "run", "--phase", "T/2", "--period", "1.3", "--cycles", "40", "--feedback", "slip",
        "--port", f"avrsim://{ELF}?imu=1&robot={floor_file}&imu_seed=3", "--notebook", str(tmp_path / "nb.sqlite"),
        "--json"], env={"SNAILCTL_PORT": None})
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["feedback"]["cycles_evaluated"] >= 38 and out["cycles"] == 40
    settled = statistics.median(c["period_s"] for c in out["feedback_cycles"][-10:])
    assert abs(settled / fastest - 1) < 0.10, (settled, fastest)
    # and there it slips less than 1 % of its travel, by the dynamic model on that robot playing that period's table
    (slipped, travel), = slip.played_slips([Gait("cosine-line", settled, A, B, settled / 2)], calibration.DEFAULT,
                                           robots.load(str(floor_file)))
    assert slipped < 0.01 * travel, (settled, slipped, travel)
