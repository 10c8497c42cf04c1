"""docs/gaits.md stays true: its table is what bench/gait_design.py prints now (within the tolerance the doc
states beside it), the gait files it shows are what the optimiser and `gait export` write now (to 1e-9 mm and
s: their numbers are printed in full, whose last digits depend on the machine's floating point), and its
commands run (in a scratch folder, checkout files found)."""
import pathlib
import shlex
import subprocess
import sys

import pytest

from tests.support import stubs
from tests.support.doctables import number_differences, stated_tolerance, table_differences, tables_block

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "gaits.md"
SNAILCTL = pathlib.Path(sys.executable).with_name("snailctl")


GAIT_FILE_TOLERANCE = 1e-9   # mm and s


def test_the_table_is_current():
    text = DOC.read_text()
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "gait_design.py"), "--tables"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    dynamic_rows = stated_tolerance(text)
    assert dynamic_rows == 0.005
    stale = table_differences(tables_block(text, "bench/gait_design.py"), done.stdout,
                              relative_of=lambda row: dynamic_rows if row[1] == "dynamic" else 0.0)
    assert not stale, "docs/gaits.md's table is stale (bench/gait_design.py --tables):\n" + "\n".join(stale)


def test_the_tolerance_reaches_only_what_it_must():
    shown = "| paper's | quasi-static | speed | 66.667 |\n| slippery | dynamic | speed | 0.2356 |\n"
    rule = dict(relative_of=lambda row: 0.005 if row[1] == "dynamic" else 0.0)
    assert table_differences(shown, shown.replace("66.667", "66.668").replace("0.2356", "0.2367"), **rule) == []
    assert len(table_differences(shown, shown.replace("66.667", "66.669"), **rule)) == 1
    assert len(table_differences(shown, shown.replace("0.2356", "0.2369"), **rule)) == 1
    assert len(table_differences(shown, shown.replace("speed", "efficiency", 1), **rule)) == 1


def test_the_fastest_gait_file_is_what_the_optimiser_writes(tmp_path):
    done = subprocess.run([str(SNAILCTL), "optimize", "-o", str(tmp_path / "fastest.csv")], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert number_differences((ROOT / "docs" / "gaits" / "fastest.csv").read_text(),
                              (tmp_path / "fastest.csv").read_text(), GAIT_FILE_TOLERANCE) == []


def test_the_exported_cosine_line_is_what_export_writes(tmp_path):
    out = tmp_path / "c.toml"
    done = subprocess.run([str(SNAILCTL), "gait", "export", "--waveform", "cosine-line", "--phase", "T/2", "-o",
                           str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert number_differences((ROOT / "docs" / "gaits" / "cosine-line-half-period.toml").read_text(),
                              out.read_text(), GAIT_FILE_TOLERANCE) == []


def doc_commands():
    return [line.strip() for line in DOC.read_text().splitlines() if line.startswith("    snailctl ")]


def test_the_doc_shows_commands():
    assert len(doc_commands()) >= 6


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("gaits-doc")


@pytest.mark.xdist_group("docs-gaits")   # in the doc's order, in one folder: `predict --gait` reads what export wrote
@pytest.mark.parametrize("line", doc_commands())
def test_doc_command(line, work):
    args = [str(ROOT / a) if "/" in a and (ROOT / a).is_file() else a for a in shlex.split(line)[1:]]
    argv, env = [str(SNAILCTL), *args], {"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}
    if "dynamic" in args:   # that it runs and writes its file: what the dynamic model makes of it is the table's
        argv, extra = stubs.command(*args)
        env.update(extra)
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=work, env=env)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
