"""The plant's time step against speed and accuracy, chapter 2's carry (`mango-carry`,
`mango-carry-3`, pneumatic drive; `mango-carry` also on a 2 s move, the sweep's fastest).

Not a timed test: figures to read and compare, measured in one run on this machine. The
issue's target is ≥ 5× real time on one core for `mango-carry`. The plant alone (SAP: two
ball constraints, the box on the compliant table) costs ~125 µs a step and the drive's Python
~100 µs whatever the step, so the step is the lever; the stroke controller keeps its own 1 kHz
rate (`drive.control_period`) whatever the step, so a longer step changes the numerics only,
not the controller.

For each (step h, flow substeps) this runs the full Diagram and compares, against a reference
at h = 0.25 ms (same controller), the study's measures (workbench/mango_metrics.py): the box's
position and yaw tracking errors, every grasp's signed peak reaction along Ox and Oy of {S}
over the run and at the start, and the largest deviation of the grasp-force series from the
reference's, relative to the reference's largest force — over the whole run and after the
first 0.1 s (the forces rise from 0 to ~1 N in the move's first 50 ms; a longer step lags that
rise by about half a step, which is most of its deviation there). One row also runs the
controller at 500 Hz (T_c = h = 2 ms): what a slower controller changes beside the step.
It also works out how explicit the seal friction is at each step (`_explicit_friction`: the
plant holds the drive's force over its step, so the friction's slope acts as an explicit
damper on the rod). Every run logs every `COMPARE_LOG_PERIOD` (a whole multiple of every
step, so the series are compared sample for sample; the scenarios log every 8 ms). The
real-time factors here are
in-process, best of `--repeats` simulated runs, with that logging, beside each other
for comparison; the speed target is judged by bench_mango.py (fresh process per case, the
scenario's own logging).

    python -m benchmarks.bench_mango_time_step [--repeats 2] [--quick]

Writes benchmarks/results/mango_time_step.json.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from benchmarks._timing import write_results

TARGET_REAL_TIME = 5.0
REFERENCE = (0.00025, 1, 0.001)
"""(h [s], flow substeps, control period [s]) of the reference run."""
CANDIDATES = ((0.001, 1, 0.001), (0.002, 2, 0.001), (0.004, 4, 0.001), (0.002, 1, 0.002))
COMPARE_LOG_PERIOD = 0.004
"""[s] The log period of every run here."""
START_EDGE = 0.1
"""[s] The forces' rise at the start of the move (path.start_time = 0 in every scenario
here), left out of the `after_start` deviation."""
MOVES = (("mango-carry", {}), ("mango-carry-3", {}), ("mango-carry", {"path.duration": 2.0}))
"""(scenario, overrides): the scenarios' own 5 s moves, then the sweep's fastest."""


def _run(name: str, step: tuple, repeats: int, overrides: dict) -> tuple[dict, dict]:
    from workbench.diagrams import get_scenario
    from workbench.diagrams.mango_carry import PlanMangoCarry
    from workbench.studies.mango_carry import case_metrics

    h, substeps, control_period = step
    scenario = get_scenario(name).load(
        {
            "plant.time_step": h,
            "drive.substeps": substeps,
            "drive.control_period": control_period,
            "drive.kind": "pneumatic",
            "log_period": COMPARE_LOG_PERIOD,
            **overrides,
        }
    )
    walls = []
    for _ in range(repeats):
        run, _ = get_scenario(name).simulate(scenario, progress=False)
        walls.append(run.wall_time)
    metrics = case_metrics(run, scenario, PlanMangoCarry(scenario))
    peaks = {
        key: {"peak_N": v["peak"]["value"], "start_peak_N": v["start_peak"]["value"]}
        for key, v in metrics["grasp_forces_N"].items()
        if "_S_" in key
    }
    row = {
        "time_step_s": h,
        "substeps": substeps,
        "control_period_s": control_period,
        "simulated_s": float(run.t[-1]),
        "wall_s_best": min(walls),
        "real_time_factor": float(run.t[-1] / min(walls)),
        "max_position_error_m": metrics["tracking"]["max_position_error_m"],
        "max_yaw_error_rad": metrics["tracking"]["max_yaw_error_rad"],
        "grasp_peaks_S": peaks,
    }
    series = {"t": run.t, "f": run.grasp_forces[..., :2], "pose": run.box_pose}
    return row, series


def _explicit_friction(name: str, steps) -> dict:
    """How explicit the seal friction is at each step: the plant holds the drive's force
    over a step, so the friction's slope c = F_c/v_s + b [N·s/m] (PneumaticCylinder) acts as
    an explicit damper on the rod; h·c/m over the least effective rod mass m along the plan
    must stay below 2 (stable) and is best below 1 (no alternation near zero speed). m =
    1/(arm²·(M⁻¹)_jj) with the robots free (one arm alone), and with the closed chain (the
    two ball constraints, the box held on the table in z, roll and pitch) as in the carry."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from workbench.diagrams import get_scenario
    from workbench.diagrams.mango_station import MakeMangoStation
    from workbench.kinematics import mango

    scenario = get_scenario(name).load({})
    station = MakeMangoStation(scenario)
    plant, scene, plan = station.plant, station.scene, station.carry.plan
    context = plant.CreateDefaultContext()
    world = plant.world_frame()
    v_box = scene.box_body.floating_velocities_start_in_v()
    least = {"free": np.inf, "closed_chain": np.inf}
    for k in range(0, plan.theta.shape[1], 10):
        for i, robot in enumerate(scene.robots):
            plant.SetPositions(context, robot.model_instance, plan.theta[i, k])
        plant.SetFreeBodyPose(context, scene.box_body, plan.X_SG[k])
        M_inv = np.linalg.inv(plant.CalcMassMatrix(context))
        rows = [
            plant.CalcJacobianTranslationalVelocity(
                context,
                JacobianWrtVariable.kV,
                g.sensor_body.body_frame(),
                np.zeros(3),
                world,
                world,
            )
            - plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, g.box_body.body_frame(), g.p_GQ, world, world
            )
            for g in scene.grasps
        ]
        rows.append(np.eye(plant.num_velocities())[[v_box, v_box + 1, v_box + 5]])
        G = np.vstack(rows)
        M_c = M_inv - M_inv @ G.T @ np.linalg.pinv(G @ M_inv @ G.T) @ G @ M_inv
        for i, robot in enumerate(scene.robots):
            arms = mango.moment_arms(plan.theta[i, k, :2])
            for j in range(2):
                v = robot.joints[j].velocity_start()
                least["free"] = min(least["free"], 1.0 / (arms[j] ** 2 * M_inv[v, v]))
                least["closed_chain"] = min(least["closed_chain"], 1.0 / (arms[j] ** 2 * M_c[v, v]))
    cylinder = scenario.drive.pneumatic.cylinder
    slope = cylinder.coulomb_friction / cylinder.friction_velocity_scale + cylinder.viscous_friction
    return {
        "friction_slope_N_s_per_m": slope,
        "least_rod_mass_kg": least,
        "h_c_over_m": {
            f"{h * 1e3:g} ms": {key: h * slope / m for key, m in least.items()} for h in steps
        },
    }


