"""The slip detector and the feedback on the real firmware in simavr, its virtual MPU-6050 (snail-emu --imu) set to
known constant accelerations frame by frame. The expected values are the closed forms of PROTOCOL.md's arithmetic
worked out here: with a_r in every rest frame the bias is b = a_r; a window of N samples whose first M read a_1 and
the rest a_2 has y = sum over j = 1..N of (N + 1 - 2j) a'_j = (a_1 - a_2) M (N - M) (the weights of the first M sum
to M (N + 1) - M (M + 1) = M (N - M), and all N to zero), d = y * um_per_lsb_sample2_q16 >> 17 and s = travel - d; so
a window with one acceleration throughout, whatever it is, has s = travel exactly, and the controller's step follows
step - (step * r >> 16), r = gain * (s - target) / 1000, cycle by cycle. Which frames are window frames follows from
the table's phase, pos * 65536 / (n << 24), and PROTOCOL.md's rule. The firmware pairs the samples read in the 20 ms
after the frame interrupt takes a frame with that frame (in simavr its pulses play then).

Then: a sensor that stops answering is LOST after feedback.lost_after failed reads, and the pulses with a sensor
read, lost or absent are the same frame for frame and 0 ticks off the Player's prediction, the Timer1 interrupt
within its 400-cycle budget throughout (isr_stats). Time is the emulator's (stepped)."""
import serial

from snailctl.board import ports  # noqa: F401  (registers avrsim://)
from snailctl.board.client import BoardClient
from snailctl.table import build
from snailctl.urlhandler.protocol_avrsim import CPU_HZ
from snailctl.wire import defs as P
from snailctl.wire.defs import Imu, Msg, State, Status

from tests.support.boards import align, lag_of
from tests.support.paths import ELF, EMU, require
from tests.support.tables import hand_table

FRAME_CYCLES = P.FRAME_US * CPU_HZ // 1_000_000
LSB = P.FB_LSB_PER_G
# 4 samples a channel, 20 frames a cycle, home at the first setpoint (the ramp is one frame).
TABLE = hand_table([3000, 3100, 3200, 3100], [2600, 2700, 2800, 2700], cycle_frames=20, ramp=50, home=(3000, 2600))
WINDOW = dict(window_start=0x4000, window_end=0x8000)   # the second quarter of the cycle (+ settle)
ISR_BUDGET = 400


