"""Formula (7) (knot count vs force error) and the `puma-knots` study (claim C3)."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from workbench.contact.surfaces import SphereSurface
from workbench.errors import WorkbenchInputError
from workbench.knot_error import (
    bisection_point_count,
    chord_mean_sag,
    chord_sag,
    knot_passage_times,
    knot_sag,
    knot_value,
    one_sided_limits,
    path_mean,
    reduction_factor,
    relative_deviation,
    small_angle_reduction,
    text_sag,
)
from workbench.planning.surface_paths import SurfacePathConfig, knot_points
from workbench.planning.time_laws import quintic_blend

R, H = 0.12, 0.005


def _mid_chord_excess(radius: float, angle: float) -> float:
    """Sag by construction: two points on the circle, distance of their midpoint inside it."""
    a = radius * np.array([math.cos(-angle / 2), math.sin(-angle / 2)])
    b = radius * np.array([math.cos(angle / 2), math.sin(angle / 2)])
    return radius - float(np.linalg.norm(0.5 * (a + b)))


@pytest.mark.parametrize("angle", [0.01, 0.3, math.pi / 6, math.pi / 2, 2.0, math.pi])
def test_chord_sag_is_the_midpoint_distance(angle):
    assert chord_sag(R, angle) == pytest.approx(_mid_chord_excess(R, angle), rel=1e-12)
    # The two forms of the text's x1: 2R·sin²(φ/4) = R(1 − cos(φ/2)).
    assert chord_sag(R, angle) == pytest.approx(R * (1 - math.cos(angle / 2)), rel=1e-12)


def test_one_segment_is_the_whole_chord_and_depth_shrinks_the_circle():
    assert text_sag(R, math.pi, 1) == pytest.approx(R, rel=1e-12)  # through the centre
    assert text_sag(R, math.pi / 6, 1) == pytest.approx(_mid_chord_excess(R, math.pi / 6))
    assert knot_sag(R, 0.0, math.pi, 6) == pytest.approx(text_sag(R, math.pi, 6), rel=1e-12)
    # Knots at depth h lie on the circle R − h: the sag scales by (R − h)/R.
    assert knot_sag(R, H, math.pi, 6) / text_sag(R, math.pi, 6) == pytest.approx((R - H) / R)
    # 1.2.9's 7 knots: x1 = 0.115·(1 − cos 15°) = 3.9185 mm.
    assert knot_sag(R, H, math.pi, 6) == pytest.approx(3.91853e-3, rel=1e-5)


@pytest.mark.parametrize("n", [3, 6, 12])
def test_knot_sag_matches_the_planners_knots(n):
    """Mid-chord immersion of the planner's own knots (sphere, tilted arc) is h + x1."""
    sphere = SphereSurface()
    config = SurfacePathConfig(
        knots=n + 1, depth=H, arc_angle=math.pi, arc_tilt=0.785, interpolation="segments"
    )
    knots, _ = knot_points(sphere, config)
    centre = np.asarray(sphere.center)
    mids = 0.5 * (knots[1:] + knots[:-1])
    immersion = sphere.radius - np.linalg.norm(mids - centre, axis=1)
    np.testing.assert_allclose(immersion, H + knot_sag(R, H, math.pi, n), rtol=1e-10)


def test_reduction_factor_hand_values():
    assert reduction_factor(math.pi, 1) == 1.0
    # φ = π, n = 2: sin²(π/8)/sin²(π/4) = (1 − cos(π/4))/(1 − cos(π/2)) = 1 − √2/2.
    assert reduction_factor(math.pi, 2) == pytest.approx(1 - math.sqrt(2) / 2, rel=1e-12)
    # It is the sag ratio, and relative to n₀ the ratio of the two factors.
    assert reduction_factor(math.pi, 6) == pytest.approx(text_sag(R, math.pi, 6) / R)
    assert reduction_factor(math.pi, 12, 3) == pytest.approx(
        reduction_factor(math.pi, 12) / reduction_factor(math.pi, 3)
    )


@pytest.mark.parametrize("n", [2, 5, 10, 40])
def test_reduction_factor_is_one_over_n_squared_for_small_angles(n):
    m = reduction_factor(1e-3, n)
    assert m == pytest.approx(small_angle_reduction(n), rel=1e-6)
    assert small_angle_reduction(n) == pytest.approx(1 / n**2, rel=1e-15)
    # On the π arc it exceeds 1/n²: sin(x/n)/sin(x) > 1/n for 0 < x ≤ π/4 (sin is concave).
    assert reduction_factor(math.pi, n) > 1 / n**2


