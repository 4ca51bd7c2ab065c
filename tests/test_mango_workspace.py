"""ManGo workspace metrics (claim C6) and the mango-workspace study."""

import copy
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import minimize

from workbench import mango_workspace as ws
from workbench.claims import CELL_LIMIT
from workbench.errors import WorkbenchInputError
from workbench.kinematics import mango
from workbench.studies import mango_workspace as study

DEG = np.pi / 180.0
Q2 = ws.square_placements()["outside Q2"]


def test_placements_put_the_axis_100_mm_from_two_bounding_lines():
    placements = ws.square_placements()
    assert len(placements) == 16
    for name, sq in placements.items():
        assert sq.x[1] - sq.x[0] == pytest.approx(0.5) and sq.y[1] - sq.y[0] == pytest.approx(0.5)
        # distances from the axis (origin) to the four edge lines: two of them are 0.1 m
        edges = np.abs([sq.x[0], sq.x[1], sq.y[0], sq.y[1]])
        assert min(edges[:2]) == pytest.approx(0.1) and min(edges[2:]) == pytest.approx(0.1)
        inside_x, inside_y = sq.x[0] < 0 < sq.x[1], sq.y[0] < 0 < sq.y[1]
        kind = name.split()[0]
        assert (inside_x + inside_y) == {"outside": 0, "mixed": 1, "inside": 2}[kind]
    assert (Q2.x, Q2.y) == ((-0.6, -0.1), (0.1, 0.6))


def test_appendix1_path_runs_corner_to_corner_of_q2_within_the_strokes():
    p = ws.appendix1_path([0.0, 5.0])
    assert_allclose(p, [[-0.545, 0.175], [-0.175, 0.545]], atol=1e-12)
    t = np.linspace(0, 5, 201)
    path = ws.appendix1_path(t)
    assert np.all((path[:, 0] >= Q2.x[0]) & (path[:, 0] <= Q2.x[1]))
    assert np.all((path[:, 1] >= Q2.y[0]) & (path[:, 1] <= Q2.y[1]))
    result = ws.coverage(path[:, 0], path[:, 1], +1)
    assert result["all_covered"]
    # the path's IK never leaves the stroke ranges: also the raising IK accepts it
    mango.inverse_kinematics(np.column_stack([path, np.zeros(len(t))]), +1)
    assert not ws.coverage(path[:, 0], path[:, 1], -1)["all_covered"]


def test_angular_span_wraps():
    assert ws.angular_span(np.radians([350.0, 10.0, 0.0]))[0] == pytest.approx(20 * DEG)
    span, start = ws.angular_span(np.radians([10.0, 100.0, 40.0]))
    assert (span, start) == (pytest.approx(90 * DEG), pytest.approx(10 * DEG))
    with pytest.raises(WorkbenchInputError):
        ws.angular_span([])


def _theta1_extreme(square, elbow, sign):
    """Independent: extreme of θ1 = atan2(y, x) − elbow·acos(r/2l) over the box, by L-BFGS-B."""

    def f(v):
        theta1 = np.arctan2(v[1], v[0]) - elbow * np.arccos(np.hypot(*v) / (2 * mango.L))
        return sign * theta1

    starts = [(x, y) for x in np.linspace(*square.x, 5) for y in np.linspace(*square.y, 5)]
    best = min(
        (minimize(f, s, bounds=[square.x, square.y], method="L-BFGS-B") for s in starts),
        key=lambda r: r.fun,
    )
    return sign * best.fun


def test_travel_needed_by_the_square_matches_closed_forms():
    x, y = ws.square_grid(Q2, 401)
    result = ws.travel_check(x, y, +1)
    # θ2 = 2·acos(r/2l) from (23): near corner r = 0.1√2, far corner r = 0.6√2
    theta2 = 2 * np.arccos(np.array([0.6, 0.1]) * np.sqrt(2) / (2 * mango.L))
    assert result["span_deg"][1] == pytest.approx(np.degrees(theta2[1] - theta2[0]), abs=1e-9)
    assert result["span_deg"][1] == pytest.approx(122.977, abs=1e-3)
    theta1 = [_theta1_extreme(Q2, +1, s) for s in (+1, -1)]
    assert result["span_deg"][0] == pytest.approx(np.degrees(theta1[1] - theta1[0]), abs=0.01)
    assert result["fits"] and np.all(result["margin_deg"] > 3.0)
    assert_allclose(result["margin_deg"], (np.array([95.0, 130.0]) - result["span_deg"]) / 2)
    # the square with the axis inside it needs θ1 all the way round
    inside = ws.square_placements()["inside Q1"]
    assert not ws.travel_check(*ws.square_grid(inside, 51), +1)["fits"]


