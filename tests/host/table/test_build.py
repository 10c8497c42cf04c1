"""Tests for snailctl.table.build: limit checks, the table builder's accuracy against the exact schedule, drift."""
import math
from dataclasses import replace

import numpy as np
import pytest

from snailctl.errors import LimitError, UsageError
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build, limits
from snailctl.table.player import Player, run_pulses
from snailctl.wire.defs import State, Status
from snailctl.wire.table import check_header, check_samples, parse_header, step_min

CAL = calibration.DEFAULT
MATRIX = [(w, T, q) for w in ("cosine-line", "cosine") for T in (2.0, 3.7, 5.0, 10.0, 20.0)
          for q in (0.0, 0.25, 0.5, 0.75, 1.0, 1.25)]


def _with(cal, ch, **changes):
    channels = list(cal.channels)
    channels[ch] = replace(channels[ch], **changes)
    return replace(cal, channels=tuple(channels))


def test_default_table_header():
    table = build.build_table(Gait("cosine-line"), CAL)
    h = parse_header(table.header_bytes())
    assert h["samples"] == 120 and h["step"] == round(120 * 2**24 * 0.02 / 15) == 2684355
    assert h["ramp_ticks"] == 20
    assert (h["ch0_min_ticks"], h["ch0_max_ticks"], h["ch0_home_ticks"]) == (1600, 4400, 3000)
    assert (h["ch1_min_ticks"], h["ch1_max_ticks"], h["ch1_home_ticks"]) == (1600, 4400, 3000)
    assert check_header(h) == Status.OK and check_samples(table) == Status.OK


def test_samples_are_pre_corrected_knots():
    g = Gait("cosine", 10.0, phase_s=2.5)
    table = build.build_table(g, CAL, samples=12)
    t = np.arange(12) * (10.0 / 12)
    for samples, exact in zip((table.ch0, table.ch1), build.exact_ticks(g, CAL, t)):
        f = 8 * exact
        for k in range(12):
            second = f[k - 1] - 2 * f[k] + f[(k + 1) % 12]
            assert samples[k] == round(f[k] - second / 16)


def test_exact_ticks_at_zero():
    t0, t1 = build.exact_ticks(Gait("cosine-line"), CAL, np.array([0.0, 2.5]))
    assert t0[0] == 4160.0 and t1[0] == 1840.0  # L1 = 142 mm (tail 2080 us), L2 = 142 mm (head 920 us)
    assert t0[1] == pytest.approx(3000.0)


def _run_frames(table, count):
    """The pulses of RUN frames 0..count-1 after START from power-up, and the ramp length seen."""
    ramp = build.ramp_frames(table)
    pulses = build.predicted_pulses(table, ramp + count)
    p = Player()
    p.load(table)
    p.start(0)
    states = []
    for _ in range(ramp + count):
        states.append(p.state)
        p.tick()
    assert states[:ramp] == [State.RAMP] * ramp and states[ramp:] == [State.RUN] * count
    return pulses[ramp:]


@pytest.mark.parametrize("waveform,T,q", MATRIX)
def test_played_pulses_within_one_tick_of_the_schedule(waveform, T, q):
    g = Gait(waveform, T, phase_s=q * T)
    table = build.build_table(g, CAL)
    count = math.ceil(table.cycle_frames) + 1
    pulses = _run_frames(table, count)
    phase_t = build.run_phases(table, count) * g.cycle_s
    exact = np.stack(build.exact_ticks(g, CAL, phase_t), axis=1)
    assert np.abs(pulses - exact).max() <= 1.0 + 1e-9   # a tick, the exact values' float rounding aside
    # The player's phase time stays within a frame of t_j = j * 20 ms for far longer than an hour.
    frames_per_hour = 3600 / build.FRAME_S
    drift_frames_per_hour = abs(table.cycle_frames - g.cycle_s / build.FRAME_S) * frames_per_hour / table.cycle_frames
    assert drift_frames_per_hour < 1.0


def test_run_phases_are_the_players():
    table = build.build_table(Gait("cosine-line", 3.7), CAL)
    phases = build.run_phases(table, 600)
    p = Player()
    p.load(table)
    p.start(0)
    while p.state == State.RAMP:
        p.tick()
    for j in range(600):
        assert phases[j] == p.pos / table.wrap
        p.tick()


