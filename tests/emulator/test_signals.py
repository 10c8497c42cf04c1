"""Every terminating signal stops the walking board (issue 18), asked of the board itself: the real firmware in
simavr (avrsim://, and the whole UNO with optiboot) is signalled mid-cycle, on the board's own clock, and the
run's JSON carries the state that the board's STATUS gave after it. HOLD is the servos holding; RUN would be a
robot left walking its remaining cycles (SIGHUP and SIGQUIT did that before)."""
import json
import os
import subprocess

import pytest

from tests.support import signal_at
from tests.support.paths import ELF

SIGNALS = [("SIGINT", 130), ("SIGTERM", 143), ("SIGHUP", 129), ("SIGQUIT", 131)]


@pytest.mark.parametrize("board", ["", "?board=uno"])
@pytest.mark.parametrize("name, code", SIGNALS)
def test_every_terminating_signal_leaves_the_emulated_board_holding(name, code, board):
    argv, env = signal_at.command(name, 1, "playing", "run", "--cycles", "3", "--json", "--port",
                                  f"avrsim://{ELF}{board}")
    done = subprocess.run(argv, env=dict(os.environ, **env), capture_output=True, text=True, timeout=300)
    assert done.returncode == code, done.stderr
    summary = json.loads(done.stdout)
    assert summary["interrupted"] and summary["terminated"] == (name != "SIGINT")
    assert summary["cycles"] < summary["cycles_requested"] == 3
    assert summary["board_state"] == "HOLD", summary
    assert "Traceback" not in done.stderr
