"""The main job's time to result (not a timed test: figures to read and compare).

Runs `workbench reproduce` (and/or `--quick`) as a user's first run would: a new process, an
empty case and calibration cache (a temporary $WORKBENCH_CACHE), the report into a
temporary folder. Records the wall and CPU time of the whole command, the time of the one
pool of cases and of the studies' own work (from the command's own lines), each study's own
time, and each case's wall time summed per study (from every `cases.csv`). Before and after
each run it measures the machine's CPU ceiling (two busy processes' throughput over one's):
a figure means something only where both are ≥ 1.9, as on a quiet 2-core machine.

    python -m benchmarks.bench_reproduce [--quick-only] [--full-only] [--repeats 1]

Writes benchmarks/results/reproduce.json (with --quick-only or --full-only, keeping the other
kind's runs from the file as it was).
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing as mp
import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._timing import write_results

_POOL = re.compile(r"^reproduce: (\d+) cases of .* run on one pool .* in (.+)$")
_DONE = re.compile(r"^reproduce: (\S+) done in (\d+) s")
_WROTE = re.compile(r"^reproduce: wrote .* after (.+)$")


def _seconds(clock: str) -> float:
    """The command's clock ("1 h 02 min", "1 min 03 s", "45 s") in seconds."""
    m = re.fullmatch(r"(?:(\d+) h )?(?:(\d+) min)?(?: ?(\d+) s)?", clock.strip())
    return 3600.0 * int(m.group(1) or 0) + 60.0 * int(m.group(2) or 0) + int(m.group(3) or 0)


def _spin(seconds: float) -> int:
    end, n = time.perf_counter() + seconds, 0
    while time.perf_counter() < end:
        n += 1
    return n


def cpu_ceiling(seconds: float = 1.0) -> float:
    """Throughput of two busy processes over one's: ~2 on a quiet 2-core machine."""
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        one = pool.apply(_spin, (seconds,))
        two = sum(pool.map(_spin, [seconds, seconds]))
    return two / one


def run_once(quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "WORKBENCH_CACHE": str(Path(tmp) / "cache")}
        out = Path(tmp) / "reports"
        command = [sys.executable, "-m", "workbench.cli", "reproduce", "--out", str(out)]
        command += ["--quick"] if quick else []
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(command, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        lines = done.stdout.splitlines()
        figures = {
            "returncode": done.returncode,
            "wall_s": round(wall, 1),
            "cpu_s": round(
                (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), 1
            ),
            "studies_own_s": {},
            "case_wall_s_per_study": {},
        }
        for line in lines:
            if m := _POOL.match(line):
                figures["cases"], figures["pool_s"] = int(m.group(1)), _seconds(m.group(2))
            elif m := _DONE.match(line):
                figures["studies_own_s"][m.group(1)] = int(m.group(2))
        if "pool_s" in figures:
            figures["after_pool_s"] = round(wall - figures["pool_s"], 1)
        for table in sorted(out.glob("*/**/cases.csv")):
            study = table.relative_to(out).parts[0]
            with open(table, newline="") as f:
                total = sum(float(r["wall_time_s"] or 0.0) for r in csv.DictReader(f))
            figures["case_wall_s_per_study"][study] = round(total, 1)
        if done.returncode != 0:
            figures["stderr_tail"] = done.stderr[-2000:]
        return figures


def _kept_runs(quick: bool) -> list[dict]:
    """The runs of one kind in the last benchmarks/results/reproduce.json, if any."""
    path = Path(__file__).with_name("results") / "reproduce.json"
    try:
        return [r for r in json.loads(path.read_text())["runs"] if r.get("quick") == quick]
    except (OSError, ValueError, KeyError, TypeError):
        return []


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick-only", action="store_true")
    parser.add_argument("--full-only", action="store_true")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args(argv)
    kinds = [True] if args.quick_only else [False] if args.full_only else [True, False]
    results = {"machine": platform.platform(), "cpus": os.cpu_count(), "runs": []}
    for quick in kinds:
        for _ in range(args.repeats):
            ceiling_before = cpu_ceiling()
            figures = run_once(quick)
            figures |= {
                "quick": quick,
                "cpu_ceiling_before": round(ceiling_before, 2),
                "cpu_ceiling_after": round(cpu_ceiling(), 2),
            }
            results["runs"].append(figures)
            print(
                f"reproduce{' --quick' if quick else ''}: {figures['wall_s']} s wall, "
                f"{figures['cpu_s']} s CPU, pool {figures.get('pool_s')} s for "
                f"{figures.get('cases')} cases, after it {figures.get('after_pool_s')} s, "
                f"rc {figures['returncode']}, CPU ceiling {figures['cpu_ceiling_before']} / "
                f"{figures['cpu_ceiling_after']}",
                flush=True,
            )
    if len(kinds) == 1:  # one kind measured: the other kind's runs of the last time stay
        results["runs"] = _kept_runs(quick=not kinds[0]) + results["runs"]
    write_results("reproduce.json", results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
