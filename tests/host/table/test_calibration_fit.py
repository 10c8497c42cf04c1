"""snailctl.table.calibration_fit: a servo's line from measured points, against simple linear regression's closed
forms (written out here: slope Sxy/Sxx, its standard error s/sqrt(Sxx), the mean's s*sqrt(1/n + ...)), its
usable range, one sentence for every set of points it refuses; and what calibrate writes loads back the same."""
import math

import numpy as np
import pytest

from snailctl.errors import CalibrationError, UsageError
from snailctl.table import build
from snailctl.table import calibration as calib
from snailctl.table import calibration_fit as cf

TAIL = calib.DEFAULT.channel("tail")


def test_exact_points_give_the_line_back():
    # a servo at 19.2 us/mm through 1480 us at 110 mm: L = 110 + (us - 1480) / 19.2
    points = [(us, 110 + (us - 1480) / 19.2) for us in (1100, 1400, 1700, 2000)]
    fit = cf.fit_channel(TAIL, points)
    c = fit.channel
    assert c.us_per_mm == pytest.approx(19.2, abs=1e-5)
    assert c.us0 == pytest.approx(1480 + 19.2 * (c.mm0 - 110), abs=1e-3)
    assert c.mm0 == round(np.mean([mm for _, mm in points]), 1)
    assert fit.residual_rms_us < 1e-9 and (c.min_us, c.max_us) == (TAIL.min_us, TAIL.max_us)


def test_noisy_points_give_least_squares_with_the_closed_forms_uncertainties():
    rng = np.random.default_rng(4)
    us = np.array([1000.0, 1200, 1400, 1600, 1800, 2000])
    mm = 113 + (us - 1500) / 20 + rng.normal(0, 0.2, len(us))
    fit = cf.fit_channel(TAIL, list(zip(us, mm)), ends_us=(950, 2050))
    x, y, n = mm, us, len(us)
    sxx = ((x - x.mean()) ** 2).sum()
    slope = ((x - x.mean()) * (y - y.mean())).sum() / sxx
    intercept = y.mean() - slope * x.mean()
    s = math.sqrt(((y - intercept - slope * x) ** 2).sum() / (n - 2))
    mm0 = fit.channel.mm0
    assert fit.channel.us_per_mm == pytest.approx(slope, abs=1e-5)
    assert fit.channel.us0 == pytest.approx(intercept + slope * mm0, abs=1e-3)
    assert fit.us_per_mm_sigma == pytest.approx(s / math.sqrt(sxx), rel=1e-9)
    assert fit.us0_sigma_us == pytest.approx(s * math.sqrt(1 / n + (mm0 - x.mean()) ** 2 / sxx), rel=1e-9)
    assert (fit.channel.min_us, fit.channel.max_us) == (950.0, 2050.0)


@pytest.mark.parametrize("points, ends, sentence", [
    ([(1300, 100.0), (1500, 110.0)], (), "the tail servo has 2 measured points: measure L at 3 or more pulses"),
    ([(1300, 100.0), (1500, 112.0), (1700, 111.0)], (),
     "the tail servo's lengths are not monotonic in its pulse (112 mm at 1500 us, then 111 mm at 1700 us)"),
    ([(1300, 100.0), (1500, 100.0), (1700, 111.0)], (),
     "the tail servo's lengths are not monotonic in its pulse (100 mm at 1300 us, then 100 mm at 1500 us)"),
    ([(1300, 100.0), (1300, 101.0), (1700, 111.0)], (), "the tail servo was measured twice at 1300 us"),
    ([(1300, 100.0), (1500, 110.0), (1700, -1.0)], (), "a measured length of the tail servo must be above 0"),
    ([(1300, 100.0), (1500, 110.0), (1700, 120.0)], (1600, 1600), "needs two different ends"),
    ([(1300, 100.0), (1500, 110.0), (1700, 120.0)], (1600, 1700), "lies outside its usable range 1600..1700 us"),
])
def test_points_it_cannot_fit_are_one_sentence(points, ends, sentence):
    with pytest.raises(CalibrationError) as e:
        cf.fit_channel(TAIL, points, ends)
    assert sentence in str(e.value) and str(e.value).count(". ") == 0


def test_measurements_keep_the_last_of_a_pulse_and_the_last_two_ends(tmp_path):
    m = cf.Measurements(calib.DEFAULT)
    for us, mm in ((1200, 98.0), (1500, 113.0), (1500, 113.2), (1800, 128.0)):
        m.measure("tail", us, mm)
    for us, mm in ((1200, 128.0), (1500, 113.0), (1800, 98.0)):
        m.measure("head", us, mm)
    for end in (900, 1000, 2100):
        m.mark_end("tail", end)
    done = m.done()
    assert done.points == 6 and done.fits[0].points == 3
    assert (done.calibration.channel("tail").min_us, done.calibration.channel("tail").max_us) == (1000.0, 2100.0)
    assert done.calibration.channel("head").us_per_mm == pytest.approx(-20.0)
    path = tmp_path / "servos.toml"
    path.write_text(calib.to_toml(done.calibration, "a comment"))
    assert calib.load(str(path)) == done.calibration          # what calibrate writes reads back the same


def test_a_hold_table_holds_both_servos_within_their_limits_at_the_runs_ramp():
    table = build.hold_table(calib.DEFAULT, (1650.0, 1400.5))
    assert set(table.ch0) == {1650 * 2 * 8} and set(table.ch1) == {int(1400.5 * 2 * 8)}
    assert table.min_ticks == (1600, 1600) and table.max_ticks == (4400, 4400) and table.ramp_ticks == 20
    with pytest.raises(UsageError) as e:      # a LimitError: exit 2, nothing sent
        build.hold_table(calib.DEFAULT, (2300.0, 1500.0))
    assert str(e.value) == "the tail servo's pulse must lie within its limits 800..2200 us, not 2300 us."
