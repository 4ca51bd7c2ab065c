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

from workbench.claims import Check, ClaimResult
from workbench.diagrams import get_scenario
from workbench.knot_error import reduction_factor, relative_deviation, small_angle_reduction
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.scenario_io import scenario_to_dict
from workbench.studies.puma_knots_metrics import KNOT_GAP, KNOT_WIDTH, case_metrics
from workbench.studies.study import Study, StudyCases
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


def _segments_and_groups(quick: bool) -> tuple[list[int], list[tuple[str, str, float]]]:
    return (
        QUICK_SEGMENTS if quick else SEGMENTS,
        [g for g in GROUPS if not quick or g[0] in QUICK_GROUPS],
    )


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """A case per (group, segment count); the coarsest case of each group checked first."""
    segments, groups = _segments_and_groups(quick)
    params, ids = [], []
    for group, model, friction in groups:
        for n in segments:
            params.append({"group": group, "n": n, "model": model, "friction": friction})
            ids.append(f"{group}_n{n:02d}")
    for _, model, friction in groups:  # bad input fails here, before any worker starts
        get_scenario(SCENARIO).check(
            {**case_overrides(segments[0], model, friction), **(overrides or {})}
        )
    fixed = {"overrides": [[k, v] for k, v in (overrides or {}).items()]}
    return StudyCases(simulate_case, CaseList(params, ids=ids), fixed)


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
    from workbench.studies.puma_knots_plots import plots

    segments, groups = _segments_and_groups(quick)
    spec = cases(quick, overrides)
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
            keep_series=True,
        )
        result.raise_if_failed(NAME)
        table = compare(result, segments, groups)
        write_csv(tmp / "knot_sweep.csv", _table_columns(table))
        plots(tmp, result, table, groups)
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


#: The groups C3 is judged on → (deviation key, quantity) of its two checks per n: with
#: friction the error is taken from the knot force (SAP's sliding term lifts knots and
#: mid-chords alike), without it from c·h.
_JUDGED = {
    "kv": (
        ("deviation_peak_over_knots", "e / c·x1 − 1, e = peak F_n − knot force"),
        (
            "deviation_ratio_over_knots_vs_m",
            "e(n)/e(n₀) ÷ m(n)/m(n₀) − 1, e = peak F_n − knot force",
        ),
    ),
    "kv_frictionless": (
        ("deviation_peak", "e / c·x1 − 1, e = peak F_n − c·h"),
        ("deviation_ratio_peak_vs_m", "e(n)/e(n₀) ÷ m(n)/m(n₀) − 1, e = peak F_n − c·h"),
    ),
}


def _worst(rows: dict, key: str) -> float:
    """The value of `key` largest in magnitude over a group's rows, with its sign."""
    return max((r[key] for r in rows.values()), key=abs)


def claims(summary: dict) -> list[ClaimResult]:
    """C3 from the headline group (Kelvin–Voigt, the text's friction) and its f = 0 twin."""
    group = GROUPS[0][0]
    rows = summary["cases"][group]
    n0 = summary["reference_segments"]
    tol = summary["tolerance"]
    worst = summary["metrics"][group]
    judged = [g for g in _JUDGED if g in summary["cases"]]
    checks = [
        Check(
            case=f"{g}, n = {r['segments']}",
            quantity=quantity,
            measured=r[key],
            comparison="in",
            threshold=(-tol, tol),
        )
        for g in judged
        for r in summary["cases"][g].values()
        for key, quantity in _JUDGED[g]
    ]
    heads = [
        f"f = {summary['groups'][g]['friction']:g} "
        + ", ".join(f"{_worst(summary['cases'][g], key):+.1%}" for key, _ in _JUDGED[g])
        for g in judged
    ]
    segments = summary["segments"]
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
            ours=f"Kelvin–Voigt, n = {segments[0]}–{segments[-1]}, worst error vs c·x1, ratio vs m: "
            + "; ".join(heads),
            criterion=f"Every n within ±{tol:.0%} of (7) on Kelvin–Voigt: with f = 0.25 (the "
            f"text's) the peak error over the knot force against c·x1 and its ratio to "
            f"n₀ = {n0} against m(n)/m(n₀); with f = 0 the peak F_n − c·h and its ratio, the "
            "same way. The hydroelastic cases are reported, not judged (their law is not linear).",
            checks=checks,
            detail="; ".join(parts) + f" — criterion: every n within ±{tol:.0%}",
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
    typical_seconds=(169, 4),
    cases=cases,
)
