"""Study `puma-force`: experiment 1.2.9 — the same path under position and position–force control.

Scenario `puma-sphere-force` (7 knots over a π arc, h = 5 mm, straight segments, f_d = 20 N)
run under position control alone (tool joint locked) and under position–force control
(law (14) on the tool joint), for both contact models, on the sweep engine. Writes

* `cases.csv` (a row per case: mode, contact model, metrics) and `series/<case>.csv`;
* `force.png` — normal force vs time for both modes with the f_d line (cf. Fig. 1.21);
* `tool_joint.png` — the tool joint's position and velocity (cf. Fig. 1.18–1.19);
* `summary.json` — parameters, metrics, versions.

The force error is |f − f_d|/f_d over the traverse: from leaving the first knot to reaching
the last one (the approach and the dwell on the first knot, where force control takes over,
are excluded).
"""

import json
from pathlib import Path

import numpy as np

from workbench.claims import Check, ClaimResult
from workbench.force_metrics import force_tracking
from workbench.outputs import atomic_directory, provenance, write_json
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseResult, Grid, run_sweep

NAME = "puma-force"
DESCRIPTION = (
    "1.2.9: position vs position-force control, 7 knots, h = 5 mm (Fig. 1.18-1.21), claim C2"
)
SCENARIO = "puma-sphere-force"
MODES = ("position", "position_force")
MODELS = ("kelvin_voigt", "hydroelastic")
#: C2's numbers: ≈ 3·f_d error under position control, ≤ 5 % under position–force control.
POSITION_ERROR_CLAIM = 3.0
FORCE_ERROR_CLAIM = 0.05
#: "≈ 3×" read as within this fraction of POSITION_ERROR_CLAIM.
POSITION_ERROR_TOLERANCE = 0.25
#: C2 is judged on the text's linear law (9); the hydroelastic cases are only reported.
JUDGED_MODEL = "kelvin_voigt"
#: --quick keeps the traverse (its speed sets the force error) and drops the slow
#: hydroelastic cases.
QUICK = {"path.hold_time": 0.1}
QUICK_MODELS = ("kelvin_voigt",)


def case(params: dict) -> CaseResult:
    """One run of the scenario; module-level so sweep workers can import it."""
    from workbench.diagrams import get_scenario

    entry = get_scenario(SCENARIO)
    overrides = json.loads(params["overrides"])
    overrides["contact.model"] = params["contact_model"]
    overrides["force_control.enabled"] = params["mode"] == "position_force"
    scenario = entry.load(overrides)
    run, _ = entry.simulate(scenario, progress=False)
    window = run.plan.traverse_window
    f_d = scenario.force_control.desired_force
    in_window = (run.t >= window[0]) & (run.t <= window[1])
    metrics = {
        **force_tracking(run.t, run.contact[:, 4], f_d, window),
        "tool_stroke_range_mm": float(np.ptp(run.tool_joint[in_window, 0]) * 1e3),
        "switch_time_s": run.switch_time if run.switch_time is not None else -1.0,
        "real_time_factor": float(run.t[-1] / run.wall_time),
        "window_start_s": window[0],
        "window_end_s": window[1],
        "desired_force_N": f_d,
    }
    series = {
        "t": run.t,
        "f_normal": run.contact[:, 4],
        "tool_d": run.tool_joint[:, 0],
        "tool_d_dot": run.tool_joint[:, 1],
        "tool_force": run.tool_force,
        "mode": run.mode,
    }
    return CaseResult(metrics=metrics, series=series)


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """A case per (mode, contact model), the scenario checked first."""
    from workbench.diagrams import get_scenario

    settings = {**(QUICK if quick else {}), **(overrides or {})}
    get_scenario(SCENARIO).check(settings)  # bad input fails here, not in a worker
    models = QUICK_MODELS if quick else MODELS
    space = Grid(mode=list(MODES), contact_model=list(models))
    return StudyCases(case, space, {"overrides": json.dumps(settings)})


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
    from workbench.diagrams import get_scenario

    spec = cases(quick, overrides)
    models = QUICK_MODELS if quick else MODELS
    scenario = get_scenario(SCENARIO).load(json.loads(spec.fixed["overrides"]))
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
        records = {f"{r.params['mode']}/{r.params['contact_model']}": r for r in result.records}
        _plots(tmp, records, scenario, models)
        from workbench.scenario_io import scenario_to_dict

        summary = {
            "study": NAME,
            "quick": quick,
            "scenario": SCENARIO,
            "parameters": scenario_to_dict(scenario),
            "error_window": "traverse: leaving the first knot to reaching the last",
            "cases": {key: r.metrics for key, r in records.items()},
            "provenance": provenance(),
        }
        write_json(tmp / "summary.json", summary)
    return summary


