"""A process killed mid-trial loses at most that trial: the notebook reopens whole and --resume goes on.
Ctrl-C (SIGINT) stops the robot, keeps the trials done and says how to go on. Real processes, on a
snailsim:// board in wall-clock time so that a trial is in progress when the signal comes."""
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from snailctl.experiment import notebook

SNAILCTL = Path(sys.executable).with_name("snailctl")
PROTOCOL = ('name = "crash"\nwaveform = "cosine-line"\nperiods_s = [0.5]\nphases = 4\ncycles = 1\n'
            'amplitude_mm = 10\n')   # 126 mm/s: within the servos' 200 mm/s


def start(tmp_path):
    (tmp_path / "p.toml").write_text(PROTOCOL)
    env = dict(os.environ, SNAILCTL_NOTEBOOK=str(tmp_path / "nb.sqlite"))
    return subprocess.Popen([SNAILCTL, "experiment", "run", str(tmp_path / "p.toml"), "--port",
                             "snailsim://?realtime=1"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def trials_recorded(path):
    if not path.exists():
        return 0
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
    try:
        return db.execute("SELECT count(*) FROM trials").fetchone()[0]
    except sqlite3.OperationalError:   # not created yet
        return 0
    finally:
        db.close()


def signal_during_the_third_trial(proc, path, signum):
    deadline = time.monotonic() + 60
    while trials_recorded(path) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    time.sleep(0.6)                     # the third trial (a boot, a 1.2 s ramp, a 0.75 s cycle) is playing
    proc.send_signal(signum)
    return proc.communicate(timeout=30)


def resume(path):
    env = dict(os.environ, SNAILCTL_NOTEBOOK=str(path))
    return subprocess.run([SNAILCTL, "experiment", "run", "--resume", "1", "--port", "snailsim://", "--json"],
                          env=env, capture_output=True, text=True, timeout=60)


def test_a_kill_mid_trial_loses_only_that_trial(tmp_path):
    path = tmp_path / "nb.sqlite"
    proc = start(tmp_path)
    signal_during_the_third_trial(proc, path, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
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
    proc = start(tmp_path)
    _, stderr = signal_during_the_third_trial(proc, path, signal.SIGINT)
    assert proc.returncode == 130
    assert stderr.splitlines()[-1] == ("stopped by Ctrl-C after 2 of 4 trials: `snailctl experiment run --resume 1` "
                                       "goes on.")
    assert "Traceback" not in stderr
    with notebook.Notebook(path) as book:
        assert book.experiment(1)["state"] == "interrupted" and [t.idx for t in book.trials(1)] == [0, 1]
    assert resume(path).returncode == 0
    with notebook.Notebook(path) as book:
        assert [t.idx for t in book.trials(1)] == [0, 1, 2, 3]
