"""snailctl works when installed, not only from the checkout: a wheel built from host/, and `pip install ./host`,
each into a fresh virtual environment, run from a directory outside the repository."""
import json
import re
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from snailctl.wire import defs as P

from tests.support.paths import ROOT

pytestmark = pytest.mark.xdist_group("packaging")   # one wheel and one venv for the module

HOST = ROOT / "host"
LOCK = HOST / "constraints.txt"   # the versions `make venv` installs, so these venvs compute what .venv does


def run(args, cwd, env=None, timeout=600):
    return subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    done = run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", out, HOST], cwd=out)
    assert done.returncode == 0, done.stderr
    (path,) = out.glob("snailctl-*.whl")
    return path


def fresh_venv(where, with_pip=True):
    venv.EnvBuilder(with_pip=with_pip).create(where)
    return where / "bin"


@pytest.fixture(scope="module")
def installed(tmp_path_factory, wheel):
    """(bin dir, a working directory outside the checkout) of a venv holding only the wheel and its dependencies."""
    base = tmp_path_factory.mktemp("venv")
    bin_dir = fresh_venv(base / "venv")
    done = run([bin_dir / "pip", "install", "-q", "--no-compile", "-c", LOCK, wheel], cwd=base)
    assert done.returncode == 0, done.stderr
    work = base / "elsewhere"
    work.mkdir()
    return bin_dir, work


def clean_env(bin_dir):
    """The environment of a new user: no SNAILCTL_* settings, this venv first on PATH, no checkout on sys.path."""
    import os
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SNAILCTL_", "PYTHON"))}
    env["PATH"] = f"{bin_dir}:/usr/bin:/bin"
    return env


