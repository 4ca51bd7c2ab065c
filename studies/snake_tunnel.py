"""Study `snake-tunnel`: chapter 3.3 — the arm follows the tunnel planner's path (Fig. 3.6–3.9),
claims C7, C8, C9.

Runs, on the sweep engine: both scenarios (`snake-tunnel-lab`: 7 × 0.1 m × 0.15 kg through the
Appendix 2 tunnel; `snake-tunnel-um`: 17 × 1 m × 1.5 kg through the tunnel ×10) × both gravity
assumptions (`gravity: in_plane`, along −y in the arm's plane, loading φ1 … φn; `normal`,
along −z, loading ψ1 only) × both starts (`path.fold: true`, the arm lying straight and
horizontal beside the mouth and folding in; `false`, the arm on a straight lead-in below the
mouth, in line with the tunnel's first stretch). Quick: the lab arm, folded, both gravities.

Per run (`<id>_*.png`, `series/<id>.csv`, `jumps_<id>.csv`):

* keyframes of the arm in the tunnel (walls, planned path, the arm at 8 instants);
* joint angles, velocities, accelerations (the reference q̈* from the exact geometry, and the
  simulated one by differencing the logged velocities), drive torques, clearance over time;
* metrics (workbench.snake_metrics): least clearance of the link surfaces (Drake's distance
  query) and of the link centre lines, largest contact force, tip tracking error, peak |τ| per
  joint in N·m and kgf·m (and the carriage forces in N) from the simulation and from inverse
  dynamics along the reference; every acceleration jump (time, joint point, the pieces of the
  path it passes between, |Δp̈| against its closed form, Δq̈, the torque jump M·Δq̈); continuity
  of q and q̇ (largest step between samples against max|q̇|·Δt, max|q̈|·Δt), and how the
  reference's largest steps change when its sampling period is divided by REFINE.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.claims import Check, ClaimResult
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.snake_metrics import (
    KGF,
    clearance_summary,
    horizontal_static_torques,
    inverse_dynamics_torques,
    peak_efforts,
    step_continuity,
)
from workbench.studies.snake_tunnel_jumps import REFINE, jump_columns, jump_summary, plan_analysis
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "snake-tunnel"
DESCRIPTION = (
    "3.3: the arm through the tunnel, both arms x gravities x starts (Fig. 3.6-3.9), claims C7-C9"
)
SCENARIOS = {"lab": "snake-tunnel-lab", "um": "snake-tunnel-um"}
GRAVITIES = ("in_plane", "normal")
STARTS = {"folded": True, "straight": False}
#: The dissertation's drive bounds (C9) [N·m]: 45 kgf·cm for the lab arm, 60 kgf·m for the UM arm.
BOUNDS_N_M = {"lab": 0.45 * KGF, "um": 60.0 * KGF}
BOUND_TEXT = {"lab": "≤ 45 kgf·cm", "um": "< 60 kgf·m"}
KEYFRAMES = 8


def _runs(quick: bool) -> list[tuple[str, dict]]:
    scales = ("lab",) if quick else tuple(SCENARIOS)
    starts = ("folded",) if quick else tuple(STARTS)
    return [
        (f"{scale}_{start}_{gravity}", {"scale": scale, "start": start, "gravity": gravity})
        for scale in scales
        for start in starts
        for gravity in GRAVITIES
    ]


def _load(params: dict, overrides: dict):
    from workbench.diagrams import get_scenario

    entry = get_scenario(SCENARIOS[params["scale"]])
    settings = {
        **overrides,
        "gravity_direction": params["gravity"],
        "path.fold": STARTS[params["start"]],
    }
    return entry, entry.load(settings)


def case(params: dict) -> CaseResult:
    """One run; module-level so sweep workers can import it."""
    entry, scenario = _load(params, json.loads(params["overrides"]))
    run, built = entry.simulate(scenario, progress=False)
    plan = built.plan
    names = run.joint_names
    control = built.controllers.control_plant
    # Inverse dynamics along the whole reference (every reference sample, finer than the log).
    tau_id = inverse_dynamics_torques(control, plan.q, plan.v, plan.a)
    at_log = np.searchsorted(plan.times, run.t - 1e-9)
    stepped = run.t > 0  # the net actuation reads 0 before the first step
    metrics = {
        "gravity_label": run.gravity,
        "folded_start": bool(plan.folded),
        "links": scenario.arm.links,
        "radius_m": plan.radius,
        "peak_tip_speed_m_per_s": plan.peak_tip_speed,
        "max_contact_force_N": run.max_contact_force,
        "max_tip_error_m": float(run.tip_error.max()),
        "planned_centerline_clearance_m": plan.planned_clearance,
    }
    joints = _joint_points(run.q, plan.link_lengths)
    inflation = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    metrics.update(
        clearance_summary(
            run.t, run.clearance, joints, plan.walls, inflation, saturation=plan.tunnel_width
        )
    )
    for source, t, effort in (
        ("sim", run.t[stepped], run.torque[stepped]),
        ("id", plan.times, tau_id),
    ):
        for name, peak in peak_efforts(t, effort, names).items():
            for unit, value in peak.items():
                metrics[f"peak_{source}_{name}_{unit}"] = value
    # Sim against inverse dynamics, revolute joints, relative to the run's peak |τ|: the
    # pointwise difference (feedback transients after the jumps) and the difference of peaks.
    sim_rev, id_rev = run.torque[stepped, 2:], tau_id[at_log][stepped, 2:]
    peak_id = float(np.abs(tau_id[:, 2:]).max())
    metrics["sim_vs_id_max_over_peak"] = float(np.abs(sim_rev - id_rev).max() / peak_id)
    metrics["sim_vs_id_peak_rel"] = float(abs(np.abs(sim_rev).max() - peak_id) / peak_id)
    static = horizontal_static_torques(plan.link_lengths, scenario.arm.masses(), scenario.gravity)
    metrics["horizontal_static_base_N_m"] = float(static[0])
    a_sim = np.gradient(run.v, run.t, axis=0)
    for what, x, rate in (("q", run.q, run.v), ("v", run.v, run.a_desired)):
        c = step_continuity(run.t, x[:, 3:], rate[:, 3:])  # φ1 … φn (ψ1 is held at 0)
        metrics[f"sim_{what}_step_ratio"] = c["worst_ratio"]
    metrics["sim_wall_time_s"] = run.wall_time
    series = run.columns()
    for j, name in enumerate(names):
        series[f"a_sim_{name}"] = a_sim[:, j]
        series[f"torque_id_{name}"] = tau_id[at_log, j]
    return CaseResult(metrics=metrics, series=series)


def _joint_points(q: np.ndarray, link_lengths: np.ndarray) -> np.ndarray:
    from workbench.kinematics.snake import forward_kinematics_planar

    return forward_kinematics_planar(q[:, 3:], link_lengths, base=q[:, :2])


def _run_summary(record, scenario, plan, events, continuity) -> dict:
    m = record.metrics
    names = ["carriage_x", "carriage_y", "psi1"] + [
        f"phi{k}" for k in range(1, scenario.arm.links + 1)
    ]
    revolute = names[2:]

    def peaks(source):
        return {
            "N_m": {k: m[f"peak_{source}_{k}_N_m"] for k in revolute},
            "kgf_m": {k: m[f"peak_{source}_{k}_kgf_m"] for k in revolute},
            "kgf_cm": {k: m[f"peak_{source}_{k}_kgf_cm"] for k in revolute},
            "time_s": {k: m[f"peak_{source}_{k}_time_s"] for k in revolute},
            "carriage_N": {k: m[f"peak_{source}_{k}_N"] for k in names[:2]},
        }

    sim = peaks("sim")
    worst = max(revolute, key=lambda k: sim["N_m"][k])
    return {
        "scenario": SCENARIOS[record.params["scale"]],
        "scale": record.params["scale"],
        "start": record.params["start"],
        "gravity": m["gravity_label"],
        "parameters": _scenario_dict(scenario),
        "clearance": {
            k: m[k]
            for k in (
                "min_surface_clearance_m",
                "t_min_surface_clearance_s",
                "min_centerline_clearance_m",
                "t_min_centerline_clearance_s",
                "link_at_min_centerline",
                "inflation_m",
                "surface_vs_centerline_max_difference_m",
                "planned_centerline_clearance_m",
            )
        },
        "max_contact_force_N": m["max_contact_force_N"],
        "max_tip_error_m": m["max_tip_error_m"],
        "peak_tip_speed_m_per_s": m["peak_tip_speed_m_per_s"],
        "peak_torque": sim,
        "peak_torque_inverse_dynamics": peaks("id"),
        "peak_joint": worst,
        "peak_N_m": sim["N_m"][worst],
        "peak_kgf_m": sim["kgf_m"][worst],
        "peak_kgf_cm": sim["kgf_cm"][worst],
        "bound_N_m": BOUNDS_N_M[record.params["scale"]],
        "sim_vs_inverse_dynamics_max_over_peak": m["sim_vs_id_max_over_peak"],
        "sim_vs_inverse_dynamics_peak_rel": m["sim_vs_id_peak_rel"],
        "horizontal_static_base_N_m": m["horizontal_static_base_N_m"],
        "horizontal_static_base_kgf_m": m["horizontal_static_base_N_m"] / KGF,
        "jumps": {**jump_summary(events, names), "file": f"jumps_{record.id}.csv"},
        "continuity": {
            "sim_q_step_ratio": m["sim_q_step_ratio"],
            "sim_v_step_ratio": m["sim_v_step_ratio"],
            "log_period_s": scenario.log_period,
            **continuity,
        },
        "sim_wall_time_s": m["sim_wall_time_s"],
        "timeseries": f"series/{record.id}.csv",
    }


def _scenario_dict(scenario) -> dict:
    from workbench.scenario_io import scenario_to_dict

    return scenario_to_dict(scenario)


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """A case per (scale, start, gravity), each scenario loaded and planned first."""
    settings = dict(overrides or {})
    runs = _runs(quick)
    for _, params in runs:  # bad input fails here, not in a worker
        entry, scenario = _load(params, settings)
        entry.plan(scenario)
    space = CaseList([p for _, p in runs], [i for i, _ in runs])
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
    from workbench.studies.snake_tunnel_plots import plot_peak_torques, plot_run

    settings = dict(overrides or {})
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
        )
        result.raise_if_failed(NAME)
        summary = {
            "study": NAME,
            "quick": quick,
            "overrides": settings,
            "gravity_settings": {g: _gravity_words(g) for g in GRAVITIES},
            "bounds": {k: {"N_m": v, "text": BOUND_TEXT[k]} for k, v in BOUNDS_N_M.items()},
            "runs": {},
            "provenance": provenance(),
        }
        for record in result.records:
            _, scenario = _load(record.params, settings)
            plan, events, continuity = plan_analysis(scenario)
            names = ["carriage_x", "carriage_y", "psi1"] + [
                f"phi{k}" for k in range(1, scenario.arm.links + 1)
            ]
            if events:
                write_csv(tmp / f"jumps_{record.id}.csv", jump_columns(events, names))
            summary["runs"][record.id] = _run_summary(record, scenario, plan, events, continuity)
            plot_run(tmp, record, scenario, plan, events)
        plot_peak_torques(tmp, summary)
        write_json(tmp / "summary.json", summary)
    return summary


def _gravity_words(setting: str) -> str:
    return {
        "in_plane": "9.81 m/s² in the arm's plane, along −y (loads φ1 … φn)",
        "normal": "9.81 m/s² normal to the arm's plane, along −z (loads ψ1 only)",
    }[setting]


# --- claims ---------------------------------------------------------------------------------


def claims(summary: dict) -> list[ClaimResult]:
    runs = summary["runs"]
    links = [f"{NAME}/summary.json", f"{NAME}/peak_torques.png"]
    results = [_claim_c7(runs, links), _claim_c8(runs)]
    for scale in SCENARIOS:
        chosen = {i: r for i, r in runs.items() if r["scale"] == scale}
        if chosen:  # quick runs only the lab arm
            results.append(_claim_c9(scale, chosen, links))
    return results


def _claim_c7(runs: dict, links: list[str]) -> ClaimResult:
    """C7: the arm clears every wall (least clearance per run, no contact)."""
    parts, checks = [], []
    for run_id, r in runs.items():
        c = r["clearance"]
        parts.append(
            f"{run_id} ({r['gravity']}): surface {c['min_surface_clearance_m'] * 1e3:.2f} mm, "
            f"centre line {c['min_centerline_clearance_m'] * 1e3:.2f} mm (planned "
            f"{c['planned_centerline_clearance_m'] * 1e3:.2f} mm), contact "
            f"{r['max_contact_force_N']:g} N"
        )
        checks += [
            Check(
                run_id,
                "least clearance of the link surfaces",
                c["min_surface_clearance_m"] * 1e3,
                ">",
                0.0,
                "mm",
            ),
            Check(run_id, "largest contact force", r["max_contact_force_N"], "==", 0.0, "N"),
        ]
    least = {
        scale: min(
            r["clearance"]["min_surface_clearance_m"] for r in runs.values() if r["scale"] == scale
        )
        for scale in SCENARIOS
        if any(r["scale"] == scale for r in runs.values())
    }
    contact = max(r["max_contact_force_N"] for r in runs.values())
    return ClaimResult(
        claim="C7",
        ours="least surface clearance "
        + ", ".join(f"{v * 1e3:.2f} mm ({_SCALE_WORDS[k]})" for k, v in least.items())
        + f" over {len(runs)} runs; largest contact force {contact:g} N",
        criterion="In every run the least distance of any link's surface to any wall stays "
        "positive and no contact force arises; any tunnel within the limits is the "
        "property-based tests' part (detail).",
        checks=checks,
        detail="Least clearance per run: "
        + "; ".join(parts)
        + ". For any tunnel within the limits: the property-based test "
        "tests/test_snake_ftl.py::test_every_link_clears_every_wall_in_random_tunnels "
        "(hypothesis, random tunnels, radii and link lists), with "
        "tests/test_folding_paths.py::test_snakeman_clears_every_wall_from_the_initial_pose_to_the_exit "
        "and tests/test_tunnel_planner.py::test_appendix2_path_stays_inside_the_corridor over "
        "Appendix 2's nine radii.",
        links=[f"{NAME}/{i}_clearance.png" for i in runs] + links,
        note="Surface clearance = centre-line clearance − ρ − w/2 of our capsule links and fin "
        "walls (thickness ours); the simulated minimum sits within the tracking error of the "
        "plan's.",
    )


def _claim_c8(runs: dict) -> ClaimResult:
    """C8: q and q̇ continuous, q̈ jumps where the path's pieces meet (against the closed form)."""
    parts, checks = [], []
    for run_id, r in runs.items():
        c, j = r["continuity"], r["jumps"]
        # No jumps leave no closed-form error to judge: NaN fails that check.
        error = j.get("closed_form_max_error_m_per_s2", float("nan"))
        checks += [
            Check(run_id, "q: largest step / (max|q̇|·Δt)", c["q_coarse_step_ratio"], "<", 1.05),
            Check(run_id, "q̇: largest step / (max|q̈*|·Δt)", c["v_coarse_step_ratio"], "<", 1.05),
            Check(
                run_id,
                f"q: largest step shrink at Δt/{REFINE}",
                c["q_step_shrink"],
                ">",
                0.8 * REFINE,
            ),
            Check(
                run_id,
                f"q̇: largest step shrink at Δt/{REFINE}",
                c["v_step_shrink"],
                ">",
                0.8 * REFINE,
            ),
            Check(run_id, f"q̈*: largest step shrink at Δt/{REFINE}", c["a_step_shrink"], "<", 1.5),
            Check(run_id, "q̈ jumps at piece junctions", j["count"], ">", 0),
            Check(run_id, "largest |Δp̈| off its closed form", error, "<", 1e-6, "m/s²"),
        ]
        parts.append(_c8_part(run_id, c, j))
    counts = [r["jumps"]["count"] for r in runs.values()]
    ratio = max(
        max(r["continuity"]["q_coarse_step_ratio"], r["continuity"]["v_coarse_step_ratio"])
        for r in runs.values()
    )
    errors = [
        r["jumps"]["closed_form_max_error_m_per_s2"] for r in runs.values() if r["jumps"]["count"]
    ]
    return ClaimResult(
        claim="C8",
        ours=f"q, q̇ steps ≤ {ratio:.3f}× max-rate·Δt; {_span(counts)} q̈ jumps per "
        f"run, off the closed form by ≤ {max(errors, default=float('nan')):.1g} m/s²",
        criterion=f"Per run, the reference's largest q and q̇ steps stay within 1.05× what the "
        f"largest rate covers in one period and shrink by more than {0.8 * REFINE:g}× at "
        f"Δt/{REFINE}, while q̈*'s largest step does not (< 1.5×); q̈ jumps are found and each "
        "matches its closed form to < 1e-6 m/s².",
        checks=checks,
        detail="; ".join(parts) + ".",
        links=[f"{NAME}/{i}_joint_accelerations.png" for i in runs]
        + [f"{NAME}/{r['jumps']['file']}" for r in runs.values() if r["jumps"]["count"]],
        note="Jumps located from the exact geometry: when joint point J_k crosses a piece junction "
        "its acceleration jumps by |Δκ|ṡ_k²/cos θ_k (ṡ²/r for the tip at a segment → arc), "
        "matched to < 1e-6 m/s² by the FTL rates on either side; every joint behind jumps at "
        "that instant and the computed torque by M·Δq̈. The simulation's logged q, q̇ "
        "(Δt = log period) also stay within max-rate·Δt.",
    )