def open_fw(query="imu=1"):
    require(ELF, "firmware")
    require(EMU, "harness")
    port = serial.serial_for_url(f"avrsim://{ELF}?emu={EMU}&{query}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    return port, dev


def run_phases(table, frames, step=None):
    """The tail phase (2^-16 cycle) of the RUN frames 0, 1, ... from START: pos from 0 by step, modulo n << 24."""
    step, wrap, pos, out = table.step if step is None else step, table.samples << 24, 0, []
    for _ in range(frames):
        out.append(pos * 65536 // wrap)
        pos = (pos + step) % wrap
    return out


def in_window(phi, window_start, window_end):
    return (phi - window_start) % 65536 < (window_end - window_start) % 65536 + P.FB_SETTLE


def now_cycle(port):
    return round(port.emulated_seconds() * CPU_HZ)


def first_run_frame_start(port, table):
    """The cycle at which the first RUN frame's pulses start (simavr shows the START's ramp frame as no pulse, so the
    first frame measured is RUN frame 0: lag -1), after checking the frames measured are the Player's."""
    while len(port.frames()) < 3:
        port.sleep(P.FRAME_US / 1e6)
    frames = port.frames()
    align(port.pulses(), build.predicted_pulses(table, len(frames) + 1), lag_of("avrsim"))
    return frames[0].start_cycle


def drive(port, start_cycle, accel_of, frames):
    """Set the sensor's x acceleration for each RUN frame j < frames (LSB, accel_of(j)) 0.3 ms into the frame, before
    its first read (1.25 ms in); frames already under way keep the value set before START (accel_of(0))."""
    j = 0
    while start_cycle + j * FRAME_CYCLES + 4800 <= now_cycle(port):
        j += 1
    for j in range(j, frames):
        port.sleep((start_cycle + j * FRAME_CYCLES + 4800 - now_cycle(port)) / CPU_HZ)
        port.imu_accel(accel_of(j) / LSB, 0.0, 1.0)


def window_runs(window, frames):
    """(first frame, frames) of each run of window frames that a rest frame ends within `frames`."""
    runs, j = [], 0
    while j < frames:
        if window[j]:
            k = j
            while k < frames and window[k]:
                k += 1
            if k < frames:
                runs.append((j, k - j))
            j = k
        else:
            j += 1
    return runs


def test_a_window_that_speeds_up_then_slows_down_against_its_rest_gives_the_closed_form():
    a_rest, a_1, a_2, travel, event = 164, 820, -300, 5000, 100
    first = 4                                      # the window's first 4 frames read a_1, the rest a_2
    cycles = 4
    frames = cycles * 20 + 4                       # ends in the rest after the fourth window
    phases = run_phases(TABLE, frames)
    window = [in_window(phi, **WINDOW) for phi in phases]
    # the window: frames 6..14 of each 20 (phase 5 is 16383; 14/20 < 0.5 + settle, 15/20 is not)
    assert window[5:16] == [False] + [True] * 9 + [False]
    runs = window_runs(window, frames)
    start_of = {j: j - s for s, w in runs for j in range(s, s + w)}
    port, dev = open_fw()
    try:
        dev.upload(TABLE)
        port.imu_accel(a_rest / LSB, 0.0, 1.0)
        dev.feedback(P.FB_MODE_DETECT, travel_um=travel, event_um=event, **WINDOW)
        port.clear_pulses()
        dev.start(0)
        start = first_run_frame_start(port, TABLE)
        drive(port, start, lambda j: a_rest if not window[j] else a_1 if start_of.get(j, 0) < first else a_2, frames)
        fs, st = dev.feedback_status(), dev.status()
    finally:
        port.close()
    slips = []
    for _, w_frames in runs[1:]:                   # the first window after START is not evaluated
        n, m = P.FB_SAMPLES_PER_FRAME * w_frames, P.FB_SAMPLES_PER_FRAME * first
        y = (a_1 - a_2) * m * (n - m)
        slips.append(travel - ((y * P.FB_UM_PER_LSB_SAMPLE2_Q16) >> 17))
    assert len(slips) == cycles - 1 and slips[0] == 5000 - (1120 * 16 * 20 * 981 >> 17) == 2318
    assert fs["bias"] == a_rest and fs["accel"] == a_rest and fs["imu"] == Imu.OK
    assert fs["cycles"] == len(slips) and fs["last_slip_um"] == slips[-1]
    assert fs["slip_events"] == st["slip_events"] == sum(s > event for s in slips)
    assert fs["slip_um"] == st["slip_um"] == sum(max(s, 0) for s in slips)
    assert fs["step"] == TABLE.step                  # detect leaves the step alone


def controller_steps(step, slip, target, gain, step_min, step_max, evaluations):
    """The step after 0, 1, ... evaluations of a constant slip estimate (PROTOCOL.md's controller)."""
    out = [step]
    for _ in range(evaluations):
        e = max(-P.FB_ERROR_MAX_UM, min(P.FB_ERROR_MAX_UM, slip - target))
        r = int(gain * e / 1000)                    # toward zero
        r = max(-P.FB_GAIN_CHANGE_MAX_Q16, min(P.FB_GAIN_CHANGE_MAX_Q16, r))
        step = max(step_min, min(step_max, step - ((step * r) >> 16)))
        out.append(step)
    return out


def _adapt_run(travel, target, gain, step_min, step_max, seconds):
    """Mode adapt with the same acceleration everywhere (no measured motion: s = travel each window); the
    (cycles, step) pairs FEEDBACK_STATUS gave every 0.1 s."""
    port, dev = open_fw()
    try:
        dev.upload(TABLE)
        port.imu_accel(300 / LSB, 0.0, 1.0)
        dev.feedback(P.FB_MODE_ADAPT, travel_um=travel, event_um=100, target_um=target, gain=gain,
                     step_min=step_min, step_max=step_max, **WINDOW)
        dev.start(0)
        seen = []
        for _ in range(round(seconds / 0.1)):
            port.sleep(0.1)
            fs = dev.feedback_status()
            seen.append((fs["cycles"], fs["step"], fs["last_slip_um"]))
        assert dev.status()["state"] == State.RUN
    finally:
        port.close()
    return seen


def test_the_controller_slows_a_walk_that_slips_more_than_the_target_step_by_step_to_its_floor():
    step_min = TABLE.step * 7 // 8
    seen = _adapt_run(travel=3000, target=1000, gain=1000, step_min=step_min, step_max=TABLE.step, seconds=4.0)
    expected = controller_steps(TABLE.step, 3000, 1000, 1000, step_min, TABLE.step, 20)
    assert expected[1] == TABLE.step - ((TABLE.step * 2000) >> 16) and expected[-1] == step_min
    assert seen[-1][0] >= 5 and seen[-1][1] == step_min      # the floor reached (r = 2000/65536: 3 % a cycle)
    for cycles, step, slip in seen:
        assert step == expected[cycles], (cycles, step, expected[:cycles + 1])
        assert slip == (3000 if cycles else 0)


def test_the_controller_speeds_up_a_walk_that_slips_less_than_the_target_up_to_its_ceiling():
    step_max = TABLE.step * 5 // 4
    seen = _adapt_run(travel=200, target=1000, gain=6000, step_min=TABLE.step, step_max=step_max, seconds=3.0)
    expected = controller_steps(TABLE.step, 200, 1000, 6000, TABLE.step, step_max, 20)
    assert expected[1] == 3355443 + 209716   # r = -4800 clamped to -4096: + 1/16 of the step, rounded up (>> floors)
    assert seen[-1][1] == step_max
    for cycles, step, _ in seen:
        assert step == expected[cycles], (cycles, step, expected[:cycles + 1])


def _played(query, lose_at_s=None):
    """Upload, FEEDBACK detect (refused without a sensor), START; 1.2 s of playback, the sensor unplugged at
    lose_at_s; (pulses measured, ISR stats, FEEDBACK_STATUS, STATUS, FEEDBACK's status after)."""
    port, dev = open_fw(query)
    try:
        dev.upload(TABLE)
        first = dev.request(Msg.FEEDBACK, allowed=tuple(Status), mode=P.FB_MODE_DETECT, travel_um=5000, event_um=100,
                            target_um=0, gain=0, step_min=0, step_max=0, **WINDOW)[0]
        port.clear_pulses()
        dev.start(0)
        port.sleep(lose_at_s or 0.6)
        if lose_at_s is not None:
            port.imu_answering(False)
        port.sleep(1.2 - (lose_at_s or 0.6))
        fs, st = dev.feedback_status(), dev.status()
        again = dev.request(Msg.FEEDBACK, allowed=tuple(Status), mode=P.FB_MODE_DETECT, travel_um=5000, event_um=100,
                            target_um=0, gain=0, step_min=0, step_max=0, **WINDOW)[0]
        port.sleep(0.1)
        stats = port.stats()
        return port.pulses(), stats, fs, st, (first, again)
    finally:
        port.close()


def test_a_sensor_that_stops_answering_is_lost_and_the_pulses_are_the_same_with_it_without_it_and_as_predicted():
    read, read_stats, read_fs, read_st, read_fb = _played("imu=1&isr_stats=1")
    lost, lost_stats, lost_fs, lost_st, lost_fb = _played("imu=1&isr_stats=1", lose_at_s=0.5)
    none, none_stats, none_fs, none_st, none_fb = _played("isr_stats=1")
    assert read_fb == (Status.OK, Status.OK) and none_fb == (Status.NO_IMU, Status.NO_IMU)
    assert lost_fb == (Status.OK, Status.NO_IMU)
    assert (read_st["imu"], lost_st["imu"], none_st["imu"]) == (Imu.OK, Imu.LOST, Imu.NONE)
    assert (read_fs["mode"], lost_fs["mode"], none_fs["mode"]) == (P.FB_MODE_DETECT, P.FB_MODE_OFF, P.FB_MODE_OFF)
    # read at 200 Hz while it answered; unplugged, 0.7 s of reads (140) fewer and none after the lost_after failed
    assert abs(read_fs["samples"] - lost_fs["samples"] - 0.7 * P.FB_SAMPLE_HZ) <= 4, (read_fs, lost_fs)
    assert lost_stats["imu_bytes_read"] == 2 * lost_fs["samples"] + 1    # WHO_AM_I, then 2 bytes a read
    assert read_fs["cycles"] >= 2 and lost_fs["cycles"] <= read_fs["cycles"]
    # the same pulses frame for frame, 0 ticks off the Player's
    assert len(read) >= 60 and read.tolist() == lost.tolist() == none.tolist()
    align(read, build.predicted_pulses(TABLE, len(read) + 1), lag_of("avrsim"))
    # the frame interrupt: the same paths with the sensor read as without, within the budget
    for s in (read_stats, lost_stats, none_stats):
        assert s["isr_max_cycles"] <= ISR_BUDGET, s
    assert read_stats["isr_max_cycles"] == none_stats["isr_max_cycles"] == lost_stats["isr_max_cycles"]
    assert read_stats["isr_min_cycles"] == none_stats["isr_min_cycles"]


def test_save_keeps_the_feedback_with_the_table_and_power_up_applies_it_only_with_a_sensor(tmp_path):
    """SAVE(feedback=1) writes a record of version_feedback; at power-up the board STARTs the table (autorun) with
    the saved FEEDBACK in use and detects on its own; the same EEPROM without a sensor plays the table alone."""
    eeprom = tmp_path / "ee.bin"
    step_min = TABLE.step * 7 // 8
    port, dev = open_fw(f"imu=1&eeprom={eeprom}")
    try:
        dev.upload(TABLE)
        assert dev.request(Msg.SAVE, allowed=tuple(Status), autorun=1, cycles=0, feedback=1)[0] == Status.BAD_FEEDBACK
        dev.feedback(P.FB_MODE_ADAPT, travel_um=3000, event_um=100, target_um=1000, gain=1000, step_min=step_min,
                     step_max=TABLE.step, **WINDOW)
        assert dev.request(Msg.SAVE, allowed=tuple(Status), autorun=1, cycles=0, feedback=2)[0] == Status.BAD_ARG
        dev.save(True, 0, feedback=True)
    finally:
        port.close()
    image = eeprom.read_bytes()
    assert image[1] == P.EEPROM_VERSION_FEEDBACK
    at = P.EEPROM_TABLE_OFFSET + len(TABLE.to_bytes())
    assert image[at] == P.FB_MODE_ADAPT and int.from_bytes(image[at + 5:at + 9], "little") == 3000
    port, dev = open_fw(f"imu=1&eeprom={eeprom}")
    try:
        port.imu_accel(300 / LSB, 0.0, 1.0)
        port.sleep(3.0)
        st, fs = dev.status(), dev.feedback_status()
    finally:
        port.close()
    assert st["boot"] == P.Boot.AUTORUN and st["state"] == State.RUN and st["imu"] == Imu.OK
    assert fs["mode"] == P.FB_MODE_ADAPT and fs["cycles"] >= 3 and fs["last_slip_um"] == 3000
    expected = controller_steps(TABLE.step, 3000, 1000, 1000, step_min, TABLE.step, fs["cycles"])
    assert fs["step"] == expected[fs["cycles"]] < TABLE.step    # walking slower, on its own
    port, dev = open_fw(f"eeprom={eeprom}")
    try:
        port.sleep(1.0)
        st, fs = dev.status(), dev.feedback_status()
    finally:
        port.close()
    assert st["boot"] == P.Boot.AUTORUN and st["state"] == State.RUN and st["imu"] == Imu.NONE
    assert fs["mode"] == P.FB_MODE_OFF and fs["step"] == TABLE.step
