"""The runner on snailsim://: the port opened once, every trial checked first, each recorded as session.run
reported it, Ctrl-C keeping the trials done, and resume() playing the rest."""
import json

import pytest

from snailctl import __version__
from snailctl.board import session
from snailctl.errors import UsageError
from snailctl.experiment import notebook, protocols, runner
from snailctl.gait.schedule import Gait
from snailctl.model import measure, quasistatic as model
from snailctl.table import build, calibration
from snailctl.wire.defs import State

CAL = calibration.DEFAULT
SIM = "snailsim://"


@pytest.fixture
def book(tmp_path):
    with notebook.Notebook(tmp_path / "nb.sqlite") as b:
        yield b


def test_fig8_records_gait_prediction_and_what_the_simulated_board_reports(book, sims):
    outcome = runner.run(book, protocols.BUILT_IN["fig8"], CAL, SIM)
    assert not outcome.interrupted and outcome.trials_planned == 3
    assert book.experiment(outcome.experiment_id)["state"] == "done"
    # what the board reports is session.run's record as motion: the same plans played in turn on one board
    # (one after another: a servo stops within its 2 us deadband of a setpoint, on the side it came from)
    with session.connected(SIM, CAL) as board:
        plans = [build.make_plan(Gait("cosine-line", 10.0, phase_s=phase_s), CAL, 2) for phase_s in (5.0, 7.5, 10.0)]
        again = [measure.run_motion(plan, session.run(board, plan)) for plan in plans]
    for trial, phase_s, motion in zip(outcome.trials, (5.0, 7.5, 10.0), again):
        gait = Gait(**json.loads(trial.gait_json))
        assert gait == Gait("cosine-line", 10.0, phase_s=phase_s)
        pred = model.predict(gait)
        assert trial.predicted_mm == pred.net_mm_per_cycle * 2 and trial.predicted_va_mm_s == pred.va_mm_s
        assert json.loads(trial.predicted_feet_json) == [2 * x for x in pred.feet_mm_per_cycle]
        assert trial.device_kind == "simulated" and trial.device_mm == motion.simulated_mm
        assert json.loads(trial.device_feet_json) == list(motion.simulated_feet_mm)
        assert json.loads(trial.run_json)["simulated_mm"] == motion.simulated_mm
        assert trial.device_mm == pytest.approx(trial.predicted_mm, abs=0.5)
        assert runner.calibration_of(trial.calibration_json) == CAL
        assert (trial.port, trial.firmware_build, trial.protocol_version, trial.host_version) == (
            SIM, "00000000", 1, __version__)
        assert trial.measured_mm is None
    assert [t.as_dict()["phase_s"] for t in outcome.trials] == [5.0, 7.5, 10.0]
    assert len(sims()) == 1 + 1          # the experiment's one port, and this test's


def test_an_experiment_opens_its_port_once_not_once_a_trial(book, sims):
    outcome = runner.run(book, protocols.BUILT_IN["fig7"], CAL, SIM)
    assert len(outcome.trials) == 2 and len(sims()) == 1     # an UNO resets at every open: once, not 3 times
    first, second = (json.loads(t.run_json)["link"]["board"]["frames_ok"] for t in outcome.trials)
    assert second > first > 0                                # one board counting on: no reset between the trials
    stopped = runner.run(book, protocols.BUILT_IN["fig7"], CAL, SIM, progress=interrupt_in_trial(2))
    runner.resume(book, stopped.experiment_id, SIM)
    assert len(sims()) == 3                                  # the interrupted experiment's one, the resume's one


def test_a_bad_trial_is_refused_before_any_board_is_opened(book, sims):
    proto = protocols.from_dict({"waveform": "cosine-line", "periods_s": [10, 5], "phases": 3, "amplitude_mm": 40})
    with pytest.raises(UsageError, match=r"^trial 1 \(cosine-line, T = 10 s, phi = 0\): the tail servo would"):
        runner.run(book, proto, CAL, SIM)
    assert sims() == [] and book.experiments() == []


def test_progress_counts_the_trials_and_the_board_time_left(book):
    seen = []
    runner.run(book, protocols.BUILT_IN["fig7"], CAL, SIM, progress=seen.append)
    assert [p.number for p in seen][0] == 1 and [p.number for p in seen][-1] == 2
    plans = protocols.plan(protocols.BUILT_IN["fig7"], CAL)
    assert seen[0].time_left_s == pytest.approx(sum(t.plan.frames_total for t in plans) * 0.02)
    left = [p.time_left_s for p in seen]
    assert left == sorted(left, reverse=True) and left[-1] == pytest.approx(0.0, abs=0.6)
    assert {p.trials for p in seen} == {2} and seen[-1].fraction == 1.0


