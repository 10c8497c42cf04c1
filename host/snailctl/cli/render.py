"""Readable text for snailctl's results: predictions, sweeps, run summaries, board info and status."""
from snailctl.wire import defs as P
from snailctl.wire.defs import Boot, Fault, State


def _f(x, decimals):
    """x rounded, without a minus sign on zero."""
    return round(x, decimals) + 0.0


def _g(x, digits=4):
    return f"{x:.{digits}g}"


def _file_gait(gait):
    """A gait from a file, in one line (None for a built-in gait)."""
    if gait.waveform != "file":
        return None
    return (f"gait file {gait.source}: {len(gait.times_s)} knots, {gait.interpolation}, "
            f"cycle {_g(gait.cycle_s)} s")


def gait_line(gait):
    if _file_gait(gait):
        return _file_gait(gait)
    phase_t = gait.phase_s / gait.period_s
    return (f"{gait.waveform}, T = {_g(gait.period_s)} s, A = {_g(gait.amplitude_mm)} mm, "
            f"B = {_g(gait.offset_mm)} mm, phi = {_g(gait.phase_s)} s ({_g(phase_t, 3)} T), "
            f"cycle {_g(gait.cycle_s)} s")


def prediction(gait, pred, friction_n):
    feet = ", ".join(f"{_f(x, 2):.2f}" for x in pred.feet_mm_per_cycle)
    return "\n".join([
        gait_line(gait),
        f"net displacement: {_f(pred.net_mm_per_cycle, 2):.2f} mm per cycle",
        f"mean velocity Va: {_f(pred.va_mm_s, 3):.3f} mm/s",
        f"mean power Pa:    {pred.pa_mw:.2f} mW (kinetic friction {_g(friction_n)} N per foot)",
        f"feet per cycle:   {feet} mm (tail, middle, head)",
    ])


def sweep(gait, preds):
    lines = [_file_gait(gait) + " (phase: L2's further delay)" if _file_gait(gait) else
             f"{gait.waveform}, T = {_g(gait.period_s)} s, A = {_g(gait.amplitude_mm)} mm, "
             f"B = {_g(gait.offset_mm)} mm, cycle {_g(gait.cycle_s)} s",
             f"{'phase_s':>9} {'phase/T':>8} {'net_mm':>9} {'va_mm_s':>9} {'pa_mw':>8}"]
    for p in preds:
        lines.append(f"{p.phase_s:9.3f} {p.phase_s / p.period_s:8.3f} {_f(p.net_mm_per_cycle, 2):9.2f} "
                     f"{_f(p.va_mm_s, 3):9.3f} {p.pa_mw:8.2f}")
    return "\n".join(lines)


def link(stats):
    return (f"{stats['frames']} frames, {stats['retransmits']} retransmits, "
            f"{stats['crc_errors']} crc errors")


def run_summary(gait, result, motion):
    """A run's lines: what the board did (board.session.RunRecord) and its motion (model.measure.Motion)."""
    head = f"stopped by {result.stopped_by} after" if result.interrupted else "played"
    plural = "" if result.cycles_done == 1 else "s"
    lines = [
        f"{head} {result.cycles_done} cycle{plural} ({result.duration_s:.2f} s) on {result.port}",
        f"gait: {gait_line(gait)}",
        f"predicted: {_f(motion.predicted_mm, 2):+.2f} mm ({_f(motion.predicted_mm_s, 3):+.3f} mm/s)",
    ]
    if motion.simulated_mm is not None:
        feet = ", ".join(f"{_f(x, 2):+.2f}" for x in motion.simulated_feet_mm)
        lines.append(f"simulated: {_f(motion.simulated_mm, 2):+.2f} mm (feet {feet} mm)")
    if motion.measured_mm is not None:
        feet = ", ".join(f"{_f(x, 2):+.2f}" for x in motion.measured_feet_mm)
        lines.append(f"measured: {_f(motion.measured_mm, 2):+.2f} mm (pulses on D9/D10 through the model; "
                     f"feet {feet} mm)")
    if result.feedback is not None:
        f = result.feedback
        lines.append(f"feedback: period {f['period_s']:.3f} s at the end, {f['slip_events']} slip "
                     f"event{'' if f['slip_events'] == 1 else 's'}, {f['slip_mm']:.2f} mm slipped in all over "
                     f"{f['cycles_evaluated']} cycles the board evaluated")
    if result.faults:
        lines.append(f"faults: {faults(result.faults)}")
    lines.append(f"link: {link(result.link)}")
    if result.autorun:
        lines.append(f"saved: CRC-32 {result.table_crc32:08x}, plays {_cycles(result.cycles)} at every power-up")
    if result.interrupted:
        lines.append("the servos hold their last position")
    if result.build_id:   # build 0 (snailsim://, a build outside git) has nothing to compare
        from snailctl.board import flash   # loads pyserial: only when a board was asked
        note = flash.build_note({"build_id": result.build_id})
        if note:
            lines.append(f"note: {note}")
    return "\n".join(lines)