def test_the_wheel_holds_every_subpackage_and_nothing_of_the_tests(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for package in ("wire", "gait", "design", "board", "cli", "urlhandler", "simboard", "experiment", "plot", "live",
                    "serve"):
        assert f"snailctl/{package}/__init__.py" in names, package
    assert {f"snailctl/serve/page/{name}" for name in ("index.html", "page.js", "page.css")} <= set(names)
    assert "snailctl/__main__.py" in names and "snailctl/urlhandler/protocol_snailsim.py" in names
    assert not [n for n in names if n.startswith(("tests/", "golden/")) or "vectors" in n]


def walks_one_cycle(stdout):
    """Whether a dry run's summary says the simulated board walked one cycle of the default gait, 2A = 58 mm,
    within 0.01 mm (the board plays the whole cycle, to its closing sample)."""
    found = re.search(r"^simulated: ([-+]\d+\.\d+) mm", stdout, re.M)
    return found is not None and abs(float(found.group(1)) - 58.0) <= 0.01


@pytest.mark.parametrize("args, holds", [
    (["predict", "--phase", "T/2", "--json"], lambda out: json.loads(out)["net_mm_per_cycle"] == pytest.approx(58.0)),
    (["sweep", "--points", "4"], lambda out: "phase_s" in out),
    (["run", "--phase", "T/2", "--dry-run"], walks_one_cycle),
    (["--version"], lambda out: "wire protocol v" in out),
    (["predict", "--waveform", "cosine", "--phase", "T/4", "--robot", "anchored", "--json"],   # a shipped robot
     lambda out: json.loads(out)["va_mm_s"] > 1),
    (["robots", "--json"], lambda out: [r["name"] for r in json.loads(out)] == ["anchored", "slippery"]),
], ids=["predict", "sweep", "run", "version", "robot by name", "robots"])
def test_commands_work_from_another_directory(installed, args, holds):
    bin_dir, work = installed
    done = run([bin_dir / "snailctl", *args], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 0, done.stderr
    assert holds(done.stdout), done.stdout


def test_an_experiment_fills_the_users_own_notebook_and_plot_says_how_to_get_matplotlib(installed):
    bin_dir, work = installed
    env = dict(clean_env(bin_dir), HOME=str(work), XDG_DATA_HOME="")   # a user with no settings at all
    done = run([bin_dir / "snailctl", "experiment", "run", "fig7", "--port", "snailsim://"], cwd=work, env=env)
    assert done.returncode == 0, done.stderr
    assert (work / ".local/share/snailctl/notebook.sqlite").is_file()
    done = run([bin_dir / "snailctl", "plot", "sweep", "1", "-o", "fig.png"], cwd=work, env=env)   # no plot extra
    assert done.returncode == 2 and not (work / "fig.png").exists()
    assert done.stderr == "Error: matplotlib is not installed: install the plot extra (pip install 'snailctl[plot]').\n"


@pytest.mark.avr   # compared with build/firmware/snailfw.hex
def test_the_wheel_carries_the_firmware_snailctl_flash_writes(wheel, installed):
    """snailfw.hex (committed in host/snailctl/firmware/, no toolchain needed) and its build id and protocol version,
    installed as package data."""
    names = zipfile.ZipFile(wheel).namelist()
    assert {"snailctl/firmware/snailfw.hex", "snailctl/firmware/snailfw.json"} <= set(names)
    bin_dir, work = installed
    script = ("from snailctl.board import flash; f = flash.packaged(); "
              "print(f.hex_path); print(f.build_id, f.protocol_version)")
    done = run([bin_dir / "python", "-c", script], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 0, done.stderr
    hex_path, ids = done.stdout.splitlines()
    committed = ROOT / "host" / "snailctl" / "firmware"
    assert Path(hex_path).read_bytes() == (committed / "snailfw.hex").read_bytes()
    assert not hex_path.startswith(str(ROOT))                      # the installed copy, not the checkout's
    build_id = json.loads((committed / "snailfw.json").read_text())["build_id"]
    assert ids == f"{build_id} {P.VERSION}"
    done = run([bin_dir / "snailctl", "flash", "--help"], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 0 and "avrdude" in done.stdout


def test_gait_files_work_and_optimize_says_how_to_get_scipy(installed):
    bin_dir, work = installed
    env = clean_env(bin_dir)
    done = run([bin_dir / "snailctl", "gait", "export", "-o", "c.csv"], cwd=work, env=env)
    assert done.returncode == 0, done.stderr
    done = run([bin_dir / "snailctl", "run", "--gait", "c.csv", "--dry-run"], cwd=work, env=env)
    assert done.returncode == 0 and walks_one_cycle(done.stdout), done.stderr   # its knots: the cosine-line
    done = run([bin_dir / "snailctl", "optimize", "-o", "fast.toml"], cwd=work, env=env)   # no optimize extra
    assert done.returncode == 2 and not (work / "fast.toml").exists()
    assert done.stderr == "Error: the optimiser needs scipy: pip install 'snailctl[optimize]'.\n"


def test_serve_says_how_to_get_its_extra(installed):
    bin_dir, work = installed
    done = run([bin_dir / "snailctl", "serve", "--port", "snailsim://"], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 2
    assert done.stderr == "Error: snailctl serve needs starlette and uvicorn: pip install 'snailctl[serve]'.\n"


def test_python_dash_m_snailctl(installed):
    bin_dir, work = installed
    done = run([bin_dir / "python", "-m", "snailctl", "--help"], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 0, done.stderr
    assert "Usage: python -m snailctl" in done.stdout or "Usage: snailctl" in done.stdout


def test_avrsim_outside_a_checkout_says_what_it_needs(installed):
    bin_dir, work = installed
    elf = work / "snailfw.elf"
    elf.write_bytes(b"\x7fELF\x01\x01\x01" + bytes(11) + (83).to_bytes(2, "little") + bytes(32))   # an AVR ELF
    done = run([bin_dir / "snailctl", "info", "--port", f"avrsim://{elf}"], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 1
    assert done.stderr == (f"Error: cannot open avrsim://{elf}: avrsim:// needs the emulator snail-emu (build it with "
                           "`make harness` in a snailctl checkout), found on PATH, in $SNAILCTL_EMU or given as "
                           "avrsim://<elf>?emu=<path>.\n")
    done = run([bin_dir / "snailctl", "info", "--port", "avrsim://"], cwd=work, env=clean_env(bin_dir))
    assert done.returncode == 1
    assert done.stderr == ("Error: cannot open avrsim://: the firmware ELF build/firmware/snailfw.elf does not exist "
                           "(build it with `make firmware` in a snailctl checkout).\n")


def test_pip_install_of_the_folder_works_too(tmp_path, installed):
    bin_dir, work = installed
    other = fresh_venv(tmp_path / "venv", with_pip=False)   # the other venv's pip installs into it (--python)
    copy = shutil.copytree(HOST, tmp_path / "host", ignore=shutil.ignore_patterns("build", "*.egg-info"))
    done = run([bin_dir / "pip", "--python", other / "python", "install", "-q", "--no-compile", "-c", LOCK, copy],
               cwd=tmp_path)   # pip builds in the folder
    assert done.returncode == 0, done.stderr
    done = run([other / "snailctl", "run", "--phase", "T/2", "--dry-run"], cwd=work, env=clean_env(other))
    assert done.returncode == 0, done.stderr
    assert walks_one_cycle(done.stdout), done.stdout
    # the folder carries the committed firmware: snailctl flash has it, with no toolchain involved
    script = "from snailctl.board import flash; print(flash.packaged().build_id)"
    done = run([other / "python", "-c", script], cwd=work, env=clean_env(other))
    committed = json.loads((HOST / "snailctl" / "firmware" / "snailfw.json").read_text())
    assert done.returncode == 0 and done.stdout.strip() == str(committed["build_id"]), done.stderr
