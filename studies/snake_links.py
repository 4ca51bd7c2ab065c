"""Study `snake-links`: how the drive torque and the clearance depend on the number of links n
and the circles' radius r (chapter 3, 3.2–3.3; claims C7, C9 at the lab scale).

Lab scale: links of l = 0.1 m and m = 0.15 kg (scenario `snake-tunnel-lab`, its folded start,
tip time law and carriage), Appendix 2's tunnel, n = 5 … 25 × the nine radii of
`appendix2_radii(0.1)` (0.051 … 0.067 m). Every case keeps the scenario's traverse_time, so
the tip covers about the same path (fold + tunnel) at about the same speed for every n.

Per case the peak torque is the arm's inverse dynamics along the planned FTL reference,
τ = M(q)q̈* + C(q, q̇*)q̇* − τ_g(q) (Drake's CalcInverseDynamics on the plant's arm, q, q̇*, q̈*
from `follow_the_leader_rates` at every reference sample): exactly what the computed-torque
drive applies when it tracks the plan, without the cost of a simulation. Both gravity
assumptions are computed (in-plane along −y: φ1 … φn carry the weight; normal along −z: ψ1
does). A few cases (VALIDATE) are also simulated, and their simulated peaks are compared with
the inverse-dynamics ones. Clearance: the plan's least centre-line distance of any link to any
wall, and the surface clearance it implies (− ρ − w/2 of the capsules and fins).

Cases the planner rejects (a fold that cannot clear the walls, an arm that does not fit) are
recorded as failed cases with their message (`cases.csv`, `errors.txt`), not raised.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.claims import Check, ClaimResult
from workbench.outputs import atomic_directory, provenance, write_json
from workbench.planning.tangent_arc import appendix2_radii
from workbench.snake_metrics import KGF, inverse_dynamics_torques, peak_efforts
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "snake-links"
DESCRIPTION = "3.2-3.3: peak torque and clearance vs link count n = 5..25 and radius r (lab scale)"
SCENARIO = "snake-tunnel-lab"
LINKS = tuple(range(5, 26))
QUICK_LINKS = (5, 7, 25)
RADIUS_INDICES = tuple(range(9))
QUICK_RADIUS_INDICES = (0, 3, 8)
GRAVITIES = ("in_plane", "normal")
#: (n, radius index) also simulated, to show the inverse dynamics is what the drive applies.
VALIDATE = ((5, 3), (25, 3), (15, 0))
QUICK_VALIDATE = ((7, 3),)
BOUND_N_M = 0.45 * KGF  # C9, lab arm: 45 kgf·cm


def _radius(index: int) -> float:
    return float(appendix2_radii(0.1)[index])


def _control_plant(scenario, gravity: str):
    """The arm's inverse-dynamics model under one gravity direction, and its joint names."""
    import dataclasses

    from workbench.diagrams.snake_station import MakeSnakeControlPlant

    plant, snake = MakeSnakeControlPlant(dataclasses.replace(scenario, gravity_direction=gravity))
    return plant, snake.joint_names


def case(params: dict) -> CaseResult:
    """One (n, r): plan, inverse dynamics under both gravities (and a simulation if asked)."""
    from workbench.diagrams import get_scenario
    from workbench.diagrams.snake_tunnel import PlanSnakePath

    entry = get_scenario(SCENARIO)
    n, radius = int(params["links"]), float(params["radius"])
    overrides = {**json.loads(params["overrides"]), "arm.links": n, "path.radius": radius}
    scenario = entry.load(overrides)
    plan = PlanSnakePath(scenario)  # raises on a rejected (n, r): a failed case
    inflation = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    metrics = {
        "folded_start": bool(plan.folded),
        "planned_centerline_clearance_m": plan.planned_clearance,
        "planned_surface_clearance_m": plan.planned_clearance - inflation,
        "peak_tip_speed_m_per_s": plan.peak_tip_speed,
        "tip_travel_m": plan.s_end - plan.s_start,
    }
    for gravity in GRAVITIES:
        plant, names = _control_plant(scenario, gravity)
        tau = inverse_dynamics_torques(plant, plan.q, plan.v, plan.a)
        peaks = peak_efforts(plan.times, tau, names)
        revolute = [k for k in names if not k.startswith("carriage")]
        worst = max(revolute, key=lambda k: peaks[k]["N_m"])
        metrics[f"peak_{gravity}_N_m"] = peaks[worst]["N_m"]
        metrics[f"peak_{gravity}_kgf_cm"] = peaks[worst]["kgf_cm"]
        metrics[f"peak_{gravity}_joint"] = worst
        metrics[f"peak_{gravity}_carriage_N"] = max(peaks[k]["N"] for k in names[:2])
    if params.get("simulate"):
        for gravity in GRAVITIES:
            scenario = entry.load({**overrides, "gravity_direction": gravity})
            run, _ = entry.simulate(scenario, progress=False)
            stepped = run.t > 0
            revolute = np.abs(run.torque[stepped, 2:]).max()
            metrics[f"sim_peak_{gravity}_N_m"] = float(revolute)
            metrics[f"sim_vs_id_{gravity}_rel"] = float(
                abs(revolute - metrics[f"peak_{gravity}_N_m"]) / metrics[f"peak_{gravity}_N_m"]
            )
            metrics[f"sim_min_clearance_{gravity}_m"] = float(run.clearance.min())
            metrics[f"sim_max_contact_force_{gravity}_N"] = run.max_contact_force
    return CaseResult(metrics=metrics)


