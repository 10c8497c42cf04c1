"""A process killed mid-trial loses at most that trial: the notebook reopens whole and --resume goes on.
Ctrl-C (SIGINT) stops the robot, keeps the trials done and says how to go on. Real processes on a snailsim://
board; each sends itself the signal while its third trial plays (tests.support.signal_at), on the board's
clock, so the signal lands mid-trial however slow the machine."""
import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

from snailctl.experiment import notebook
from tests.support.signal_at import command

SNAILCTL = Path(sys.executable).with_name("snailctl")
PROTOCOL = ('name = "crash"\nwaveform = "cosine-line"\nperiods_s = [0.5]\nphases = 4\ncycles = 1\n'
            'amplitude_mm = 10\n')   # 126 mm/s: within the servos' 200 mm/s


def run_signalled_during_the_third_trial(tmp_path, signal_name):
    """Run the 4-trial protocol, signalled while its third trial plays; (return code, stderr)."""
    (tmp_path / "p.toml").write_text(PROTOCOL)
    argv, env = command(signal_name, 3, "playing", "experiment", "run", tmp_path / "p.toml", "--port", "snailsim://")
    done = subprocess.run(argv, env=dict(os.environ, SNAILCTL_NOTEBOOK=str(tmp_path / "nb.sqlite"), **env),
                          capture_output=True, text=True, timeout=120)
    return done.returncode, done.stderr


def resume(path):
    env = dict(os.environ, SNAILCTL_NOTEBOOK=str(path))
    return subprocess.run([SNAILCTL, "experiment", "run", "--resume", "1", "--port", "snailsim://", "--json"],
                          env=env, capture_output=True, text=True, timeout=60)


def test_a_kill_mid_trial_loses_only_that_trial(tmp_path):
    path = tmp_path / "nb.sqlite"
    returncode, stderr = run_signalled_during_the_third_trial(tmp_path, "SIGKILL")
    assert returncode == -signal.SIGKILL, stderr
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    db.close()
    with notebook.Notebook(path) as book:
        assert book.experiment(1)["state"] == "running"
        assert [t.idx for t in book.trials(1)] == [0, 1]
    done = resume(path)
    assert done.returncode == 0, done.stderr
    with notebook.Notebook(path) as book:
        assert book.experiment(1)["state"] == "done" and [t.idx for t in book.trials(1)] == [0, 1, 2, 3]


def test_ctrl_c_mid_trial_keeps_the_trials_done_and_says_how_to_go_on(tmp_path):
    path = tmp_path / "nb.sqlite"
    returncode, stderr = run_signalled_during_the_third_trial(tmp_path, "SIGINT")
    assert returncode == 130, stderr
    assert stderr.splitlines()[-1] == ("stopped by Ctrl-C after 2 of 4 trials: `snailctl experiment run --resume 1 "
                                       "--port snailsim://` goes on.")
    assert "Traceback" not in stderr
    with notebook.Notebook(path) as book:
        assert book.experiment(1)["state"] == "interrupted" and [t.idx for t in book.trials(1)] == [0, 1]
    assert resume(path).returncode == 0
    with notebook.Notebook(path) as book:
        assert [t.idx for t in book.trials(1)] == [0, 1, 2, 3]


def test_sigterm_mid_trial_says_so_and_exits_143(tmp_path):
    path = tmp_path / "nb.sqlite"
    returncode, stderr = run_signalled_during_the_third_trial(tmp_path, "SIGTERM")
    assert returncode == 143, stderr
    assert stderr.splitlines()[-1] == ("stopped by SIGTERM after 2 of 4 trials: `snailctl experiment run --resume 1 "
                                       "--port snailsim://` goes on.")
    with notebook.Notebook(path) as book:
        assert book.experiment(1)["state"] == "interrupted" and [t.idx for t in book.trials(1)] == [0, 1]
