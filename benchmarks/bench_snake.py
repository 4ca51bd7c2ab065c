"""Speed of chapter 3's planner, IK and Diagram (not a timed test: figures to read and compare).

* planning: `plan_path` on the Appendix 2 tunnel (target ≤ 10 ms), and the folded plan of
  `snake-tunnel-lab` (PlanSnakePath's path part: folding, with its clearance verification);
* FTL IK for 17 links on the ×10 tunnel, positions alone and with exact rates, in time samples
  per second (target ≥ 2000 /s);
* snake-tunnel-um: real-time factor of the full Diagram (monitors, loggers) and of the bare one
  (station and controllers: `MakeBareSnakeDiagram`) on one core, best of `--repeats`, in a
  child process (so its peak memory is its own); target ≥ 2× real time.

    python -m benchmarks.bench_snake [--repeats 2] [--quick]

Writes benchmarks/results/bench_snake.json.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from benchmarks._timing import best_wall, in_fresh_process, speed_figures, write_results


def _best(function, repeats: int) -> float:
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        walls.append(time.perf_counter() - start)
    return min(walls)


def _planning(repeats: int) -> dict:
    from workbench.diagrams import get_scenario
    from workbench.diagrams.snake_plan import _load_tunnel, _plan_geometry
    from workbench.planning.tangent_arc import plan_path
    from workbench.planning.tunnel import load_tunnel

    tunnel = load_tunnel("appendix2")
    plan_s = _best(lambda: plan_path(tunnel, 0.057, lead_in=0.7, lead_out=0.05), 20 * repeats)
    load_s = _best(lambda: load_tunnel("appendix2"), 20 * repeats)
    scenario = get_scenario("snake-tunnel-lab").load()
    lab_tunnel = _load_tunnel(scenario)
    folded_s = _best(lambda: _plan_geometry(scenario, lab_tunnel), repeats)
    return {
        "plan_path_appendix2_ms": 1e3 * plan_s,
        "load_tunnel_appendix2_ms": 1e3 * load_s,
        "folded_plan_lab_ms": 1e3 * folded_s,
        "plan_target_ms": 10.0,
    }


def _ik(repeats: int, samples: int = 5000) -> dict:
    from workbench.kinematics.snake import follow_the_leader, follow_the_leader_rates
    from workbench.planning.tangent_arc import plan_path
    from workbench.planning.tunnel import load_tunnel

    lengths = np.full(17, 1.0)
    path = plan_path(load_tunnel("appendix2_x10"), 0.57, lead_in=17.0, lead_out=0.5)
    s = np.linspace(17.0, path.length, samples)
    ik = _best(lambda: follow_the_leader(path, s, lengths), repeats)
    rates = _best(lambda: follow_the_leader_rates(path, s, 1.0, 0.1, lengths), repeats)
    return {
        "ftl_17_links_samples_per_s": samples / ik,
        "ftl_rates_17_links_samples_per_s": samples / rates,
        "ik_target_samples_per_s": 2000.0,
    }


def _diagram(name: str, repeats: int, overrides: dict) -> dict:
    from workbench.diagrams import get_scenario
    from workbench.diagrams.snake_tunnel import MakeBareSnakeDiagram, MakeSnakeTunnelDiagram

    scenario = get_scenario(name).load(overrides)
    duration = scenario.sim_duration

    start = time.perf_counter()
    MakeSnakeTunnelDiagram(scenario)
    build = time.perf_counter() - start
    full = best_wall(lambda: MakeSnakeTunnelDiagram(scenario).diagram, duration, repeats)
    bare = best_wall(lambda: MakeBareSnakeDiagram(scenario)[0], duration, repeats)
    return {
        "scenario": name,
        "drive": scenario.drive.kind,
        "gravity": scenario.gravity_setting,
        "time_step_s": scenario.time_step,
        "log_period_s": scenario.log_period,
        "build_and_plan_s": build,
        **speed_figures(duration, full, bare),
        "rtf_target": 2.0,
    }


def _child(args):
    return _diagram(*args)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="a 5 s piece of the UM run")
    args = parser.parse_args()
    planning = _planning(args.repeats)
    print(
        f"planning: plan_path(appendix2) {planning['plan_path_appendix2_ms']:.2f} ms "
        f"(target ≤ 10), load_tunnel {planning['load_tunnel_appendix2_ms']:.2f} ms, "
        f"folded lab plan {planning['folded_plan_lab_ms']:.0f} ms"
    )
    ik = _ik(args.repeats)
    print(
        f"FTL, 17 links: {ik['ftl_17_links_samples_per_s']:.0f} samples/s, with rates "
        f"{ik['ftl_rates_17_links_samples_per_s']:.0f} samples/s (target ≥ 2000)"
    )
    overrides = {"duration": 5.0} if args.quick else {}
    row = in_fresh_process(_diagram, "snake-tunnel-um", args.repeats, overrides)
    print(
        f"snake-tunnel-um: full {row['full_real_time_factor']:.2f}x real time "
        f"({row['full_wall_s']:.2f} s for {row['simulated_s']:.1f} s), bare "
        f"{row['bare_real_time_factor']:.2f}x, full/bare {row['full_over_bare']:.3f}, "
        f"build {row['build_and_plan_s']:.2f} s, peak RSS {row['peak_rss_MiB']:.0f} MiB"
    )
    write_results(
        "bench_snake.json",
        {"machine": platform.platform(), "planning": planning, "ik": ik, "diagram": row},
    )


if __name__ == "__main__":
    main()