def _cases(quick: bool) -> tuple[list[dict], list[str]]:
    links = QUICK_LINKS if quick else LINKS
    radii = QUICK_RADIUS_INDICES if quick else RADIUS_INDICES
    validate = set(QUICK_VALIDATE if quick else VALIDATE)
    cases, ids = [], []
    for n in links:
        for i in radii:
            cases.append(
                {
                    "links": n,
                    "radius": _radius(i),
                    "radius_index": i + 1,
                    "simulate": (n, i) in validate,
                }
            )
            ids.append(f"n{n}_r{i + 1}")
    return cases, ids


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """A case per (link count, tunnel radius), the scenario checked first."""
    from workbench.diagrams import get_scenario

    settings = dict(overrides or {})
    get_scenario(SCENARIO).check(settings)  # bad input fails here, not in a worker
    params, ids = _cases(quick)
    return StudyCases(case, CaseList(params, ids), {"overrides": json.dumps(settings)})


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
    from workbench.studies.snake_links_plots import plots

    spec = cases(quick, overrides)
    base = get_scenario(SCENARIO).load(dict(overrides or {}))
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
        rows = {}
        for r in result.records:
            row = {k: v for k, v in r.params.items() if k != "overrides"}
            row.update(status=r.status, **r.metrics)
            if not r.ok:
                row["error"] = r.error
            rows[r.id] = row
        ok = [x for x in rows.values() if x["status"] == "ok"]
        summary = {
            "study": NAME,
            "quick": quick,
            "scenario": SCENARIO,
            "parameters": scenario_to_dict(base),
            "method": "peak |τ| of the revolute joints by inverse dynamics along the planned FTL "
            "reference (computed-torque drive on an exact model), every reference sample",
            "gravity_settings": {
                "in_plane": f"{base.gravity:g} m/s² in the arm's plane, along −y",
                "normal": f"{base.gravity:g} m/s² normal to the arm's plane, along −z",
            },
            "links": sorted({x["links"] for x in rows.values()}),
            "radii_m": sorted({x["radius"] for x in rows.values()}),
            "bound_N_m": BOUND_N_M,
            "counts": {"cases": len(rows), "ok": len(ok), "failed": len(rows) - len(ok)},
            "failed": {i: x["error"] for i, x in rows.items() if x["status"] != "ok"},
            "headline": _headline(ok),
            "validation": _validation(ok),
            "cases": rows,
            "provenance": provenance(),
        }
        if ok:
            plots(tmp, ok, base)
        write_json(tmp / "summary.json", summary)
    return summary


def _headline(ok: list[dict]) -> dict:
    if not ok:
        return {}
    out = {}
    for gravity in GRAVITIES:
        key = f"peak_{gravity}_N_m"
        ns = {x["links"] for x in ok}
        within = [n for n in ns if all(x[key] <= BOUND_N_M for x in ok if x["links"] == n)]
        worst = max(ok, key=lambda x: x[key])
        best = min(ok, key=lambda x: x[key])
        out[gravity] = {
            "max_links_within_45_kgf_cm_every_radius": max(within) if within else None,
            "largest": {
                "links": worst["links"],
                "radius_m": worst["radius"],
                "kgf_cm": worst[f"peak_{gravity}_kgf_cm"],
                "joint": worst[f"peak_{gravity}_joint"],
            },
            "smallest": {
                "links": best["links"],
                "radius_m": best["radius"],
                "kgf_cm": best[f"peak_{gravity}_kgf_cm"],
                "joint": best[f"peak_{gravity}_joint"],
            },
            "links_7": {
                f"{x['radius']:.3f}": x[f"peak_{gravity}_kgf_cm"] for x in ok if x["links"] == 7
            },
        }
    clear = [x["planned_centerline_clearance_m"] for x in ok]
    out["min_planned_centerline_clearance_m"] = min(clear)
    out["clearance_by_radius_m"] = {
        f"{x['radius']:.3f}": x["planned_centerline_clearance_m"]
        for x in sorted(ok, key=lambda x: x["links"])
    }
    return out


