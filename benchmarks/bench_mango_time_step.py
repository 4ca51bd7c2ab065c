"""The plant's time step against speed and accuracy, chapter 2's carry (`mango-carry`,
`mango-carry-3`, pneumatic drive).

Not a timed test: figures to read and compare, measured in one run on this machine. The
issue's target is ≥ 5× real time on one core for `mango-carry`. At the 1 ms step the plant
alone (SAP: two ball constraints, the box on the compliant table) costs ~190 µs a step, so
the step is the lever; the stroke controller keeps its own 1 kHz rate (`drive.control_period`)
whatever the step, so a longer step changes the numerics only, not the controller.

For each (step h, flow substeps) this runs the full Diagram and compares, against a reference
at h = 0.25 ms (same controller), the study's measures (workbench/mango_metrics.py): the box's
position and yaw tracking errors, every grasp's signed peak reaction along Ox and Oy of {S}
over the run and at the start, and the largest deviation of the grasp-force series from the
reference's, relative to the reference's largest force. One row also runs the controller at
500 Hz (T_c = h = 2 ms): what a slower controller changes beside the step. The real-time
factors here are in-process, best of `--repeats` SimulateMangoCarry runs, beside each other
for comparison; the speed target is judged by bench_mango.py (fresh process per case).

    python -m benchmarks.bench_mango_time_step [--repeats 2] [--quick]

Writes benchmarks/results/mango_time_step.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).with_name("results")
TARGET_REAL_TIME = 5.0
REFERENCE = (0.00025, 1, 0.001)
"""(h [s], flow substeps, control period [s]) of the reference run."""
CANDIDATES = ((0.001, 1, 0.001), (0.002, 2, 0.001), (0.002, 1, 0.002))


def _run(name: str, step: tuple, repeats: int, overrides: dict) -> tuple[dict, dict]:
    from diagrams import get_scenario
    from diagrams.mango_carry import PlanMangoCarry, SimulateMangoCarry
    from studies.mango_carry import case_metrics

    h, substeps, control_period = step
    scenario = get_scenario(name).load({
        "time_step": h, "drive.substeps": substeps, "drive.control_period": control_period,
        "drive.kind": "pneumatic", **overrides})
    walls = []
    for _ in range(repeats):
        run, _ = SimulateMangoCarry(scenario, progress=False)
        walls.append(run.wall_time)
    metrics = case_metrics(run, scenario, PlanMangoCarry(scenario))
    peaks = {key: {"peak_N": v["peak"]["value"], "start_peak_N": v["start_peak"]["value"]}
             for key, v in metrics["grasp_forces_N"].items() if "_S_" in key}
    row = {
        "time_step_s": h, "substeps": substeps, "control_period_s": control_period,
        "simulated_s": float(run.t[-1]), "wall_s_best": min(walls),
        "real_time_factor": float(run.t[-1] / min(walls)),
        "max_position_error_m": metrics["tracking"]["max_position_error_m"],
        "max_yaw_error_rad": metrics["tracking"]["max_yaw_error_rad"],
        "grasp_peaks_S": peaks,
    }
    series = {"t": run.t, "f": run.grasp_forces[..., :2], "pose": run.box_pose}
    return row, series


def _against(row: dict, series: dict, ref_row: dict, ref_series: dict) -> dict:
    """The row's deviations from the reference."""
    t = ref_series["t"]
    f = np.stack([[np.interp(t, series["t"], series["f"][i, :, k]) for k in range(2)]
                  for i in range(series["f"].shape[0])], axis=0).transpose(0, 2, 1)
    scale = np.abs(ref_series["f"]).max()
    peak_dev = {}
    for key, ref in ref_row["grasp_peaks_S"].items():
        mine = row["grasp_peaks_S"][key]
        peak_dev[key] = {k: abs(mine[k] - ref[k]) for k in ref}
    return {
        "max_force_deviation_N": float(np.abs(f - ref_series["f"]).max()),
        "max_force_deviation_rel": float(np.abs(f - ref_series["f"]).max() / scale),
        "max_peak_deviation_N": max(max(v.values()) for v in peak_dev.values()),
        "max_peak_deviation_rel": max(max(v.values()) for v in peak_dev.values()) / scale,
        "max_start_peak_deviation_N": max(v["start_peak_N"] for v in peak_dev.values()),
        "position_error_change_m": row["max_position_error_m"] - ref_row["max_position_error_m"],
        "yaw_error_change_rad": row["max_yaw_error_rad"] - ref_row["max_yaw_error_rad"],
        "peak_deviation_N": peak_dev,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="a 2.5 s move")
    args = parser.parse_args(argv)
    overrides = {"path.duration": 2.5, "settle_time": 0.2} if args.quick else {}
    load = os.getloadavg()[0]
    report = {"machine": platform.platform(), "cpus": os.cpu_count(),
              "load_average_1min_at_start": load, "quick": args.quick,
              "reference": dict(zip(("time_step_s", "substeps", "control_period_s"), REFERENCE)),
              "target_real_time": TARGET_REAL_TIME, "scenarios": {}}
    for name in ("mango-carry", "mango-carry-3"):
        start = time.perf_counter()
        ref_row, ref_series = _run(name, REFERENCE, 1, overrides)
        rows = [ref_row]
        print(f"{name:14s} reference h = {REFERENCE[0] * 1e3:.2f} ms: "
              f"{ref_row['real_time_factor']:.2f}x real time "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
        for step in CANDIDATES:
            row, series = _run(name, step, args.repeats, overrides)
            row["against_reference"] = dev = _against(row, series, ref_row, ref_series)
            rows.append(row)
            print(f"{name:14s} h = {step[0] * 1e3:.1f} ms x{step[1]} substeps, T_c = "
                  f"{step[2] * 1e3:.0f} ms: {row['real_time_factor']:5.2f}x real time; against "
                  f"the reference: grasp forces within {dev['max_force_deviation_N']:.3f} N "
                  f"({100 * dev['max_force_deviation_rel']:.1f} % of the largest), peaks "
                  f"{dev['max_peak_deviation_N']:.3f} N, start peaks "
                  f"{dev['max_start_peak_deviation_N']:.4f} N, box error "
                  f"{1e3 * row['max_position_error_m']:.3f} mm (ref. "
                  f"{1e3 * ref_row['max_position_error_m']:.3f})", flush=True)
        report["scenarios"][name] = rows
    RESULTS.mkdir(exist_ok=True)
    out = RESULTS / "mango_time_step.json"
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}")
    return report


if __name__ == "__main__":
    main()
