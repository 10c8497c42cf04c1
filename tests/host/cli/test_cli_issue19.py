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


SIM = "snailsim://"


def _run(args, **kwargs):
    import subprocess
    import sys
    from pathlib import Path
    return subprocess.run([str(Path(sys.executable).with_name("snailctl")), *map(str, args)], capture_output=True,
                          text=True, timeout=120, **kwargs)


def test_2_the_printed_resume_command_runs_as_printed_on_the_experiments_port(tmp_path):
    """Defect 2: after Ctrl-C on 'snailsim://?...' the printed `--resume 3` looked for an UNO on auto (exit 1)."""
    import os
    import shlex
    import subprocess
    from tests.support.signal_at import command
    (tmp_path / "p.toml").write_text('waveform = "cosine-line"\nperiods_s = [0.5]\nphases = 3\ncycles = 1\n'
                                     'amplitude_mm = 10\n')
    url = "snailsim://?seed=1&drop=0"   # a URL a shell must be given quoted
    argv, env = command("SIGINT", 2, "playing", "experiment", "run", tmp_path / "p.toml", "--port", url)
    env = dict(os.environ, SNAILCTL_NOTEBOOK=str(tmp_path / "nb.sqlite"), **env)
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 130, done.stderr
    printed = done.stderr.splitlines()[-1].split("`")[1]
    assert printed == f"snailctl experiment run --resume 1 --port '{url}'"
    again = _run(shlex.split(printed)[1:], env=dict(os.environ, SNAILCTL_NOTEBOOK=str(tmp_path / "nb.sqlite")))
    assert again.returncode == 0, again.stderr
    shown = _run(["notebook", "show", "1", "--json"], env=dict(os.environ, SNAILCTL_NOTEBOOK=str(tmp_path / "nb.sqlite")))
    assert [t["port"] for t in json.loads(shown.stdout)["trials"]] == [url] * 3


def test_2_resume_without_port_takes_the_experiments_and_show_names_every_port(tmp_path):
    from snailctl.experiment import notebook
    nb = tmp_path / "nb.sqlite"
    protocol = tmp_path / "p.toml"
    protocol.write_text('waveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/2", "T"]\ncycles = 1\n')
    assert invoke("experiment", "run", protocol, "--port", "snailsim://?seed=2", "--notebook", nb).exit_code == 0
    with notebook.Notebook(nb) as book:   # as Ctrl-C leaves it: the second trial missing
        book.db.execute("DELETE FROM trials WHERE idx = 1")
        book.db.execute("UPDATE experiments SET state = 'interrupted'")
    resumed = invoke("experiment", "run", "--resume", "1", "--notebook", nb)
    assert resumed.exit_code == 0, resumed.output
    assert invoke("experiment", "run", "--resume", "1", "--notebook", nb).exit_code == 2   # complete now
    with notebook.Notebook(nb) as book:
        assert [t.port for t in book.trials(1)] == ["snailsim://?seed=2"] * 2
        book.db.execute("UPDATE trials SET port = 'snailsim://?seed=3' WHERE idx = 1")   # resumed elsewhere
    shown = invoke("notebook", "show", "1", "--notebook", nb).stdout.splitlines()
    assert shown[1].startswith("port snailsim://?seed=2, then snailsim://?seed=3, firmware build")


def test_3_experiment_run_takes_the_option_its_speed_limit_sentence_names(tmp_path):
    """Defect 3: a protocol at T = 0.3 s was refused "... or --ignore-speed-limit", which experiment run lacked."""
    protocol = tmp_path / "fast.toml"
    protocol.write_text('waveform = "cosine-line"\nperiods_s = [0.3]\nphases = ["T/2"]\ncycles = 1\n')
    refused = invoke("experiment", "run", protocol, "--port", SIM, "--notebook", tmp_path / "nb")
    assert refused.exit_code == 2 and "--ignore-speed-limit" in refused.stderr
    played = invoke("experiment", "run", protocol, "--port", SIM, "--notebook", tmp_path / "nb",
                    "--ignore-speed-limit", "--json")
    assert played.exit_code == 0, played.output
    assert len(json.loads(played.stdout)["trials"]) == 1
    from snailctl.experiment import notebook
    with notebook.Notebook(tmp_path / "nb") as book:   # kept with the protocol: --resume plays it the same
        assert book.decoded(book.experiment(1), "protocol_json").ignore_speed_limit is True
    in_the_file = tmp_path / "fast-anyway.toml"
    in_the_file.write_text(protocol.read_text() + "ignore_speed_limit = true\n")
    assert invoke("experiment", "show", in_the_file).exit_code == 0


