"""Long computations (fit, dynamic sweeps, optimize) show their progress on a terminal's stderr, on a clock the
test steps (no wall-clock), and a Ctrl-C or a signal keeps what they have: said in one line, exit 128 + the signal."""
import io

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.cli.progress import FitProgress, IterationProgress, StatusLine, duration
from snailctl.design import construct
from snailctl.errors import Terminated
from snailctl.experiment.fit import Evaluation
from snailctl.model import predictions
from tests.support import stubs


class Tty(io.StringIO):
    def __init__(self, tty=True):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_a_status_line_is_rewritten_in_place_on_a_terminal_and_absent_elsewhere():
    clock = Clock()
    tty = Tty()
    with StatusLine(tty, every_s=1.0, clock=clock) as line:
        line.show("first, longer")
        clock.t = 0.5
        line.show("skipped: too soon")
        clock.t = 1.5
        line.show("second")
    assert tty.getvalue() == "\rfirst, longer\rsecond       " + "\r" + " " * 6 + "\r"
    log = Tty(tty=False)
    with StatusLine(log, clock=clock) as line:
        line.show("nothing")
    assert log.getvalue() == ""


def test_the_time_left_comes_from_the_mean_time_a_step():
    clock, tty = Clock(), Tty()
    shown = IterationProgress("optimize", tty, every_s=0.0, clock=clock)
    clock.t = 30.0
    shown(3, 12, "best so far 4 mm/s")
    assert tty.getvalue().endswith("optimize: 3 of 12, best so far 4 mm/s, 1 min 30 s left; Ctrl-C stops")
    assert [duration(s) for s in (4.4, 65, 3725)] == ["4 s", "1 min 5 s", "1 h 2 min"]


def test_the_fits_progress_says_the_evaluation_the_residual_and_what_is_left():
    tty = Tty()
    show = FitProgress(tty, every_s=0.0)
    show(Evaluation("fitting", 4, 201, 0.75, 0.7, 12.0, 591.0))
    assert "fit: evaluation 4, residual RMS 0.75 mm (best 0.7), 12 s so far, 3.0 s an evaluation" in tty.getvalue()
    show(Evaluation("uncertainty", 12, 13, 0.7, 0.7, 40.0, 3.3))
    assert tty.getvalue().rstrip().endswith("fit: uncertainties, evaluation 12 of about 13, about 3 s left; Ctrl-C "
                                            "keeps the fitted values")


@pytest.mark.parametrize("interrupt, code, words", [(KeyboardInterrupt, 130, "Ctrl-C"),
                                                    (lambda: Terminated(15), 143, "SIGTERM")])
def test_a_stopped_period_sweep_keeps_the_periods_done(monkeypatch, interrupt, code, words):
    stubs.quasi_static_for_dynamic(monkeypatch)
    real, calls = predictions.predict, []

    def stopping(gait, phys):
        calls.append(gait.period_s)
        if len(calls) == 3:
            raise interrupt()
        return real(gait, phys)
    monkeypatch.setattr(predictions, "predict", stopping)
    done = CliRunner().invoke(cli, ["sweep", "--over", "period", "--periods", "1,2,5,10", "--model", "dynamic"])
    assert done.exit_code == code, done.output
    rows = [line.split() for line in done.stdout.splitlines() if line.strip()[:1].isdigit()]
    assert [float(r[0]) for r in rows] == [1.0, 2.0]
    assert f"stopped by {words} after 2 of 4 periods: those are kept above." in done.stderr


def test_a_stopped_optimisation_keeps_and_writes_its_best_candidate(monkeypatch, tmp_path):
    real, calls = construct.build, []

    def stopping(*args, **kwargs):      # the 9th of the 14 cycle lengths (of 2 frames to 144): some are built
        calls.append(None)
        if len(calls) == 9:
            raise KeyboardInterrupt()
        return real(*args, **kwargs)
    monkeypatch.setattr(construct, "build", stopping)
    out = tmp_path / "best.toml"
    done = CliRunner().invoke(cli, ["optimize", "--objective", "speed", "-o", str(out)])
    assert done.exit_code == 130, done.output
    assert "stopped by Ctrl-C after " in done.stderr and f"the best of them kept and written to {out}." in done.stderr
    from snailctl.gait import gaitfile
    assert gaitfile.load(str(out)).cycle_s > 0