def test_the_measured_displacement_asked_after_each_trial(book):
    answers = iter([57.2, None])
    asked = []

    def ask(trial, record):
        asked.append((trial.idx, record.cycles_done, trial.device_mm is not None))
        return next(answers)
    outcome = runner.run(book, protocols.BUILT_IN["fig7"], CAL, SIM, ask_measured=ask)
    assert asked == [(0, 2, True), (1, 2, True)]
    assert [(t.measured_mm, t.measured_source) for t in outcome.trials] == [(57.2, "prompt"), (None, None)]


def interrupt_in_trial(number):
    def progress(p):
        if p.number == number and p.fraction > 0.3:
            raise KeyboardInterrupt
    return progress


def test_ctrl_c_stops_the_robot_keeps_the_trials_done_and_resume_goes_on(book, sims):
    proto = protocols.BUILT_IN["fig8"]
    outcome = runner.run(book, proto, CAL, SIM, progress=interrupt_in_trial(2))
    assert outcome.interrupted and [t.idx for t in outcome.trials] == [0]
    assert book.experiment(outcome.experiment_id)["state"] == "interrupted"
    assert sims()[-1].board.player.state == State.HOLD          # session.run sent STOP: the servos hold
    resumed = runner.resume(book, outcome.experiment_id, SIM)
    assert not resumed.interrupted and [t.idx for t in resumed.trials] == [0, 1, 2]
    assert book.experiment(outcome.experiment_id)["state"] == "done"
    fresh = runner.run(book, proto, CAL, SIM)
    with session.connected(SIM, CAL) as board:     # what the resume played: trials 1 and 2 on a board opened anew
        rest = [measure.run_motion(t.plan, session.run(board, t.plan)).simulated_mm
                for t in protocols.plan(proto, CAL)[1:]]
    assert [t.device_mm for t in resumed.trials] == [fresh.trials[0].device_mm] + rest
    with pytest.raises(UsageError, match=f"^experiment {outcome.experiment_id} is complete: there is nothing"):
        runner.resume(book, outcome.experiment_id, SIM)


def test_resume_uses_the_experiments_own_calibration(book, tmp_path):
    cal = calibration.from_dict({"tail": {"mm0": 113, "us0": 1520, "us_per_mm": 19, "min_us": 700, "max_us": 2300},
                                 "head": {"mm0": 113, "us0": 1480, "us_per_mm": -21, "min_us": 700, "max_us": 2300}})
    outcome = runner.run(book, protocols.BUILT_IN["fig8"], cal, SIM, progress=interrupt_in_trial(1))
    resumed = runner.resume(book, outcome.experiment_id, SIM)
    assert {runner.calibration_of(t.calibration_json) for t in resumed.trials} == {cal}


def test_a_board_lost_mid_experiment_keeps_the_trials_done_and_says_how_to_go_on(book, monkeypatch):
    from snailctl.errors import BoardError
    from snailctl.urlhandler.protocol_snailsim import Serial as SnailsimSerial
    sleep, played = SnailsimSerial.sleep, []

    def reset_in_the_second_trial(self, seconds):   # the board resets while trial 2's table plays: a power dip
        if self.board.player.state == State.RUN and self.board.player.table not in played:
            played.append(self.board.player.table)
            if len(played) == 2:
                self.board._watchdog_reset(self.board.now_ns)
        sleep(self, seconds)
    monkeypatch.setattr(SnailsimSerial, "sleep", reset_in_the_second_trial)
    with pytest.raises(BoardError) as e:
        runner.run(book, protocols.BUILT_IN["fig8"], CAL, SIM)
    assert str(e.value).startswith("the board on snailsim:// reset during the run (servo power dip?): ")
    assert str(e.value).endswith(": experiment 1 keeps its 1 trial done, and `snailctl experiment run --resume 1 "
                                 f"--port snailsim:// --notebook {book.path}` goes on.")
    assert book.experiment(1)["state"] == "interrupted" and [t.idx for t in book.trials(1)] == [0]
    monkeypatch.setattr(SnailsimSerial, "sleep", sleep)
    assert [t.idx for t in runner.resume(book, 1, SIM).trials] == [0, 1, 2]