def test_bisection_point_count_is_two_to_the_levels_plus_one():
    assert [bisection_point_count(k) for k in range(6)] == [2, 3, 5, 9, 17, 33]


@pytest.mark.parametrize("angle", [0.05, math.pi / 6, math.pi / 3, 2.5])
def test_chord_mean_sag_by_quadrature(angle):
    rho = R - H
    a, d = rho * math.sin(angle / 2), rho * math.cos(angle / 2)
    mean = quad(lambda s: rho - math.hypot(d, s), -a, a)[0] / (2 * a)
    assert chord_mean_sag(rho, angle) == pytest.approx(mean, rel=1e-9)
    if angle < 0.1:  # a parabola's mean is 2/3 of its peak
        assert chord_mean_sag(rho, angle) / chord_sag(rho, angle) == pytest.approx(2 / 3, rel=1e-3)


def test_knot_passage_times_follow_the_quintic_law():
    knots = np.array([[0, 0, 0], [1, 0, 0], [1, 2, 0], [1, 2, 1.0]])  # fractions 0, ¼, ¾, 1
    times = knot_passage_times(knots, (1.0, 3.0))
    assert times[0] == 1.0 and times[-1] == 3.0
    np.testing.assert_allclose(quintic_blend((times - 1.0) / 2.0), [0, 0.25, 0.75, 1], atol=1e-10)
    # The law is symmetric: fractions ¼ and ¾ are passed at mirrored times.
    assert times[1] - 1.0 == pytest.approx(3.0 - times[2], abs=1e-9)


def test_knot_value_recovers_the_stiffness_term_at_a_corner():
    """y = c·δ + k·δ̇ on a V-shaped, curved immersion: the mean of the one-sided limits is
    c·δ(knot), though k·δ̇ jumps there, even with the knot time off by the drives' lag."""
    c, k, v, slope, curv = 1e4, 100.0, 0.2, 0.26, 0.4
    t = np.arange(0.0, 0.4, 0.001)
    tk = 0.2
    s = t - tk
    delta = H + slope * v * np.abs(s) - 0.5 * curv * s**2
    ddelta = slope * v * np.sign(s) - curv * s
    y = c * delta + k * ddelta
    left, right = one_sided_limits(t, y, tk, gap=0.015, width=0.03)
    assert right - left == pytest.approx(2 * k * slope * v, rel=1e-3)
    for lag in (0.0, 0.0025, -0.003):
        # The slopes ±c·s·v cancel in the mean; what is left of a misplaced knot time is
        # the curvature's −k·κ·lag − c·κ·lag²/2 (0.1 N for 2.5 ms).
        expected = c * (H - 0.5 * curv * lag**2) - k * curv * lag
        value = knot_value(t, y, tk + lag, gap=0.015, width=0.03)
        assert value == pytest.approx(expected, abs=1e-6)
        assert value == pytest.approx(c * H, abs=0.15)


def test_path_mean_weights_by_speed():
    t = np.linspace(0.0, 2.0, 2001)
    speed = np.where(t < 1.0, 1.0, 3.0)
    y = np.where(t < 1.0, 10.0, 20.0)
    assert path_mean(t, y, speed, (0.0, 2.0)) == pytest.approx((10 + 3 * 20) / 4, rel=2e-3)
    assert path_mean(t, np.full_like(t, 7.0), 1 + t, (0.5, 1.5)) == pytest.approx(7.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: text_sag(R, math.pi, 0),
        lambda: text_sag(R, math.pi, 2.0),
        lambda: knot_sag(R, 0.2, math.pi, 3),
        lambda: reduction_factor(0.0, 3),
        lambda: chord_mean_sag(R, math.pi),
        lambda: bisection_point_count(-1),
        lambda: relative_deviation(1.0, 0.0),
        lambda: knot_passage_times(np.zeros((1, 3)), (0, 1)),
        lambda: one_sided_limits(np.arange(10.0), np.arange(10.0), 5.0, gap=1.0, width=1.0),
    ],
)
def test_bad_input_raises(call):
    with pytest.raises(WorkbenchInputError):
        call()


# --- the study ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def quick_summary(tmp_path_factory):
    from workbench.studies import puma_knots

    out = tmp_path_factory.mktemp("study") / puma_knots.NAME
    summary = puma_knots.run(out, quick=True, executor="serial")
    return out, summary


