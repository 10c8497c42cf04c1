"""`snailctl serve` owns the emulated UNO's port: other commands given that port talk through it and the UNO is
not reset (its reset count, as the emulator saw it), where each of them alone resets it."""
import os
import subprocess
import sys
import time

from snailctl.board import served

from tests.support.boards import EmulatedUno
from tests.support.paths import ELF, require


def snailctl(*args, env):
    return subprocess.run([sys.executable, "-m", "snailctl", *args], capture_output=True, text=True, timeout=120,
                          env=env)


def test_commands_through_serve_do_not_reset_the_uno(tmp_path):
    require(ELF, "firmware")
    env = dict(os.environ, SNAILCTL_RUNTIME_DIR=str(tmp_path / "run"), SNAILCTL_NOTEBOOK=str(tmp_path / "nb.sqlite"))
    (tmp_path / "run").mkdir(mode=0o700)
    with EmulatedUno(ELF) as uno:
        server = subprocess.Popen([sys.executable, "-m", "snailctl", "serve", "--port", uno.pty, "--http",
                                   "127.0.0.1:0"], env=env, stderr=subprocess.PIPE, text=True)
        try:
            os.environ[served.RUNTIME_ENV] = str(tmp_path / "run")
            deadline = time.monotonic() + 60
            while served.read_entry(uno.pty) is None:
                assert server.poll() is None and time.monotonic() < deadline, server.stderr.read()
                time.sleep(0.1)
            served_resets = uno.resets()
            assert served_resets.count("external") == 1         # serve's own open reset it, once
            for command in ("status", "info", "stop", "release"):
                done = snailctl("-v", command, "--port", uno.pty, env=env)
                assert done.returncode == 0, done.stderr
                assert "through snailctl serve" in done.stderr and "instead of opening the port" in done.stderr
            assert uno.resets() == served_resets                # four commands, no reset
        finally:
            del os.environ[served.RUNTIME_ENV]
            server.terminate()
            server.wait(timeout=30)
        assert server.returncode != 0 and "Stopped by SIGTERM." in server.stderr.read()
        assert not list((tmp_path / "run").iterdir())           # its entry and socket removed
        done = snailctl("status", "--port", uno.pty, env=env)   # the control: alone, a command resets the UNO
        assert done.returncode == 0, done.stderr
        assert uno.resets().count("external") == 2
