"""Study `puma-breathing`: breathing tissue under position and position–force control.

The dissertation motivates force control by the patient's breathing (1.2.7) but never
simulates it. Scenario `puma-sphere-breathing` (the arc of 1.2.5, h = 2 mm, so the position
programme's nominal force c·h equals f_d = 20 N) with the tissue moving along its normal by
a·sin(2πft), swept over amplitude × frequency for both modes on the sweep engine. Metrics:
max and RMS of |f − f_d|/f_d over the traverse, and the share of it spent out of contact.
Writes cases.csv, series/, `error_map.png`, `force_examples.png`, summary.json.

Position–force control runs twice: with ẋ from a velocity sensor on the tool (what a real tool
measures: it cannot see the tissue move, so the law's damping term −m·k_vf·ẋ fights the
breathing and leaves ≈ k_p·k_vf·v_tissue/k_pf of force error), and with an ideal sensor of the
rate into the tissue, which leaves only the breathing's acceleration as a disturbance.
"""

import json
from pathlib import Path

import numpy as np

from workbench.force_metrics import force_tracking
from workbench.outputs import atomic_directory, provenance, write_json
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseResult, Grid, run_sweep

NAME = "puma-breathing"
DESCRIPTION = "breathing tissue (amplitude x frequency): position vs position-force control"
SCENARIO = "puma-sphere-breathing"
#: position control; position–force control with the tool's own velocity sensor (it cannot
#: see the tissue move); and with an ideal sensor of the rate into the tissue.
MODES = ("position", "position_force", "position_force_relative")
AMPLITUDES_MM = (1.0, 2.0, 3.0, 5.0)
FREQUENCIES_HZ = (0.1, 0.25, 0.5)
QUICK_AMPLITUDES_MM = (1.0, 3.0)
QUICK_FREQUENCIES_HZ = (0.25, 0.5)


def case(params: dict) -> CaseResult:
    from workbench.diagrams import get_scenario

    entry = get_scenario(SCENARIO)
    overrides = json.loads(params["overrides"])
    overrides.update(
        {
            "breathing.amplitude": params["amplitude_mm"] * 1e-3,
            "breathing.frequency": params["frequency_hz"],
            "force_control.enabled": params["mode"] != "position",
            "force_control.velocity_sensor": "relative"
            if params["mode"].endswith("relative")
            else "tool",
        }
    )
    scenario = entry.load(overrides)
    run, _ = entry.simulate(scenario, progress=False)
    metrics = force_tracking(
        run.t, run.contact[:, 4], scenario.force_control.desired_force, run.plan.traverse_window
    )
    series = {"t": run.t, "f_normal": run.contact[:, 4], "tool_d": run.tool_joint[:, 0]}
    return CaseResult(metrics=metrics, series=series)


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """The grid of control modes × breathing amplitudes × frequencies, the scenario checked."""
    from workbench.diagrams import get_scenario

    settings = dict(overrides or {})
    get_scenario(SCENARIO).check(settings)  # bad input fails here, not in a worker
    amplitudes = QUICK_AMPLITUDES_MM if quick else AMPLITUDES_MM
    frequencies = QUICK_FREQUENCIES_HZ if quick else FREQUENCIES_HZ
    space = Grid(mode=list(MODES), amplitude_mm=list(amplitudes), frequency_hz=list(frequencies))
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
    from workbench.scenario_io import scenario_to_dict

    spec = cases(quick, overrides)
    scenario = get_scenario(SCENARIO).load(dict(overrides or {}))
    amplitudes = QUICK_AMPLITUDES_MM if quick else AMPLITUDES_MM
    frequencies = QUICK_FREQUENCIES_HZ if quick else FREQUENCIES_HZ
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
        _plots(tmp, result, amplitudes, frequencies, scenario)
        summary = {
            "study": NAME,
            "quick": quick,
            "scenario": SCENARIO,
            "parameters": scenario_to_dict(scenario),
            "swept": {
                "mode": list(MODES),
                "amplitude_mm": list(amplitudes),
                "frequency_hz": list(frequencies),
            },
            "cases": [
                {**{k: v for k, v in r.params.items() if k != "overrides"}, **r.metrics}
                for r in result.records
            ],
            "provenance": provenance(),
        }
        write_json(tmp / "summary.json", summary)
    return summary


def _plots(folder: Path, result, amplitudes, frequencies, scenario) -> None:
    import matplotlib.pyplot as plt

    from workbench.plotting import (
        contrast_text_colour,
        plain_log_ticks,
        save_figure,
        shared_log_norm,
    )

    grids = {}
    for mode in MODES:
        grid = np.full((len(amplitudes), len(frequencies)), np.nan)
        for r in result.records:
            if r.params["mode"] == mode:
                i = amplitudes.index(r.params["amplitude_mm"])
                j = frequencies.index(r.params["frequency_hz"])
                grid[i, j] = 100.0 * r.metrics["max_rel_error"]
        grids[mode] = grid
    # The modes' errors differ by two orders of magnitude (≈ 250 %, 30 %, 2.4 %): one log
    # scale over all panels, so a colour is one error everywhere and 3 % reads as 3 %.
    norm = shared_log_norm(*grids.values())
    fig, axes = plt.subplots(
        1, len(MODES), figsize=(4.6 * len(MODES) + 1.2, 4.2), sharey=True, layout="constrained"
    )
    for ax, mode in zip(axes, MODES):
        grid = grids[mode]
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", norm=norm)
        for i in range(len(amplitudes)):
            for j in range(len(frequencies)):
                ax.text(
                    j,
                    i,
                    f"{grid[i, j]:.0f} %" if grid[i, j] >= 10 else f"{grid[i, j]:.2g} %",
                    ha="center",
                    va="center",
                    color=contrast_text_colour(image.cmap(norm(grid[i, j]))),
                    fontsize=9,
                )
        ax.set_xticks(range(len(frequencies)), [f"{f:g}" for f in frequencies])
        ax.set_yticks(range(len(amplitudes)), [f"{a:g}" for a in amplitudes])
        ax.set_xlabel("breathing frequency [Hz]")
        label = {
            "position": "position control",
            "position_force": "position–force, tool sensor",
            "position_force_relative": "position–force, relative sensor",
        }[mode]
        ax.set_title(label, fontsize=10)
    axes[0].set_ylabel("breathing amplitude [mm]")
    bar = fig.colorbar(image, ax=list(axes), label="max |f − f_d|/f_d [%] (log scale)")
    plain_log_ticks(bar.ax, x=False)
    fig.suptitle("Largest force error over the traverse, breathing tissue", fontsize=11)
    save_figure(fig, folder / "error_map.png")

    a, f = max(amplitudes), frequencies[len(frequencies) // 2]
    fig, ax = plt.subplots(figsize=(10, 3.8))
    for r in result.records:
        if r.params["amplitude_mm"] == a and r.params["frequency_hz"] == f:
            ax.plot(r.series["t"], r.series["f_normal"], label=r.params["mode"].replace("_", "–"))
    ax.axhline(
        scenario.force_control.desired_force,
        color="k",
        ls=":",
        label=f"f_d = {scenario.force_control.desired_force:g} N",
    )
    ax.set_title(f"Normal force with breathing {a:g} mm at {f:g} Hz", fontsize=10)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("F_n [N]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, folder / "force_examples.png")


def claims(summary: dict) -> list:
    return []


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
    typical_seconds=(124, 14),
    cases=cases,
)
