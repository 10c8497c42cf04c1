"""docs/gaits.md stays true: its table is what bench/gait_design.py prints now, the gait file it shows is
what the optimiser writes now, and its commands run (in a scratch folder, checkout files found)."""
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "gaits.md"
SNAILCTL = pathlib.Path(sys.executable).with_name("snailctl")


def test_the_table_is_current():
    (block,) = re.findall(r"<!-- tables: bench/gait_design.py --tables -->\n(.*?)<!-- end of tables -->",
                          DOC.read_text(), re.S)
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "gait_design.py"), "--tables"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert block == done.stdout


def test_the_fastest_gait_file_is_what_the_optimiser_writes(tmp_path):
    done = subprocess.run([str(SNAILCTL), "optimize", "-o", str(tmp_path / "fastest.csv")], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "fastest.csv").read_text() == (ROOT / "docs" / "gaits" / "fastest.csv").read_text()


def test_the_exported_cosine_line_is_what_export_writes(tmp_path):
    out = tmp_path / "c.toml"
    done = subprocess.run([str(SNAILCTL), "gait", "export", "--waveform", "cosine-line", "--phase", "T/2", "-o",
                           str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.read_text() == (ROOT / "docs" / "gaits" / "cosine-line-half-period.toml").read_text()


def doc_commands():
    return [line.strip() for line in DOC.read_text().splitlines() if line.startswith("    snailctl ")]


def test_the_doc_shows_commands():
    assert len(doc_commands()) >= 6


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("gaits-doc")


@pytest.mark.parametrize("line", doc_commands())
def test_doc_command(line, work):
    args = [str(ROOT / a) if "/" in a and (ROOT / a).is_file() else a for a in shlex.split(line)[1:]]
    done = subprocess.run([str(SNAILCTL), *args], capture_output=True, text=True, timeout=300, cwd=work,
                          env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
