"""Memory held by repeated runs in one process (not a timed test: figures to read and compare).

For each scenario, in a child process of its own (so no scenario inherits another's heap):
`--runs` times, load the scenario with a short `--duration` (the memory a run keeps is what
its build keeps: plant, scene graph, tissue meshes, loggers; the simulated time adds only the
logs), `entry.simulate(scenario)`, drop the results, `gc.collect()`, read the resident set
size. The growth per run is the least-squares slope of RSS over the runs after `--warmup`
(the first runs fill the caches that are meant to stay: imports, contact calibration,
generated meshes). Target: ≤ 5 MB per run (a notebook or a service must not run out).

Two children per scenario: one reads RSS as the process has it (what a notebook sees), the
other first hands glibc's free heap pages back to the system (`malloc_trim`), so it reads
the memory still held. The first can step up once by a free arena's worth (snake-tunnel-lab:
+19 MB at one run, flat before and after, while the allocator's in-use bytes stay equal).

    python -m benchmarks.bench_memory [--runs 30] [--warmup 3] [--duration 0.05]

Writes benchmarks/results/memory.json.
"""

from __future__ import annotations

import argparse
import platform

from benchmarks._timing import in_fresh_process, write_results

SCENARIOS = ("puma-sphere-position", "mango-carry", "snake-tunnel-lab")
TARGET_MB_PER_RUN = 5.0


def resident_mb() -> float:
    """This process's resident set size now [MB] (Linux); elsewhere its peak, which a leak
    raises just as surely."""
    import os
    import resource

    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except OSError:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 1e6 if platform.system() == "Darwin" else peak * 1024 / 1e6


def release_free_heap() -> bool:
    """Returns glibc's free heap pages to the system (`malloc_trim(0)`); False where there
    is no glibc."""
    import ctypes

    try:
        trim = ctypes.CDLL(None).malloc_trim
    except (AttributeError, OSError):
        return False
    trim(0)
    return True


def growth_per_run(rss: list[float], warmup: int) -> float:
    """Least-squares slope of `rss` [MB] against the run number over the runs after `warmup`."""
    import numpy as np

    tail = np.asarray(rss[warmup:], dtype=float)
    return float(np.polyfit(np.arange(tail.size), tail, 1)[0])


def repeated_runs(name: str, runs: int, duration: float, *, trim: bool = False) -> list[float]:
    """RSS [MB] after each of `runs` builds and runs of scenario `name`, results dropped;
    `trim`: after handing the free heap back (`release_free_heap`)."""
    import gc

    from workbench.diagrams import get_scenario

    entry = get_scenario(name)
    rss = []
    for _ in range(runs):
        run, built = entry.simulate(entry.load({"duration": duration}), progress=False)
        del run, built
        gc.collect()
        if trim:
            release_free_heap()
        rss.append(resident_mb())
    return rss


def _measure(name: str, runs: int, warmup: int, duration: float, trim: bool) -> dict:
    import time

    start = time.perf_counter()
    rss = repeated_runs(name, runs, duration, trim=trim)
    wall = time.perf_counter() - start
    return {
        "rss_first_MB": rss[0],
        "rss_after_warmup_MB": rss[warmup - 1] if warmup > 0 else rss[0],
        "rss_last_MB": rss[-1],
        "growth_MB_per_run": growth_per_run(rss, warmup),
        "wall_s_per_run": wall / runs,
        "rss_MB": rss,
    }


def main() -> None:
    from importlib.metadata import version

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--duration", type=float, default=0.05, help="simulated s per run")
    args = parser.parse_args()
    if not 0 <= args.warmup <= args.runs - 2:
        parser.error("need at least two runs after the warm-up to fit a slope")
    can_trim = release_free_heap()
    rows = []
    print(
        f"{'scenario':22s} {'runs':>4s} {'RSS first':>9s} {'last':>6s} {'MB/run':>7s}   "
        f"{'held first':>10s} {'last':>6s} {'MB/run':>7s} {'s/run':>6s}"
    )
    for name in SCENARIOS:
        measure = (name, args.runs, args.warmup, args.duration)
        raw = in_fresh_process(_measure, *measure, False)
        held = in_fresh_process(_measure, *measure, True) if can_trim else None
        worst = max(raw["growth_MB_per_run"], held["growth_MB_per_run"] if held else 0.0)
        row = {
            "scenario": name,
            "runs": args.runs,
            "warmup_runs": args.warmup,
            "simulated_s_per_run": args.duration,
            "rss": raw,
            "rss_after_malloc_trim": held,
            "within_target": worst <= TARGET_MB_PER_RUN,
        }
        rows.append(row)
        held_text = (
            f"{held['rss_first_MB']:9.0f}M {held['rss_last_MB']:5.0f}M "
            f"{held['growth_MB_per_run']:7.3f}"
            if held
            else f"{'n/a':>10s} {'':6s} {'':7s}"
        )
        print(
            f"{name:22s} {args.runs:4d} {raw['rss_first_MB']:8.0f}M {raw['rss_last_MB']:5.0f}M "
            f"{raw['growth_MB_per_run']:7.3f}   {held_text} {raw['wall_s_per_run']:6.2f}  "
            f"{'ok' if row['within_target'] else 'OVER TARGET'}"
        )
    write_results(
        "memory.json",
        {
            "machine": platform.platform(),
            "python": platform.python_version(),
            "drake": version("drake"),
            "target_MB_per_run": TARGET_MB_PER_RUN,
            "rows": rows,
        },
    )


if __name__ == "__main__":
    main()