def _cycles(n):
    return "until power-off" if n == 0 else f"{n} cycle{'' if n == 1 else 's'}"


def save_summary(gait, result):
    at_power_up = (f"plays {_cycles(result.cycles)} at every power-up" if result.autorun
                   else "loaded at every power-up, not played (no --autorun)")
    return "\n".join([
        f"saved the table (CRC-32 {result.table_crc32:08x}, {result.table_bytes} bytes) on {result.port}: "
        + at_power_up,
        f"gait: {gait_line(gait)}",
    ] + (["feedback: saved with the table; at every power-up the board detects its slips and adapts its speed"]
         if result.feedback else []) + [
        f"link: {link(result.link)}",
    ])


def saved(fields):
    """The saved-table line of a status: CRC-32 and what power-up does with it."""
    if not fields["saved_crc32"]:
        return "saved table: none"
    what = "played at power-up (autorun)" if fields["autorun"] else "loaded at power-up, not played"
    return f"saved table: CRC-32 {fields['saved_crc32']:08x}, {what}"


def boot(code):
    try:
        code = Boot(code)
    except ValueError:
        return f"unknown boot code {code}"
    return f"{code.name} ({P.BOOT_TEXT[code]})"


def faults(bits):
    names = [f.name for f in Fault if bits & f]
    unknown = bits & ~sum(Fault)
    words = [f"{n} ({P.FAULT_TEXT[Fault[n]]})" for n in names] + ([f"unknown bits 0x{unknown:02x}"] if unknown else [])
    return ", ".join(words) or "none"


def info(fields):
    from snailctl.board import flash   # loads pyserial: only when a board was asked
    note = flash.build_note(fields)   # the board's build against the one this snailctl ships
    return "\n".join([
        f"snail board on {fields['port']}: snailfw protocol v{fields['proto_version']}, "
        f"build {fields['build_id']:08x}",
        f"table: up to {fields['table_capacity']} samples per channel ({fields['table_max_bytes']} bytes), "
        f"{fields['channels']} channels",
        f"timing: tick {fields['tick_ns']} ns, frame {fields['frame_us']} us, {fields['baud']} baud, "
        f"{fields['chunk_data_max']} bytes per chunk",
        "accelerometer: " + ("an MPU-6050 answered at power-up (slip feedback: docs/feedback.md)"
                             if fields["sensors"] & 1 else "none found at power-up (no slip feedback)"),
    ] + ([f"note: {note}"] if note else []))


def status(fields):
    def us(ticks):
        return f"{ticks / 2:g} us" if ticks else "off"
    try:
        state = State(fields["state"])
        state_text = f"{state.name} ({P.STATE_TEXT[state]})"
    except ValueError:
        state_text = f"unknown state {fields['state']} (a newer firmware? `snailctl info` shows its protocol)"
    return "\n".join([
        f"board on {fields['port']}: {state_text}",
        f"cycles done: {fields['cycles_done']}, frame {fields['frame_in_cycle']} of the current cycle",
        f"pulses: tail {us(fields['ch0_ticks'])}, head {us(fields['ch1_ticks'])}",
        f"faults: {faults(fields['faults'])}",
        "table in use: " + (f"CRC-32 {fields['table_crc32']:08x}" if fields["table_crc32"] else "none"),
        saved(fields),
        f"last power-up: {boot(fields['boot'])}",
        f"accelerometer: {imu(fields['imu'])}" + (
            f"; {fields['slip_events']} slip event{'' if fields['slip_events'] == 1 else 's'}, "
            f"{fields['slip_um'] / 1000:.2f} mm slipped since the start" if fields["imu"] else ""),
        f"link: {fields['frames_ok']} frames ok, {fields['crc_errors']} crc errors, "
        f"{fields['resyncs']} resyncs, {fields['duplicates']} duplicates",
    ])


