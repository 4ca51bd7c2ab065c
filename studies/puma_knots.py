"""Study `puma-knots`: knot count vs force error under position control, formula (7), claim C3.

The arc of experiment 1.2.9 (central angle π on the sphere R = 0.12 m, knots immersed
h = 5 mm, straight segments; `puma-sphere-position`'s tilt and azimuth) is split into n equal
segments (n + 1 knots), and the tool follows the polyline under the position control of 1.2.5.
Between knots the chord lies deeper than the knots by x1 = (R − h)(1 − cos(φ/(2n))), so the
normal force rises above c·h by e_f = c·x1 (formula (7), linear law (9)).

Sweep: n = 3…12 (`SEGMENTS`). n = 1 is impossible (the chord across a π arc passes through
the sphere's centre, where the tool's normal is undefined); n = 2 plans, but its chord runs
38.7 mm deep, past the tool sphere's 30 mm radius, where the tool's cylinder (no collision
geometry) would be inside the tissue. The ratios of (7) are therefore taken against n₀ = 3:
m(n)/m(n₀) = sin²(π/(4n))/sin²(π/12). Cases (`GROUPS`):

* Kelvin–Voigt (law (9) exactly), friction f = 0.25 (the text's);
* Kelvin–Voigt, f = 0: Drake's SAP adds a normal force c·(δt + τ)·f·|v_t| to a sliding point
  contact (its convex approximation of friction; measured here within ±5 %), ≈ 6 N at the
  traverse's peak speed, which law (9)–(10) does not have; f = 0 shows the normal law alone;
* hydroelastic, f = 0.25, calibrated at h (F(h) = c·h): its force is ≈ quadratic in depth, so
  (7) predicts e_f = F(h + x1) − F(h) (Drake's static force of the same meshes,
  `static_normal_force`), not c·x1, and the ratio is not m.

Metrics per case (`workbench.knot_error` holds the formulas): over the traverse, the peak and
arc-length mean of F_n − c·h; the force at each interior knot (mean of its one-sided limits)
and the peak less the force at the knots bounding its segment; the predictions c·x1 (exact)
and 2R·sin²(φ/4n)·c (the text's, with the surface's R), the mean-sag prediction; the
deviations. Outputs: cases.csv and series/ (the sweep), knot_sweep.csv (one row per case with
the study's comparison), error_vs_segments.png, ratio_vs_m.png, normal_force.png, summary.json.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from workbench.claims import ClaimResult
from workbench.diagrams import get_scenario
from workbench.knot_error import (
    chord_mean_sag,
    knot_passage_times,
    knot_sag,
    knot_value,
    path_mean,
    reduction_factor,
    relative_deviation,
    small_angle_reduction,
    text_sag,
)
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.planning.surface_paths import make_surface
from workbench.scenario_io import scenario_to_dict
from workbench.studies.study import Study
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "puma-knots"
DESCRIPTION = "(7): knot count vs force error on the sphere under position control, claim C3"

SCENARIO = "puma-sphere-position"
ARC_ANGLE = math.pi
DEPTH = 0.005
SEGMENTS = list(range(3, 13))
QUICK_SEGMENTS = [3, 6, 12]
#: (group id, contact model, friction f); the first group is the headline (the text's values).
GROUPS = [
    ("kv", "kelvin_voigt", 0.25),
    ("kv_frictionless", "kelvin_voigt", 0.0),
    ("hydro", "hydroelastic", 0.25),
]
QUICK_GROUPS = ["kv", "kv_frictionless"]
#: The traverse keeps the scenario's 3 s (its speed sets the drives' lag and SAP's friction
#: term); the pauses only need to settle the force. Kelvin–Voigt is logged every step.
BASE_OVERRIDES = {
    "path.arc_angle": ARC_ANGLE,
    "path.depth": DEPTH,
    "path.interpolation": "segments",
    "path.dwell_time": 0.1,
    "path.hold_time": 0.1,
    "contact.operating_depth": DEPTH,
}
LOG_PERIOD = {"kelvin_voigt": 0.001, "hydroelastic": 0.002}
#: One-sided knot-force fits skip this long after/before a knot (the arm rounds the corner
#: over ≈ 10 ms) and fit this long a window [s].
KNOT_GAP, KNOT_WIDTH = 0.015, 0.030
#: C3 holds if every case of the headline group is within this of (7) — the peak error over
#: the knot force against c·x1, and its ratio to n₀ against m(n)/m(n₀) — and so is every
#: frictionless Kelvin–Voigt case's peak F_n − c·h against c·x1 (no knot reference needed).
TOLERANCE = 0.10


def case_overrides(n: int, model: str, friction: float) -> dict:
    """The scenario overrides of one case (n segments = n + 1 knots)."""
    return {
        **BASE_OVERRIDES,
        "path.knots": int(n) + 1,
        "contact.model": model,
        "contact.friction": float(friction),
        "log_period": LOG_PERIOD[model],
    }


def simulate_case(params: dict) -> CaseResult:
    """Sweep case: one traverse with n = params["n"] segments; metrics and the force series."""
    extra = dict(params.get("overrides") or [])
    entry = get_scenario(SCENARIO)
    scenario = entry.load(
        {**case_overrides(params["n"], params["model"], params["friction"]), **extra}
    )
    run, _ = entry.simulate(scenario, progress=False)
    metrics = case_metrics(run, scenario)
    series = {"t": run.t, "f_normal": run.contact[:, 4], "f_friction": run.contact[:, 5]}
    return CaseResult(metrics, series)


def case_metrics(run, scenario) -> dict:
    """Force-error metrics of one run against (7); see the module docstring."""
    path, contact = scenario.path, scenario.contact
    n = path.knots - 1
    R = make_surface(path.surface).radius
    c, h = contact.stiffness, path.depth
    window = run.plan.traverse_window
    t, F = run.t, run.contact[:, 4]
    inside = (t >= window[0]) & (t <= window[1])
    knot_times = knot_passage_times(run.plan.knots, window)
    knot_forces = np.array(
        [knot_value(t, F, tk, gap=KNOT_GAP, width=KNOT_WIDTH) for tk in knot_times[1:-1]]
    )
    i_peak = int(np.flatnonzero(inside)[np.argmax(F[inside])])
    t_peak, F_peak = float(t[i_peak]), float(F[i_peak])
    segment = int(np.clip(np.searchsorted(knot_times, t_peak) - 1, 0, n - 1))
    # Interior knots bounding the peak's segment (a traverse end is at rest, not a corner).
    bounding = [knot_forces[k - 1] for k in (segment, segment + 1) if 1 <= k <= n - 1]
    F_knots = float(np.mean(bounding))

    plan = run.plan
    speed_plan = np.linalg.norm(np.gradient(plan.p_WTip, plan.times, axis=0), axis=1)
    speed = np.interp(t, plan.times, speed_plan)
    x1 = knot_sag(R, h, path.arc_angle, n)
    x1_text = text_sag(R, path.arc_angle, n)
    mean_sag = chord_mean_sag(R - h, path.arc_angle / n)
    if contact.model == "kelvin_voigt":
        predicted = c * x1
        predicted_mean = c * mean_sag
        tau = contact.damping / contact.stiffness
        glide = c * (scenario.time_step + tau) * contact.friction * float(speed[i_peak])
    else:
        predicted, predicted_mean = _hydroelastic_prediction(scenario, x1, mean_sag)
        glide = None
    peak_error = F_peak - c * h
    peak_over_knots = F_peak - F_knots
    mean_error = path_mean(t, F - c * h, speed, window)
    dwell = run.plan.phases["dwell"]
    at_rest = (t >= dwell[0] + 0.5 * (dwell[1] - dwell[0])) & (t <= dwell[1])
    return {
        "segments": n,
        "knots": n + 1,
        "nominal_force_N": c * h,
        "dwell_force_N": float(np.mean(F[at_rest])),
        "segment_angle_rad": path.arc_angle / n,
        "x1_exact_m": x1,
        "x1_text_m": x1_text,
        "predicted_error_N": predicted,
        "predicted_error_linear_N": c * x1,
        "predicted_error_text_N": c * x1_text,
        "predicted_mean_error_N": predicted_mean,
        "peak_force_N": F_peak,
        "peak_time_s": t_peak,
        "peak_segment": segment + 1,
        "peak_error_N": peak_error,
        "knot_force_mean_N": float(np.mean(knot_forces)),
        "knot_force_min_N": float(np.min(knot_forces)),
        "knot_force_max_N": float(np.max(knot_forces)),
        "knot_force_at_peak_N": F_knots,
        "peak_error_over_knots_N": peak_over_knots,
        "mean_error_N": mean_error,
        "deviation_peak": relative_deviation(peak_error, predicted),
        "deviation_peak_over_knots": relative_deviation(peak_over_knots, predicted),
        "deviation_mean": relative_deviation(mean_error, predicted_mean),
        "sap_friction_normal_N": glide,
        "speed_at_peak_m_s": float(speed[i_peak]),
        "max_tracking_error_rad": float(np.max(np.abs(run.q - run.q_desired)[inside])),
        "real_time_factor": float(t[-1] / run.wall_time) if run.wall_time > 0 else None,
    }


def _hydroelastic_prediction(scenario, x1: float, mean_sag: float) -> tuple[float, float]:
    """(7) for the hydroelastic force law F(δ): F(h + x1) − F(h), and the mean-sag analogue,
    from Drake's static force of the same meshes (friction-free)."""
    from workbench.contact.calibration import static_normal_force

    surface = make_surface(scenario.path.surface)
    h = scenario.path.depth
    F_h = static_normal_force(surface, scenario.contact, h)
    return (
        static_normal_force(surface, scenario.contact, h + x1) - F_h,
        static_normal_force(surface, scenario.contact, h + mean_sag) - F_h,
    )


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
    """Runs the sweep and writes the study folder `out_dir` whole (or not at all)."""
    segments = QUICK_SEGMENTS if quick else SEGMENTS
    groups = [g for g in GROUPS if not quick or g[0] in QUICK_GROUPS]
    cases, ids = [], []
    for group, model, friction in groups:
        for n in segments:
            cases.append({"group": group, "n": n, "model": model, "friction": friction})
            ids.append(f"{group}_n{n:02d}")
    fixed = {"overrides": [[k, v] for k, v in (overrides or {}).items()]}
    # Bad input fails here, before any worker starts: the coarsest case of each group.
    for _, model, friction in groups:
        get_scenario(SCENARIO).check(
            {**case_overrides(segments[0], model, friction), **(overrides or {})}
        )
    with atomic_directory(out_dir) as tmp:
        result = run_sweep(
            simulate_case,
            CaseList(cases, ids=ids),
            tmp,
            executor=executor,
            workers=workers,
            dask=dask,
            fixed=fixed,
            progress=progress,
            label=NAME,
            keep_series=True,
        )
        failed = result.failed()
        if failed:
            raise RuntimeError(
                f"{NAME}: {result.summary()}; first: {failed[0].id}: "
                f"{failed[0].error} (see errors.txt)"
            )
        table = compare(result, segments, groups)
        write_csv(tmp / "knot_sweep.csv", _table_columns(table))
        _plots(tmp, result, table, groups)
        entry = get_scenario(SCENARIO)
        summary = {
            "study": NAME,
            "quick": quick,
            "scenario": SCENARIO,
            "arc_angle_rad": ARC_ANGLE,
            "depth_m": DEPTH,
            "segments": segments,
            "reference_segments": segments[0],
            "groups": {g: {"model": m, "friction": f} for g, m, f in groups},
            "knot_force_fit_s": {"gap": KNOT_GAP, "width": KNOT_WIDTH},
            "tolerance": TOLERANCE,
            "parameters": {
                g: scenario_to_dict(
                    entry.load({**case_overrides(segments[0], m, f), **(overrides or {})})
                )
                for g, m, f in groups
            },
            "cases": table,
            "metrics": aggregate(table, groups),
            "provenance": provenance(),
        }
        write_json(tmp / "summary.json", summary)
    return summary


