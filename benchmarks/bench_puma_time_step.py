"""The plant's time step against speed and accuracy, hydroelastic `puma-sphere-force` (1.2.9).

Not a timed test: figures to read and compare, measured in one run on this machine. The
issue's target is ≥ 5× real time on one core for this scenario with hydroelastic contact; at
the default 1 ms step the contact surface (hundreds of polygons at the resolution that keeps
the calibrated force law within 2 %, see bench_contact_resolution) costs ~1.5 ms a step. The
step is the one other lever, so this measures, for each step h, the real-time factor and the
claim-C2 metrics over the traverse (max and RMS of |f − f_d|/f_d, force-mode run) and the
position-mode run's mean normal force (claim C1's measure), each beside its 1 ms value.

    python -m benchmarks.bench_puma_time_step [--steps 0.001 0.002 0.004 0.008] [--repeats 1]

Writes benchmarks/results/puma_time_step.json.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from benchmarks._timing import write_results

TARGET_REAL_TIME = 5.0


def _run(name: str, time_step: float, repeats: int) -> dict:
    from workbench.diagrams import get_scenario
    from workbench.force_metrics import force_tracking

    entry = get_scenario(name)
    scenario = entry.load({"plant.time_step": time_step, "contact.model": "hydroelastic"})
    walls = []
    for _ in range(repeats):
        run, _ = entry.simulate(scenario, progress=False)
        walls.append(run.wall_time)
    window = run.plan.traverse_window
    f_normal = run.contact[:, 4]
    out = {
        "simulated_s": float(run.t[-1]),
        "wall_s_best": min(walls),
        "real_time_factor": float(run.t[-1] / min(walls)),
        "max_joint_error_rad": float(np.max(np.abs(run.tracking_error))),
    }
    if name == "puma-sphere-force":
        out.update(force_tracking(run.t, f_normal, scenario.force_control.desired_force, window))
    else:
        inside = (run.t >= window[0]) & (run.t <= window[1])
        out["mean_normal_force_N"] = float(f_normal[inside].mean())
        out["ptp_normal_force_N"] = float(np.ptp(f_normal[inside]))
    return out


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=float, nargs="+", default=[0.001, 0.002, 0.004, 0.008])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args(argv)
    rows = {}
    load = os.getloadavg()[0]
    for name in ("puma-sphere-force", "puma-sphere-position"):
        rows[name] = {}
        for h in args.steps:
            start = time.perf_counter()
            rows[name][str(h)] = r = _run(name, h, args.repeats)
            print(
                f"{name:22s} h = {h * 1e3:4.1f} ms: {r['real_time_factor']:5.2f}x real time"
                + (
                    f", max|e_f|/f_d = {r['max_rel_error']:.4f}, rms {r['rms_rel_error']:.4f}"
                    if "max_rel_error" in r
                    else f", mean F_n = {r['mean_normal_force_N']:.3f} N"
                )
                + f" ({time.perf_counter() - start:.0f} s)",
                flush=True,
            )
    force = rows["puma-sphere-force"]
    best = max(force.values(), key=lambda r: r["real_time_factor"])
    report = {
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "load_average_1min_at_start": load,
        "contact_model": "hydroelastic",
        "runs": rows,
        "target_real_time": TARGET_REAL_TIME,
        "best_force_mode_real_time": best["real_time_factor"],
        "target_met_at_any_step": best["real_time_factor"] >= TARGET_REAL_TIME,
    }
    write_results("puma_time_step.json", report)
    return report


if __name__ == "__main__":
    main()