def test_coverage_of_q2_against_closed_forms():
    n = 301
    x, y = ws.square_grid(Q2, n)
    c = ws.coverage(x, y, +1)
    limits = mango.JOINT_LIMITS
    r_reach = 2 * mango.L * np.cos(limits[1, 0] / 2)  # θ2 ≥ 48.44° ⇔ r ≤ 0.8208 m
    assert r_reach == pytest.approx(ws.reach_radii(limits)[1])
    assert c["failing_by_joint"][1] == int((np.hypot(x, y) > r_reach).sum()) > 0
    # joint 2's least margin: the far corner's θ2 against 48.44°
    theta2_far = 2 * np.arccos(0.6 * np.sqrt(2) / (2 * mango.L))
    assert c["joint_margin_lower_deg"][1] == pytest.approx(np.degrees(theta2_far - limits[1, 0]))
    assert c["joint_margin_lower_deg"][1] == pytest.approx(-9.497, abs=1e-3)
    # joint 1's least margin from the independent minimum of θ1 over the box
    theta1_min = _theta1_extreme(Q2, +1, +1)
    assert c["joint_margin_lower_deg"][0] == pytest.approx(
        np.degrees(theta1_min - limits[0, 0]), abs=0.01
    )
    # stroke margins are the strokes (21)–(22) at those angles
    q_needed = mango.cylinder_strokes(np.array([theta1_min, theta2_far]))
    assert_allclose(c["stroke_margin_extended_mm"], 1e3 * (mango.STROKE - q_needed), atol=0.02)
    assert not c["all_covered"] and c["covered_points"] == n * n - len(
        np.flatnonzero(~c["covered"])
    )
    # every listed failing point really fails the raising IK
    for px, py in c["failing_points_listed"]:
        with pytest.raises(WorkbenchInputError):
            mango.inverse_kinematics([px, py, 0.0], +1)


def test_area_beyond_radius():
    unit = ws.Square((0.0, 1.0), (0.0, 1.0))
    assert ws.area_beyond_radius(unit, 1.0) == pytest.approx(1 - np.pi / 4, abs=1e-12)
    assert ws.area_beyond_radius(Q2, 0.9) == pytest.approx(0.0, abs=1e-15)
    assert ws.area_beyond_radius(Q2, 0.1) == pytest.approx(0.25, abs=1e-15)
    r = ws.reach_radii(mango.JOINT_LIMITS)[1]
    centres = lambda lo, hi: lo + (np.arange(2000) + 0.5) * (hi - lo) / 2000  # noqa: E731
    x, y = np.meshgrid(centres(*Q2.x), centres(*Q2.y))  # midpoint rule, cells of 0.25 mm
    fraction = np.mean(np.hypot(x, y) > r)
    assert ws.area_beyond_radius(Q2, r) / 0.25 == pytest.approx(fraction, rel=0.01)


def test_rotation_window_turns_joint_1_into_range():
    x, y = ws.square_grid(Q2, 201)
    lo, hi = ws.rotation_window(x, y, +1)
    assert np.degrees([lo, hi]) == pytest.approx([5.25, 11.02], abs=0.01)
    assert hi - lo == pytest.approx(
        np.diff(mango.JOINT_LIMITS[0])[0] - ws.travel_check(x, y, +1)["span_deg"][0] * DEG
    )
    for psi, expect in ((lo, 0.0), (hi, 0.0), ((lo + hi) / 2, (hi - lo) / 2)):
        c, s = np.cos(psi), np.sin(psi)
        result = ws.coverage(c * x - s * y, s * x + c * y, +1)
        assert result["failing_by_joint"][0] == 0
        assert result["least_joint_margin_deg"][0] == pytest.approx(np.degrees(expect), abs=1e-6)
        assert result["failing_by_joint"][1] > 0  # joint 2 does not care about turns
    assert ws.rotation_window(*ws.square_grid(ws.square_placements()["inside Q1"], 21), +1) is None


