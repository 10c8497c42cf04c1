"""Bench: time of a 1000-phase model sweep, and predict()'s accuracy against the paper's closed forms."""
import time

import numpy as np

from snailctl.gait.schedule import Gait
from snailctl.model.quasistatic import feet_from_lengths, predict, sweep


def _time_sweep(waveform, points=1000, repeats=5):
    gait = Gait(waveform)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        sweep(gait, points)
        best = min(best, time.perf_counter() - start)
    return best


def _closed_form_errors():
    """Largest relative error on nonzero closed forms and largest |Va| where the paper says 0."""
    worst_rel, worst_zero = 0.0, 0.0
    for T in (1.0, 2.0, 3.7, 10.0, 20.0, 60.0):
        for A in (5.0, 29.0):
            va, C = 4 * A / (3 * T), A / T
            line = lambda q: predict(Gait("cosine-line", T, amplitude_mm=A, phase_s=q * T))  # noqa: E731
            for got, want in ((line(0.5).va_mm_s, va), (line(1.0).va_mm_s, -va), (line(0.5).pa_mw, 4 * C),
                              (line(1.0).pa_mw, 4 * C), (line(0.0).pa_mw, 16 * C / 3)):
                worst_rel = max(worst_rel, abs(got / want - 1))
            zeros = [line(0.0).va_mm_s, line(0.75).va_mm_s]
            zeros += [p.va_mm_s for p in sweep(Gait("cosine", T, amplitude_mm=A), 200)]
            worst_zero = max(worst_zero, max(abs(z) for z in zeros))
    return worst_rel, worst_zero


def _sampled_error(step_s=0.020):
    """Largest relative Va and Pa error of the 20 ms sampled model against predict() (cosine-line, 12 phases off the 20 ms grid)."""
    worst = 0.0
    for q in np.arange(1, 13) * 0.1 + 0.0123:
        g = Gait("cosine-line", 10.0, phase_s=q * 10.0)
        p = predict(g)
        t = np.linspace(0, g.cycle_s, int(round(g.cycle_s / step_s)) + 1)
        x = feet_from_lengths(*g.lengths(t))
        va = np.mean([xi[-1] - xi[0] for xi in x]) / g.cycle_s
        pa = sum(np.abs(np.diff(xi)).sum() for xi in x) / g.cycle_s
        worst = max(worst, abs(pa / p.pa_mw - 1), abs(va - p.va_mm_s) / abs(p.va_mm_s) if abs(p.va_mm_s) > 1e-6 else 0)
    return worst


def main():
    for waveform in ("cosine-line", "cosine"):
        print(f"sweep of 1000 phases, {waveform}: {_time_sweep(waveform) * 1e3:.1f} ms")
    start = time.perf_counter()
    for _ in range(100):
        predict(Gait("cosine-line"))
    print(f"one predict(): {(time.perf_counter() - start) * 10:.2f} ms")
    rel, zero = _closed_form_errors()
    print(f"predict vs closed forms: max relative error {rel:.2e}, max |Va| where 0: {zero:.2e} mm/s")
    print(f"20 ms sampled model vs predict: max relative error {_sampled_error():.2e}")


if __name__ == "__main__":
    main()
