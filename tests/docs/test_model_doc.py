"""docs/model.md stays true: its tables are what bench/model_fig9.py prints now, and its commands run."""
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "model.md"
SNAILCTL = pathlib.Path(sys.executable).with_name("snailctl")


def test_the_tables_are_current():
    text = DOC.read_text()
    (block,) = re.findall(r"<!-- tables: bench/model_fig9.py --tables -->\n(.*?)<!-- end of tables -->", text, re.S)
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "model_fig9.py"), "--tables"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert block == done.stdout


def doc_commands():
    return [line.strip() for line in DOC.read_text().splitlines()
            if line.startswith("    snailctl ")]


def test_the_doc_shows_commands():
    assert len(doc_commands()) >= 5


@pytest.mark.parametrize("line", doc_commands())
def test_doc_command(line):
    done = subprocess.run([str(SNAILCTL), *shlex.split(line)[1:]], capture_output=True, text=True, timeout=300,
                          cwd=ROOT)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
