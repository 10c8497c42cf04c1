"""run --feedback as a user meets it: the refusals (one sentence, nothing sent), and the issue's proof on snailsim://: a
board robot whose friction the host is not told, 40 cycles from a slow start, and the period it settles at within
10 % of the fastest period at which that robot does not slip, found independently by a sweep of the dynamic model
(snailctl.model.slip.fastest_without_slip on the board's robot file), while it slips less than 1 % of its travel.

The board's robot is slippery.toml with every friction coefficient 0.8 times its own: the host plans with the paper's
robot (which feet hold is all it needs) and learns the floor only through the board's accelerometer."""
import json
import sqlite3
import statistics

import click
import pytest
from click.testing import CliRunner

from snailctl.board import feedback as fb
from snailctl.board import session
from snailctl.cli import cli
from snailctl.errors import BoardError
from snailctl.gait.schedule import Gait
from snailctl.model import robot as robots
from snailctl.model import slip
from snailctl.table import build, calibration

A, B = 29.0, 113.0
FLOOR = 0.8          # the board's floor: slippery.toml's friction times this (the host is not told)


def invoke(args):
    return CliRunner().invoke(cli, args, env={"SNAILCTL_PORT": None})


@pytest.fixture(scope="module")
def floor_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("floor") / "floor.toml"
    path.write_text(robots.to_toml(slip.friction_scaled(robots.load("slippery"), FLOOR)))
    return path


@pytest.fixture(scope="module")
def fastest_s(floor_file):
    """The sweep's answer, on the board's robot: the shortest period of cosine-line at T/2 that does not slip."""
    return slip.fastest_without_slip(Gait("cosine-line", 1.0, A, B, 0.5), robots.load(str(floor_file)), 0.9, 2.0)


def test_the_cli_defaults_are_the_feedback_plans():
    params = {p.name: p for p in cli.get_command(click.Context(cli), "run").params}
    assert params["slip_target_mm"].default == fb.TARGET_MM and params["slip_event_mm"].default == fb.EVENT_MM


def test_slip_options_without_feedback_are_refused():
    result = invoke(["run", "--dry-run", "--slip-event", "2"])
    assert result.exit_code == 2
    assert result.output == ("Error: --slip-event sets the slip feedback: add --feedback slip (or detect), "
                             "or leave them out.\n")


def test_a_gait_that_walks_nowhere_is_refused_before_the_port_opens():
    result = invoke(["run", "--waveform", "cosine", "--phase", "0", "--feedback", "slip", "--port", "/dev/nonexistent"])
    assert result.exit_code == 2
    assert "does not move in this gait" in result.output and result.output.count("\n") == 1


def test_a_board_without_a_sensor_refuses_and_nothing_is_sent():
    the_plan = build.make_plan(Gait("cosine-line", 2.0, A, B, 1.0), calibration.DEFAULT, 2)
    plan = fb.make(the_plan)
    with session.connected("snailsim://", calibration.DEFAULT) as board:
        with pytest.raises(BoardError, match="found no accelerometer"):
            session.run(board, the_plan, feedback=plan)
        assert board.status()["table_crc32"] == 0      # no table went up
    result = invoke(["run", "--dry-run", "--feedback", "slip"])
    assert result.exit_code == 1 and result.output.count("Error:") == 1 and "accelerometer" in result.output


@pytest.fixture(scope="module")
def settled_run(floor_file, tmp_path_factory):
    """40 cycles of run --feedback slip from T = 1.3 s on the floor the host is not told: the --json output and the
    notebook it wrote."""
    book = tmp_path_factory.mktemp("nb") / "notebook.sqlite"
    result = invoke(["run", "--phase", "T/2", "--period", "1.3", "--cycles", "40", "--feedback", "slip",
                     "--port", f"snailsim://?robot={floor_file}&imu=1&imu_seed=3", "--notebook", str(book), "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    return out, statistics.median(c["period_s"] for c in out["feedback_cycles"][-10:]), book


def test_feedback_settles_within_ten_percent_of_the_fastest_period_without_slip(settled_run, fastest_s):
    out, settled, _ = settled_run
    assert out["feedback"]["cycles_evaluated"] >= 38 and out["feedback"]["cycles_missed"] == 0
    assert abs(settled / fastest_s - 1) < 0.10, (settled, fastest_s)


def test_at_the_settled_period_the_robot_slips_less_than_one_percent(settled_run, floor_file):
    """The slip at the settled period, by the dynamic model on the board's robot playing that period's table."""
    _, settled, _ = settled_run
    (slipped, travel), = slip.played_slips([Gait("cosine-line", settled, A, B, settled / 2)], calibration.DEFAULT,
                                           robots.load(str(floor_file)))
    assert slipped < 0.01 * travel


def test_the_notebook_keeps_every_cycle_as_json_gave_it(settled_run):
    out, _, book = settled_run
    cycles = out["feedback_cycles"]
    db = sqlite3.connect(book)
    rows = db.execute("SELECT cycle, period_s, slip_mm, event FROM feedback_cycles ORDER BY cycle").fetchall()
    assert [(c["cycle"], c["period_s"], c["slip_mm"], int(c["event"])) for c in cycles] == rows
    (events,), = db.execute("SELECT slip_events FROM feedback_runs").fetchall()
    assert events == out["feedback"]["slip_events"]


def test_the_host_shows_the_period_and_slip_of_each_cycle_as_it_goes(floor_file, tmp_path):
    result = invoke(["run", "--phase", "T/2", "--period", "1.5", "--cycles", "4", "--feedback", "detect",
                     "--port", f"snailsim://?robot={floor_file}&imu=1", "--notebook", str(tmp_path / "nb.sqlite")])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.stderr.splitlines() if line.startswith("feedback cycle ")]
    assert [int(line.split()[2].rstrip(":")) for line in lines] == [1, 2, 3]   # the first window is not armed
    assert all("period 1.500 s, slip " in line for line in lines)               # detect: the speed stays


def test_save_keeps_the_feedback_and_power_up_walks_with_it(floor_file, tmp_path):
    """save --feedback slip on snailsim with an EEPROM file; the next power-up (the port opened again) autoruns the
    table with the feedback in use, as the firmware does; without a sensor the same record plays the table alone."""
    eeprom = tmp_path / "eeprom.bin"
    url = f"snailsim://?robot={floor_file}&imu=1&eeprom={eeprom}"
    result = invoke(["save", "--phase", "T/2", "--period", "1.5", "--autorun", "--cycles", "5", "--feedback", "slip",
                     "--port", url, "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["feedback"] is True
    with session.connected(url, calibration.DEFAULT) as board:
        assert board.feedback_status()["mode"] == fb.MODES["slip"]
        board.sleep(6.0)
        assert board.feedback_status()["cycles"] >= 1
    with session.connected(f"snailsim://?eeprom={eeprom}", calibration.DEFAULT) as board:
        assert board.feedback_status()["mode"] == 0 and board.status()["state"] != 0   # it plays, without feedback
    refused = invoke(["save", "--phase", "T/2", "--autorun", "--feedback", "slip", "--port", "snailsim://"])
    assert refused.exit_code == 1 and "accelerometer" in refused.output and refused.output.count("\n") == 1
