"""Study `puma-force-gains`: the force loop's gains (1.2.8–1.2.9, Fig. 1.20, eq. (13)), claim C4.

A force STEP on the PUMA's tool joint. Scenario `puma-sphere-force` reduced to a point: two
knots 0.01 rad apart (the arm is still for the whole record), knots 1 mm deep, no standoff,
so under position control the tool rests on its stop pressing ≈ c·h = 10 N (10.44 N measured)
into the Kelvin–Voigt tissue. At `switch_time` = 1 s the switches S, S′ hand the tool joint
to law (14) with f_d = 20 N: the force steps from its value just before the switch to 20 N.

Cases, on the sweep engine (one row each in `cases.csv`):

* k_pf over a log-spaced list with critical k_vf = 2√k_pf (the designed ζ = 1 of (13));
* at k_pf ∈ ZETA_K_PF, nominal damping ratios ζ = k_vf/(2√k_pf) from 0 to 3;
* the critical k_pf list again with the tissue damping k_v = contact.damping = 0.

Per case: overshoot, 2 % settling time and steady error of F_n (workbench.force_metrics.
step_response, from the switch), against

* (13)'s closed forms at the nominal ζ (critical: t_s = 5.834/√k_pf);
* the closed forms at ζ_eff = (k_vf + k_pf·k_v/k_p + h·k_p/m)/(2√k_pf): law (14) meets
  f_e = k_p·x + k_v·ẋ (11), whose k_v·ẋ enters through k_pf·e_f as extra damping
  k_pf·k_v/k_p, and the discrete plant's one-step-old sampled f_e adds h·k_p/m
  (workbench/systems/force_control.py); with and without the zero at −k_p/k_v that the
  measured k_v·ẋ puts in F_n;
* the discrete equivalent ζ_eq of the exact 1-DOF plant step (poles of the recursion
  `discrete_force_step`), and that recursion's own step response (an independent model of
  the same loop; its distance from the PUMA's F_n is `max_dev_discrete_N`).

Writes `cases.csv` and `series/` (the sweep), `force_responses.png`, `settling_vs_kpf.png`,
`zeta_sweep.png` and `summary.json`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from workbench.claims import Check, ClaimResult
from workbench.force_metrics import (
    critical_settling_time,
    discrete_equivalent_loop,
    discrete_force_step,
    effective_damping_ratio,
    second_order_step_metrics,
    step_response,
)
from workbench.outputs import atomic_directory, provenance, write_json
from workbench.studies.study import Study, StudyCases
from workbench.sweeps import CaseList, CaseResult, run_sweep

NAME = "puma-force-gains"
DESCRIPTION = "1.2.8-1.2.9: force-loop gains, a 10 -> 20 N force step (Fig. 1.20, eq. 13), claim C4"
SCENARIO = "puma-sphere-force"
#: The step: the arm parked on one point, the tool pressing c·h = 10 N under position control
#: until the scheduled switch. path.dwell_time and duration are set per case (`case`).
STEP = {
    "path.knots": 2,
    "path.arc_angle": 0.01,
    "path.depth": 0.001,
    "tool.standoff": 0.0,
    "path.approach_time": 0.5,
    "path.traverse_time": 0.1,
    "path.hold_time": 0.1,
    "force_control.enabled": True,
    "force_control.switch": "schedule",
    "force_control.switch_time": 1.0,
    "force_control.desired_force": 20.0,
    "contact.model": "kelvin_voigt",
    "log_period": 0.001,
}
K_PF = (100.0, 200.0, 400.0, 1000.0, 2500.0, 5000.0, 10000.0, 20000.0, 40000.0)  # [1/s²]
ZETAS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0)
ZETA_K_PF = (400.0, 2500.0)
QUICK_K_PF = (400.0, 2500.0, 10000.0)
QUICK_ZETAS = (0.3, 0.5, 1.0)
QUICK_ZETA_K_PF = (2500.0,)
#: "Non-oscillating" for C4: overshoot below 2 % of the step (the settling band).
OVERSHOOT_LIMIT = 0.02
#: Record after the switch: this many times the discrete model's settling time, within limits.
RECORD_FACTOR, RECORD_MIN, RECORD_MAX = 2.5, 0.3, 6.0  # [-], [s], [s]


def _tool_mass() -> float:
    from pydrake.multibody.plant import MultibodyPlant

    from workbench.puma_model import AddPuma

    return AddPuma(MultibodyPlant(time_step=0.0)).tool_body.default_mass()


def loop_constants(scenario) -> dict[str, float]:
    """k_p, k_v, m, h of the force loop a scenario builds (k_p as law (14) assumes it)."""
    fc = scenario.force_control
    return {
        "stiffness": fc.environment_stiffness or scenario.contact.stiffness,
        "damping": scenario.contact.damping,
        "mass": _tool_mass(),
        "time_step": scenario.time_step,
    }


def predictions(
    k_pf: float, k_vf: float, constants: dict, f_start: float, f_desired: float, record: float
) -> dict[str, float]:
    """The closed forms and the discrete model's step metrics for one gain pair."""
    zeta = k_vf / (2.0 * math.sqrt(k_pf))
    zeta_eff = effective_damping_ratio(k_pf, k_vf, **constants)
    tau = constants["damping"] / constants["stiffness"]
    w_eq, zeta_eq = discrete_equivalent_loop(k_pf, k_vf, **constants)
    out = {
        "zeta_eff": zeta_eff,
        "zeta_eq": zeta_eq,
        "omega_eq": w_eq,
        "t_s_critical_theory": critical_settling_time(k_pf),
    }
    forms = {
        "nominal": (k_pf, zeta, 0.0),
        "zeff": (k_pf, zeta_eff, 0.0),
        "zeff_zero": (k_pf, zeta_eff, tau),
        "zeq_zero": (w_eq**2, zeta_eq, tau),
    }
    for key, (k, z, t) in forms.items():
        if z > 0 and math.isfinite(z):
            m = second_order_step_metrics(k, z, t)
        else:  # undamped (13): a sustained oscillation of amplitude one step
            m = {"overshoot": math.sqrt(1.0 + t * t * k), "settling_time": math.inf}
        out[f"overshoot_{key}"], out[f"t_s_{key}"] = m["overshoot"], m["settling_time"]
    steps = int(round(record / constants["time_step"]))
    f = discrete_force_step(
        k_pf, k_vf, f_start=f_start, f_desired=f_desired, num_steps=steps, **constants
    )
    t = np.arange(steps + 1) * constants["time_step"]
    m = step_response(t, f, f_desired, 0.0)
    out["overshoot_discrete"] = m["overshoot"]
    out["t_s_discrete"] = math.inf if math.isnan(m["settling_time"]) else m["settling_time"]
    return {k: (math.inf if isinstance(v, float) and math.isnan(v) else v) for k, v in out.items()}


