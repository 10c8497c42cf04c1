"""docs/video.md stays true: its accuracy table is what bench/video_accuracy.py prints now (within the tolerance
the doc states after it), and its commands run, in order, in one folder."""
import os
import pathlib
import shlex
import subprocess
import sys

import pytest

from tests.support.doctables import stated_tolerance, table_differences, tables_block

pytest.importorskip("cv2")
ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "video.md"
SNAILCTL = pathlib.Path(sys.executable).with_name("snailctl")


def test_the_accuracy_table_is_current():
    text = DOC.read_text()
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "video_accuracy.py"), "--tables"],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    tolerance = stated_tolerance(text)
    assert tolerance == 0.10
    stale = table_differences(tables_block(text, "bench/video_accuracy.py"), done.stdout,
                              relative_of=lambda row: tolerance)
    assert not stale, "docs/video.md's table is stale (bench/video_accuracy.py):\n" + "\n".join(stale)


def doc_commands():
    return [line.strip() for line in DOC.read_text().splitlines() if line.startswith("    snailctl ")]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("video-doc")


def test_the_doc_shows_commands():
    assert len(doc_commands()) >= 5


@pytest.mark.xdist_group("video-doc")   # in the doc's order, in one folder: track needs the run's videos
@pytest.mark.parametrize("line", doc_commands())
def test_doc_command(line, folder):
    env = {k: v for k, v in os.environ.items() if not k.startswith("SNAILCTL_")}
    done = subprocess.run([str(SNAILCTL), *shlex.split(line)[1:]], capture_output=True, text=True, timeout=300,
                          cwd=folder, env=dict(env, MPLBACKEND="Agg"))
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
