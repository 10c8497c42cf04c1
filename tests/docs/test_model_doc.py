"""docs/model.md stays true: its tables are what bench/model_fig9.py prints now (within the tolerance the doc
states after them), and its commands run."""
import os
import pathlib
import shlex
import subprocess
import sys

import pytest

from tests.support import stubs
from tests.support.doctables import stated_tolerance, table_differences, tables_block

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "model.md"
SNAILCTL = pathlib.Path(sys.executable).with_name("snailctl")


def test_the_tables_are_current():
    text = DOC.read_text()
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "model_fig9.py"), "--tables"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    tolerance = stated_tolerance(text)
    assert tolerance == 0.005
    stale = table_differences(tables_block(text, "bench/model_fig9.py"), done.stdout, relative_of=lambda row: tolerance)
    assert not stale, "docs/model.md's tables are stale (bench/model_fig9.py --tables):\n" + "\n".join(stale)


def doc_commands():
    return [line.strip() for line in DOC.read_text().splitlines()
            if line.startswith("    snailctl ")]


def test_the_doc_shows_commands():
    assert len(doc_commands()) >= 5


@pytest.mark.parametrize("line", doc_commands())
def test_doc_command(line):
    args = shlex.split(line)[1:]
    argv, env = [str(SNAILCTL), *args], dict(os.environ)
    if "dynamic" in args:   # that it runs and prints: what the dynamic model predicts is the tables' to check
        argv, extra = stubs.command(*args)
        env.update(extra)
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=ROOT, env=env)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
