"""Text and --json for snailctl optimize: the optimised gait beside the best cosine-line."""
from snailctl.cli import json_out, render


def _energy(pred):
    return pred.pa_mw / pred.va_mm_s if pred.va_mm_s > 1e-9 else None


def _numbers(pred):
    return {"va_mm_s": pred.va_mm_s, "pa_mw": pred.pa_mw, "energy_mj_per_mm": _energy(pred)}


def _ratio(a, b):
    return a / b if a is not None and b not in (None, 0) else None


def as_dict(design, phys, written):
    """The optimize document (docs/json.md)."""
    mine, base = _numbers(design.prediction), _numbers(design.baseline_prediction)
    return {"objective": design.objective, "model": phys.model_name,
            "robot": None if phys.robot is None else phys.robot.source,
            "gait_file": None if written is None else written.source,
            "cycle_s": design.gait.cycle_s, "knots": len(design.gait.times_s), **mine,
            "baseline": {"gait": json_out.gait(design.baseline_gait), **base},
            "ratio": {"va": _ratio(mine["va_mm_s"], base["va_mm_s"]),
                      "energy": _ratio(mine["energy_mj_per_mm"], base["energy_mj_per_mm"])},
            "optimum": {"va_mm_s": design.mix.va_mm_s, "energy_mj_per_mm": design.mix.energy_mj_per_mm},
            "energy_bound_mj_per_mm": design.energy_bound_mj_per_mm}


def _row(name, pred):
    e = _energy(pred)
    return f"{name:<28} {pred.va_mm_s:9.3f} {pred.pa_mw:9.2f} {'-' if e is None else f'{e:.4f}':>12}"


def text(design, phys, limits, written):
    """Readable: the limits, the two gaits and their ratio, the optimum and the bound."""
    mine, base = design.prediction, design.baseline_prediction
    bg = design.baseline_gait
    robot = "the paper's robot" if phys.robot is None else phys.robot.source
    ranges = ", ".join(f"{lo:.2f}-{hi:.2f} mm" for lo, hi in zip(limits.lo_mm, limits.hi_mm))
    speeds = ", ".join(f"{s:g}" for s in limits.speed_mm_s)
    accel = "" if limits.accel_mm_s2 is None else f", {limits.accel_mm_s2:g} mm/s^2"
    ratio_e = _ratio(_energy(mine), _energy(base))
    lines = [
        f"objective: {design.objective}; {phys.model_name} model, {robot}; limits (tail, head): {ranges}, "
        f"{speeds} mm/s{accel}",
        f"{'':<28} {'Va mm/s':>9} {'Pa mW':>9} {'energy mJ/mm':>12}",
        _row("optimised gait", mine),
        _row(f"cosine-line, phi = {bg.phase_s / bg.period_s:.3g} T", base),
        f"{'ratio':<28} {_ratio(mine.va_mm_s, base.va_mm_s) or 0:9.3f} {_ratio(mine.pa_mw, base.pa_mw) or 0:9.3f} "
        f"{'-' if ratio_e is None else f'{ratio_e:.4f}':>12}",
        f"cosine-line: {render.gait_line(bg)}",
        f"optimum of any gait (quasi-static{', without the acceleration limit' if limits.accel_mm_s2 else ''}): "
        f"Va {design.mix.va_mm_s:.3f} mm/s at "
        f"{design.mix.energy_mj_per_mm:.4f} mJ/mm; no forward gait needs less than "
        f"{design.energy_bound_mj_per_mm:.4f} mJ/mm",
        f"wrote {render.gait_line(written)}" if written is not None else "no gait file written (-o FILE writes one)",
    ]
    return "\n".join(lines)