def test_study_quick_run_writes_files_matching_the_metrics(tmp_path):
    out = tmp_path / study.NAME
    summary = study.run(out, quick=True)
    assert {"grid.csv", "summary.json", "workspace_square.png", "workspace_base_frame.png"} <= {
        p.name for p in out.iterdir()
    }
    saved = json.loads((out / "summary.json").read_text())
    assert saved["study"] == "mango-workspace" and saved["quick"] is True
    n = study.QUICK_GRID_POINTS
    x, y = ws.square_grid(Q2, n)
    direct = ws.coverage(x, y, +1)
    head = saved["headline"]["elbow+1"]
    assert head["covered_fraction"] == pytest.approx(direct["covered_fraction"])
    assert_allclose(head["least_joint_margin_deg"], direct["least_joint_margin_deg"])
    assert_allclose(head["least_stroke_margin_mm"], direct["least_stroke_margin_mm"])
    grid = np.genfromtxt(out / "grid.csv", delimiter=",", names=True)
    assert len(grid) == n * n
    assert grid["covered_elbowp"].sum() == direct["covered_points"]
    assert_allclose(
        grid["theta2_deg_elbowp"],
        np.degrees(mango.planar_inverse_kinematics(x, y, +1)[1]).ravel(),
        atol=1e-6,
    )
    assert saved["headline"]["area_beyond_stroke_reach_mm2"] == pytest.approx(
        1e6 * ws.area_beyond_radius(Q2, ws.reach_radii(mango.JOINT_LIMITS)[1])
    )
    assert saved["mount_design"]["joint1_from_stroke_limits"]["k_mm"] == pytest.approx(313.71)
    assert saved["appendix1_path"]["all_covered"] is True
    table = saved["placements"]
    assert len(table) == 32
    assert table["outside Q2 elbow+1"]["covered_fraction"] == pytest.approx(
        direct["covered_fraction"]
    )
    travel, strokes = study.claims(summary)
    assert (travel.claim, strokes.claim) == ("C6 travel", "C6 strokes")
    # The square fits the stated travel; the text's strokes leave part of it uncovered,
    # the far corner at any turn.
    assert travel.verdict == "✓" and strokes.verdict == "✗"
    assert [(c.quantity, c.unit) for c in travel.checks] == [
        ("θ1 span the square needs", "°"),
        ("θ2 span the square needs", "°"),
        ("grid points beyond the arm's reach", ""),
    ]
    assert [c.threshold for c in travel.checks[:2]] == [95.0, 130.0]
    assert [c.case for c in strokes.checks] == [
        "outside Q2, elbow +1",
        "outside Q2, elbow +1",
        "outside Q2, elbow +1",
        "outside Q2, any turn",
        f"outside Q2 turned by ψ = {saved['headline']['turned_to_fit']['psi_deg']:.2f}°, elbow +1",
    ]
    assert strokes.checks[0].measured == pytest.approx(direct["covered_fraction"])
    assert "89.89°" in strokes.detail and "0.8208 m" in strokes.detail
    for r in (travel, strokes):
        assert len(r.ours) < CELL_LIMIT and r.criterion and r.detail, r.claim
        for link in r.links:
            assert (out.parent / link).exists(), link
    # From the JSON as the report reads it.
    assert [r.ours for r in study.claims(saved)] == [travel.ours, strokes.ours]


def test_study_verdicts_follow_the_measured_values(tmp_path):
    summary = study.run(tmp_path / study.NAME, quick=True)
    flipped = copy.deepcopy(summary)
    flipped["headline"]["travel"]["elbow+1"]["span_deg"][1] = 131.0  # beyond 130°
    travel, _ = study.claims(flipped)
    assert travel.verdict == "~" and not travel.checks[1].passed
    # Every point covered, both joints in range, nothing beyond the reach, turned or not.
    covered = copy.deepcopy(summary)
    h = covered["headline"]
    h["elbow+1"]["covered_fraction"] = h["turned_to_fit"]["covered_fraction"] = 1.0
    h["elbow+1"]["least_joint_margin_deg"] = [1.0, 1.0]
    h["fraction_beyond_stroke_reach"] = 0.0
    _, strokes = study.claims(covered)
    assert strokes.verdict == "✓"
    assert [r.verdict for r in study.claims(summary)] == ["✓", "✗"]


def test_study_rejects_bad_overrides(tmp_path):
    with pytest.raises(WorkbenchInputError, match="override"):
        study.run(tmp_path / "x", quick=True, overrides={"grid": 5})
    with pytest.raises(WorkbenchInputError, match="grid_points"):
        study.run(tmp_path / "x", quick=True, overrides={"grid_points": 1})
    # 200 000 per side would ask for 298 GiB: refused before any array is made
    with pytest.raises(WorkbenchInputError, match=r"grid_points = 200000: an integer in \[2, "):
        study.run(tmp_path / "x", quick=True, overrides={"grid_points": 200_000})
    assert not (tmp_path / "x").exists()
