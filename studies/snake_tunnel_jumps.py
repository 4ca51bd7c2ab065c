"""The tunnel planner's reference in study `snake-tunnel` (`workbench.studies.snake_tunnel`),
claim C8: its exact acceleration jumps (`workbench.snake_metrics.exact_jumps`) and the
continuity of q, q̇, q̈* at the scenario's sampling period and at 1/REFINE of it.
"""

from __future__ import annotations

import numpy as np

from workbench.snake_metrics import exact_jumps, find_jumps, step_continuity

#: The reference is re-planned with its period divided by this to see what continuity means:
#: steps of q, q̇ shrink with the period, the jumps of q̈ do not.
REFINE = 4
#: find_jumps threshold on q̈*, relative to max|q̈*| of the run.
JUMP_THRESHOLD = 1e-3


def _mass_matrix_function(scenario):
    from pydrake.multibody.plant import MultibodyPlant

    from workbench.snake_model import AddSnake

    plant = MultibodyPlant(0.0)
    AddSnake(
        plant,
        link_lengths=scenario.arm.lengths(),
        link_masses=scenario.arm.masses(),
        link_radius=scenario.arm.link_radius,
        carriage_mass=scenario.arm.carriage_mass,
        contact=None,
    )
    plant.Finalize()
    context = plant.CreateDefaultContext()

    def mass_matrix(q):
        plant.SetPositions(context, q)
        return plant.CalcMassMatrix(context)

    return mass_matrix


def plan_analysis(scenario) -> tuple[object, list[dict], dict]:
    """The plan of one run, its exact acceleration jumps, and the continuity of its reference
    at the scenario's sampling period and at 1/REFINE of it."""
    import dataclasses

    from workbench.diagrams.snake_tunnel import PlanSnakePath

    plan = PlanSnakePath(scenario)
    events = exact_jumps(
        plan.path,
        plan.link_lengths,
        plan.times,
        plan.s_tip,
        plan.motion.solution.arc_lengths,
        mass_matrix=_mass_matrix_function(scenario),
    )
    period = scenario.motion.reference_period
    fine = dataclasses.replace(
        scenario, motion=dataclasses.replace(scenario.motion, reference_period=period / REFINE)
    )
    fine_plan = PlanSnakePath(fine)
    revolute = slice(3, None)
    continuity = {"reference_period_s": period, "refine": REFINE}
    steps = {}
    for label, p in (("coarse", plan), ("fine", fine_plan)):
        for what, x, rate in (("q", p.q, p.v), ("v", p.v, p.a)):
            c = step_continuity(p.times, x[:, revolute], rate[:, revolute])
            steps[(label, what)] = c
            continuity[f"{what}_{label}_step_ratio"] = c["worst_ratio"]
        steps[(label, "a")] = float(np.abs(np.diff(p.a[:, revolute], axis=0)).max())
    for what in ("q", "v"):
        continuity[f"{what}_largest_step"] = float(steps[("coarse", what)]["largest_step"].max())
        continuity[f"{what}_largest_step_fine"] = float(steps[("fine", what)]["largest_step"].max())
        continuity[f"{what}_step_shrink"] = (
            continuity[f"{what}_largest_step"] / continuity[f"{what}_largest_step_fine"]
        )
    continuity["a_largest_step"] = steps[("coarse", "a")]
    continuity["a_largest_step_fine"] = steps[("fine", "a")]
    continuity["a_step_shrink"] = steps[("coarse", "a")] / steps[("fine", "a")]
    # Jumps seen in the sampled reference (independent of the geometry) against the exact ones.
    a = plan.a[:, revolute]
    detected = find_jumps(plan.times, a, JUMP_THRESHOLD * np.abs(a).max())
    intervals = {e["sample_interval"] for e in events}
    matched = [
        d for d in detected if {d["interval"] - 1, d["interval"], d["interval"] + 1} & intervals
    ]
    continuity["sampled_jumps_detected"] = len(detected)
    continuity["sampled_jumps_at_exact_events"] = len(matched)
    return plan, events, continuity


def jump_summary(events: list[dict], names: list[str]) -> dict:
    """The exact jumps of one run in brief: counts by kind, the closed form's largest error,
    the largest jumps of a joint point, of a joint and of a torque, the tip's segment → arc."""
    if not events:
        return {"count": 0}
    by_kind: dict[str, int] = {}
    for e in events:
        by_kind[e["kind"]] = by_kind.get(e["kind"], 0) + 1
    error = max(abs(e["point_jump_m_per_s2"] - e["predicted_point_jump_m_per_s2"]) for e in events)
    largest_point = max(events, key=lambda e: e["point_jump_m_per_s2"])
    largest_joint = max(events, key=lambda e: abs(e["largest_joint_jump_rad_per_s2"]))
    largest_torque = max(events, key=lambda e: abs(e.get("largest_torque_jump_N_m", 0.0)))
    tips = [
        e for e in events if e["joint_point_name"].endswith("(tip)") and e["kind"] == "segment→arc"
    ]

    def brief(e):
        keys = (
            "time_s",
            "joint_point_name",
            "transition",
            "joint_speed_m_per_s",
            "point_jump_m_per_s2",
            "predicted_point_jump_m_per_s2",
            "largest_joint",
            "largest_joint_jump_rad_per_s2",
            "largest_torque_joint",
            "largest_torque_jump_N_m",
        )
        return {k: e[k] for k in keys if k in e}

    return {
        "count": len(events),
        "by_kind": by_kind,
        "closed_form_max_error_m_per_s2": error,
        "largest_point_jump": brief(largest_point),
        "largest_joint_jump": brief(largest_joint),
        "largest_torque_jump": brief(largest_torque),
        "tip_segment_to_arc": [brief(e) for e in tips],
    }


def jump_columns(events: list[dict], names: list[str]) -> dict:
    """The columns of `jumps_<id>.csv`: one row per exact jump."""
    columns = {
        k: np.array([e[k] for e in events], float)
        for k in (
            "time_s",
            "joint_point",
            "break_s",
            "joint_speed_m_per_s",
            "point_jump_m_per_s2",
            "predicted_point_jump_m_per_s2",
            "link_ahead_angle_rad",
            "largest_joint_jump_rad_per_s2",
            "largest_torque_jump_N_m",
        )
    }
    for j, name in enumerate(names):
        columns[f"delta_qddot_{name}"] = np.array([e["delta_qddot"][j] for e in events])
        columns[f"delta_torque_{name}"] = np.array([e["delta_torque"][j] for e in events])
    return columns
