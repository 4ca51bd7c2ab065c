"""Study `mango-sweep`: the pneumatic carry's tracking and grasp forces against the move's
duration, the supply pressure and the stroke controller's gain (chapter 2, beyond the text).

Scenario `mango-carry` (pneumatic drive, box on the table), on the sweep engine: a grid of
path.duration (2–8 s) × drive.pneumatic.air.supply_pressure_gauge × a gain scale applied to
the stroke controller's k_p and k_d (k_ff and k_f kept). Per case (one row of `cases.csv`):
the box's largest position and yaw errors during the move, the largest |f| of any grasp in
the plane and along Ox, the air used (normal litres) and the real-time factor.

What to expect: with the integral action off, the stroke controller's proportional force
feedback leaves a stroke error e ≈ k_f·F/k_p against a load F (seal friction, 20 N, plus the
box's friction reflected to the rod), falling as 1/(gain scale); the scenarios' integral
action and seal-friction feedforward remove most of it, so what is left is dynamic and
depends on the duration; the supply pressure changes the valve's flow gain.

Writes `cases.csv`, `series/`, `tracking_vs_gain.png`, `force_vs_duration.png`,
`summary.json`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.claims import ClaimResult
from workbench.diagrams import get_scenario
from workbench.outputs import atomic_directory, provenance, write_json
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseResult, Grid, run_sweep

NAME = "mango-sweep"
DESCRIPTION = "2.3 beyond the text: pneumatic carry vs duration, supply pressure, gain"
SCENARIO = "mango-carry"
DURATIONS = (2.0, 3.5, 5.0, 8.0)  # [s]
SUPPLY_GAUGE = (4.0e5, 6.0e5, 8.0e5)  # [Pa gauge]
GAIN_SCALES = (0.5, 1.0, 2.0, 4.0)  # × (k_p, k_d) of StrokeControllerGains
QUICK_DURATIONS = (2.0, 3.0)
QUICK_SUPPLY_GAUGE = (6.0e5,)
QUICK_GAIN_SCALES = (1.0, 2.0)
# The 2 s moves want a finer plant step than the 5 s carry's 4 ms: on a 2 s move the 4 ms
# step puts the peak grasp forces 0.039 N and the box's error 0.08 mm off a 0.25 ms step's,
# 2 ms 0.023 N and 0.04 mm (benchmarks/bench_mango_time_step.py). Two 1 ms flow steps, the
# controller at 1 kHz, as in the scenario.
FIXED = {
    "settle_time": 0.2,
    "drive.kind": "pneumatic",
    "plant.time_step": 0.002,
    "drive.substeps": 2,
    "log_period": 0.01,
}


def case(params: dict) -> CaseResult:
    """One carry; module-level so sweep workers can import it."""
    from workbench.mango_metrics import normal_litres, pose_tracking_error
    from workbench.pneumatic_params import StrokeControllerGains

    overrides = json.loads(params["overrides"])
    scale = float(params["gain_scale"])
    base = StrokeControllerGains(**{k: v for k, v in _gain_overrides(overrides).items()})
    overrides.update(
        {
            "path.duration": float(params["duration"]),
            "drive.pneumatic.air.supply_pressure_gauge": float(params["supply_gauge"]),
            "drive.stroke_gains.k_p": base.k_p * scale,
            "drive.stroke_gains.k_d": base.k_d * scale,
        }
    )
    entry = get_scenario(SCENARIO)
    scenario = entry.load(overrides)
    run, _ = entry.simulate(scenario, progress=False)
    moving = (run.t >= scenario.path.start_time) & (run.t <= scenario.move_end)
    tracking = pose_tracking_error(run.box_pose[moving], run.box_pose_planned[moving])
    f = run.grasp_forces[:, 1:]
    metrics = {
        "max_position_error_mm": tracking["max_position_error_m"] * 1e3,
        "max_yaw_error_deg": float(np.degrees(tracking["max_yaw_error_rad"])),
        "peak_planar_force_N": float(np.hypot(f[..., 0], f[..., 1]).max()),
        "peak_ox_force_N": float(np.abs(f[..., 0]).max()),
        "max_stroke_error_mm": float(np.abs(run.strokes - run.strokes_planned).max() * 1e3),
        "air_normal_litres": float(normal_litres(run.air_mass_supplied[:, -1].sum())),
        "real_time_factor": float(run.t[-1] / run.wall_time),
    }
    series = {
        "t": run.t,
        "box_error_x": run.box_error[:, 0],
        "box_error_y": run.box_error[:, 1],
        "box_error_yaw": run.box_error[:, 3],
        "fx_1": run.grasp_forces[0, :, 0],
        "fx_2": run.grasp_forces[1, :, 0],
    }
    return CaseResult(metrics=metrics, series=series)


def _gain_overrides(overrides: dict) -> dict:
    prefix = "drive.stroke_gains."
    return {k[len(prefix) :]: v for k, v in overrides.items() if k.startswith(prefix)}


def _grid(quick: bool) -> dict[str, list]:
    return {
        "duration": list(QUICK_DURATIONS if quick else DURATIONS),
        "supply_gauge": list(QUICK_SUPPLY_GAUGE if quick else SUPPLY_GAUGE),
        "gain_scale": list(QUICK_GAIN_SCALES if quick else GAIN_SCALES),
    }


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """The grid of move durations × supply pressures × gain scales, the scenario checked."""
    settings = {**FIXED, **(overrides or {})}
    get_scenario(SCENARIO).check(settings)  # bad input fails here, not in a worker
    return StudyCases(case, Grid(_grid(quick)), {"overrides": json.dumps(settings)})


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
    from workbench.scenario_io import scenario_to_dict

    spec = cases(quick, overrides)
    scenario = get_scenario(SCENARIO).load(json.loads(spec.fixed["overrides"]))
    grid = _grid(quick)
    with atomic_directory(out_dir) as tmp:
        result = run_sweep(
            spec.fn,
            spec.space,
            tmp,
            executor=executor,
            workers=workers,
            dask=dask,
            fixed=spec.fixed,
            progress=progress,
            label=NAME,
        )
        result.raise_if_failed(NAME)
        rows = [
            {**{k: v for k, v in r.params.items() if k != "overrides"}, **r.metrics, "id": r.id}
            for r in result.records
        ]
        summary = {
            "study": NAME,
            "quick": quick,
            "scenario": SCENARIO,
            "parameters": scenario_to_dict(scenario),
            "grid": grid,
            "cases": rows,
            "provenance": provenance(),
        }
        _plots(tmp, rows)
        write_json(tmp / "summary.json", summary)
    return summary


def _plots(folder: Path, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.plotting import factor_styles, figure_legend, plain_log_ticks, save_figure

    durations = sorted({r["duration"] for r in rows})
    supplies = sorted({r["supply_gauge"] for r in rows})
    scales = sorted({r["gain_scale"] for r in rows})
    # Up to 4 × 3 series: the duration (or gain) by colour, the supply pressure by marker and
    # line style; open markers, as the supply pressures' points nearly coincide. Supply in
    # the outer loop: the legend's columns are then the supply pressures.
    styles = factor_styles(len(durations), len(supplies))
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), layout="constrained")
    for j, p in enumerate(supplies):
        for i, d in enumerate(durations):
            sel = sorted(
                (r for r in rows if r["duration"] == d and r["supply_gauge"] == p),
                key=lambda r: r["gain_scale"],
            )
            label = f"T = {d:g} s, p_s = {p / 1e5:g} bar"
            for ax, key in zip(axes, ("max_position_error_mm", "max_yaw_error_deg")):
                ax.plot(
                    [r["gain_scale"] for r in sel],
                    [r[key] for r in sel],
                    label=label,
                    **styles[i][j],
                )
    axes[0].set_ylabel("max box position error [mm]")
    axes[1].set_ylabel("max box yaw error [deg]")
    axes[0].set_title("a) box position", fontsize=10)
    axes[1].set_title("b) box yaw", fontsize=10)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("stroke controller gain scale (× k_p, k_d) [-]")
        ax.grid(alpha=0.3, which="both")
        plain_log_ticks(ax)
        ax.set_xticks(scales)
    figure_legend(fig, axes, ncols=len(supplies))
    fig.suptitle("Pneumatic carry: tracking against the controller gain", fontsize=10)
    save_figure(fig, folder / "tracking_vs_gain.png")

    styles = factor_styles(len(scales), len(supplies), cmap="viridis" if len(scales) > 4 else None)
    fig, ax = plt.subplots(figsize=(7.5, 5), layout="constrained")
    for j, p in enumerate(supplies):
        for i, g in enumerate(scales):
            sel = sorted(
                (r for r in rows if r["gain_scale"] == g and r["supply_gauge"] == p),
                key=lambda r: r["duration"],
            )
            ax.plot(
                [r["duration"] for r in sel],
                [r["peak_planar_force_N"] for r in sel],
                label=f"gain × {g:g}, p_s = {p / 1e5:g} bar",
                **styles[i][j],
            )
    ax.set_xlabel("move duration T [s]")
    ax.set_ylabel("peak planar grasp force [N]")
    ax.set_title("Pneumatic carry: peak grasp force against the move's duration", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncols=len(supplies) if len(rows) > 8 else 1)
    save_figure(fig, folder / "force_vs_duration.png")


def claims(summary: dict) -> list[ClaimResult]:
    """Backs no claim of the text (the text does not model the drive)."""
    del summary
    return []


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=2,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
    typical_seconds=(20, 2),
    cases=cases,
)