def test_ramp_frames_from_home_and_held():
    table = build.build_table(Gait("cosine-line"), CAL, ramp_ticks=7)
    assert build.first_setpoint(table) == (4160, 1840)
    assert build.ramp_frames(table) == math.ceil(1160 / 7)
    assert build.ramp_frames(table, held=(4160, 1840)) == 1
    assert build.ramp_frames(table, held=(4100, 1850)) == 9
    for held in (None, (4100, 1850), (4100, 1840)):
        n = build.ramp_frames(table, held)
        out, p = run_pulses(table, n, held=held)
        assert p.state == State.RUN and out[-1] == (4160, 1840)
        out, p = run_pulses(table, n - 1, held=held)
        assert p.state == State.RAMP


def test_predicted_pulses_are_the_players():
    table = build.build_table(Gait("cosine", 2.0), CAL)
    got = build.predicted_pulses(table, 300, cycles=1)
    out, p = run_pulses(table, 300, cycles=1)
    assert got.shape == (300, 2) and got.dtype.kind == "i"
    assert [tuple(r) for r in got] == out and p.state == State.HOLD


def test_limit_error_names_channel_place_and_excess():
    with pytest.raises(LimitError) as e:
        limits.check_limits(Gait("cosine-line", amplitude_mm=35.5), CAL)
    assert str(e.value) == ("the tail servo would need 2210 us at L1 = 148.5 mm (t = 0.00 s), "
                            "10 us above its 2200 us limit.")
    with pytest.raises(LimitError) as e:
        build.build_table(Gait("cosine-line"), _with(CAL, 1, min_us=950.0))
    assert str(e.value) == ("the head servo would need 920 us at L2 = 142 mm (t = 5.00 s), "
                            "30 us below its 950 us limit.")
    with pytest.raises(LimitError) as e:
        limits.check_limits(Gait("cosine", 10.0, phase_s=2.5), _with(CAL, 1, max_us=2000.0))
    assert str(e.value) == ("the head servo would need 2080 us at L2 = 84 mm (t = 7.50 s), "
                            "80 us above its 2000 us limit.")


def test_exactly_at_the_limit_is_allowed():
    limits.check_limits(Gait("cosine-line", amplitude_mm=35.0), CAL)  # 2200 us and 800 us exactly
    table = build.build_table(Gait("cosine-line", amplitude_mm=35.0), CAL)
    assert max(table.ch0) <= 40000


def test_fractional_limits_round_inwards_and_home_is_clamped():
    # Same maps as the default (us0 moved along the line with mm0), homes outside the limits.
    cal = _with(_with(CAL, 0, min_us=800.3, max_us=2199.7, us0=2300.0, mm0=153.0), 1, us0=600.0, mm0=158.0,
                min_us=700.0)
    table = build.build_table(Gait("cosine-line"), cal)
    assert table.min_ticks[0] == 1601 and table.max_ticks[0] == 4399
    assert table.home_ticks == (4399, 1400)


@pytest.mark.parametrize("kwargs", [dict(samples=1), dict(samples=145), dict(samples=2.5), dict(ramp_ticks=0),
                                    dict(ramp_ticks=51), dict(ramp_ticks=True)])
def test_bad_table_options(kwargs):
    with pytest.raises(UsageError):
        build.build_table(Gait("cosine-line"), CAL, **kwargs)


def test_cycles_the_player_cannot_play():
    with pytest.raises(UsageError, match="cannot be played"):
        build.table_step(1500.0, 144)  # 1500 s > 65535 frames
    with pytest.raises(UsageError, match="cannot be played"):
        build.table_step(0.03, 144)  # under 2 frames
    with pytest.raises(UsageError, match="the period must be from 0.02667 s to 873.8 s, not 1000 s"):
        Gait("cosine-line", 1000.0)   # no gait has such a cycle: what the player plays bounds every period
    assert build.table_step(65535 * 0.02, 144) == step_min(144)
    assert build.build_table(Gait("cosine", 0.04), CAL).cycle_frames == 2.0
