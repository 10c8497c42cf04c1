"""The defects of issue 19 ("the lab's whole day"), each held fixed by the test that would have caught it."""
import json

import pytest
from click.testing import CliRunner

from snailctl.cli import cli


def invoke(*args, env=None, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env=dict({"SNAILCTL_PORT": None}, **(env or {})),
                              input=input)


def test_9_optimize_without_o_writes_no_file(tmp_path, monkeypatch):
    """Defect 9: `optimize --json` without -o wrote ./efficiency-gait.toml."""
    monkeypatch.chdir(tmp_path)
    result = invoke("optimize", "--objective", "efficiency", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["gait_file"] is None
    text = invoke("optimize")
    assert text.exit_code == 0 and text.stdout.splitlines()[-1] == "no gait file written (-o FILE writes one)"
    assert list(tmp_path.iterdir()) == []
