"""Study `mango-carry`: 2.3 — two ManGo robots carry the 0.6 kg box corner to corner, claim C5.

Runs scenario `mango-carry` four ways — the box lying on the table (the text's model) or
lifted 20 mm off it, each under the pneumatic drive and the ideal joint servo
(`drive.kind`) — and writes

* `timeseries.csv` (the headline case, pneumatic on the table) and `timeseries_<case>.csv`;
* plots like Fig. 2.12 (body centre, angle, cylinder strokes and speeds of robot 1),
  Fig. 2.13–2.14 (reaction forces along Ox and Oy at each grasp), and a comparison of the
  four cases' Ox forces in {S} and in the body frame G;
* `summary.json`: per case the box's position and orientation tracking errors, the signed
  peak Ox/Oy reaction at each grasp (whole run and the first `START_WINDOW` s) in {S}, in G
  and in each robot's base frame, strokes and joints against their limits, supply-air use
  (normal litres), and the closed-form loads m·a(0) and μ·m·g.

Why four cases: the text reports ≈ 1.6 N along Ox at the start, mirrored with opposite signs
for the two robots. The box's own inertia there is only m·a(0) = 0.6·0.0888 = 0.053 N per
axis, so 1.6 N must come from something else: the table's friction (μ·m·g = 1.77 N with
μ = 0.3), an internal force the two position-controlled robots exert on each other through
the closed chain, or the drive. Lifting the box removes the friction; the ideal drive removes
the pneumatic dynamics; the frames show which components are "mirror images".
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.claims import Check, ClaimResult
from workbench.diagrams import get_scenario
from workbench.kinematics import mango
from workbench.mango_metrics import (
    forces_in_frame,
    inertial_force,
    mirror_asymmetry,
    normal_litres,
    pose_tracking_error,
    range_against_limits,
    signed_peak,
    sliding_friction,
    yaw_rotation,
)
from workbench.mango_model import BOX_FRICTION, BOX_MASS
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.scenario_io import scenario_to_dict
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "mango-carry"
DESCRIPTION = "2.3: two ManGo robots carry the box corner to corner (Fig. 2.12-2.14), claim C5"
SCENARIO = "mango-carry"
#: (case, overrides); the first is the headline case.
CASES = [
    ("pneumatic_table", {"drive.kind": "pneumatic", "path.lift": 0.0}),
    ("ideal_table", {"drive.kind": "ideal", "path.lift": 0.0}),
    ("pneumatic_lifted", {"drive.kind": "pneumatic", "path.lift": 0.02}),
    ("ideal_lifted", {"drive.kind": "ideal", "path.lift": 0.02}),
]
START_WINDOW = 0.5
"""[s] "At the start": the first half second of the move."""
TEXT_PEAK_OX = 1.6
"""[N] 2.3.1: the reaction forces along Ox reach 1.6 N in magnitude at the start."""
PEAK_TOLERANCE = 0.3
"""C5's force part holds if a start peak is within ±30 % of 1.6 N, opposite in sign for the
two robots."""
POSITION_BOUND = 0.005
"""[m] C5's motion part: the box stays within 5 mm of its planned centre …"""
YAW_BOUND = np.radians(2.0)
"""[rad] … and within 2° of its set orientation."""
#: --quick: a 2.5 s move (twice the accelerations) and a short settle.
QUICK = {"path.duration": 2.5, "settle_time": 0.2}


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """The study's four runs as sweep cases (the scenario checked and planned first)."""
    settings = {**(QUICK if quick else {}), **(overrides or {})}
    get_scenario(SCENARIO).check(settings)  # bad input fails here, not in a worker
    params = [{"overrides": json.dumps({**settings, **extra})} for _, extra in CASES]
    return StudyCases(simulate_case, CaseList(params, ids=[case for case, _ in CASES]))


def simulate_case(params: dict) -> CaseResult:
    """Sweep case: one run of the scenario under `params["overrides"]` (JSON); its series is
    every logged signal (`MangoRun.arrays`)."""
    entry = get_scenario(SCENARIO)
    run_, _ = entry.simulate(entry.load(json.loads(params["overrides"])), progress=False)
    metrics = {"simulation_wall_time_s": run_.wall_time, "drive_kind": run_.drive_kind}
    return CaseResult(metrics, run_.arrays())


