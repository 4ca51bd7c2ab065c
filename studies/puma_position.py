"""Study `puma-position`: experiment 1.2.5 — position control along an arc on the sphere.

Runs `puma-sphere-position` under both contact models (hydroelastic, the default, and the
Kelvin–Voigt law (9)–(10)) and `puma-zsurface-position`, and writes

* `timeseries.csv` (sphere, hydroelastic) and `timeseries_<case>.csv`: t, joint angles,
  velocities, drive torques, tracking errors, tool joint, contact force total/normal/friction;
* plots like Fig. 1.12–1.15: joint angles, velocities, torques, contact forces;
* `summary.json`: the parameters of every case, its metrics, versions and git commit.

The "steady part of the path" is the traverse (first to last knot) with 10 % of its duration
cut at each end, so the metrics exclude the approach and the transients at start and stop.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.claims import Check, ClaimResult
from workbench.diagrams import get_scenario
from workbench.metrics import max_tracking_error, peak_abs, signal_stats, trimmed_window
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.plotting import plot_joint_panels, plot_series
from workbench.scenario_io import scenario_to_dict
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "puma-position"
DESCRIPTION = "1.2.5: position control on the sphere and the zSurface (Fig. 1.12-1.15), claim C1"

#: (case, scenario, overrides) — the first case is the headline one.
CASES = [
    ("sphere_hydroelastic", "puma-sphere-position", {}),
    ("sphere_kelvin_voigt", "puma-sphere-position", {"contact.model": "kelvin_voigt"}),
    ("zsurface_hydroelastic", "puma-zsurface-position", {}),
]
STEADY_TRIM = 0.10
#: C1 ("nearly constant") holds if the normal force stays within this fraction of its mean
#: over the steady part of the arc.
NEARLY_CONSTANT = 0.10
#: --quick keeps the traverse (its speed sets the drives' lag, hence the force) and trims
#: the pauses.
QUICK = {"path.hold_time": 0.2, "path.dwell_time": 0.1}


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """The study's three runs as sweep cases (each scenario checked and planned first)."""
    params = []
    for _, scenario_name, case_overrides in CASES:
        settings = {**(QUICK if quick else {}), **case_overrides, **(overrides or {})}
        get_scenario(scenario_name).check(settings)  # bad input fails here, not in a worker
        params.append({"scenario": scenario_name, "overrides": json.dumps(settings)})
    return StudyCases(simulate_case, CaseList(params, ids=[case for case, _, _ in CASES]))


def simulate_case(params: dict) -> CaseResult:
    """Sweep case: one run of `params["scenario"]` under `params["overrides"]` (JSON); its
    series is every logged signal (`PumaRun.arrays`)."""
    entry = get_scenario(params["scenario"])
    run_, _ = entry.simulate(entry.load(json.loads(params["overrides"])), progress=False)
    return CaseResult({"simulation_wall_time_s": run_.wall_time}, run_.arrays())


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
    """Runs every case and writes the study folder `out_dir` whole (or not at all)."""
    from workbench.diagrams.puma_massage import PumaRun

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
    runs = []
    for (case, scenario_name, _), record in zip(CASES, result.records, strict=True):
        entry = get_scenario(scenario_name)
        scenario = entry.load(json.loads(record.params["overrides"]))
        wall_time = record.metrics["simulation_wall_time_s"]
        runs.append(
            (
                case,
                scenario_name,
                scenario,
                PumaRun.from_arrays(record.series, entry.plan(scenario), wall_time),
            )
        )

    with atomic_directory(out_dir) as tmp:
        summary = {
            "study": NAME,
            "quick": quick,
            "steady_window": f"traverse minus {STEADY_TRIM:.0%} at each end",
            "cases": {},
            "provenance": provenance(),
        }
        for case, scenario_name, scenario, r in runs:
            csv_name = "timeseries.csv" if case == CASES[0][0] else f"timeseries_{case}.csv"
            write_csv(tmp / csv_name, r.columns())
            summary["cases"][case] = {
                "scenario": scenario_name,
                "parameters": scenario_to_dict(scenario),
                "metrics": case_metrics(r, scenario),
                "timeseries": csv_name,
            }
        _plots(tmp, runs)
        write_json(tmp / "summary.json", summary)
    return summary


def case_metrics(r, scenario) -> dict:
    """The metrics of one run (see the module docstring for the window)."""
    steady = trimmed_window(r.plan.traverse_window, STEADY_TRIM)
    normal = signal_stats(r.t, r.contact[:, 4], steady)
    return {
        "steady_window_s": list(steady),
        "normal_force_N": normal,
        "total_force_N": signal_stats(r.t, r.contact[:, 3], steady),
        "friction_force_N": signal_stats(r.t, r.contact[:, 5], steady),
        "linear_law_force_N": scenario.contact.stiffness * scenario.path.depth,
        "max_tracking_error_rad": max_tracking_error(r.q, r.q_desired).tolist(),
        "max_tracking_error_steady_rad": max_tracking_error(
            r.q[(r.t >= steady[0]) & (r.t <= steady[1])],
            r.q_desired[(r.t >= steady[0]) & (r.t <= steady[1])],
        ).tolist(),
        "peak_torque_Nm": peak_abs(r.torque[1:]).tolist(),
        "peak_tool_joint_m": float(peak_abs(r.tool_joint[:, :1])[0]),
        "real_time_factor": float(r.t[-1] / r.wall_time) if r.wall_time > 0 else None,
        "ik_branch": r.plan.branch,
    }