def imu(code):
    """STATUS.imu as words."""
    try:
        return f"{P.Imu(code).name} ({P.IMU_TEXT[P.Imu(code)]})"
    except ValueError:
        return f"unknown sensor state {code}"


def calibration(cal, source):
    lines = [f"calibration: {source}",
             f"{'servo':<6}{'pin':>4}{'mm0':>8}{'us0':>8}{'us_per_mm':>11}{'min_us':>8}{'max_us':>8}{'max_mm_s':>10}"]
    for c in cal.channels:
        lines.append(f"{c.name:<6}{c.pin:>4}{c.mm0:>8g}{c.us0:>8g}{c.us_per_mm:>11g}{c.min_us:>8g}{c.max_us:>8g}"
                     f"{c.max_mm_s:>10g}")
    return "\n".join(lines)


def ports(infos):
    """One block a port, as `python -m serial.tools.list_ports -v` shows them, UNO-like ones named."""
    if not infos:
        return "no serial ports found"
    lines = []
    for p in infos:
        head = f"{p.device}: {p.description or 'no USB device (a built-in or virtual serial port)'}"
        if p.likely_uno:
            head += f"  <- {p.board}" + (", the one --port auto takes" if p.auto else "")
        lines.append(head)
        details = [f"USB id {p.usb_id}" if p.usb_id else "", f"manufacturer {p.manufacturer}" if p.manufacturer else "",
                   f"serial number {p.serial_number}" if p.serial_number else "",
                   f"at {p.location}" if p.location else ""]
        if any(details):
            lines.append("    " + ", ".join(d for d in details if d))
    if sum(p.likely_uno for p in infos) > 1:
        lines.append("several ports look like an UNO: --port auto takes none, choose one with --port")
    return "\n".join(lines)


def model_line(model_name, robot, servos=None):
    """Which model and robot a prediction used (printed when either is not the paper's default)."""
    where = "the paper's robot" if robot is None else f"robot {robot.source}"
    line = f"model: {model_name}, {where}"
    if servos is not None:
        line += (f", servos {_g(servos.speed_mm_s)} mm/s, jitter +-{_g(servos.jitter_mm)} mm, "
                 f"backlash {_g(servos.backlash_mm)} mm")
    return line


def model_prediction(gait, pred, robot, friction_n=None, servos=None):
    """A prediction of the dynamic model or for a robot file: which model, prediction()'s lines, the slip."""
    lines = prediction(gait, pred, friction_n or 1.0).split("\n")
    if robot is not None:
        lines[3] = f"mean power Pa:    {pred.pa_mw:.2f} mW (friction from {robot.source})"
    if pred.slip_mm_per_cycle is not None:
        slip = ", ".join(f"{_f(x, 2):.2f}" for x in pred.slip_mm_per_cycle)
        lines.append(f"slid backward:    {slip} mm per cycle (tail, middle, head)")
    return "\n".join([model_line(pred.model, robot, servos)] + lines)


def period_sweep(gait, phase_text, preds):
    """Va against the period T for one phase (sweep --over period); `gait` the first of them."""
    lines = [f"gait file {gait.source} (period: its cycle)" if _file_gait(gait) else
             f"{gait.waveform}, A = {_g(gait.amplitude_mm)} mm, B = {_g(gait.offset_mm)} mm, phi = {phase_text}",
             f"{'period_s':>9} {'phase_s':>8} {'net_mm':>9} {'va_mm_s':>9} {'pa_mw':>8} {'slip_mm':>8}"]
    for p in preds:
        slip = "-" if p.slip_mm_per_cycle is None else f"{sum(p.slip_mm_per_cycle):.2f}"
        lines.append(f"{p.period_s:9.3f} {p.phase_s:8.3f} {_f(p.net_mm_per_cycle, 2):9.2f} "
                     f"{_f(p.va_mm_s, 3):9.3f} {p.pa_mw:8.2f} {slip:>8}")
    return "\n".join(lines)