def run(
    out_dir: Path,
    *,
    quick: bool = False,
    overrides: dict | None = None,
    progress=None,
    executor: str | None = None,
    workers: int | None = None,
    dask: str | None = None,
) -> dict:
    """Runs the four cases and writes `out_dir` whole or not at all."""
    from workbench.diagrams.mango_carry import MangoRun

    spec = cases(quick, overrides)
    result = run_sweep(
        spec.fn,
        spec.space,
        executor=executor,
        workers=workers,
        dask=dask,
        progress=progress,
        label=NAME,
    )
    result.raise_if_failed(NAME)
    entry = get_scenario(SCENARIO)
    runs = []
    for (case, _), record in zip(CASES, result.records, strict=True):
        scenario = entry.load(json.loads(record.params["overrides"]))
        carry = entry.plan(scenario)
        m = record.metrics
        r = MangoRun.from_arrays(record.series, carry, m["drive_kind"], m["simulation_wall_time_s"])
        runs.append((case, scenario, r, carry))

    with atomic_directory(out_dir) as tmp:
        summary = {
            "study": NAME,
            "quick": quick,
            "start_window_s": START_WINDOW,
            "closed_forms": closed_forms(runs[0][1]),
            "cases": {},
            "provenance": provenance(),
        }
        for case, scenario, r, carry in runs:
            csv_name = "timeseries.csv" if case == CASES[0][0] else f"timeseries_{case}.csv"
            write_csv(tmp / csv_name, r.columns())
            summary["cases"][case] = {
                "parameters": scenario_to_dict(scenario),
                "metrics": case_metrics(r, scenario, carry),
                "timeseries": csv_name,
            }
        _plots(tmp, runs)
        write_json(tmp / "summary.json", summary)
    return summary


def closed_forms(scenario) -> dict:
    """The loads at the start of the move: m·a(0) per axis and μ·m·g (module docstring)."""
    travel = np.asarray(scenario.path.travel)
    a0 = 6.0 * travel / scenario.path.duration**2  # s(τ) = 3τ² − 2τ³: s̈(0) = 6/T²
    return {
        "box_mass_kg": BOX_MASS,
        "start_acceleration_m_s2": a0.tolist(),
        "inertial_force_start_N": inertial_force(BOX_MASS, a0).tolist(),
        "sliding_friction_N": sliding_friction(BOX_MASS, BOX_FRICTION, scenario.gravity),
        "friction_coefficient": BOX_FRICTION,
    }


def grasp_forces_by_frame(r, carry) -> dict[str, np.ndarray]:
    """(N, T, 3) grasp forces in {S}, in the box frame G (its measured yaw) and in each
    robot's base frame B_i."""
    f_S = r.grasp_forces
    f_G = forces_in_frame(f_S, yaw_rotation(r.box_pose[:, 3])[None])
    R_SB = np.stack([X.rotation().matrix() for X in carry.bases])[:, None]
    return {"S": f_S, "G": f_G, "B": forces_in_frame(f_S, R_SB)}