def compare(result, segments: list[int], groups) -> dict:
    """Per group, per n: the case metrics plus the ratios to n₀ = segments[0] against (7)."""
    by_id = {r.id: r.metrics for r in result}
    n0 = segments[0]
    table: dict[str, dict] = {}
    for group, _, _ in groups:
        rows = {n: dict(by_id[f"{group}_n{n:02d}"]) for n in segments}
        ref = rows[n0]
        for n, row in rows.items():
            row["m_ratio"] = reduction_factor(ARC_ANGLE, n, n0)
            row["m_small_angle"] = small_angle_reduction(n, n0)
            row["m_text_vs_two_knots"] = reduction_factor(ARC_ANGLE, n, 1)
            row["predicted_ratio"] = row["predicted_error_N"] / ref["predicted_error_N"]
            for key in ("peak_error_N", "peak_error_over_knots_N", "mean_error_N"):
                row[key.replace("_N", "_ratio")] = row[key] / ref[key]
            row["deviation_ratio_over_knots_vs_m"] = relative_deviation(
                row["peak_error_over_knots_ratio"], row["m_ratio"]
            )
            row["deviation_ratio_peak_vs_m"] = relative_deviation(
                row["peak_error_ratio"], row["m_ratio"]
            )
            row["deviation_ratio_over_knots_vs_prediction"] = relative_deviation(
                row["peak_error_over_knots_ratio"], row["predicted_ratio"]
            )
        table[group] = {str(n): row for n, row in rows.items()}
    return table


