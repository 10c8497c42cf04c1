#!/usr/bin/env python3
"""Start-up as ratios on this machine: each snailctl command against the bare imports it cannot do without,
measured side by side (A B A B ...: a drift of the machine's speed moves both), as the median of the
pairs' ratios of CPU time (user + system: on a shared machine, wall time also counts the other processes'
turns; the wall ratio is printed beside it, and the ratio against the same imports with one OpenBLAS
thread: snailctl asks numpy for one, and a bare `import numpy` starts one a core, which spin a while).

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
    {"cpu", "wall", "cpu_one_thread"}: the medians of the runs' ratios of A's time over B's; "a_cpu_s", "b_cpu_s"."""
    env = _env()
    env_one = dict(env, OPENBLAS_NUM_THREADS="1")
    for _ in range(warmup):
        _once(a, env)
        _once(b, env)
    runs = [(_once(a, env), _once(b, env), _once(b, env_one)) for _ in range(pairs)]
    return {"cpu": statistics.median(ra[1] / rb[1] for ra, rb, _ in runs),
            "wall": statistics.median(ra[0] / rb[0] for ra, rb, _ in runs),
            "cpu_one_thread": statistics.median(ra[1] / r1[1] for ra, _, r1 in runs),
            "a_cpu_s": statistics.median(ra[1] for ra, _, _ in runs),
            "b_cpu_s": statistics.median(rb[1] for _, rb, _ in runs)}


def rows(python=sys.executable, pairs=15):
    """The three ratios as bench rows {"figure", "measured", "unit", "limit"} (with the wall ratio, and the ratio
    against the imports with one OpenBLAS thread: snailctl asks for one, the bare `python -c` starts one a core)."""
    snailctl = str(Path(python).with_name("snailctl"))
    out = []
    for figure, args, imports, limit in CASES:
        r = side_by_side([snailctl, *args], [python, "-c", imports], pairs)
        out.append({"figure": f"start-up: {figure}", "measured": round(r["cpu"], 3), "unit": "x (CPU)",
                    "limit": limit, "wall_ratio": round(r["wall"], 3),
                    "one_thread_ratio": round(r["cpu_one_thread"], 3), "a_cpu_s": round(r["a_cpu_s"], 4),
                    "b_cpu_s": round(r["b_cpu_s"], 4)})
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=15, help="A/B pairs a ratio is the median of (default 15)")
    parser.add_argument("--venv", type=Path, default=None, help="measure the snailctl of this .venv instead")
    args = parser.parse_args(argv)
    python = str(args.venv / "bin" / "python") if args.venv else sys.executable
    result = rows(python, args.pairs)
    for r in result:
        print(f"{r['figure']:<72} {r['measured']:6.2f}x CPU ({r['wall_ratio']:.2f}x wall, "
              f"{r['one_thread_ratio']:.2f}x against one OpenBLAS thread; {r['a_cpu_s'] * 1000:.0f} vs "
              f"{r['b_cpu_s'] * 1000:.0f} ms)  limit {r['limit']:g}x")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
