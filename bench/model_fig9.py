"""Fig. 9 of the paper (Va against the phase) for the paper's robot, a robot with directional friction
and one whose inertia matters at T = 1 s, as the markdown tables of docs/model.md; then timings.

    python bench/model_fig9.py            # tables and timings
    python bench/model_fig9.py --tables   # only the tables (tests/docs/test_model_doc.py compares them)
"""
import sys
import time

import numpy as np

from snailctl.gait.schedule import Gait
from snailctl.model import chain, dynamic, quasistatic as model, robot
from snailctl.model.robot import Foot, Robot
from snailctl.table import calibration

ANCHORED, SLIPPERY = (robot.load(name) for name in ("anchored", "slippery"))


def _table(waveform, points):
    columns = [
        ("paper T=10", lambda g: model.sweep(g(10.0), points)),
        ("paper T=5", lambda g: model.sweep(g(5.0), points)),
        ("anchored T=10", lambda g: model.sweep(g(10.0), points, robot=ANCHORED)),
        ("anchored T=5", lambda g: model.sweep(g(5.0), points, robot=ANCHORED)),
        ("slippery T=1 quasi-static", lambda g: model.sweep(g(1.0), points, robot=SLIPPERY)),
        ("slippery T=1 dynamic", lambda g: dynamic.sweep(g(1.0), points, robot=SLIPPERY)),
    ]
    results = [run(lambda T: Gait(waveform, T)) for _, run in columns]
    slips = [sum(p.slip_mm_per_cycle) for p in results[-1]]
    phases = np.array([[0.0, p.phase_s] for p in results[-1]])
    planned = chain.integrate(waveform, 1.0, 29.0, 113.0, phases, *SLIPPERY.kinetic_n())[2].sum(axis=1)
    head = ["phase/T"] + [name for name, _ in columns] + ["slid back, quasi-static", "slid back, dynamic"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---:|" * len(head)]
    for k in range(points):
        fraction = results[0][k].phase_s / results[0][k].period_s
        row = ([f"{fraction:.3f}"] + [_f(col[k].va_mm_s) for col in results]
               + [f"{planned[k]:.2f}", f"{slips[k]:.2f}"])
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _f(x, decimals=3):
    """x to `decimals` places, without a minus sign on a rounded zero."""
    return f"{round(x, decimals) + 0.0:.{decimals}f}"


def _rows(head, rows):
    return "\n".join(["| " + " | ".join(head) + " |", "|" + "---:|" * len(head)]
                     + ["| " + " | ".join(row) + " |" for row in rows])


def _periods():
    rows = []
    for T in (0.5, 0.7, 1.0, 1.5, 2.0, 3.0):
        g = Gait("cosine-line", T, phase_s=T / 2)
        d = dynamic.predict(g, SLIPPERY)
        rows.append([f"{T:g}", f"{model.predict(g, robot=SLIPPERY).va_mm_s:.3f}", f"{d.va_mm_s:.3f}",
                     f"{d.va_mm_s / model.predict(g).va_mm_s:.3f}", f"{sum(d.slip_mm_per_cycle):.2f}"])
    return _rows(["T s", "Va quasi-static", "Va dynamic", "ratio", "slid back mm/cycle"], rows)


def _feet(mu, mu_static):
    return Robot((Foot(0.1, 0.981, mu, mu, mu_static, mu_static),) * 3, source=f"{mu}/{mu_static}")


def _disturbances():
    rows = []
    g = Gait("cosine-line", 1.0, phase_s=0.5)
    for jitter_us in (0.0, 2.0, 4.0, 10.0):
        servos = dynamic.Servos.from_pulses(calibration.DEFAULT, jitter_us=jitter_us, seed=1)
        for rob, name in ((None, "paper's (massless)"), (_feet(0.3, 0.3), "0.1 kg, mu 0.3")):
            d = dynamic.predict(g, rob, servos=servos)
            rows.append([f"jitter {jitter_us:g} us", name, f"{d.net_mm_per_cycle:.2f}", f"{sum(d.slip_mm_per_cycle):.2f}"])
    g = Gait("cosine-line", 0.6, phase_s=0.3)
    for mu in (0.4, 0.3, 0.2):
        d = dynamic.predict(g, _feet(mu, 0.4), servos=dynamic.Servos(jitter_mm=0.2, seed=1), step_s=0.001)
        rows.append(["T 0.6 s, jitter 0.2 mm", f"0.1 kg, static 0.4, kinetic {mu}", f"{d.net_mm_per_cycle:.2f}",
                     f"{sum(d.slip_mm_per_cycle):.2f}"])
    for backlash_mm in (0.0, 1.0, 4.0):
        d = dynamic.predict(Gait("cosine-line", 10.0, phase_s=5.0), servos=dynamic.Servos(backlash_mm=backlash_mm),
                            step_s=0.01)
        rows.append([f"T 10 s, backlash {backlash_mm:g} mm", "paper's (massless)", f"{d.net_mm_per_cycle:.2f}",
                     f"{sum(d.slip_mm_per_cycle):.2f}"])
    return _rows(["disturbance (phi = T/2)", "robot", "net mm/cycle", "slid back mm/cycle"], rows)


def tables():
    return "\n".join([
        "Va in mm/s. (a) Pure cosine, 9 phases k T/8 over T, both ends:", "", _table("cosine", 9), "",
        "(b) Cosine-line, 13 phases k T/8 over 3T/2, both ends:", "", _table("cosine-line", 13), "",
        "Va in mm/s against the period, cosine-line at phi = T/2, the slippery robot (ratio: to the paper's 4A/3T):",
        "", _periods(), "",
        "The dynamic model's slip, cosine-line at phi = T/2 (58 mm/cycle without it):", "", _disturbances()])


def _best(fn, repeats=3):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    print(tables())
    if "--tables" in sys.argv:
        return
    print()
    g = Gait("cosine-line", 10.0)
    print(f"quasi-static sweep of 1000 phases, paper's robot: {_best(lambda: model.sweep(g, 1000)) * 1e3:.1f} ms")
    print(f"quasi-static sweep of 1000 phases, anchored robot: "
          f"{_best(lambda: model.sweep(g, 1000, robot=ANCHORED)) * 1e3:.1f} ms")
    steps = (dynamic.WARMUP_CYCLES + 1) * round(g.cycle_s / dynamic.DEFAULT_STEP_S)
    for points in (1, 13):
        s = _best(lambda: dynamic.sweep(g, points, robot=SLIPPERY), repeats=1)
        print(f"dynamic, T = 10 s, {points} phase(s) side by side: {s:.2f} s ({steps} steps, "
              f"{s / steps * 1e6:.0f} us a step)")


if __name__ == "__main__":
    main()
