"""Hydroelastic `puma-sphere-force` (1.2.9 under law (14)): accuracy and speed over the tissue
mesh, the tool mesh and the plant step.

Not a timed test: figures to read and compare, measured in one run on this machine. Each
setting (tissue hint, tool hint, step) runs the whole scenario in a fresh process, one at a
time; its normal force over the force-controlled traverse is compared with the finest
setting's (the first of `SETTINGS`, interpolated onto its samples): mean, RMS and largest
difference relative to the finest run's mean force, and the largest joint-angle difference.
Beside them: claim C2's |f − f_d|/f_d (largest and RMS), the contact polygons at mid-traverse,
the wall time and the real-time factor of the full Diagram. Each mesh is calibrated on itself
at the operating depth (`ContactConfig.operating_depth`), so under force control, which holds
the tool near that depth, a coarse mesh errs little. A setting is converged when its force is
within `TOLERANCE` of the finest's and its joint angles within `JOINT_TOLERANCE`; the scenario
`puma-sphere-force-live` is the fastest converged one (its row is reported as "live").

    python -m benchmarks.bench_hydro_force [--only-fast]

Writes benchmarks/results/hydro_force.json.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from benchmarks._timing import in_fresh_process, write_results

SCENARIO = "puma-sphere-force"
#: (tissue hint [m], tool hint [m], plant step [s]); the first is the reference.
SETTINGS = (
    (0.0025, 0.0025, 0.001),
    (0.005, 0.005, 0.001),
    (0.005, 0.005, 0.002),
    (0.01, 0.01, 0.001),
    (0.01, 0.01, 0.002),
    (0.01, 0.01, 0.004),
    (0.01, 0.01, 0.008),
)
TOLERANCE = 0.02
#: A step that changes the joint angles by more than this [rad] (5 % of the ≈ 2e-3 rad
#: tracking error at 1 ms) changes the arm's motion, whatever the force does.
JOINT_TOLERANCE = 1e-4
LIVE = "puma-sphere-force-live"
TARGET_REAL_TIME = 2.0


def _run(tissue_hint: float, tool_hint: float, time_step: float) -> dict:
    from pydrake.systems.analysis import Simulator

    from workbench.diagrams import get_scenario
    from workbench.force_metrics import relative_force_error

    entry = get_scenario(SCENARIO)
    scenario = entry.load(
        {
            "contact.tissue_resolution_hint": tissue_hint,
            "contact.tool_resolution_hint": tool_hint,
            "plant.time_step": time_step,
        }
    )
    run, built = entry.simulate(scenario, progress=False)
    window = run.plan.traverse_window
    # Polygons of the contact surface halfway along the traverse (a bare Diagram run there).
    diagram, _ = entry.chapter.make_station(scenario)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.5 * (window[0] + window[1]))
    station = diagram.GetSubsystemByName("puma_station")
    plant, scene_graph = (station.GetSubsystemByName(n) for n in ("plant", "scene_graph"))
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(simulator.get_context())
    )
    surfaces = query.ComputeContactSurfaces(plant.get_contact_surface_representation())
    error = relative_force_error(
        run.t, run.contact[:, 4], scenario.force_control.desired_force, window
    )
    return {
        "tissue_resolution_hint_m": tissue_hint,
        "tool_resolution_hint_m": tool_hint,
        "time_step_s": time_step,
        "contact_polygons_mid_traverse": int(sum(s.num_faces() for s in surfaces)),
        "simulated_s": float(run.t[-1]),
        "wall_s": run.wall_time,
        "real_time_factor": float(run.t[-1] / run.wall_time),
        "max_force_error_rel": error["max_rel"],
        "rms_force_error_rel": error["rms_rel"],
        "window_s": list(window),
        "t": run.t.tolist(),
        "f_normal": run.contact[:, 4].tolist(),
        "q": run.q.tolist(),
    }


def _against(reference: dict, row: dict) -> dict:
    """The row's force and joint angles against the reference run over its traverse."""
    t_ref, f_ref = np.asarray(reference["t"]), np.asarray(reference["f_normal"])
    t0, t1 = reference["window_s"]
    inside = (t_ref >= t0) & (t_ref <= t1)
    f = np.interp(t_ref[inside], row["t"], row["f_normal"])
    scale = float(np.mean(np.abs(f_ref[inside])))
    diff = f - f_ref[inside]
    q_ref, q = np.asarray(reference["q"]), np.asarray(row["q"])
    q_at = np.column_stack([np.interp(t_ref, row["t"], q[:, i]) for i in range(q.shape[1])])
    return {
        "force_mean_diff_rel": float(diff.mean() / scale),
        "force_rms_diff_rel": float(np.sqrt(np.mean(diff**2)) / scale),
        "force_max_diff_rel": float(np.max(np.abs(diff)) / scale),
        "max_joint_diff_rad": float(np.max(np.abs(q_at - q_ref))),
    }


def _live_row(rows: list[dict]) -> dict | None:
    """The row of the settings `LIVE` runs with, or None if none of `SETTINGS` is them."""
    from workbench.diagrams import get_scenario

    live = get_scenario(LIVE).load()
    settings = (
        live.contact.tissue_resolution_hint,
        live.contact.tool_resolution_hint,
        live.plant.time_step,
    )
    matches = [
        r
        for r in rows
        if (r["tissue_resolution_hint_m"], r["tool_resolution_hint_m"], r["time_step_s"])
        == settings
    ]
    return matches[0] if matches else None


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args(argv)
    load = os.getloadavg()[0]
    rows = []
    for tissue, tool, step in SETTINGS:
        start = time.perf_counter()
        row = in_fresh_process(_run, tissue, tool, step)
        row.update(_against(rows[0] if rows else row, row))
        rows.append(row)
        print(
            f"tissue {tissue:<6g} tool {tool:<6g} step {step * 1e3:g} ms: "
            f"{row['real_time_factor']:5.2f}x real time, "
            f"{row['contact_polygons_mid_traverse']:4d} polygons, force vs finest "
            f"max {row['force_max_diff_rel']:.2%} rms {row['force_rms_diff_rel']:.2%}, "
            f"max|f - f_d|/f_d {row['max_force_error_rel']:.2%} "
            f"({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    for row in rows:  # the series stay out of the JSON
        for key in ("t", "f_normal", "q"):
            row.pop(key)
    converged = [
        r
        for r in rows[1:]
        if r["force_max_diff_rel"] <= TOLERANCE and r["max_joint_diff_rad"] <= JOINT_TOLERANCE
    ]
    fastest = max(converged, key=lambda r: r["real_time_factor"]) if converged else None
    live = _live_row(rows)
    report = {
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "load_average_1min_at_start": load,
        "scenario": SCENARIO,
        "tolerance": TOLERANCE,
        "joint_tolerance_rad": JOINT_TOLERANCE,
        "runs": rows,
        "fastest_converged": fastest,
        "live": live,
        "live_is_fastest_converged": live is not None and live is fastest,
        "target_real_time": TARGET_REAL_TIME,
        "default_over_live_wall": rows[1]["wall_s"] / live["wall_s"] if live else None,
    }
    if fastest is not None:
        print(
            f"fastest converged: tissue {fastest['tissue_resolution_hint_m']:g} tool "
            f"{fastest['tool_resolution_hint_m']:g} step {fastest['time_step_s'] * 1e3:g} ms, "
            f"{fastest['real_time_factor']:.2f}x real time; {LIVE} "
            + ("is it" if report["live_is_fastest_converged"] else "is NOT it")
        )
    write_results("hydro_force.json", report)
    return report


if __name__ == "__main__":
    main()