def case_metrics(r, scenario, carry) -> dict:
    """The metrics of one run (see the module docstring)."""
    start = scenario.path.start_time
    window = (start, start + START_WINDOW)
    frames = grasp_forces_by_frame(r, carry)
    forces = {}
    for frame, f in frames.items():
        for i, name in enumerate(r.robot_names):
            for k, axis in enumerate(("x", "y")):
                key = f"{name}_{frame}_{axis}"
                forces[key] = {
                    "peak": signed_peak(r.t, f[i, :, k]),
                    "start_peak": signed_peak(r.t, f[i, :, k], window),
                }
    mirror = {
        frame: {axis: mirror_asymmetry(f[0, :, k], f[1, :, k]) for k, axis in enumerate(("x", "y"))}
        for frame, f in frames.items()
    }
    elbows = carry.plan.elbows
    strokes, joints = {}, {}
    for i, name in enumerate(r.robot_names):
        limits = mango.joint_limits(elbows[i])
        for j in range(2):
            lo, hi = mango.STROKE_LIMITS[j]
            strokes[f"{name}_q{j + 1}_m"] = range_against_limits(r.strokes[i, :, j], lo, hi)
            joints[f"{name}_theta{j + 1}_rad"] = range_against_limits(r.theta[i, :, j], *limits[j])
    air = None
    if r.drive_kind == "pneumatic":
        supplied = r.air_mass_supplied[:, -1, :]
        air = {
            "supplied_kg": float(supplied.sum()),
            "supplied_normal_litres": float(normal_litres(supplied.sum())),
            "per_cylinder_normal_litres": normal_litres(supplied).tolist(),
        }
    moving = (r.t >= start) & (r.t <= scenario.move_end)
    return {
        "tracking": pose_tracking_error(r.box_pose, r.box_pose_planned),
        "tracking_during_move": pose_tracking_error(r.box_pose[moving], r.box_pose_planned[moving]),
        "max_joint_error_rad": np.abs(r.theta - r.theta_planned)[..., :2].max(axis=1).tolist(),
        "max_stroke_error_m": np.abs(r.strokes - r.strokes_planned).max(axis=1).tolist(),
        "grasp_forces_N": forces,
        "mirror_asymmetry": mirror,
        "strokes": strokes,
        "joints": joints,
        "peak_stroke_speed_m_s": np.abs(r.stroke_speeds).max(axis=1).tolist(),
        "air": air,
        "real_time_factor": float(r.t[-1] / r.wall_time) if r.wall_time > 0 else None,
    }


def _plots(folder: Path, cases) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.plotting import OVER, UNDER, save_figure

    case, scenario, r, carry = cases[0]
    label = _label(scenario)
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    # The plan is tracked to a fraction of a millimetre: dashed on top of a wide translucent
    # simulated curve, or the one would hide the other.
    ax = axes[0, 0]
    for k, name in enumerate(("x", "y")):
        ax.plot(r.t, r.box_pose[:, k], f"C{k}", label=f"{name} (simulated)", **UNDER)
        ax.plot(r.t, r.box_pose_planned[:, k], f"C{k}", label=f"{name} (planned)", **OVER)
    ax.set_ylabel("body centre [m]")
    ax = axes[0, 1]
    ax.plot(r.t, np.degrees(r.box_pose[:, 3]), "C2", label="simulated", **UNDER)
    ax.plot(r.t, np.degrees(r.box_pose_planned[:, 3]), "k", label="set orientation", **OVER)
    ax.set_ylabel("body angle [deg]")
    ax = axes[1, 0]
    for j in range(2):
        ax.plot(r.t, r.strokes[0, :, j] * 1e3, f"C{j}", label=f"q{j + 1} (simulated)", **UNDER)
        ax.plot(r.t, r.strokes_planned[0, :, j] * 1e3, f"C{j}", label=f"q{j + 1}*", **OVER)
    ax.set_ylabel(f"{r.robot_names[0]} strokes [mm]")
    ax = axes[1, 1]
    for j in range(2):
        ax.plot(r.t, r.stroke_speeds[0, :, j] * 1e3, f"C{j}", label=f"q̇{j + 1}")
    ax.set_ylabel(f"{r.robot_names[0]} stroke speeds [mm/s]")
    for ax in axes.ravel():
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Body centre, angle, strokes and speeds (cf. Fig. 2.12) — {label}", fontsize=10)
    save_figure(fig, folder / "body_and_strokes.png")

    for i, name in enumerate(r.robot_names):
        fig, axes = plt.subplots(1, 2, figsize=(12, 4))
        for c, (_, scenario_i, r_i, _) in enumerate(cases):
            for k in range(2):
                axes[k].plot(
                    r_i.t[1:],
                    r_i.grasp_forces[i, 1:, k],
                    f"C{c}",
                    lw=1.2 if c else 2,
                    label=_label(scenario_i),
                )
        for k, axis in enumerate(("Ox", "Oy")):
            axes[k].set_ylabel(f"f_{axis[1]} at grasp of {name} [N]")
            axes[k].set_xlabel("t [s]")
            axes[k].grid(alpha=0.3)
            axes[k].legend(fontsize=7)
        fig.suptitle(
            f"Reaction forces along Ox, Oy of {{S}} at {name}'s grasp "
            f"(cf. Fig. 2.{13 + i if i < 2 else 13})",
            fontsize=10,
        )
        save_figure(fig, folder / f"grasp_forces_{name}.png")

    fig, axes = plt.subplots(
        len(cases), 2, figsize=(12, 2.6 * len(cases) + 0.4), sharex=True, squeeze=False
    )
    for c, (_, scenario_i, r_i, carry_i) in enumerate(cases):
        frames = grasp_forces_by_frame(r_i, carry_i)
        for col, frame in enumerate(("S", "G")):
            ax = axes[c, col]
            for i, name in enumerate(r_i.robot_names):
                ax.plot(r_i.t[1:], frames[frame][i, 1:, 0], f"C{i}", label=f"{name}")
            ax.set_title(f"{_label(scenario_i)}: f_x in {{{frame}}}", fontsize=9)
            ax.set_ylabel(f"f_x in {{{frame}}} [N]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(
        "Grasp force along Ox of {S} and of the box frame {G}, every case",
        fontsize=10,
    )
    save_figure(fig, folder / "ox_forces_cases.png")


