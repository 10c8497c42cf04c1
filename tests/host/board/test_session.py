"""Tests for snailctl.board.session: operations on a connected board, connected() the one place a port opens,
and a run's record of what the board did (its motion is model.measure's)."""
import json

import pytest
from click.testing import CliRunner

from snailctl.board import session
from snailctl.cli import cli
from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration
from snailctl.wire.defs import State

PLAN = build.make_plan(Gait("cosine-line", 10.0, phase_s=5.0), calibration.DEFAULT, 1)


def test_a_run_records_what_the_board_did_and_no_motion(sims):
    with session.connected("snailsim://", PLAN.calibration) as board:
        record = session.run(board, PLAN)
    assert (record.port, record.cycles, record.cycles_done, record.frame_in_cycle) == ("snailsim://", 1, 1, 0)
    assert record.duration_s == pytest.approx(15.0, abs=1e-4) and record.table_crc32 == PLAN.table.crc32
    assert not (record.interrupted or record.terminated or record.autorun) and record.build_id == 0
    start, end = record.feet_mm
    assert start == pytest.approx((-142.0, 0.0, 142.0)) and end[1] - start[1] == pytest.approx(58.0, abs=0.5)
    assert record.pulses.shape[1] == 2 and len(record.pulses) > PLAN.table.cycle_frames   # the ramp, the cycle
    assert record.link["board"]["frames_ok"] == record.link["frames"]
    assert not any(hasattr(record, name) for name in ("predicted_mm", "simulated_mm", "measured_mm"))
    assert json.loads(json.dumps(record.as_dict()))["table_crc32"] == f"{PLAN.table.crc32:08x}"
    assert len(sims()) == 1


def test_operations_share_one_connection(sims):
    with session.connected("snailsim://") as board:
        first = session.run(board, PLAN)
        second = session.run(board, PLAN)
        assert session.status(board)["state"] == State.HOLD
        assert session.release(board)["state"] == State.IDLE
        assert session.identify(board)["port"] == "snailsim://"
    assert second.link["board"]["frames_ok"] > first.link["board"]["frames_ok"]   # no reset in between
    assert len(sims()) == 1


@pytest.mark.parametrize("args", [["run", "--dry-run"], ["save", "--port", "snailsim://"],
                                  ["forget", "--port", "snailsim://"], ["status", "--port", "snailsim://"],
                                  ["info", "--port", "snailsim://"], ["stop", "--port", "snailsim://"],
                                  ["release", "--port", "snailsim://"]])
def test_each_command_opens_its_port_once(args, sims):
    result = CliRunner().invoke(cli, [*args, "--json"])
    assert result.exit_code == 0, result.output
    assert len(sims()) == 1