def _plots(folder: Path, records: dict, scenario, models) -> None:
    import matplotlib.pyplot as plt

    from workbench.plotting import save_figure

    f_d = scenario.force_control.desired_force
    fig, axes = plt.subplots(
        len(models), 1, figsize=(10, 3.2 * len(models) + 0.5), sharex=True, squeeze=False
    )
    axes = axes[:, 0]
    for ax, model in zip(axes, models):
        for mode in MODES:
            s = records[f"{mode}/{model}"].series
            ax.plot(s["t"], s["f_normal"], label=mode.replace("_", "–") + " control")
        ax.axhline(f_d, color="k", ls=":", label=f"f_d = {f_d:g} N")
        m = records[f"position/{model}"].metrics
        ax.axvspan(
            m["window_start_s"],
            m["window_end_s"],
            color="tab:green",
            alpha=0.08,
            label="error window",
        )
        ax.set_title(
            f"{model}: normal force, {scenario.path.knots} knots, "
            f"h = {scenario.path.depth * 1e3:g} mm (cf. Fig. 1.21)",
            fontsize=10,
        )
        ax.set_ylabel("F_n [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    save_figure(fig, folder / "force.png")

    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for model in models:
        s = records[f"position_force/{model}"].series
        axes[0].plot(s["t"], s["tool_d"] * 1e3, label=model)
        axes[1].plot(s["t"], s["tool_d_dot"] * 1e3, label=model)
    axes[0].set_ylabel("tool joint d [mm]")
    axes[1].set_ylabel("ḋ [mm/s]")
    fig.suptitle("Tool (7th) joint under position–force control (cf. Fig. 1.18–1.19)", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].set_xlabel("t [s]")
    save_figure(fig, folder / "tool_joint.png")


def claims(summary: dict) -> list[ClaimResult]:
    cases = summary["cases"]
    parts, heads = [], []
    for model in [m for m in MODELS if f"position/{m}" in cases]:
        p, f = cases[f"position/{model}"], cases[f"position_force/{model}"]
        parts.append(
            f"{model}: position control max |f − f_d| = {p['max_rel_error']:.2f}·f_d "
            f"(peak {p['peak_normal_force_N']:.0f} N), position–force control max "
            f"{f['max_rel_error']:.1%}, RMS {f['rms_rel_error']:.1%} of f_d"
        )
        heads.append(f"{model} {p['max_rel_error']:.2f}, {f['max_rel_error']:.1%}")
    quantity = "max |f − f_d| / f_d over the traverse"
    band = POSITION_ERROR_TOLERANCE * POSITION_ERROR_CLAIM
    checks = [
        Check(
            case=f"position/{JUDGED_MODEL}",
            quantity=quantity,
            measured=cases[f"position/{JUDGED_MODEL}"]["max_rel_error"],
            comparison="in",
            threshold=(POSITION_ERROR_CLAIM - band, POSITION_ERROR_CLAIM + band),
        ),
        Check(
            case=f"position_force/{JUDGED_MODEL}",
            quantity=quantity,
            measured=cases[f"position_force/{JUDGED_MODEL}"]["max_rel_error"],
            comparison="<=",
            threshold=FORCE_ERROR_CLAIM,
        ),
    ]
    return [
        ClaimResult(
            claim="C2",
            ours="max |f − f_d|/f_d, position vs position–force control: " + "; ".join(heads),
            criterion=f"Judged on the Kelvin–Voigt law (9), the text's: under position control "
            f"max |f − f_d|/f_d within ±{POSITION_ERROR_TOLERANCE:.0%} of "
            f"{POSITION_ERROR_CLAIM:g} ('≈ 3×'), under position–force control ≤ "
            f"{FORCE_ERROR_CLAIM:.0%}; the hydroelastic cases are reported, not judged.",
            checks=checks,
            detail="; ".join(parts) + " — over the traverse",
            links=[f"{NAME}/force.png", f"{NAME}/tool_joint.png", f"{NAME}/summary.json"],
            note="Judged on the Kelvin–Voigt law (9), the text's: '≈ 3×' read as within ±25 %. "
            "Under position control the straight chords dip x1 = 2(R − h)·sin²(π/24) ≈ 4.0 mm "
            "deeper than the 5 mm knots, so the linear law gives c·(h + x1) ≈ 90 N at "
            "mid-chord; the hydroelastic force grows ≈ quadratically with depth and errs more.",
        )
    ]


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
    typical_seconds=(62, 3),
    cases=cases,
)
