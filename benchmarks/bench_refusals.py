"""How long a refused input takes (not a timed test: figures to read on a quiet machine).

The input contract says a bad input ends in one line and exit 2 "in under a second". For
each input of the reliability review (a hang, an abort or a traceback before), this times the
whole command as a user runs it (`python -m workbench.cli ...`, a fresh process: importing
pydrake included) and the command inside an already-running interpreter (`main([...])`, the
checks alone), beside `workbench list` as the baseline of a process that does nothing.

    python -m benchmarks.bench_refusals [--repeats 3]

Writes benchmarks/results/refusals.json.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import platform
import statistics
import subprocess
import sys
import time

from benchmarks._timing import write_results

INPUTS = (
    ["run", "puma-sphere-breathing", "--set", "path.arc_angle=1e-300", "--duration", "0.2"],
    ["run", "puma-sphere-position", "--duration", "1e308"],
    ["run", "puma-sphere-breathing", "--set", "plant.time_step=1e-300"],
    ["run", "puma-sphere-force", "--set", "contact.tissue_resolution_hint=1e-300"],
    ["run", "snake-tunnel-lab", "--set", "arm.links=1000000"],
    ["run", "snake-tunnel-lab", "--set", "gravity=1e308"],
    ["run", "mango-carry", "--set", "drive.pneumatic.air.temperature=1e308"],
    ["run", "mango-carry", "--set", "drive.pneumatic.valve.nominal_pressure_drop=1e-300"],
    ["run", "snake-tunnel-lab", "--set", "robot_base=" + "[" * 200 + "]" * 200],
    ["run", "puma-sphere-position", "--set", "path.section_start=[.nan,.nan]"],
    ["study", "mango-workspace", "--quick", "--set", "grid_points=200000"],
)
TARGET_S = 1.0


def _process_seconds(argv: list[str]) -> tuple[float, int]:
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "workbench.cli", *argv], capture_output=True, text=True
    )
    return time.perf_counter() - start, done.returncode


def _in_process_seconds(argv: list[str]) -> tuple[float, int]:
    from workbench.cli import main

    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        start = time.perf_counter()
        code = main(list(argv))
        return time.perf_counter() - start, code


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    baseline = statistics.median(_process_seconds(["list"])[0] for _ in range(args.repeats))
    _in_process_seconds(INPUTS[0])  # imports once, as a notebook would have
    rows = []
    print(f"baseline `workbench list` process: {baseline:.2f} s")
    print(f"{'input':70s} {'exit':>4s} {'process s':>9s} {'in-process s':>12s}")
    for argv in INPUTS:
        process = [_process_seconds(argv) for _ in range(args.repeats)]
        inside = [_in_process_seconds(argv) for _ in range(args.repeats)]
        row = {
            "argv": argv,
            "exit_code": process[0][1],
            "process_s": statistics.median(p[0] for p in process),
            "in_process_s": statistics.median(p[0] for p in inside),
        }
        row["process_over_baseline"] = row["process_s"] / baseline
        rows.append(row)
        shown = " ".join(argv)
        shown = shown if len(shown) <= 70 else shown[:67] + "..."
        print(
            f"{shown:70s} {row['exit_code']:4d} {row['process_s']:9.2f} {row['in_process_s']:12.4f}"
        )
    write_results(
        "refusals.json",
        {
            "machine": platform.platform(),
            "python": platform.python_version(),
            "target_s": TARGET_S,
            "baseline_list_process_s": baseline,
            "rows": rows,
            "all_exit_2": all(r["exit_code"] == 2 for r in rows),
            "worst_in_process_s": max(r["in_process_s"] for r in rows),
            "worst_process_s": max(r["process_s"] for r in rows),
        },
    )


if __name__ == "__main__":
    main()