def case(params: dict) -> CaseResult:
    """One force step; module-level so sweep workers can import it."""
    from workbench.diagrams import get_scenario

    entry = get_scenario(SCENARIO)
    overrides = json.loads(params["overrides"])
    k_pf, zeta = float(params["k_pf"]), float(params["zeta"])
    k_vf = zeta * 2.0 * math.sqrt(k_pf)
    overrides.update(
        {
            "force_control.k_pf": k_pf,
            "force_control.k_vf": k_vf,
            "contact.damping": float(params["tissue_damping"]),
        }
    )
    scenario = entry.load(overrides)
    constants = loop_constants(scenario)
    f_d = scenario.force_control.desired_force
    # Size the record from the discrete model (started from ≈ c·h), so slow loops settle too.
    guess = predictions(k_pf, k_vf, constants, 10.0, f_d, RECORD_MAX)["t_s_discrete"]
    record = (
        RECORD_MAX
        if not math.isfinite(guess)
        else min(RECORD_MAX, max(RECORD_MIN, RECORD_FACTOR * guess))
    )
    t_switch = scenario.force_control.switch_time
    overrides.update({"duration": t_switch + record, "path.dwell_time": t_switch + record})
    scenario = entry.load(overrides)
    run, _ = entry.simulate(scenario, progress=False)
    f_n = run.contact[:, 4]
    # The law acts from the first step after the scheduled time; F_n there is still the
    # position-mode force, the step's start.
    t_step = run.switch_time
    i0 = int(np.searchsorted(run.t, t_step - 1e-9))
    f_start = float(f_n[i0])
    measured = step_response(run.t, f_n, f_d, t_step)
    # A response still outside the band at the record's end: t_s = ∞ (NaN marks a failed case).
    t_s = measured["settling_time"]
    metrics = {
        "k_vf": k_vf,
        "f_start_N": f_start,
        "switch_time_s": t_step,
        "record_s": record,
        "overshoot": measured["overshoot"],
        "t_s": math.inf if math.isnan(t_s) else t_s,
        "steady_error_rel": measured["steady_error_rel"],
    }
    metrics.update(predictions(k_pf, k_vf, constants, f_start, f_d, float(run.t[-1] - t_step)))
    model = discrete_force_step(
        k_pf, k_vf, f_start=f_start, f_desired=f_d, num_steps=len(run.t) - 1 - i0, **constants
    )
    metrics["max_dev_discrete_N"] = float(np.max(np.abs(f_n[i0:] - model)))
    metrics["real_time_factor"] = float(run.t[-1] / run.wall_time)
    in_arm = run.t >= t_switch - 0.05
    series = {
        "t": run.t[in_arm] - t_step,
        "f_normal": f_n[in_arm],
        "tool_d": run.tool_joint[in_arm, 0],
        "tool_force": run.tool_force[in_arm],
        "mode": run.mode[in_arm],
    }
    return CaseResult(metrics=metrics, series=series)


