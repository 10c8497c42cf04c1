"""Readable text for experiments and trials (the notebook's tables, a run's outcome)."""
import math


def _mm(x):
    return "-" if x is None else f"{round(x, 2) + 0.0:+.2f}"


def trials(rows, notes=None, tags=None):
    """The trials in the order played; a repeated protocol's adds each trial's repeat (`rep`), and a trial's
    tags and notes follow its line."""
    repeated = any(t.get("repeat", 1) != 1 for t in rows)
    rep = f"{'rep':>4}" if repeated else ""
    lines = [f"{'trial':>6}{rep} {'waveform':<12}{'T_s':>6} {'phi':<7}{'cycles':>7}{'predicted_mm':>14}"
             f"{'device_mm':>11}{'measured_mm':>13}"]
    for t in rows:
        rep = f"{t.get('repeat', 1):>4}" if repeated else ""
        lines.append(f"{t['trial_id']:>6}{rep} {t['waveform']:<12}{t['period_s']:>6g} {t['phase_label']:<7}"
                     f"{t['cycles']:>7}{_mm(t['predicted_mm']):>14}{_mm(t['device_mm']):>11}"
                     f"{_mm(t['measured_mm']):>13}")
        if tags and tags.get(t["trial_id"]):
            lines.append(f"{'':>8}tags: {', '.join(tags[t['trial_id']])}")
        for note in (notes or {}).get(t["trial_id"], []):
            lines.append(f"{'':>8}note: {note}")
    return "\n".join(lines)


def experiments(rows):
    if not rows:
        return "the notebook holds no experiments yet"
    lines = [f"{'id':>4}  {'state':<12}{'trials':>8}  {'started (UTC)':<26}{'port':<24}name"]
    for e in rows:
        done = f"{e['trials_done']}/{e['trials_planned']}"
        lines.append(f"{e['id']:>4}  {e['state']:<12}{done:>8}  {e['started_at']:<26}{e['port']:<24}{e['name']}")
    return "\n".join(lines)


def _ports(e, trial_rows):
    """The experiment's port, and the others its trials played on (a --resume elsewhere)."""
    others = [p for p in dict.fromkeys(t["port"] for t in trial_rows if "port" in t) if p != e["port"]]
    return f"port {e['port']}" + "".join(f", then {p}" for p in others)


def experiment(e, trial_rows, notes=None, tags=None):
    head = [f"experiment {e['id']}: {e['name']} ({e['state']}, {len(trial_rows)} of {e['trials_planned']} trials)",
            f"{_ports(e, trial_rows)}, firmware build {e['firmware_build'] or 'unknown'}, protocol "
            f"v{e['protocol_version']}, snailctl {e['host_version']}, started {e['started_at']}"]
    if tags and tags.get(None):
        head.append(f"tags: {', '.join(tags[None])}")
    head += [f"note: {note}" for note in (notes or {}).get(None, [])]
    return "\n".join(head + [trials(trial_rows, notes, tags)])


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


def _periods(periods_s):
    return ", ".join(f"{p:g}" for p in periods_s)


def _design(d):
    out = f"{d['repeats']} repeat{'' if d['repeats'] == 1 else 's'}"
    if d["order"] == "random":
        out += f", random order (seed {d['seed']})"
    if d["blocks"] != "none":
        out += f", blocks by {d['blocks']}"
    return out


def protocols(docs):
    """`experiment list`: a line a built-in protocol."""
    lines = [f"{'name':<18}{'waveform':<13}{'T_s':<10}{'phases':>7}{'trials':>8}  what"]
    for d in docs:
        lines.append(f"{d['name']:<18}{d['waveform']:<13}{_periods(d['periods_s']):<10}{d['phases']:>7}"
                     f"{d['trials_planned']:>8}  {d['title']}")
    return "\n".join(lines)


def protocol(doc):
    """`experiment show`: the protocol, then its trials in the order they play."""
    lines = [f"{doc['name']}: {doc['title']}",
             f"{doc['waveform']}, T = {_periods(doc['periods_s'])} s, {doc['phases']} phases, {doc['cycles']} cycles a "
             f"trial, {_design(doc)}: {doc['trials_planned']} trials",
             f"{'order':>6}{'rep':>4} {'T_s':>6} {'phi':<8}{'phase/T':>8}{'predicted_mm':>14}"]
    for t in doc["trials"]:
        lines.append(f"{t['order']:>6}{t['repeat']:>4} {t['period_s']:>6g} {t['phase']:<8}{t['phase_T']:>8.3f}"
                     f"{_mm(t['predicted_mm']):>14}")
    return "\n".join(lines)


def experiment_json(e, trials, notes, tags):
    """`notebook show --json`: the experiment, its notes and tags, its trials (as `experiment run --json`'s, with
    each trial's port, measured_source, notes and tags)."""
    keys = ("id", "name", "state", "trials_planned", "port", "firmware_build", "protocol_version", "host_version",
            "started_at", "finished_at")
    rows = []
    for t in trials:
        rows.append(dict(t.as_dict(), phase=t.row["phase_label"], port=t.row["port"],
                         measured_source=t.row.get("measured_source") if t.row["measured_mm"] is not None else None,
                         notes=notes.get(t.id, []), tags=tags.get(t.id, [])))
    return {"experiment": {k: e[k] for k in keys}, "notes": notes.get(None, []), "tags": tags.get(None, []),
            "trials": rows}
