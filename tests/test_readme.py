"""The README stays true: every command it shows runs here (a board's port stands for snailsim://)."""
import json
import os
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

from tests.support import stubs
from tests.support.boards import EmulatedUno

ROOT = pathlib.Path(__file__).resolve().parents[1]
SNAILCTL = pathlib.Path(sys.executable).with_name("snailctl")
HARDWARE_PORTS = ("/dev/ttyACM0", "COM3")
RUN_BY_CI = {"make test", "make firmware"}  # `make test` is what CI runs, and it builds the firmware


def readme_commands(prefix):
    """The command lines in README.md's (indented) code blocks that start with `prefix`, comments removed."""
    lines = []
    for line in (ROOT / "README.md").read_text().splitlines():
        text = line.strip()
        if line.startswith("    ") and text.startswith(prefix + " "):
            lines.append(re.sub(r"\s+#.*$", "", text))
    return lines


def test_the_readme_shows_commands():
    assert len(readme_commands("snailctl")) >= 10 and {"make demo", "make test"} <= set(readme_commands("make"))


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """Where the commands run, in README order: their files and one notebook land here, not in the checkout."""
    return tmp_path_factory.mktemp("readme")


NEEDS_TOOLCHAIN = ("flash", "hil-demo", "bench", "bench-all", "fuzz")   # the AVR build, simavr, clang


def with_marks(lines, *marks):
    """The command lines as pytest params, marked avr (and `marks`) where the command needs the build."""
    return [pytest.param(line, marks=[pytest.mark.avr, *marks]) if shlex.split(line)[1] in NEEDS_TOOLCHAIN else line
            for line in lines]


@pytest.mark.xdist_group("readme")   # in README order, in one folder: `experiment measure 27` needs the run before
@pytest.mark.parametrize("line", with_marks(readme_commands("snailctl")))
def test_snailctl_command(line, work):
    args = [("snailsim://" if a in HARDWARE_PORTS else a) for a in shlex.split(line)[1:]]
    args = [str(ROOT / a) if "/" in a and (ROOT / a).is_file() else a for a in args]   # a file of the checkout
    if args[0] == "flash":     # writes a real UNO's flash: the emulated UNO's, from empty
        with EmulatedUno() as board:
            env = dict(os.environ, SNAILCTL_PORT=board.pty)
            done = subprocess.run([str(SNAILCTL), *args], env=env, capture_output=True, text=True, timeout=120)
            assert done.returncode == 0, done.stderr
            assert board.app_flash()[1] > 0
        return
    env = dict(os.environ, SNAILCTL_PORT="snailsim://", SNAILCTL_NOTEBOOK=str(work / "notebook.sqlite"),
               SNAILCTL_RUNTIME_DIR=str(work / "run"))
    (work / "run").mkdir(mode=0o700, exist_ok=True)
    argv = [str(SNAILCTL), *args]
    if args[0] == "serve":     # serves until stopped: started, a command through it, then SIGTERM (the robot holds)
        server = subprocess.Popen([*argv, "--http", "127.0.0.1:0"], env=env, stderr=subprocess.PIPE, text=True,
                                  cwd=work)
        lines = [server.stderr.readline() for _ in range(2)]
        assert any("serving snailsim:// on http://127.0.0.1:" in line for line in lines), lines
        through = subprocess.run([str(SNAILCTL), "-v", "status", "--port", "snailsim://"], env=env,
                                 capture_output=True, text=True, timeout=60, cwd=work)
        assert through.returncode == 0 and "through snailctl serve" in through.stderr, through.stderr
        server.terminate()
        assert server.wait(timeout=30) == 143 and "Stopped by SIGTERM." in server.stderr.read()
        return
    if args[0] == "fit" or "dynamic" in args:   # that it runs, prints and writes: the numbers are tested elsewhere
        argv, extra = stubs.command(*args)
        env.update(extra)
    stdin = subprocess.DEVNULL if args[0] == "drive" else None   # drive reads its keys or lines from stdin
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120, cwd=work, stdin=stdin)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr


# `make bench-all`'s parts, and those of them bench/report.py (`make bench`) runs itself: bench-firmware, and the
# scripts of bench-fuzz (firmware_fuzz_speed.py) and bench-host (snailsim_speed.py), reports included.
BENCH_ALL_PARTS = ["bench-firmware", "bench-firmware-imu", "bench-emulator", "bench-hil", "bench-experiment",
                   "bench-fuzz", "bench-host", "bench-design", "bench-live"]
