"""The force-error metrics of one case of study `puma-knots` (`workbench.studies.puma_knots`)
against formula (7); `workbench.knot_error` holds the formulas."""

from __future__ import annotations

import numpy as np

from workbench.knot_error import (
    chord_mean_sag,
    knot_passage_times,
    knot_sag,
    knot_value,
    path_mean,
    relative_deviation,
    text_sag,
)
from workbench.planning.surface_paths import make_surface

#: One-sided knot-force fits skip this long after/before a knot (the arm rounds the corner
#: over ≈ 10 ms) and fit this long a window [s].
KNOT_GAP, KNOT_WIDTH = 0.015, 0.030


def case_metrics(run, scenario) -> dict:
    """Force-error metrics of one run against (7); see `workbench.studies.puma_knots`."""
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
    from workbench.contact.calibration import static_normal_forces

    surface = make_surface(scenario.path.surface)
    h = scenario.path.depth
    F_h, F_x1, F_sag = static_normal_forces(surface, scenario.contact, [h, h + x1, h + mean_sag])
    return float(F_x1 - F_h), float(F_sag - F_h)