def aggregate(table: dict, groups) -> dict:
    """Largest |deviations| per group."""
    out = {}
    for group, _, _ in groups:
        rows = list(table[group].values())

        def worst(key, rows=rows):
            values = [r[key] for r in rows]
            i = int(np.argmax(np.abs(values)))
            return {"value": float(values[i]), "segments": int(rows[i]["segments"])}

        out[group] = {
            key: worst(key)
            for key in (
                "deviation_peak",
                "deviation_peak_over_knots",
                "deviation_mean",
                "deviation_ratio_over_knots_vs_m",
                "deviation_ratio_peak_vs_m",
                "deviation_ratio_over_knots_vs_prediction",
            )
        }
    return out


def _table_columns(table: dict) -> dict[str, np.ndarray]:
    keys = [
        "segments",
        "predicted_error_N",
        "predicted_error_text_N",
        "peak_error_N",
        "peak_error_over_knots_N",
        "knot_force_mean_N",
        "mean_error_N",
        "predicted_mean_error_N",
        "m_ratio",
        "predicted_ratio",
        "peak_error_ratio",
        "peak_error_over_knots_ratio",
        "deviation_peak",
        "deviation_peak_over_knots",
        "deviation_ratio_over_knots_vs_m",
    ]
    rows = [(g, r) for g, group in table.items() for r in group.values()]
    groups = sorted(table)
    cols = {"group": np.array([groups.index(g) for g, _ in rows], dtype=float)}
    for k in keys:
        cols[k] = np.array([r[k] if r[k] is not None else np.nan for _, r in rows], dtype=float)
    return cols


