"""Speed of chapter 2's Diagram and planner (not a timed test: figures to read and compare).

In one child process per case (so peak memory is its own):
* the full Diagram of `mango-carry` (grasp-force sensor, loggers) under each drive kind;
* the bare Diagram: the same plant, drives and programme, nothing that only reads it
  (`MakeBareMangoDiagram`), so full / bare is the workbench's own overhead;
* real-time factor = simulated time / wall time on one core (best of `--repeats`), at the
  scenarios' own step and logging (4 ms in four 1 ms flow steps, the controller at 1 kHz,
  logs every 8 ms; bench_mango_time_step.py: accuracy against a 0.25 ms step);
* the planner + IK of the whole path (`PlanMangoCarry`: body path, (28)–(30), IK, strokes).

    python -m benchmarks.bench_mango [--repeats 2] [--quick]

Writes benchmarks/results/bench_mango.json. Targets: real-time factor ≥ 5, plan ≤ 20 ms.
"""

from __future__ import annotations

import argparse
import platform
import time

from benchmarks._timing import best_wall, in_fresh_process, speed_figures, write_results

CASES = (
    ("mango-carry", "pneumatic"),
    ("mango-carry", "ideal"),
    ("mango-carry-3", "pneumatic"),
    ("mango-carry-3", "ideal"),
)


def _measure(name: str, kind: str, repeats: int, overrides: dict) -> dict:
    from workbench.diagrams import get_scenario
    from workbench.diagrams.mango_carry import (
        MakeBareMangoDiagram,
        MakeMangoCarryDiagram,
        PlanMangoCarry,
    )

    scenario = get_scenario(name).load({"drive.kind": kind, **overrides})
    duration = scenario.sim_duration
    plans = []
    for _ in range(max(repeats, 5)):
        start = time.perf_counter()
        PlanMangoCarry(scenario)
        plans.append(time.perf_counter() - start)

    def full():
        built = MakeMangoCarryDiagram(scenario)
        return built.diagram, built.CreateInitialContext()

    def bare():
        diagram, station = MakeBareMangoDiagram(scenario)
        context = diagram.CreateDefaultContext()
        station.initialize(context)
        return diagram, context

    start = time.perf_counter()
    MakeMangoCarryDiagram(scenario)
    build = time.perf_counter() - start
    full_wall, bare_wall = best_wall(full, duration, repeats), best_wall(bare, duration, repeats)
    return {
        "scenario": name,
        "drive": kind,
        "robots": scenario.num_robots,
        "time_step_s": scenario.time_step,
        "log_period_s": scenario.log_period,
        "plan_s": min(plans),
        "plan_samples": int(round(duration / 0.01)) + 1,
        "build_s": build,
        **speed_figures(duration, full_wall, bare_wall),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="a 1 s run")
    args = parser.parse_args()
    overrides = {"duration": 1.0} if args.quick else {}
    rows = []
    for name, kind in CASES:
        row = in_fresh_process(_measure, name, kind, args.repeats, overrides)
        rows.append(row)
        print(
            f"{name:14s} {kind:9s} full {row['full_real_time_factor']:5.2f}x real time "
            f"({row['full_wall_s']:.2f} s for {row['simulated_s']:.2f} s), bare "
            f"{row['bare_real_time_factor']:5.2f}x, full/bare {row['full_over_bare']:.3f}, "
            f"plan + IK {row['plan_s'] * 1e3:.1f} ms ({row['plan_samples']} samples), "
            f"build {row['build_s']:.2f} s, peak RSS {row['peak_rss_MiB']:.0f} MiB"
        )
    write_results("bench_mango.json", {"machine": platform.platform(), "runs": rows})


if __name__ == "__main__":
    main()