RUN_BY_MAKE_BENCH = {"bench-firmware": '"bench-firmware"', "bench-firmware-imu": "bench/firmware_imu.py",
                     "bench-fuzz": "bench/firmware_fuzz_speed.py",
                     "bench-host": "bench/snailsim_speed.py",
                     "bench-live": "bench/live_bench.py"}   # what bench/report.py runs of each


def bench_all_parts():
    """The prerequisites of bench-all in the Makefile."""
    (line,) = [line for line in (ROOT / "Makefile").read_text().splitlines() if line.startswith("bench-all:")]
    return line.split(":", 1)[1].split()


# The ones that need the toolchain run one at a time (xdist_group "make"): they share build/, and would build
# what is missing side by side; `make demo` and `make figures` need only the .venv.
@pytest.mark.parametrize("line", with_marks([c for c in readme_commands("make") if c not in RUN_BY_CI],
                                            pytest.mark.xdist_group("make")))
def test_make_command(line, tmp_path):
    args = shlex.split(line)[1:]
    if args[0] == "flash":     # the emulated UNO's pty stands for /dev/ttyACM0, its flash empty
        with EmulatedUno() as board:
            args = [a.replace("/dev/ttyACM0", board.pty) for a in args]
            done = subprocess.run(["make", "-s", *args], cwd=ROOT, capture_output=True, text=True, timeout=120)
            assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
            assert "bytes of flash verified" in done.stderr and board.app_flash()[1] > 0
        return
    if args[0] == "fuzz":      # the same run, shorter than its default minute
        args.append("FUZZ_SECONDS=3")
    if args[0] == "figures":   # drawn elsewhere: the committed docs/figures/ stay as they are
        args += [f"FIGURES={tmp_path}", f"FIGURES_BUILD={tmp_path / 'build'}"]
    if args == ["bench-all"]:  # its parts, but those `make bench` (the line before) runs itself, scripts and all
        assert bench_all_parts() == BENCH_ALL_PARTS, "bench-all changed: say here which parts make bench runs"
        report = (ROOT / "bench" / "report.py").read_text()
        assert all(runs in report for runs in RUN_BY_MAKE_BENCH.values()), "make bench no longer runs them all"
        args = [part for part in BENCH_ALL_PARTS if part not in RUN_BY_MAKE_BENCH]
    # A guard against a hang, not a speed target: `make bench` takes about 3 minutes alone on 2 cores and went
    # past 5 beside a loaded machine's other work (load 12).
    done = subprocess.run(["make", "-s", *args], cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    if args == ["bench"]:      # one table, and the same rows as JSON (the numbers are the bench's, not a test's)
        rows = json.loads((ROOT / "build" / "bench.json").read_text())
        assert all(set(r) == {"figure", "measured", "unit", "limit", "ratio"} for r in rows)
        figures = [r["figure"] for r in rows]
        assert any("interrupt" in f for f in figures) and any("upload" in f for f in figures)
        assert all(f in done.stdout for f in figures)


@pytest.mark.xdist_group("readme")   # after the commands: it reads the Parquet export they wrote
def test_the_pandas_example_reads_the_export(work):
    """The README's ```python pandas block, in the folder where its commands ran: the repeated protocol's export."""
    text = (ROOT / "README.md").read_text()
    (block,) = re.findall(r"```python pandas\n(.*?)```", text, flags=re.S)
    if not (work / "trials.parquet").exists():
        pytest.skip("the README's commands did not run in this process (run tests/test_readme.py whole)")
    done = subprocess.run([sys.executable, "-c", block], capture_output=True, text=True, timeout=120, cwd=work)
    assert done.returncode == 0, done.stderr
    rows = [line.split() for line in done.stdout.splitlines()[2:]]   # the header and the index names first
    # docs/examples/repeated-randomised.toml: 2 periods x 3 phases, each played 3 times
    assert len(rows) == 6 and all(row[-1] == "3" for row in rows), done.stdout


def test_the_python_example_runs():
    text = (ROOT / "README.md").read_text()
    (block,) = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    done = subprocess.run([sys.executable, "-c", block], capture_output=True, text=True, timeout=120, cwd="/")
    assert done.returncode == 0, done.stderr
    va, sim_pred, versions = done.stdout.splitlines()
    assert abs(float(va) - 4 * 29 / 30) < 1e-9
    simulated, predicted = map(float, sim_pred.split())
    assert predicted == pytest.approx(116.0, abs=1e-9) and abs(simulated - predicted) < 1.0
    assert versions.split()[1] == "1"