def _span(counts: list[int]) -> str:
    low, high = min(counts), max(counts)
    return f"{low}" if low == high else f"{low}–{high}"


def _c8_part(run_id: str, c: dict, j: dict) -> str:
    text = (
        f"{run_id}: q, q̇ steps ≤ {max(c['q_coarse_step_ratio'], c['v_coarse_step_ratio']):.3f}× "
        f"max-rate·Δt, shrinking {c['q_step_shrink']:.2f}×/{c['v_step_shrink']:.2f}× at "
        f"Δt/{REFINE}; q̈* largest step {c['a_largest_step']:.3g} rad/s² stays "
        f"({c['a_step_shrink']:.2f}×); {j['count']} jumps"
    )
    if not j["count"]:
        return text
    joint, torque = j["largest_joint_jump"], j["largest_torque_jump"]
    return (
        f"{text} ({', '.join(f'{v} {k}' for k, v in j.get('by_kind', {}).items())}), largest "
        f"{joint['largest_joint']} {joint['largest_joint_jump_rad_per_s2']:.3g} rad/s² at "
        f"t = {joint['time_s']:.2f} s ({joint['joint_point_name']}, {joint['transition']}); "
        f"torque jump up to {abs(torque['largest_torque_jump_N_m']):.3g} N·m"
    )


