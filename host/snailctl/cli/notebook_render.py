"""Readable text for experiments and trials (the notebook's tables, a run's outcome)."""
import math


def _mm(x):
    return "-" if x is None else f"{round(x, 2) + 0.0:+.2f}"


def trials(rows):
    lines = [f"{'trial':>6} {'waveform':<12}{'T_s':>6} {'phi':<7}{'cycles':>7}{'predicted_mm':>14}"
             f"{'device_mm':>11}{'measured_mm':>13}"]
    for t in rows:
        lines.append(f"{t['trial_id']:>6} {t['waveform']:<12}{t['period_s']:>6g} {t['phase_label']:<7}"
                     f"{t['cycles']:>7}{_mm(t['predicted_mm']):>14}{_mm(t['device_mm']):>11}"
                     f"{_mm(t['measured_mm']):>13}")
    return "\n".join(lines)


def experiments(rows):
    if not rows:
        return "the notebook holds no experiments yet"
    lines = [f"{'id':>4}  {'state':<12}{'trials':>8}  {'started (UTC)':<26}{'port':<24}name"]
    for e in rows:
        done = f"{e['trials_done']}/{e['trials_planned']}"
        lines.append(f"{e['id']:>4}  {e['state']:<12}{done:>8}  {e['started_at']:<26}{e['port']:<24}{e['name']}")
    return "\n".join(lines)


def experiment(e, trial_rows):
    head = [f"experiment {e['id']}: {e['name']} ({e['state']}, {len(trial_rows)} of {e['trials_planned']} trials)",
            f"port {e['port']}, firmware build {e['firmware_build'] or 'unknown'}, protocol v{e['protocol_version']}, "
            f"snailctl {e['host_version']}, started {e['started_at']}"]
    return "\n".join(head + [trials(trial_rows)])


def _source(source):
    """Where a measurement came from, in words (the trials table's measured_source)."""
    if source == "manual":
        return "entered by hand"
    if source == "prompt":
        return "entered at the run's prompt"
    if source and source.startswith("tracking:"):
        return f"tracked in {source[len('tracking:'):]}"
    if source == "tracked-video":
        return "tracked from a video"
    return "from an earlier snailctl"


def measured(measured_mm, replaced):
    """'measured -0.40 mm', and what it replaced: ', replacing +57.20 mm (entered by hand)'."""
    text = f"measured {_mm(measured_mm)} mm"
    if replaced is None:
        return text
    old = replaced["measured_mm"]
    old = _mm(old) if math.isfinite(old) else f"{old:+}"
    return f"{text}, replacing {old} mm ({_source(replaced['measured_source'])})"


def measured_json(trial_id, measured_mm, source, replaced):
    """A trial's new measurement, and the one it replaced (null if none; its mm null if it was not finite)."""
    if replaced is not None:
        old = replaced["measured_mm"]
        replaced = {"measured_mm": old if math.isfinite(old) else None, "measured_source": replaced["measured_source"]}
    return {"trial_id": trial_id, "measured_mm": measured_mm, "measured_source": source, "replaced": replaced}


def taken(notebook_path, kept_path, ops):
    """The note for writes kept beside a notebook that it took in when it opened."""
    from snailctl.experiment import pending
    return f"note: the notebook {notebook_path} took in {pending.count(ops)} kept in {kept_path}."


def _count(n, word, words=None):
    return f"{n} {word if n == 1 else words or word + 's'}"


def check(report):
    """`notebook check`'s text: one line if the notebook is ok, else a line a problem; then the kept writes."""
    nouns = (("experiment", None), ("trial", None), ("trajectory", "trajectories"))
    counts = ", ".join(_count(n, *noun) for n, noun in zip(report.counts.values(), nouns) if n is not None)
    lines = report.integrity_check
    integrity = "PRAGMA integrity_check: " + ("ok" if lines == ["ok"] else _count(len(lines), "problem")) \
        if not lines[0].startswith("cannot run:") else "PRAGMA integrity_check cannot run"
    about = f"{integrity}; schema version {report.schema_version}" + (f"; {counts}" if counts else "")
    if report.ok:
        lines = [f"{report.path}: ok ({about})"]
    else:
        lines = [f"{report.path}: damaged, {_count(len(report.problems), 'problem')} ({about}):"]
        lines += [f"  {p}" for p in report.problems]
    lines += [f"{what} kept in {file}, which the next snailctl command to open the notebook adds to it"
              for file, _, what in report.kept]
    return "\n".join(lines)
