"""Tests for the simulated board's accelerometer, slip detector and feedback (snailctl.simboard.feedback and
snailsim://?robot=FILE&imu=1), against PROTOCOL.md's "Slip detection and feedback" worked by hand: a
synthetic acceleration whose travel between two rests is known in closed form, the controller's step formula, the
sensor's 200 Hz reads, NO_IMU, NO_TABLE and BAD_FEEDBACK, and LOST after the sensor stops answering."""
import types

import pytest
import serial

from snailctl.board import ports  # noqa: F401  (registers snailsim://)
from snailctl.board.client import BoardClient
from snailctl.errors import BoardError
from snailctl.gait.schedule import Gait
from snailctl.simboard.feedback import SlipFeedback
from snailctl.table import build, calibration
from snailctl.urlhandler import URLOptionError
from snailctl.wire import defs as P
from snailctl.wire import table as tbl
from snailctl.wire.defs import Imu, Msg, State, Status

from tests.support import feedback_window
from tests.support.simboard import Raw, open_sim

SAMPLES = 144
WRAP = SAMPLES << 24
DETECT, ADAPT = P.FB_MODE_DETECT, P.FB_MODE_ADAPT
ROBOT = "robot=slippery&imu=1"


def player(step=WRAP // 100):
    return types.SimpleNamespace(table=types.SimpleNamespace(samples=SAMPLES, wrap=WRAP), step=step)


def settings(**kw):
    fields = dict(mode=DETECT, window_start=16384, window_end=32768, travel_um=50_000, event_um=2000, target_um=0,
                  gain=0, step_min=0, step_max=0)
    fields.update(kw)
    return fields


def pos_of(phi):
    """A tail phase pos (2^-24 sample) whose FEEDBACK phase (pos * 65536 / wrap, down) is phi."""
    return -(-phi * WRAP // 65536)


def run_cycles(fb, pl, accel_in_window, cycles, bias=0, frames=100):
    """`cycles` cycles of `frames` frames (4 reads each): rest frames read bias, window frames bias +
    accel_in_window(i) for the i-th sample since the window began (a window may run on into the next cycle)."""
    i, was_in = 0, False
    for k in range(cycles * frames):
        phi = (k % frames) * 65536 // frames
        in_window = (phi - fb.window_start) % 65536 < (fb.window_end - fb.window_start) % 65536 + P.FB_SETTLE
        if in_window and not was_in:
            i = 0
        reads = []
        for _ in range(4):
            reads.append(fb.read(bias + (accel_in_window(i) if in_window else 0)))
            i += in_window
        fb.frame(pos_of(phi), SAMPLES, reads, pl)
        was_in = in_window


def triangle(a, n):
    """+a for n samples, then -a for n: v climbs to a n and back, x = sum of v = a n^2 exactly."""
    return lambda i: a if i < n else -a if i < 2 * n else 0


def test_the_detector_double_integrates_the_window_against_the_rest_bias_in_its_integers():
    fb, pl = SlipFeedback(found=True), player()
    assert fb.request(pl, **settings()) == Status.OK
    fb.start()
    d = 480_000 * 981 >> 16   # +300 LSB for 40 samples, -300 for 40: x = 300 * 40^2 LSB sample^2, d = 7185 um
    run_cycles(fb, pl, triangle(300, 40), 1, bias=-37)
    assert fb.cycles == 0                              # the first window after START is not armed
    run_cycles(fb, pl, triangle(300, 40), 2, bias=-37)
    assert fb.bias == -37 and fb.cycles == 2
    assert fb.last_slip_um == 50_000 - d               # s = travel - d: the body fell 42.8 mm short
    assert fb.slip_events == 2 and fb.slip_um == 2 * (50_000 - d)
    fb.start()
    assert (fb.cycles, fb.slip_events, fb.slip_um) == (0, 0, 0)


def test_an_offset_the_rest_did_not_show_drops_out_of_the_window_as_the_body_rests_at_both_ends():
    # The triangle plus 25 LSB through the whole window (188 samples: phases 16384 to 32768 + settle are frames 25
    # to 71 of 100): the plain double integral would add 25 * 188 * 189 / 2 LSB sample^2 (6.6 mm); y's weights
    # N + 1 - 2j sum to zero.
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings())
    run_cycles(fb, pl, lambda i: 25 + triangle(300, 40)(i), 3, bias=-37)
    assert fb.bias == -37 and fb._n == 188
    assert fb.cycles == 3 and fb.last_slip_um == 50_000 - (480_000 * 981 >> 16)     # no START: all 3 armed
    # An acceleration that grows through the window: a'_j = j, y = sum (N + 1 - 2j) j = -N (N^2 - 1) / 6.
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings())
    run_cycles(fb, pl, lambda i: i + 1, 3)
    y = -188 * (188 ** 2 - 1) // 6
    assert fb.cycles == 3 and fb.last_slip_um == 50_000 - (y * 981 >> 17)