def _cases(quick: bool, tissue_damping: float) -> tuple[list[dict], list[str]]:
    k_pfs = QUICK_K_PF if quick else K_PF
    zetas, zeta_k_pf = (QUICK_ZETAS, QUICK_ZETA_K_PF) if quick else (ZETAS, ZETA_K_PF)
    undamped_tissue = QUICK_ZETA_K_PF if quick else K_PF
    wanted = [(k, 1.0, tissue_damping) for k in k_pfs]
    wanted += [(k, z, tissue_damping) for k in zeta_k_pf for z in zetas]
    wanted += [(k, 1.0, 0.0) for k in undamped_tissue]
    cases, ids = [], []
    for k, z, damping in dict.fromkeys(wanted):  # ζ = 1 cases are in two groups: run once
        cases.append({"k_pf": k, "zeta": z, "tissue_damping": damping})
        ids.append(f"kpf{k:g}_zeta{z:g}_kv{damping:g}")
    return cases, ids


def cases(quick: bool = False, overrides: dict | None = None) -> StudyCases:
    """The k_pf sweep, the ζ sweeps and the undamped-tissue cases (each pair once), the
    scenario checked first."""
    from workbench.diagrams import get_scenario

    settings = {**STEP, **(overrides or {})}
    scenario = get_scenario(SCENARIO).check(settings)  # bad input fails here, not in a worker
    params, ids = _cases(quick, scenario.contact.damping)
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
    from workbench.studies.puma_force_gains_plots import plots

    spec = cases(quick, overrides)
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
        records = {r.id: r for r in result.records}
        rows = [{**r.params, **r.metrics, "id": r.id} for r in result.records]
        # fixed for every case, and already in summary["parameters"]
        for row in rows:
            row.pop("overrides")
        k_v = scenario.contact.damping
        groups = {
            "kpf_sweep": [x["id"] for x in rows if x["zeta"] == 1.0 and x["tissue_damping"] == k_v],
            "zeta_sweeps": {
                f"{k:g}": [x["id"] for x in rows if x["k_pf"] == k and x["tissue_damping"] == k_v]
                for k in (QUICK_ZETA_K_PF if quick else ZETA_K_PF)
            },
            "undamped_tissue": [x["id"] for x in rows if x["tissue_damping"] != k_v],
        }
        by_id = {x["id"]: x for x in rows}
        summary = {
            "study": NAME,
            "quick": quick,
            "scenario": SCENARIO,
            "parameters": scenario_to_dict(scenario),
            "loop_constants": loop_constants(scenario),
            "overshoot_limit": OVERSHOOT_LIMIT,
            "groups": groups,
            "cases": by_id,
            "fastest_non_oscillating": {
                k: fastest_non_oscillating([by_id[i] for i in ids_])
                for k, ids_ in groups["zeta_sweeps"].items()
            },
            "provenance": provenance(),
        }
        plots(tmp, records, by_id, groups, scenario)
        write_json(tmp / "summary.json", summary)
    return summary


def fastest_non_oscillating(rows: list[dict], limit: float = OVERSHOOT_LIMIT) -> dict:
    """The case with the shortest settling time among those overshooting less than `limit`."""
    ok = [r for r in rows if r["overshoot"] < limit and math.isfinite(r["t_s"])]
    if not ok:
        return {}
    best = min(ok, key=lambda r: r["t_s"])
    strict = [r for r in rows if r["overshoot"] == 0.0 and math.isfinite(r["t_s"])]
    best_strict = min(strict, key=lambda r: r["t_s"]) if strict else None
    return {
        "zeta": best["zeta"],
        "zeta_eff": best["zeta_eff"],
        "zeta_eq": best["zeta_eq"],
        "t_s": best["t_s"],
        "overshoot": best["overshoot"],
        "t_s_at_zeta_1": next((r["t_s"] for r in rows if r["zeta"] == 1.0), None),
        "zeta_no_overshoot": best_strict["zeta"] if best_strict else None,
        "t_s_no_overshoot": best_strict["t_s"] if best_strict else None,
    }