def _label(scenario) -> str:
    where = f"lifted {scenario.path.lift * 1e3:g} mm" if scenario.path.lift > 0 else "on table"
    return f"{scenario.drive.kind}, {where}, {scenario.path.duration:g} s"


def claims(summary: dict) -> list[ClaimResult]:
    """C5 from the four cases (module docstring): the motion and the forces, each its verdict."""
    return [_claim_c5_motion(summary), _claim_c5_forces(summary)]


def _claim_c5_motion(summary: dict) -> ClaimResult:
    cases = summary["cases"]
    judged = "ideal_table" if "ideal_table" in cases else next(iter(cases))
    tr = cases[judged]["metrics"]["tracking_during_move"]
    checks = [
        Check(
            judged,
            "largest box centre error during the move",
            tr["max_position_error_m"] * 1e3,
            "<=",
            POSITION_BOUND * 1e3,
            "mm",
        ),
        Check(
            judged,
            "largest box yaw error during the move",
            float(np.degrees(tr["max_yaw_error_rad"])),
            "<=",
            float(np.degrees(YAW_BOUND)),
            "°",
        ),
    ]
    parts = []
    for case, data in cases.items():
        m = data["metrics"]
        t = m["tracking_during_move"]
        text = (
            f"{case}: box within {t['max_position_error_m'] * 1e3:.2f} mm and "
            f"{np.degrees(t['max_yaw_error_rad']):.2f}° of its plan"
        )
        if m["air"]:
            text += f", air {m['air']['supplied_normal_litres']:.2f} Nl"
        parts.append(text)
    ours = (
        f"box within {tr['max_position_error_m'] * 1e3:.2f} mm, "
        f"{np.degrees(tr['max_yaw_error_rad']):.2f}° of its plan ({_case_words(judged)})"
    )
    pneumatic = cases.get("pneumatic_table")
    if judged != "pneumatic_table" and pneumatic is not None:
        p = pneumatic["metrics"]["tracking_during_move"]
        ours += (
            f"; pneumatic {p['max_position_error_m'] * 1e3:.2f} mm, "
            f"{np.degrees(p['max_yaw_error_rad']):.2f}°"
        )
    return ClaimResult(
        claim="C5 motion",
        ours=ours,
        criterion=f"The ideal drive on the table (case {judged}) keeps the box within "
        f"{POSITION_BOUND * 1e3:g} mm of its planned centre and {np.degrees(YAW_BOUND):g}° of "
        "its set yaw during the move; the other cases are reported, not judged.",
        checks=checks,
        detail="; ".join(parts) + ".",
        links=[f"{NAME}/body_and_strokes.png", f"{NAME}/summary.json"],
        note="Judged on the ideal drive because the text does not model the drive; the "
        "pneumatic drive's stroke errors (a few tenths of a millimetre, ×11 at the box) show "
        "in the pneumatic cases' larger box errors.",
    )


