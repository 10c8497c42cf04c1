"""An experiment on the emulated firmware (avrsim://): each trial records the measured pulses turned into
motion, as session.run's record through model.measure.run_motion gives it, and `snailctl plot sweep` draws
it. The protocol is short (under a minute of emulated time) because the emulator runs a few hundred times
faster than real time, not more."""
import json

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from click.testing import CliRunner  # noqa: E402
from matplotlib import image  # noqa: E402

from snailctl.board import session  # noqa: E402
from snailctl.cli import cli  # noqa: E402
from snailctl.experiment import notebook  # noqa: E402
from snailctl.gait.schedule import Gait  # noqa: E402
from snailctl.model import measure  # noqa: E402
from snailctl.plot import notebook_figures  # noqa: E402
from snailctl.table import build, calibration  # noqa: E402
from tests.support.paths import ELF, require  # noqa: E402

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

SHORT = ('name = "short sweep"\nwaveform = "cosine-line"\nperiods_s = [5, 4]\nphases = ["T/2", "3T/4", "T"]\n'
         'cycles = 1\n')
TWO_A = 58.0


def test_a_short_protocol_on_the_emulated_firmware_fills_the_notebook_and_plots(tmp_path):
    require(ELF, "firmware")
    url = f"avrsim://{ELF}"
    (tmp_path / "short.toml").write_text(SHORT)
    nb = tmp_path / "nb.sqlite"
    result = CliRunner().invoke(cli, ["experiment", "run", str(tmp_path / "short.toml"), "--port", url,
                                      "--notebook", str(nb), "--json"])
    assert result.exit_code == 0, result.output
    trials = json.loads(result.stdout)["trials"]
    assert [(t["period_s"], t["phase_s"]) for t in trials] == [(5.0, 2.5), (5.0, 3.75), (5.0, 5.0),
                                                               (4.0, 2.0), (4.0, 3.0), (4.0, 4.0)]
    with notebook.Notebook(nb) as book:
        rows, recorded_build = book.trials(1), book.experiment(1)["firmware_build"]
    with session.connected(url) as board:   # the same trials in turn on one board, as the experiment played them
        build_id = session.identify(board)["build_id"]
        plans = [build.make_plan(Gait(**row.gait), calibration.DEFAULT, 1) for row in rows]
        again = [measure.run_motion(plan, session.run(board, plan)) for plan in plans]
    assert recorded_build == f"{build_id:08x}" != "00000000"
    for row, expected, motion in zip(rows, [TWO_A, 0.0, -TWO_A] * 2, again):
        assert row.device_kind == "emulated" and row.firmware_build == f"{build_id:08x}"
        assert row.predicted_mm == pytest.approx(expected, abs=1e-9)
        assert row.device_mm == pytest.approx(expected, abs=0.01 * TWO_A)
        assert row.device_mm == motion.measured_mm and json.loads(row.device_feet_json) == list(motion.measured_feet_mm)

    out = tmp_path / "sweep.png"
    result = CliRunner().invoke(cli, ["plot", "sweep", "1", "-o", str(out), "--notebook", str(nb)])
    assert result.exit_code == 0, result.output
    assert image.imread(out).shape[2] in (3, 4)
    fig = notebook_figures.sweep([r.row for r in rows], "short")
    points = {line.get_gid(): line for line in fig.axes[0].get_lines()}
    x, va = points["device T=5"].get_data()
    assert list(x) == [0.5, 0.75, 1.0] and list(va) == [r.device_mm / 7.5 for r in rows[:3]]
    assert points["device T=5"].get_label() == "emulated firmware (avrsim://), T = 5 s"