@pytest.mark.slow
def test_quick_study_writes_its_folder(quick_summary):
    out, summary = quick_summary
    for name in (
        "cases.csv",
        "knot_sweep.csv",
        "summary.json",
        "error_vs_segments.png",
        "ratio_vs_m.png",
        "normal_force.png",
    ):
        assert (out / name).is_file(), name
    assert json.loads((out / "summary.json").read_text())["study"] == "puma-knots"
    assert summary["parameters"]["kv"]["path"]["arc_angle"] == pytest.approx(math.pi)
    assert summary["parameters"]["kv"]["path"]["interpolation"] == "segments"


@pytest.mark.slow
def test_frictionless_kelvin_voigt_error_is_c_times_x1(quick_summary):
    """Law (9) is linear: the peak force error is c·x1 and falls as m(n)/m(n₀)."""
    _, summary = quick_summary
    rows = summary["cases"]["kv_frictionless"]
    for r in rows.values():
        assert r["peak_error_N"] == pytest.approx(
            1e4 * knot_sag(R, H, math.pi, r["segments"]), rel=0.10
        )
        assert r["peak_error_ratio"] == pytest.approx(r["m_ratio"], rel=0.10)
        # The force at the knots is c·h (to the arm's gravity sag of ~1 N).
        assert r["knot_force_mean_N"] == pytest.approx(50.0, abs=2.0)
    errors = [r["peak_error_N"] for r in rows.values()]
    assert errors == sorted(errors, reverse=True)


@pytest.mark.slow
def test_friction_adds_saps_sliding_term_and_claim_holds(quick_summary):
    """With f = 0.25 SAP adds ≈ c·(δt + τ)·f·|v| everywhere; measured from the knots, the
    error is again c·x1, so C3 holds on the text's values."""
    from workbench.studies import puma_knots

    _, summary = quick_summary
    kv, free = summary["cases"]["kv"], summary["cases"]["kv_frictionless"]
    for n, r in kv.items():
        lift = r["peak_force_N"] - free[n]["peak_force_N"]
        assert lift == pytest.approx(r["sap_friction_normal_N"], rel=0.15)
        assert r["peak_error_over_knots_N"] == pytest.approx(r["predicted_error_N"], rel=0.10)
    (claim,) = puma_knots.claims(summary)
    assert claim.claim == "C3" and claim.verdict == "✓"


@pytest.mark.slow
def test_claim_c3_checks_every_n_of_both_kelvin_voigt_groups(quick_summary):
    from workbench.claims import CELL_LIMIT
    from workbench.studies import puma_knots

    out, summary = quick_summary
    (claim,) = puma_knots.claims(summary)
    assert len(claim.ours) < CELL_LIMIT
    tol = puma_knots.TOLERANCE
    # Two checks per n (the error against c·x1, its ratio against m) in each Kelvin–Voigt
    # group; hydroelastic is not judged (a quick run has none).
    expected = [
        f"{g}, n = {n}" for g in ("kv", "kv_frictionless") for n in puma_knots.QUICK_SEGMENTS
    ]
    assert [c.case for c in claim.checks] == [case for case in expected for _ in range(2)]
    assert all(c.comparison == "in" and c.threshold == (-tol, tol) for c in claim.checks)
    for check in claim.checks:
        group, n = check.case.split(", n = ")
        row = summary["cases"][group][n]
        assert check.measured in {
            row["deviation_peak_over_knots"] if group == "kv" else row["deviation_peak"],
            row["deviation_ratio_over_knots_vs_m"]
            if group == "kv"
            else row["deviation_ratio_peak_vs_m"],
        }
    assert "n=3:" in claim.detail and claim.criterion
    for link in claim.links:  # relative to the reports folder, the study folder's parent
        assert (out.parent / link).is_file(), link


@pytest.mark.slow
def test_claim_c3_fails_when_one_n_strays_from_formula_7(quick_summary):
    from workbench.studies import puma_knots

    _, summary = quick_summary
    (before,) = puma_knots.claims(summary)
    n = str(summary["segments"][-1])
    flipped = copy.deepcopy(summary)
    flipped["cases"]["kv"][n]["deviation_peak_over_knots"] = 2 * summary["tolerance"]
    (after,) = puma_knots.claims(flipped)
    failed = [c for c, old in zip(after.checks, before.checks) if c.passed != old.passed]
    assert [(c.case, c.passed) for c in failed] == [(f"kv, n = {n}", False)]
    assert before.verdict == "✓" and after.verdict == "~"