def test_a_window_longer_than_window_samples_max_is_not_evaluated():
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings(window_start=0, window_end=40000))   # 0.61 of a cycle + settle: 0.82
    frames = -(-P.FB_WINDOW_SAMPLES_MAX // 4)                      # a cycle of this many frames, 4 reads each
    run_cycles(fb, pl, lambda i: 0, 3, frames=frames * 2)
    assert fb.cycles == 0 and fb._n > P.FB_WINDOW_SAMPLES_MAX - 4
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings(window_start=0, window_end=40000))
    run_cycles(fb, pl, lambda i: 0, 3, frames=frames // 2)         # windows of 0.41 of the limit
    assert fb.cycles == 2


def test_a_negative_travel_counts_a_shortfall_backward_as_slip_and_an_overshoot_as_negative():
    fb, pl = SlipFeedback(found=True), player()
    assert fb.request(pl, **settings(travel_um=-7000, event_um=100)) == Status.OK
    run_cycles(fb, pl, triangle(-300, 40), 3)
    # d = -480000 * 981 >> 16 = -7186 (an arithmetic shift rounds toward minus infinity); s = d - travel
    assert fb.last_slip_um == -186 and fb.slip_events == 0 and fb.slip_um == 0
    fb.request(pl, **settings(travel_um=-7400, event_um=100))
    run_cycles(fb, pl, triangle(-300, 40), 3)
    assert fb.last_slip_um == 214 and fb.slip_events == 3 and fb.slip_um == 3 * 214   # no START: 3 windows


def test_the_bias_rounds_toward_zero_and_a_short_rest_leaves_the_window_unarmed():
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings())
    fb._rest_sum, fb._rest_n = -7, 4                   # -1.75 -> -1 (toward zero, as C's division)
    fb.frame(pos_of(20000), SAMPLES, [0, 0, 0, 0], pl)
    assert fb.bias == -1 and fb._armed
    fb = SlipFeedback(found=True)
    fb.request(pl, **settings())
    fb.frame(pos_of(10000), SAMPLES, [0, 0, 0], pl)    # 3 rest samples < rest_samples_min
    fb.frame(pos_of(20000), SAMPLES, [0, 0, 0, 0], pl)
    fb.frame(pos_of(40000), SAMPLES, [0, 0, 0, 0], pl)
    assert not fb._armed and fb.cycles == 0


def test_a_window_that_wraps_round_the_cycle_is_evaluated():
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings(window_start=60000, window_end=5000, travel_um=7185))
    run_cycles(fb, pl, triangle(300, 20), 3)           # x = 300 * 400 = 120,000: d = 1796 um
    # windows end cycles 1 to 3, each evaluated in the next cycle's rest (the one before cycle 1 had no rest)
    assert fb.cycles == 2 and fb.last_slip_um == 7185 - (120_000 * 981 >> 16)