def claims(summary: dict) -> list[ClaimResult]:
    parts, heads, checks = [], [], []
    limit = summary["overshoot_limit"]
    for key, best in summary["fastest_non_oscillating"].items():
        # A sweep with no case under the limit cannot show ζ = 1 fastest: a failed check.
        checks.append(
            Check(
                case=f"ζ sweep at k_pf = {key} 1/s²",
                quantity=f"nominal ζ of the fastest response with overshoot < {limit:.0%}",
                measured=best["zeta"] if best else math.nan,
                comparison="==",
                threshold=1.0,
            )
        )
        if not best:
            heads.append(f"none (k_pf = {key})")
            continue
        heads.append(f"{best['zeta']:g} (k_pf = {key}, ζ_eq {best['zeta_eq']:.2f})")
        parts.append(
            f"k_pf = {key} 1/s²: fastest with overshoot < {limit:.0%} at nominal ζ = "
            f"{best['zeta']:g} (ζ_eff = {best['zeta_eff']:.2f}, discrete ζ_eq = "
            f"{best['zeta_eq']:.2f}): t_s = {best['t_s'] * 1e3:.0f} ms against "
            f"{best['t_s_at_zeta_1'] * 1e3:.0f} ms at ζ = 1; with no overshoot at all at "
            f"ζ = {best['zeta_no_overshoot']:g} ({best['t_s_no_overshoot'] * 1e3:.0f} ms)"
        )
    cases = summary["cases"]
    sweep = [cases[i] for i in summary["groups"]["kpf_sweep"]]
    ratios = [r["t_s"] / r["t_s_critical_theory"] for r in sweep]
    zeq = [r["zeta_eq"] for r in sweep]
    parts.append(
        f"with k_vf = 2√k_pf (k_pf {min(r['k_pf'] for r in sweep):g}–"
        f"{max(r['k_pf'] for r in sweep):g}) no case overshoots (max "
        f"{max(r['overshoot'] for r in sweep):.1%}), ζ_eq = {min(zeq):.2f}–{max(zeq):.2f}, "
        f"and t_s is {min(ratios):.2f}–{max(ratios):.2f}× (13)'s 5.83/√k_pf"
    )
    return [
        ClaimResult(
            claim="C4",
            ours=f"fastest with overshoot < {limit:.0%} at nominal ζ = " + ", ".join(heads),
            criterion=f"Judged on the nominal ζ = k_vf/(2√k_pf) of (13): in each ζ sweep the "
            f"fastest response overshooting less than {limit:.0%} (the settling band) must be "
            "the one at ζ = 1 (k_vf = 2√k_pf). ζ_eff, ζ_eq and the k_pf sweep are reported, "
            "not judged.",
            checks=checks,
            detail="; ".join(parts),
            links=[
                f"{NAME}/zeta_sweep.png",
                f"{NAME}/settling_vs_kpf.png",
                f"{NAME}/force_responses.png",
                f"{NAME}/summary.json",
            ],
            note="C4 is true of (13) itself, but the loop as built is damped more than k_vf "
            "says: the tissue's k_v·ẋ in f_e adds k_pf·k_v/k_p, the sampled (one-step-old) "
            "f_e adds ≈ h·k_p/m = 26.7 1/s, so ζ_eff = (k_vf + k_pf·k_v/k_p + h·k_p/m)/"
            "(2√k_pf); the implicit tissue damper also acts as an unmodelled mass ≈ h·k_v, "
            "which the exact discrete poles (ζ_eq) hold. k_vf = 2√k_pf is therefore "
            "overdamped, and the fastest response without (or with < 2 %) overshoot comes at "
            "a nominal ζ well below 1, where ζ_eq ≈ 0.8–1: the claim holds for the loop's "
            "effective damping, not for the gain k_vf = 2√k_pf. The 1-DOF discrete model "
            "reproduces the PUMA's force to < 0.04 N; the continuous closed forms at ζ_eff "
            "overestimate t_s by 20–60 %. 'holds' is judged on the nominal ζ.",
        )
    ]


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=(SCENARIO,),
    run=run,
    claims=claims,
    typical_seconds=(29, 6),
    cases=cases,
)
