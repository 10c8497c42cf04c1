"""A protocol may play a gait file: its trials are the file's gait over each period, L2 delayed by each phase,
planned and checked like the built-in waveforms, recorded in the notebook and resumable from it."""
import json

import pytest

from snailctl.errors import UsageError
from snailctl.experiment import notebook, protocols, runner
from snailctl.gait import gaitfile
from snailctl.model import quasistatic as model
from snailctl.table import calibration
from tests.support.paths import ROOT

CAL = calibration.DEFAULT
FASTEST = ROOT / "docs" / "gaits" / "fastest.csv"


def write(tmp_path, text):
    (tmp_path / "fastest.csv").write_text(FASTEST.read_text())
    path = tmp_path / "p.toml"
    path.write_text(text)
    return str(path)


def test_a_protocol_with_a_gait_file_relative_to_it(tmp_path):
    path = write(tmp_path, 'name = "designed"\ngait = "fastest.csv"\nperiods_s = [0.96, 1.92]\n'
                           'phases = ["0", "T/3"]\ncycles = 1\n')
    trials = protocols.plan(protocols.load(path), CAL)
    assert [(t.gait.waveform, t.gait.cycle_s, t.phase_label) for t in trials] == [
        ("file", 0.96, "0"), ("file", 0.96, "T/3"), ("file", 1.92, "0"), ("file", 1.92, "T/3")]
    file_gait = gaitfile.load(FASTEST)
    assert trials[0].prediction.net_mm_per_cycle == model.predict(file_gait).net_mm_per_cycle == pytest.approx(40.0)
    assert trials[1].prediction.net_mm_per_cycle == pytest.approx(0.0, abs=1e-9)   # L2 a third late
    assert trials[2].prediction.va_mm_s == pytest.approx(40.0 / 1.92)   # the fastest gait's 40 mm a cycle


def test_the_default_is_the_files_own_cycle_and_timing_and_the_dict_keeps_the_knots(tmp_path):
    protocol = protocols.load(write(tmp_path, 'gait = "fastest.csv"\n'))
    (trial,) = protocols.plan(protocol, CAL)
    assert trial.gait.cycle_s == 0.6 and trial.phase_s == 0.0 and trial.plan.cycles == 2
    again = protocols.from_dict(json.loads(json.dumps(protocol.as_dict())))
    assert again.as_dict() == protocol.as_dict() and again.knot_gait.l1_mm == protocol.knot_gait.l1_mm


@pytest.mark.parametrize("text, fragment", [
    ('gait = "fastest.csv"\nwaveform = "cosine"\n', "the gait file gives the whole gait: leave waveform out."),
    ('gait = "missing.csv"\n', "cannot read the gait file"),
    ('gait = 3\n', "gait must be a gait file's path or a table of knots, not 3."),
    ('gait = "fastest.csv"\nperiods_s = [0.5]\n', "trial 1 (file, T = 0.5 s, phi = 0): the tail servo would have "
                                                  "to move L1 at 240 mm/s"),   # 40 mm in a third of 0.5 s
])
def test_a_bad_gait_protocol_is_one_sentence(tmp_path, text, fragment):
    with pytest.raises(UsageError) as e:
        protocols.plan(protocols.load(write(tmp_path, text)), CAL)
    assert fragment in str(e.value)


def test_a_gait_file_experiment_on_the_simulated_board_is_recorded_and_read_back(tmp_path):
    book = notebook.open_notebook(tmp_path / "nb.sqlite")
    protocol = protocols.load(write(tmp_path, 'gait = "fastest.csv"\ncycles = 2\n'))
    outcome = runner.run(book, protocol, CAL, "snailsim://")
    (trial,) = book.trials(outcome.experiment_id)
    assert trial.waveform == "file" and trial.predicted_mm == pytest.approx(80.0)
    stored = gaitfile.from_json(trial.gait)
    assert stored.l1_mm == protocol.knot_gait.l1_mm and stored.cycle_s == 0.6
    assert abs(trial.device_mm - 80.0) < 0.02 * 80.0