def _plots(folder: Path, cases) -> None:
    case, _, scenario, r = cases[0]
    windows = {"traverse": r.plan.traverse_window}
    label = (
        f"{scenario.path.surface}, {scenario.contact.model}, h = {scenario.path.depth * 1e3:g} mm"
    )
    plot_joint_panels(
        r.t,
        np.degrees(r.q),
        reference=np.degrees(r.q_desired),
        ylabel="φ [deg]",
        title=f"Joint angles (cf. Fig. 1.12) — {label}",
        path=folder / "joint_angles.png",
        windows=windows,
    )
    plot_joint_panels(
        r.t,
        r.v,
        reference=r.v_desired,
        ylabel="φ̇ [rad/s]",
        title=f"Joint velocities (cf. Fig. 1.13) — {label}",
        path=folder / "joint_velocities.png",
        windows=windows,
    )
    plot_joint_panels(
        r.t[1:],
        r.torque[1:],
        ylabel="M [N·m]",
        title=f"Drive torques (cf. Fig. 1.14) — {label}",
        path=folder / "joint_torques.png",
        windows=windows,
    )
    plot_series(
        r.t,
        {
            "total |F|": r.contact[:, 3],
            "normal F_n": r.contact[:, 4],
            "friction |F_t|": r.contact[:, 5],
        },
        ylabel="force [N]",
        panels=True,
        title=f"Contact forces (cf. Fig. 1.15) — {label}",
        path=folder / "contact_forces.png",
        windows=windows,
    )
    plot_series(
        r.t,
        {
            f"{c} ({s.contact.model}, {s.path.surface})": run_.contact[:, 4]
            for c, _, s, run_ in cases
        },
        ylabel="F_n [N]",
        title="Normal force on the tool, every case",
        path=folder / "normal_force_cases.png",
        hlines={
            f"c·h = {scenario.contact.stiffness * scenario.path.depth:g} N": scenario.contact.stiffness
            * scenario.path.depth
        },
    )


def claims(summary: dict) -> list[ClaimResult]:
    """C1 from the sphere cases (the zSurface case is reported in its folder, not judged)."""
    parts, heads, checks = [], [], []
    for case in ("sphere_hydroelastic", "sphere_kelvin_voigt"):
        m = summary["cases"][case]["metrics"]
        f = m["normal_force_N"]
        spread = max(f["max"] - f["mean"], f["mean"] - f["min"]) / f["mean"]
        model = case.split("_", 1)[1]
        parts.append(
            f"{model}: F_n = {f['mean']:.2f} ± {f['std']:.2f} N, range "
            f"{f['min']:.2f}–{f['max']:.2f} N (within ±{spread:.1%} of the mean) vs c·h = "
            f"{m['linear_law_force_N']:.0f} N"
        )
        heads.append(f"{f['mean']:.1f} N ±{spread:.1%} ({model})")
        checks.append(
            Check(
                case=case,
                quantity="F_n spread max(max − mean, mean − min) / mean",
                measured=spread,
                comparison="<=",
                threshold=NEARLY_CONSTANT,
            )
        )
    return [
        ClaimResult(
            claim="C1",
            ours=f"steady-arc F_n {', '.join(heads)}; c·h = {m['linear_law_force_N']:.0f} N",
            criterion=f"'Nearly constant' read as: on the sphere, under each contact model, F_n "
            f"stays within ±{NEARLY_CONSTANT:.0%} of its mean over the steady part of the arc "
            f"(the traverse less {STEADY_TRIM:.0%} at each end).",
            checks=checks,
            detail="; ".join(parts)
            + f" — over the steady part of the arc; 'nearly constant' taken as within "
            f"±{NEARLY_CONSTANT:.0%} of the mean",
            links=[
                f"{NAME}/contact_forces.png",
                f"{NAME}/normal_force_cases.png",
                f"{NAME}/summary.json",
            ],
            note="The force follows the traverse speed: the back-EMF term b2·θ̇ of (8) makes "
            "each joint trail its programme by b2·θ̇/(b1·k1) (≈ 2.5–2.8 ms of lag, up to "
            "2 mrad here), a tenth of a millimetre at the tool against a 2 mm immersion.",
        )
    ]


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=tuple(dict.fromkeys(name for _, name, _ in CASES)),
    run=run,
    claims=claims,
    typical_seconds=(34, 33),
    cases=cases,
)
