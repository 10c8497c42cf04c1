#!/usr/bin/env python3
"""Start-up as ratios on this machine: each snailctl command against the bare imports it cannot do without,
measured side by side (A B A B ...: a drift of the machine's speed moves both), as the median of the pairs'
ratios of wall time. Beside it: the CPU-time ratio (user + system), and the wall ratio against the same
imports with one OpenBLAS thread, as snailctl runs numpy (a bare `import numpy` starts one thread a core,
which spin a while: CPU the bare imports spend on the second core, so their CPU time flatters snailctl).

    snailctl --help                                    vs  python -c "import click"                 limit 1.3
    snailctl predict                                   vs  python -c "import numpy, click"          limit 1.3
    snailctl run --phase T/2 --cycles 100 --dry-run    vs  python -c "import numpy, serial, click"  limit 2

    .venv/bin/python bench/startup.py [--pairs N] [--venv DIR]   (DIR: another checkout's .venv, to compare)

Both sides run with bytecode writing on and after warm-up runs, as an installed snailctl runs (pip compiles
it): a PYTHONDONTWRITEBYTECODE in the environment would make every snailctl module compile at each start.
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

CASES = [
    ("snailctl --help vs python -c 'import click'", ["--help"], "import click", 1.3),
    ("snailctl predict vs python -c 'import numpy, click'", ["predict"], "import numpy, click", 1.3),
    ("run --dry-run --cycles 100 vs python -c 'import numpy, serial, click'",
     ["run", "--phase", "T/2", "--cycles", "100", "--dry-run"], "import numpy, serial, click", 2.0),
]


def _env():
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    for name in [n for n in env if n.startswith("SNAILCTL_")]:   # a user's SNAILCTL_PORT must not change the run
        del env[name]
    return env


def _once(args, env):
    """(wall s, CPU s) of one whole process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=env, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def side_by_side(a, b, pairs, warmup=2):
    """A against B, and against B with one OpenBLAS thread (as snailctl runs numpy), run in turn `pairs` times:
    the medians of the runs' ratios of A's time over B's: {"wall", "cpu", "wall_one_thread"}, and of A's and B's
    wall times."""
    env = _env()
    env_one = dict(env, OPENBLAS_NUM_THREADS="1")
    for _ in range(warmup):
        _once(a, env)
        _once(b, env)
    runs = [(_once(a, env), _once(b, env), _once(b, env_one)) for _ in range(pairs)]
    return {"wall": statistics.median(ra[0] / rb[0] for ra, rb, _ in runs),
            "cpu": statistics.median(ra[1] / rb[1] for ra, rb, _ in runs),
            "wall_one_thread": statistics.median(ra[0] / r1[0] for ra, _, r1 in runs),
            "a_wall_s": statistics.median(ra[0] for ra, _, _ in runs),
            "b_wall_s": statistics.median(rb[0] for _, rb, _ in runs)}


def rows(python=sys.executable, pairs=15):
    """The three ratios as bench rows {"figure", "measured", "unit", "limit"} (and the CPU ratio, the ratio
    against the imports with one OpenBLAS thread, and the median wall times)."""
    snailctl = str(Path(python).with_name("snailctl"))
    out = []
    for figure, args, imports, limit in CASES:
        r = side_by_side([snailctl, *args], [python, "-c", imports], pairs)
        out.append({"figure": f"start-up: {figure}", "measured": round(r["wall"], 3), "unit": "x (wall)",
                    "limit": limit, "cpu_ratio": round(r["cpu"], 3),
                    "one_thread_ratio": round(r["wall_one_thread"], 3), "a_wall_s": round(r["a_wall_s"], 4),
                    "b_wall_s": round(r["b_wall_s"], 4)})
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=15, help="A/B pairs a ratio is the median of (default 15)")
    parser.add_argument("--venv", type=Path, default=None, help="measure the snailctl of this .venv instead")
    args = parser.parse_args(argv)
    python = str(args.venv / "bin" / "python") if args.venv else sys.executable
    result = rows(python, args.pairs)
    for r in result:
        print(f"{r['figure']:<72} {r['measured']:5.2f}x wall ({r['cpu_ratio']:.2f}x CPU, "
              f"{r['one_thread_ratio']:.2f}x against one OpenBLAS thread; {r['a_wall_s'] * 1000:.0f} vs "
              f"{r['b_wall_s'] * 1000:.0f} ms)  limit {r['limit']:g}x")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
