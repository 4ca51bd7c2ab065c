"""Speed and memory of chapter 1's Diagram (not a timed test: figures to read and compare).

For each scenario and contact model, in one child process (so peak memory is its own):
* the full Diagram of `puma-sphere-position` / `puma-sphere-force` (drive monitor,
  contact-force sensor, loggers);
* the bare Diagram: the same plant, contact, drives and programme, nothing that only reads it
  (`MakeBarePumaDiagram`), so the ratio full / bare is the workbench's own overhead;
* real-time factor = simulated time / wall time on one core (best of `--repeats`).

    python -m benchmarks.bench_puma_diagram [--repeats 2] [--quick]

Writes benchmarks/results/puma_diagram.json.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import time

from benchmarks._timing import best_wall, in_fresh_process, speed_figures, write_results

#: The position-control run of 1.2.5 and the position–force run of 1.2.9 (whose force loop —
#: contact sensor, velocity sensor, law, switch — acts on the plant, so it is in "bare" too).
SCENARIOS = ("puma-sphere-position", "puma-sphere-force")


def _measure(scenario_name: str, model: str, repeats: int, overrides: dict) -> dict:
    from workbench.diagrams import get_scenario
    from workbench.diagrams.puma_massage import MakeBarePumaDiagram, MakePumaMassageDiagram

    entry = get_scenario(scenario_name)
    scenario = entry.load({"contact.model": model, **overrides})
    duration = scenario.sim_duration

    start = time.perf_counter()
    MakePumaMassageDiagram(scenario)
    build = time.perf_counter() - start
    full = best_wall(lambda: MakePumaMassageDiagram(scenario).diagram, duration, repeats)
    bare = best_wall(lambda: MakeBarePumaDiagram(scenario)[0], duration, repeats)
    return {
        "scenario": scenario_name,
        "contact_model": model,
        "time_step_s": scenario.time_step,
        "log_period_s": scenario.log_period,
        "tissue_resolution_hint_m": scenario.contact.tissue_resolution_hint,
        "tool_resolution_hint_m": scenario.contact.tool_resolution_hint,
        "build_and_plan_s": build,
        **speed_figures(duration, full, bare),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="a 1 s traverse")
    args = parser.parse_args()
    overrides = {"path.traverse_time": 1.0} if args.quick else {}
    rows = []
    for name, model in itertools.product(SCENARIOS, ("hydroelastic", "kelvin_voigt")):
        row = in_fresh_process(_measure, name, model, args.repeats, overrides)
        rows.append(row)
        print(
            f"{name:22s} {model:13s} full {row['full_real_time_factor']:5.2f}x real time "
            f"({row['full_wall_s']:.2f} s for {row['simulated_s']:.2f} s), bare "
            f"{row['bare_real_time_factor']:5.2f}x, full/bare {row['full_over_bare']:.3f}, "
            f"build {row['build_and_plan_s']:.2f} s, peak RSS {row['peak_rss_MiB']:.0f} MiB"
        )
    write_results("puma_diagram.json", {"machine": platform.platform(), "runs": rows})


if __name__ == "__main__":
    main()