def _validation(ok: list[dict]) -> list[dict]:
    out = []
    for x in ok:
        if not x.get("simulate"):
            continue
        out.append(
            {
                "links": x["links"],
                "radius_m": x["radius"],
                **{k: x[k] for k in x if k.startswith("sim_")},
                **{f"peak_{g}_N_m": x[f"peak_{g}_N_m"] for g in GRAVITIES},
            }
        )
    return out


#: C9 names the lab bound for this many links.
TEXT_LINKS = 7


def claims(summary: dict) -> list[ClaimResult]:
    h = summary["headline"]
    sevens = {i: x for i, x in summary["cases"].items() if x["links"] == TEXT_LINKS}
    if not h or not sevens:
        return []
    bound = summary["bound_N_m"] / KGF * 100.0
    checks = [
        Check(
            f"n = {TEXT_LINKS}, r = {x['radius']:.3f} m, gravity {gravity}",
            "peak |τ| by inverse dynamics",
            # A rejected (n, r) has no peak: NaN fails, the text's arm must pass at every r.
            x[f"peak_{gravity}_N_m"] / KGF * 100.0 if x["status"] == "ok" else float("nan"),
            "<=",
            bound,
            "kgf·cm",
        )
        for gravity in GRAVITIES
        for x in sevens.values()
    ]
    parts = []
    for gravity in GRAVITIES:
        g = h[gravity]
        seven = ", ".join(f"{v:.1f}" for v in g["links_7"].values())
        parts.append(
            f"gravity {gravity}: n = 7 needs {seven} kgf·cm over r = "
            f"{', '.join(g['links_7'])} m; the largest n within 45 kgf·cm at every r is "
            f"{g['max_links_within_45_kgf_cm_every_radius']}; peak {g['largest']['kgf_cm']:.0f} kgf·cm at "
            f"n = {g['largest']['links']}, r = {g['largest']['radius_m']:.3f} m "
            f"({g['largest']['joint']})"
        )
    validation = summary["validation"]
    agreement = max(
        (v for c in validation for k, v in c.items() if k.startswith("sim_vs_id")), default=None
    )
    counts = summary["counts"]
    detail = "; ".join(parts) + (
        f". {counts['ok']} of {counts['cases']} (n, r) planned ({counts['failed']} rejected); "
        f"least planned centre-line clearance {h['min_planned_centerline_clearance_m'] * 1e3:.1f} mm"
    )
    if agreement is not None:
        detail += (
            f"; on {len(validation)} simulated cases the logged peak differs from the "
            f"inverse-dynamics peak by up to {agreement:.2%} (the sweep's figures are "
            "the inverse dynamics, so they may overstate a simulated peak by that much)"
        )
    planned = [c.measured for c in checks if not np.isnan(c.measured)]
    worst = max(planned, default=float("nan"))
    heavy = h[max(GRAVITIES, key=lambda g: h[g]["largest"]["kgf_cm"])]["largest"]
    return [
        ClaimResult(
            claim="C9 lab",
            ours=f"n = {TEXT_LINKS} needs ≤ {worst:.1f} kgf·cm at all {len(sevens)} r, both "
            f"gravities; up to {heavy['kgf_cm']:.0f} kgf·cm at n = {heavy['links']}",
            criterion=f"The text's arm (n = {TEXT_LINKS}) keeps its peak revolute-joint torque "
            f"within {bound:g} kgf·cm at every radius of the sweep, under both gravity "
            "directions; the other n show how the bound is lost and are not judged.",
            checks=checks,
            detail=detail + ".",
            links=[
                f"{NAME}/peak_torque_heatmap.png",
                f"{NAME}/peak_torque_vs_links.png",
                f"{NAME}/clearance_vs_radius.png",
                f"{NAME}/summary.json",
            ],
            note="The lab bound (45 kgf·cm) is a statement about 7 links; this sweep shows how fast "
            "it is lost with n: the folded start holds the whole arm horizontal, m·g·l·n²/2 at the "
            "base, so the peak grows about as n². Same tip time law for every n (the scenario's). "
            "The peaks are the inverse dynamics along the plan, which the computed-torque drive "
            "applies (the validation cases compare them with simulated peaks).",
        )
    ]


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=3,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
    typical_seconds=(80, 5),
    cases=cases,
)