#: C9's checks read in the bound's own unit: kgf·cm for the lab arm, kgf·m for the UM arm.
_BOUND_UNITS = {"lab": ("kgf·cm", 100.0), "um": ("kgf·m", 1.0)}
#: The text's strict < for the UM arm, ≤ for the lab arm (BOUND_TEXT).
_BOUND_COMPARISONS = {"lab": "<=", "um": "<"}
_SCALE_WORDS = {"lab": "lab", "um": "UM"}


def _claim_c9(scale: str, runs: dict, links: list[str]) -> ClaimResult:
    """C9 for one arm: the peak drive torque of each of its runs against the text's bound."""
    unit, per_kgf_m = _BOUND_UNITS[scale]
    parts, checks = [], []
    for run_id, r in runs.items():
        check = Check(
            run_id,
            f"peak |τ| ({r['peak_joint']})",
            r["peak_N_m"] / KGF * per_kgf_m,
            _BOUND_COMPARISONS[scale],
            r["bound_N_m"] / KGF * per_kgf_m,
            unit,
        )
        checks.append(check)
        parts.append(
            f"{run_id} ({r['gravity']}): peak {check.measured:.1f} {unit} at {r['peak_joint']} "
            f"({'within' if check.passed else 'above'} {BOUND_TEXT[scale]}; inverse dynamics "
            f"along the plan: {r['sim_vs_inverse_dynamics_peak_rel']:.1%} off the peak; "
            f"horizontal-arm static base moment {r['horizontal_static_base_kgf_m']:.3g} kgf·m)"
        )
    by_start: dict[str, float] = {}
    for r, check in zip(runs.values(), checks):
        by_start[r["start"]] = max(by_start.get(r["start"], 0.0), check.measured)
    return ClaimResult(
        claim=f"C9 {_SCALE_WORDS[scale]}",
        ours="peak |τ| "
        + ", ".join(f"{v:.1f} {unit} ({start} start)" for start, v in by_start.items())
        + f" against {BOUND_TEXT[scale]}",
        criterion=f"Every {_SCALE_WORDS[scale]} run's largest simulated drive torque of any "
        f"revolute joint is {BOUND_TEXT[scale]}, for every start and gravity direction run.",
        checks=checks,
        detail="; ".join(parts) + ".",
        links=[f"{NAME}/{i}_joint_torques.png" for i in runs] + links,
        note="Computed-torque drive: the torque is the arm's inverse dynamics along the plan "
        "plus the feedback's share (largest just after the big acceleration jumps, which the "
        "1 ms plant step meets with a torque held from the step's start), so it "
        "depends on the start and the gravity assumption, not on gains. The folded start lays "
        "the arm out straight and horizontal beside the mouth: under in-plane gravity φ1 holds "
        "m·g·l·Σ(k−½) statically (17 × 1 m × 1.5 kg: 2126 N·m = 217 kgf·m) whatever the "
        "controller, under normal gravity ψ1 holds the same moment; the straight start keeps "
        "the arm in line below the mouth, so the weight's moment arms stay short until the arm "
        "is in the tunnel. A ~ verdict means some runs keep within the bound and others do "
        "not; for the UM arm the start decides it, and the text does not say how its UM run "
        "started nor where gravity pointed. The base is ours too: "
        "follow-the-leader holds every joint on the path, the first included, so the base "
        "rides an actuated planar carriage along the path (the text hangs it at a fixed "
        "(x0, y0, z0)); the φ1/ψ1 torques are for that moving base, and the carriage's forces "
        "(summary.json, 'carriage') come on top of them.",
    )


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=3,
    scenarios=tuple(SCENARIOS.values()),
    run=run,
    claims=claims,
    typical_seconds=(67, 8),
    cases=cases,
)
