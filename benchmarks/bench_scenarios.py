"""Real-time factor of every registered scenario (not a timed test: figures to read and compare).

For each scenario of `workbench.diagrams.scenarios()`, in one child process (so peak memory
is its own):
* the full Diagram (`entry.build`: station, controllers, monitors, loggers) from the context
  a run starts from (`CreateInitialContext`);
* the bare Diagram (`entry.chapter.make_station`: the plant and all that acts on it, nothing
  that only reads it) from the same state, so full / bare is the workbench's own overhead;
* real-time factor = simulated time / wall time on one core (best of `--repeats`), and the
  cost of one plant step (wall / (simulated time / plant.time_step)) [µs];
* build-and-plan time of the full Diagram (the least of its builds).

Both run in Drake's default Simulator, which is the scenarios' `simulator:` default (no
registered file sets one). `--duration` caps each scenario's simulated time (its `duration`
field); without it each runs for its whole duration.

    python -m benchmarks.bench_scenarios [--repeats 1] [--duration S] [--only NAME ...]

Writes benchmarks/results/scenarios.json.
"""

from __future__ import annotations

import argparse
import platform
import time

from benchmarks._timing import best_wall, in_fresh_process, speed_figures, write_results


def _measure(name: str, repeats: int, max_duration: float | None) -> dict:
    from workbench.diagrams import get_scenario

    entry = get_scenario(name)
    scenario = entry.load()
    if max_duration is not None and max_duration < scenario.sim_duration:
        scenario = entry.load({"duration": max_duration})
    duration, step = scenario.sim_duration, scenario.time_step

    builds = []

    def full():
        start = time.perf_counter()
        built = entry.build(scenario)
        builds.append(time.perf_counter() - start)
        return built.diagram, built.CreateInitialContext()

    def bare():
        diagram, station = entry.chapter.make_station(scenario)
        context = diagram.CreateDefaultContext()
        # Mango's full CreateInitialContext pre-charges the chambers; without it the bare
        # arm moves differently. The other stations start from their default context.
        if hasattr(station, "initialize"):
            station.initialize(context)
        return diagram, context

    full_wall, bare_wall = best_wall(full, duration, repeats), best_wall(bare, duration, repeats)
    steps = round(duration / step)
    # Chapter 1's tissue law (hydroelastic or kelvin_voigt); the others have only the plant's.
    tissue = getattr(getattr(scenario, "contact", None), "model", None)
    return {
        "scenario": name,
        "chapter": entry.chapter_name,
        "contact_model": tissue,
        "plant_contact_model": scenario.plant.contact_model,
        "time_step_s": step,
        "plant_steps": steps,
        "build_and_plan_s": min(builds),
        **speed_figures(duration, full_wall, bare_wall),
        "full_us_per_step": 1e6 * full_wall / steps,
        "bare_us_per_step": 1e6 * bare_wall / steps,
    }


def _table(rows: list[dict]) -> str:
    lines = [
        "| scenario | contact | step | sim s | full wall s | bare wall s | RTF full | RTF bare "
        "| full/bare | µs/step bare |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['contact_model'] or r['plant_contact_model']} "
            f"| {r['time_step_s'] * 1e3:g} ms | {r['simulated_s']:.2f} | {r['full_wall_s']:.2f} "
            f"| {r['bare_wall_s']:.2f} | {r['full_real_time_factor']:.2f} "
            f"| {r['bare_real_time_factor']:.2f} | {r['full_over_bare']:.3f} "
            f"| {r['bare_us_per_step']:.0f} |"
        )
    return "\n".join(lines)


def main() -> None:
    from workbench.diagrams import scenarios

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--duration", type=float, help="cap on each simulated time [s]")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="these scenarios alone")
    args = parser.parse_args()
    registry = scenarios()
    names = args.only or list(registry)
    if unknown := [n for n in names if n not in registry]:
        parser.error(f"unknown scenario(s) {', '.join(unknown)}; valid: {', '.join(registry)}")
    rows = []
    for name in names:
        row = in_fresh_process(_measure, name, args.repeats, args.duration)
        rows.append(row)
        print(
            f"{name:24s} full {row['full_real_time_factor']:5.2f}x real time "
            f"({row['full_wall_s']:.2f} s for {row['simulated_s']:.2f} s, "
            f"{row['full_us_per_step']:.0f} µs/step), bare {row['bare_real_time_factor']:5.2f}x "
            f"({row['bare_us_per_step']:.0f} µs/step), full/bare {row['full_over_bare']:.3f}, "
            f"build {row['build_and_plan_s']:.2f} s, peak RSS {row['peak_rss_MiB']:.0f} MiB"
        )
    print(_table(rows))
    write_results(
        "scenarios.json",
        {
            "machine": platform.platform(),
            "repeats": args.repeats,
            "max_duration_s": args.duration,
            "runs": rows,
        },
    )


if __name__ == "__main__":
    main()