def _group_label(group: str, groups) -> str:
    model, friction = next((m, f) for g, m, f in groups if g == group)
    return f"{model.replace('_', '–')}, f = {friction:g}"


def _plots(folder: Path, result, table: dict, groups) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    for k, (group, _, _) in enumerate(groups):
        rows = list(table[group].values())
        n = [r["segments"] for r in rows]
        color = f"C{k}"
        ax.plot(
            n,
            [r["peak_error_N"] for r in rows],
            "o",
            color=color,
            mfc="none",
            label=f"simulated peak F_n − c·h ({_group_label(group, groups)})",
        )
        ax.plot(
            n,
            [r["peak_error_over_knots_N"] for r in rows],
            "s",
            color=color,
            ms=4,
            label=f"simulated peak − knot force ({_group_label(group, groups)})",
        )
        if group == "hydro":
            ax.plot(
                n,
                [r["predicted_error_N"] for r in rows],
                "-",
                color=color,
                label="(7) with the hydroelastic F(δ): F(h + x1) − F(h)",
            )
    first = list(table[groups[0][0]].values())
    n = [r["segments"] for r in first]
    ax.plot(
        n,
        [r["predicted_error_linear_N"] for r in first],
        "k-",
        label="(7): c·x1, x1 = (R − h)(1 − cos(φ/2n))",
    )
    ax.plot(
        n,
        [r["predicted_error_text_N"] for r in first],
        "k:",
        label="(7) as printed: c·2R·sin²(φ/4n)",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(n, [str(v) for v in n])
    ax.set_xlabel("segments n (knots = n + 1)")
    ax.set_ylabel("normal-force error [N]")
    ax.set_title(
        f"Force error vs knot count, arc {math.degrees(ARC_ANGLE):g}°, "
        f"h = {DEPTH * 1e3:g} mm, straight segments"
    )
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "error_vs_segments.png", dpi=110)
    plt.close(fig)

    n0 = first[0]["segments"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for k, (group, _, _) in enumerate(groups):
        rows = list(table[group].values())
        ax.plot(
            [r["segments"] for r in rows],
            [r["peak_error_over_knots_ratio"] for r in rows],
            "s",
            color=f"C{k}",
            label=f"simulated, peak − knot force ({_group_label(group, groups)})",
        )
        ax.plot(
            [r["segments"] for r in rows],
            [r["peak_error_ratio"] for r in rows],
            "o",
            color=f"C{k}",
            mfc="none",
            label=f"simulated, peak − c·h ({_group_label(group, groups)})",
        )
    ax.plot(
        n, [r["m_ratio"] for r in first], "k-", label=f"m(n)/m({n0}) = sin²(φ/4n)/sin²(φ/{4 * n0})"
    )
    ax.plot(n, [r["m_small_angle"] for r in first], "k:", label=f"({n0}/n)²")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(n, [str(v) for v in n])
    ax.set_xlabel("segments n")
    ax.set_ylabel(f"error(n) / error({n0})")
    ax.set_title("Error ratio vs (7)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "ratio_vs_m.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(
        len(groups), 1, figsize=(9, 2.8 * len(groups) + 0.8), sharex=True, squeeze=False
    )
    for ax, (group, _, _) in zip(axes[:, 0], groups):
        for record in result:
            if record.params["group"] != group or record.series is None:
                continue
            s = record.series
            ax.plot(s["t"], s["f_normal"], lw=1.0, label=f"n = {record.params['n']}")
        ax.axhline(
            first[0]["nominal_force_N"],
            color="k",
            ls=":",
            lw=1.0,
            label=f"c·h = {first[0]['nominal_force_N']:g} N",
        )
        ax.set_title(_group_label(group, groups), fontsize=10)
        ax.set_ylabel("F_n [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle("Normal force along the polyline, per segment count")
    fig.tight_layout()
    fig.savefig(folder / "normal_force.png", dpi=110)
    plt.close(fig)


def claims(summary: dict) -> list[ClaimResult]:
    """C3 from the headline group (Kelvin–Voigt, the text's friction)."""
    group = GROUPS[0][0]
    rows = summary["cases"][group]
    n0 = summary["reference_segments"]
    tol = summary["tolerance"]
    worst = summary["metrics"][group]
    holds = all(
        abs(r["deviation_peak_over_knots"]) <= tol
        and abs(r["deviation_ratio_over_knots_vs_m"]) <= tol
        for r in rows.values()
    )
    if "kv_frictionless" in summary["cases"]:
        holds &= all(
            abs(r["deviation_peak"]) <= tol and abs(r["deviation_ratio_peak_vs_m"]) <= tol
            for r in summary["cases"]["kv_frictionless"].values()
        )
    table = "; ".join(
        f"n={r['segments']}: {r['peak_error_over_knots_N']:.1f} vs {r['predicted_error_N']:.1f} N"
        for r in rows.values()
    )
    parts = [
        f"Kelvin–Voigt, f = 0.25, π arc, h = 5 mm: peak F_n less the knot force vs c·x1 — "
        f"{table}. Worst deviation {worst['deviation_peak_over_knots']['value']:+.1%} "
        f"(n = {worst['deviation_peak_over_knots']['segments']}); ratio to n₀ = {n0} vs "
        f"m(n)/m({n0}) worst {worst['deviation_ratio_over_knots_vs_m']['value']:+.1%}. "
        f"Peak F_n − c·h worst {worst['deviation_peak']['value']:+.1%}",
    ]
    if "kv_frictionless" in summary["cases"]:
        w = summary["metrics"]["kv_frictionless"]
        parts.append(
            f"f = 0: peak F_n − c·h vs c·x1 worst {w['deviation_peak']['value']:+.1%}, "
            f"ratio vs m worst {w['deviation_ratio_peak_vs_m']['value']:+.1%}"
        )
    if "hydro" in summary["cases"]:
        w = summary["metrics"]["hydro"]
        parts.append(
            f"hydroelastic: vs F(h + x1) − F(h) worst "
            f"{w['deviation_peak_over_knots']['value']:+.1%}, its ratio vs m worst "
            f"{w['deviation_ratio_over_knots_vs_m']['value']:+.1%} (not linear: (7) "
            "does not apply)"
        )
    return [
        ClaimResult(
            claim="C3",
            ours="; ".join(parts) + f" — criterion: every n within ±{tol:.0%}",
            holds=holds,
            links=[
                f"{NAME}/error_vs_segments.png",
                f"{NAME}/ratio_vs_m.png",
                f"{NAME}/normal_force.png",
                f"{NAME}/summary.json",
            ],
            note=(
                f"n = 1, 2 are not simulated (the π-arc chord runs through the sphere's "
                f"centre / 38.7 mm deep, past the 30 mm tool sphere), so ratios are to "
                f"n₀ = {n0}. x1 uses the knots' circle R − h (the printed 2R·sin² with the "
                "surface's R is 4 % larger). With friction, Drake's SAP adds "
                "c·(δt + τ)·f·|v_t| (≈ 6 N at peak speed) to the normal force of a sliding "
                "contact, which law (9) lacks; it lifts knots and mid-chords alike, so the "
                "error is measured from the force at the knots."
            ),
        )
    ]


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
)
