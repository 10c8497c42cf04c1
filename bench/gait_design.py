"""The optimiser's gaits beside the best cosine-line under the default calibration's limits (78-148 mm,
200 mm/s), for the paper's robot, a robot with directional friction and one with inertia, as the markdown
table of docs/gaits.md; then how long each optimisation takes.

    python bench/gait_design.py            # table and timings
    python bench/gait_design.py --tables   # only the table (tests/docs/test_gaits_doc.py compares it)
"""
import sys
import time

from snailctl.design import search

CASES = [("paper's", None, "quasi-static"),
         ("anchored", "anchored", "quasi-static"),
         ("slippery", "slippery", "quasi-static"),
         ("slippery", "slippery", "dynamic")]


def _e(pred):
    return pred.pa_mw / pred.va_mm_s


def rows():
    out, timings = [], []
    for name, path, model_name in CASES:
        for objective in ("speed", "efficiency"):
            start = time.perf_counter()
            d, _, _ = search.design(objective, path, model_name)
            timings.append((name, model_name, objective, time.perf_counter() - start))
            mine, base = d.prediction, d.baseline_prediction
            out.append(f"| {name} | {model_name} | {objective} | {mine.va_mm_s:.3f} | {base.va_mm_s:.3f} | "
                       f"{mine.va_mm_s / base.va_mm_s:.3f} | {_e(mine):.4f} | {_e(base):.4f} | "
                       f"{d.energy_bound_mj_per_mm:.4f} | {_e(mine) / d.energy_bound_mj_per_mm:.4f} | "
                       f"{_e(base) / d.energy_bound_mj_per_mm:.4f} | {d.gait.cycle_s:g} | "
                       f"{d.baseline_gait.phase_s / d.baseline_gait.period_s:.3f} |")
    return out, timings


def main():
    table, timings = rows()
    head = ["robot", "model", "objective", "Va optimised", "Va cosine-line", "ratio", "E optimised", "E cosine-line",
            "bound", "E optimised / bound", "E cosine-line / bound", "cycle s", "cosine-line phi/T"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * 3 + "---:|" * (len(head) - 3))
    print("\n".join(table))
    if "--tables" in sys.argv:
        return
    print()
    for name, model_name, objective, seconds in timings:
        print(f"{name:9} {model_name:12} {objective:10} {seconds:6.2f} s")


if __name__ == "__main__":
    main()