def test_4_phase_T_is_phase_over_T_in_json_as_in_the_text():
    """Defect 4: phase_fraction was phase/cycle (0.333 at T/2) while the text said 0.5 T."""
    out = json.loads(invoke("predict", "--phase", "T/2", "--json").stdout)
    assert out["phase_T"] == 0.5 and "phase_fraction" not in out
    assert "(0.5 T)" in invoke("predict", "--phase", "T/2").stdout
    from tests.support.paths import ROOT
    doc = (ROOT / "docs" / "json.md").read_text()
    assert "`phase_T` is the\nphase over the period T" in doc and "phase_fraction" not in doc


def test_5_every_command_takes_json_but_the_export_whose_format_is_json():
    """Defect 5: notebook show, gait export and the four plots took no --json, though the README said all do."""
    from tests.support.cli import leaf_commands
    lacking = [" ".join(path) for path, command in leaf_commands(cli)
               if not any(p.name == "as_json" for p in command.params)]
    assert sorted(lacking) == ["notebook export", "notebook export-session", "serve"]   # as docs/json.md says


def test_7_sweep_points_include_both_ends_as_a_protocols_phases():
    """Defect 7: --points 13 left the cycle's end out and missed T/2, while phases = 13 included both ends."""
    from snailctl.experiment import protocols
    points = json.loads(invoke("sweep", "--points", "13", "--json").stdout)["points"]
    assert [p["phase_T"] for p in points] == pytest.approx([k / 8 for k in range(13)])   # T/8 steps to 3T/2
    assert points[4]["va_mm_s"] == pytest.approx(4 * 29 / 30)   # 4A/3T at T/2, the paper's fastest
    planned = protocols.phases_of(protocols.from_dict({"waveform": "cosine-line", "periods_s": 10, "phases": 13}), 10.0)
    assert [p["phase_s"] for p in points] == pytest.approx([phase_s for _, phase_s in planned])


def test_10_tracking_never_replaces_a_hand_entered_measurement_silently(tmp_path):
    """Defect 10: experiment track turned 57.20 mm entered by hand into 112.58 mm without a word."""
    from tests.support.paths import ROOT
    nb = tmp_path / "nb"
    csv_file = ROOT / "docs/examples/tracker-fig8-half-period.csv"
    assert invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb).exit_code == 0
    assert invoke("experiment", "measure", "1", "--mm", "57.2", "--notebook", nb).exit_code == 0
    track = ["experiment", "track", "1", csv_file, "--foot1", "x1", "--foot2", "x2", "--foot3", "x3", "--unit", "cm",
             "--notebook", nb]
    refused = invoke(*track)
    assert refused.exit_code == 2
    assert refused.stderr == ("Error: trial 1 has a displacement entered by hand, +57.20 mm: the tracked +112.58 mm "
                              "would replace it; --replace replaces it (nothing was imported).\n")
    shown = json.loads(invoke("notebook", "show", "1", "--notebook", nb, "--json").stdout)["trials"][0]
    assert (shown["measured_mm"], shown["measured_source"]) == (57.2, "manual")
    replaced = invoke(*track, "--replace")
    assert replaced.exit_code == 0
    assert replaced.stdout.endswith("measured +112.58 mm, replacing +57.20 mm (entered by hand)\n")
    again = invoke(*track)   # a tracked value is replaced by a new tracking, and said
    assert again.exit_code == 0 and again.stdout.endswith(f"replacing +112.58 mm (tracked in {csv_file})\n")


def test_11_the_shipped_robots_are_listed_and_taken_by_name():
    """Defect 11: outside the checkout --robot docs/robots/slippery.toml failed: the robots were not installed."""
    listed = json.loads(invoke("robots", "--json").stdout)
    assert [r["name"] for r in listed] == ["anchored", "slippery"]
    assert all("/snailctl/model/robots/" in r["file"] for r in listed)
    slippery = listed[1]["feet"][0]
    assert (slippery["mass_kg"], slippery["mu_forward"], slippery["mu_static_forward"]) == (0.1, 0.08, 0.1)
    by_name = json.loads(invoke("predict", "--waveform", "cosine", "--phase", "T/4", "--robot", "anchored",
                                "--json").stdout)
    by_file = json.loads(invoke("predict", "--waveform", "cosine", "--phase", "T/4", "--robot", listed[0]["file"],
                                "--json").stdout)
    assert by_name["va_mm_s"] == by_file["va_mm_s"] > 1   # directional friction: pure cosine walks
    unknown = invoke("predict", "--robot", "sticky")
    assert unknown.exit_code == 2 and unknown.stderr == (
        "Error: there is no robot 'sticky': give a robot file (.toml) or one of the shipped robots (anchored, "
        "slippery; `snailctl robots` lists them) (--robot).\n")