def _claim_c5_forces(summary: dict) -> ClaimResult:
    cases = summary["cases"]
    band = (TEXT_PEAK_OX * (1 - PEAK_TOLERANCE), TEXT_PEAK_OX * (1 + PEAK_TOLERANCE))
    checks, parts, matches = [], [], []
    mirrored = {"S": 0, "G": 0}
    largest = 0.0
    for case, data in cases.items():
        f = data["metrics"]["grasp_forces_N"]
        names = sorted({k.split("_")[0] for k in f})
        peaks = {
            frame: [f[f"{n}_{frame}_x"]["start_peak"]["value"] for n in names]
            for frame in ("S", "G")
        }
        for frame, values in peaks.items():
            where = f"{case} in {{{frame}}}"
            # Opposite signs are the text's "mirror images"; NaN (one robot) fails the check.
            product = values[0] * values[1] if len(values) == 2 else float("nan")
            frame_checks = [
                Check(
                    where, f"{' · '.join(names)} start peaks f_x (product)", product, "<", 0.0, "N²"
                )
            ] + [
                Check(where, f"{n} start peak |f_x|", abs(v), "in", band, "N")
                for n, v in zip(names, values)
            ]
            checks += frame_checks
            mirrored[frame] += frame_checks[0].passed
            largest = max(largest, *(abs(v) for v in values))
            if all(c.passed for c in frame_checks):
                matches.append(where)
        whole = ", ".join(f"{abs(f[n + '_S_x']['peak']['value']):.2f}" for n in names)
        parts.append(
            f"{case}: start peaks along Ox {', '.join(f'{v:+.2f}' for v in peaks['S'])} N in "
            f"{{S}}, along x_G {', '.join(f'{v:+.2f}' for v in peaks['G'])} N; whole-run "
            f"|f_x| peaks {whole} N"
        )
    closed = summary["closed_forms"]
    parts.append(
        f"m·a(0) = {closed['inertial_force_start_N'][0]:.3f} N per axis, "
        f"μ·m·g = {closed['sliding_friction_N']:.2f} N"
    )
    parts.append(
        f"a ±{TEXT_PEAK_OX:g} N mirrored start peak reproduced by: "
        + (", ".join(matches) if matches else "no case")
    )
    n = len(cases)
    return ClaimResult(
        claim="C5 forces",
        ours=f"start |f_x| ≤ {largest:.2f} N (text {TEXT_PEAK_OX:g} N); opposite signs along x_G "
        f"in {mirrored['G']}/{n} cases, along Ox of {{S}} in {mirrored['S']}/{n}",
        criterion=f"Per case and frame ({{S}} and the box frame G), the two robots' start peaks "
        f"of f_x (first {summary['start_window_s']:g} s of the move) have opposite signs and "
        f"each lies within ±{PEAK_TOLERANCE:.0%} of {TEXT_PEAK_OX:g} N.",
        checks=checks,
        detail="; ".join(parts) + ".",
        links=[
            f"{NAME}/ox_forces_cases.png",
            f"{NAME}/grasp_forces_mango1.png",
            f"{NAME}/grasp_forces_mango2.png",
            f"{NAME}/summary.json",
        ],
        note="With the box lifted the grasps carry only m·a plus the internal force the two "
        "servos exert on each other through the closed chain (whole-run peaks 0.09–0.16 N), "
        "far below 1.6 N; on the table the two grasps together pull the sliding friction "
        "μ·m·g along the path (not in equal shares: the start peaks along Ox differ by "
        "0.7–0.8 N), and their components along the grasp line x_G are equal and opposite (an "
        "internal squeeze: 'mirror images of opposite sign'), whereas along Ox of {S} both "
        "robots pull the same way. The pneumatic drive's stroke errors (a few tenths of a "
        "millimetre with the stroke controller's seal-friction feedforward and integral "
        "action, ×11 at the box) add an internal fight between the robots that shows in the "
        "whole-run peaks, not at the start.",
    )


def _case_words(case: str) -> str:
    drive, _, where = case.partition("_")
    return f"{drive} drive, {where}" if where else case


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=2,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
    typical_seconds=(4, 2),
    cases=cases,
)