def test_adapt_changes_the_step_by_the_controllers_formula_and_clamps_it():
    step = WRAP // 100
    fb, pl = SlipFeedback(found=True), player(step)
    lo, hi = tbl.step_min(SAMPLES), tbl.step_max(SAMPLES)
    fb.request(pl, **settings(mode=ADAPT, travel_um=7185 + 3000, target_um=1000, gain=500, step_min=lo, step_max=hi))
    run_cycles(fb, pl, triangle(300, 40), 1)
    s = 3000 + (7185 - (480_000 * 981 >> 16))          # 3000 um short
    assert fb.last_slip_um == s
    r = 500 * (s - 1000) // 1000                       # 1000: above the target, so r > 0 and the walk slows
    assert pl.step == step - (step * r >> 16) and pl.step < step
    # the body went 6.2 mm further than predicted: r = 65535 * -6185 / 1000 clamps at -4096 (1/16 faster), and
    # step_max (1/32 faster) holds it; a cycle later r is the same and the step stays there
    for cycles, expected in ((1, step + step // 32), (2, step + step // 32)):
        fb2, pl2 = SlipFeedback(found=True), player(step)
        fb2.request(pl2, **settings(mode=ADAPT, travel_um=1000, target_um=0, gain=65535, step_min=lo,
                                     step_max=step + step // 32))
        run_cycles(fb2, pl2, triangle(300, 40), cycles)
        assert fb2.last_slip_um == 1000 - 7185 and pl2.step == expected
    fb3, pl3 = SlipFeedback(found=True), player(step)
    fb3.request(pl3, **settings(mode=ADAPT, travel_um=1000, target_um=0, gain=65535, step_min=lo, step_max=hi))
    run_cycles(fb3, pl3, triangle(300, 40), 1)
    assert pl3.step == step - ((step * -4096) >> 16) == step + -(-step // 16)


def test_feedback_refusals_in_order():
    pl = player()
    assert SlipFeedback(found=False).request(pl, **settings()) == Status.NO_IMU
    assert SlipFeedback(found=False).request(pl, **settings(mode=P.FB_MODE_OFF)) == Status.OK
    assert SlipFeedback(found=True).request(types.SimpleNamespace(table=None), **settings()) == Status.NO_TABLE
    lo, hi = tbl.step_min(SAMPLES), tbl.step_max(SAMPLES)
    for bad in (dict(mode=3), dict(window_end=16384), dict(travel_um=0), dict(travel_um=P.FB_TRAVEL_MAX_UM + 1),
                dict(travel_um=-P.FB_TRAVEL_MAX_UM - 1), dict(event_um=0),
                dict(mode=ADAPT, step_min=lo - 1, step_max=hi), dict(mode=ADAPT, step_min=lo, step_max=hi + 1),
                dict(mode=ADAPT, step_min=hi, step_max=lo)):
        assert SlipFeedback(found=True).request(pl, **settings(**bad)) == Status.BAD_FEEDBACK, bad
    assert SlipFeedback(found=True).request(pl, **settings(travel_um=-P.FB_TRAVEL_MAX_UM)) == Status.OK


def test_the_sensor_is_lost_after_lost_after_failed_reads_in_a_row():
    fb, pl = SlipFeedback(found=True), player()
    fb.request(pl, **settings())
    for _ in range(P.FB_LOST_AFTER - 1):
        fb.read(None)
    fb.read(5)
    for _ in range(P.FB_LOST_AFTER - 1):
        fb.read(None)
    assert fb.imu == Imu.OK and fb.samples == 1 and fb.mode == DETECT
    fb.read(None)
    assert fb.imu == Imu.LOST and fb.mode == P.FB_MODE_OFF
    assert fb.request(pl, **settings()) == Status.NO_IMU


# --- snailsim:// -------------------------------------------------------------------------------------------------

def cosine_line(period_s):
    table = build.build_table(Gait("cosine-line", period_s=period_s, phase_s=period_s / 2), calibration.DEFAULT)
    return table, feedback_window.window(table, calibration.DEFAULT)


def client(options):
    port = serial.serial_for_url("snailsim://?" + options, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    board = BoardClient(port, name="sim", observer=port.observer)
    board.connect()
    return port, board


def test_without_imu_the_board_has_no_sensor_and_refuses_detection_with_no_imu():
    board = Raw(open_sim("robot=slippery"))
    assert board.ask(1, Msg.IDENTIFY)[1]["sensors"] == 0
    assert board.ask(2, Msg.STATUS)[1]["imu"] == Imu.NONE
    assert board.ask(3, Msg.FEEDBACK, **settings())[0] == Status.NO_IMU
    assert board.ask(4, Msg.FEEDBACK, **settings(mode=P.FB_MODE_OFF))[0] == Status.OK
    status, f = board.ask(5, Msg.FEEDBACK_STATUS)
    assert status == Status.OK and f["imu"] == Imu.NONE and f["samples"] == 0 and f["mode"] == 0


@pytest.mark.parametrize("options, words", [
    ("imu=1&imu_noise_ug=0", "need robot=<file>"),
    ("robot=slippery&imu_lost_s=2", "need imu=1"),
    ("robot=slippery&imu_noise_ug=0", "need imu=1"),
    ("robot=slippery&imu=2", "imu must be a number from 0 to 1"),
    ("robot=slippery&imu=1&imu_lost_s=-1", "imu_lost_s must be a number from 0 to 86400"),
])
def test_bad_imu_options_are_refused_in_a_sentence(options, words):
    with pytest.raises(URLOptionError, match=words.replace("(", r"\(")):
        serial.serial_for_url("snailsim://?" + options, baudrate=P.BAUD)


def test_imu_without_a_robot_is_a_sensor_that_reads_zero_and_a_window_then_misses_its_whole_travel():
    table, (start, end, travel) = cosine_line(1.4)
    port, board = client("imu=1")
    assert board.identify()["sensors"] == 1 and board.status()["imu"] == Imu.OK
    board.upload(table)
    board.feedback(DETECT, start, end, travel, event_um=3000)
    board.start(3)
    while board.status()["state"] != State.HOLD:
        port.sleep(0.25)
    fs = board.feedback_status()
    assert fs["accel"] == 0 and fs["bias"] == 0 and fs["cycles"] >= 1 and fs["last_slip_um"] == travel
    walked = port.simulated_feet()[1] - port.playback_start_feet()[1]
    assert walked == pytest.approx(3 * travel / 1000, abs=0.01)         # the paper's feet walk 3 x 2A


def test_with_imu_the_board_reads_its_sensor_four_times_a_frame_and_refuses_feedback_without_a_table():
    port, board = client(ROBOT)
    assert board.identify()["sensors"] == 1 and board.status()["imu"] == Imu.OK
    before = board.feedback_status()["samples"]
    port.sleep(1.0)
    assert board.feedback_status()["samples"] - before == pytest.approx(200, abs=8)   # 200 Hz, give or take a frame
    with pytest.raises(BoardError, match="no table in use"):
        board.feedback(**settings())


def test_a_walk_that_does_not_slip_estimates_a_slip_near_zero_and_its_feet_walk_the_quasi_static_2a():
    table, (start, end, travel) = cosine_line(1.4)
    port, board = client(ROBOT + "&imu_seed=4")
    board.upload(table)
    board.feedback(DETECT, start, end, travel, event_um=3000)
    board.start(7)
    x0, slips = None, {}
    while board.status()["state"] != State.HOLD:
        port.sleep(0.1)
        if x0 is None and port.playback_start_feet() is not None:
            x0 = port.playback_start_feet()[1]
        fs = board.feedback_status()
        slips[fs["cycles"]] = fs["last_slip_um"]
    fs, st = board.feedback_status(), board.status()
    # 7 cycles: the first window after START is not armed, the last is evaluated in the closing frame's rest or not
    assert fs["cycles"] in (5, 6) and st["slip_events"] == fs["slip_events"] and st["slip_um"] == fs["slip_um"]
    assert sorted(slips) == list(range(fs["cycles"] + 1))
    # The noise double integrated over a window of 0.78 s (156 samples: 45.8 LSB x 5 ms^2 x 0.015 um x
    # sqrt(156^3 / 3) = 0.8 mm) and the bias's error over the rest before it (45.8 / sqrt(250) LSB x 156^2 / 2:
    # 0.5 mm): sigma about 1 mm (bench/slip_detector.py measures it); no slip at T = 1.4 s (bench/).
    values = [slips[c] for c in range(1, fs["cycles"] + 1)]
    assert max(abs(v) for v in values) < 4000 and abs(sum(values) / len(values)) < 2000
    walked = port.simulated_feet()[1] - x0
    assert walked == pytest.approx(7 * travel / 1000, rel=0.01)   # 7 x 2A


def test_a_lost_sensor_stops_detection_and_the_pulses_go_on_as_without_one():
    table, (start, end, travel) = cosine_line(1.4)
    runs = []
    for options in (ROBOT + "&imu_lost_s=1.5", "robot=slippery"):
        port, board = client(options)
        board.upload(table)
        if "imu=1" in options:
            board.feedback(DETECT, start, end, travel, event_um=3000)
        port.clear_pulses()
        board.start(2)
        while board.status()["state"] != State.HOLD:
            port.sleep(0.25)
        runs.append((board, port.pulses()))
    board, pulses = runs[0]
    assert board.status()["imu"] == Imu.LOST and board.feedback_status()["mode"] == P.FB_MODE_OFF
    assert board.identify()["sensors"] == 1          # it answered at power-up
    with pytest.raises(BoardError, match="no accelerometer that answers"):
        board.feedback(**settings())
    assert pulses.tolist() == runs[1][1].tolist()


def test_adapt_on_snailsim_applies_the_controllers_step_after_each_window_as_live_does():
    table, (start, end, travel) = cosine_line(1.4)
    fastest = build.table_step(1.5 * 1.0, table.samples)  # the step of T = 1 s
    port, board = client(ROBOT + "&imu_seed=6")
    board.upload(table)
    board.feedback(ADAPT, start, end, travel, event_um=3000, target_um=3000, gain=2000, step_min=table.step,
                   step_max=fastest)
    board.start(0)
    seen = []                                             # (cycles, last_slip_um, step) after each evaluation
    while len(seen) < 6:
        port.sleep(0.1)
        fs = board.feedback_status()
        if not seen or fs["cycles"] != seen[-1][0]:
            seen.append((fs["cycles"], fs["last_slip_um"], fs["step"]))
    board.stop()
    assert seen[0] == (0, 0, table.step)
    for (_, _, step), (_, s, new) in zip(seen, seen[1:]):
        e = max(-16000, min(16000, s - 3000))
        r = max(-4096, min(4096, int(2000 * e / 1000)))
        assert new == max(table.step, min(fastest, step - (step * r >> 16)))
    assert seen[-1][2] > table.step and board.live_status()["step"] == seen[-1][2]