def _against(row: dict, series: dict, ref_row: dict, ref_series: dict) -> dict:
    """The row's deviations from the reference."""
    t = ref_series["t"]
    f = np.stack(
        [
            [np.interp(t, series["t"], series["f"][i, :, k]) for k in range(2)]
            for i in range(series["f"].shape[0])
        ],
        axis=0,
    ).transpose(0, 2, 1)
    scale = np.abs(ref_series["f"]).max()
    late = t > START_EDGE
    deviation = np.abs(f - ref_series["f"])
    peak_dev = {}
    for key, ref in ref_row["grasp_peaks_S"].items():
        mine = row["grasp_peaks_S"][key]
        peak_dev[key] = {k: abs(mine[k] - ref[k]) for k in ref}
    return {
        "max_force_deviation_N": float(deviation.max()),
        "max_force_deviation_rel": float(deviation.max() / scale),
        "max_force_deviation_after_start_N": float(deviation[:, late].max()),
        "max_force_deviation_after_start_rel": float(deviation[:, late].max() / scale),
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
    report = {
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "load_average_1min_at_start": load,
        "quick": args.quick,
        "reference": dict(zip(("time_step_s", "substeps", "control_period_s"), REFERENCE)),
        "compare_log_period_s": COMPARE_LOG_PERIOD,
        "start_edge_s": START_EDGE,
        "target_real_time": TARGET_REAL_TIME,
        "scenarios": {},
    }
    steps = sorted({step[0] for step in CANDIDATES})
    report["explicit_friction"] = friction = _explicit_friction("mango-carry", steps)
    print(
        "seal friction as an explicit damper, h·c/m (least rod mass "
        + ", ".join(f"{k} {m:.1f} kg" for k, m in friction["least_rod_mass_kg"].items())
        + "): "
        + "; ".join(
            f"{h}: " + ", ".join(f"{k} {x:.2f}" for k, x in v.items())
            for h, v in friction["h_c_over_m"].items()
        ),
        flush=True,
    )
    for name, move in MOVES[:2] if args.quick else MOVES:
        label = name + (f" ({move['path.duration']:g} s move)" if move else "")
        move = {**move, **overrides}
        start = time.perf_counter()
        ref_row, ref_series = _run(name, REFERENCE, 1, move)
        rows = [ref_row]
        print(
            f"{label:24s} reference h = {REFERENCE[0] * 1e3:.2f} ms: "
            f"{ref_row['real_time_factor']:.2f}x real time "
            f"({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
        for step in CANDIDATES:
            row, series = _run(name, step, args.repeats, move)
            row["against_reference"] = dev = _against(row, series, ref_row, ref_series)
            rows.append(row)
            print(
                f"{label:24s} h = {step[0] * 1e3:.1f} ms x{step[1]}, T_c = "
                f"{step[2] * 1e3:.0f} ms: {row['real_time_factor']:5.2f}x real time; against "
                f"the reference: grasp forces within {dev['max_force_deviation_N']:.3f} N "
                f"({100 * dev['max_force_deviation_rel']:.1f} % of the largest; "
                f"{dev['max_force_deviation_after_start_N']:.3f} N after "
                f"{START_EDGE:g} s), peaks {dev['max_peak_deviation_N']:.3f} N, start peaks "
                f"{dev['max_start_peak_deviation_N']:.4f} N, box error "
                f"{1e3 * row['max_position_error_m']:.3f} mm (ref. "
                f"{1e3 * ref_row['max_position_error_m']:.3f})",
                flush=True,
            )
        report["scenarios"][label] = rows
    write_results("mango_time_step.json", report)
    return report


if __name__ == "__main__":
    main()
