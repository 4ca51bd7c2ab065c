"""Study `mango-workspace`: does ManGo cover its 500 × 500 mm square (2.1, claim C6)?

Kinematics only (no simulation): IK (23), (25) over a grid of the square, boundary included,
against the joint ranges the 0–150 mm cylinder strokes allow ((21)–(22) with the text's mount
a, b, m, n) and against the stated 95°/130° travel. Placements of the square
(`workbench.mango_workspace.square_placements`): the headline is "outside Q2",
[−0.6, −0.1] × [0.1, 0.6] m in the base frame, the square Appendix 1's path crosses corner to
corner; every other reading is in `placements`. Writes

* `grid.csv` — the headline square: x, y, r, and per elbow θ1, θ2 [deg], q1, q2 [mm], covered;
* `workspace_square.png` — the headline square per elbow: least joint margin (colour), the
  joint-range boundaries, the stroke-reach circle, the Appendix 1 path;
* `workspace_base_frame.png` — where the as-built arm reaches in its base frame (both elbows),
  with every "outside" square and the turn of Q2 that fits joint 1;
* `summary.json` — joint ranges from the strokes, mount design (27) against the text, the
  coverage and travel metrics of every placement, and provenance.

The work is a few vectorised numpy calls (well under a second at 1 mm spacing), so the
sweep-engine options are accepted and unused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench import mango_workspace as ws
from workbench.claims import Check, ClaimResult
from workbench.errors import bad_value
from workbench.kinematics import mango
from workbench.outputs import atomic_directory, provenance, write_csv, write_json
from workbench.studies.study import Study

NAME = "mango-workspace"
DESCRIPTION = "2.1: ManGo's reach over the 500 x 500 mm square vs strokes and travel, claim C6"

GRID_POINTS = 501  # per side: 1 mm spacing, boundary included
QUICK_GRID_POINTS = 101  # 5 mm
MAX_GRID = 2001  # 0.25 mm spacing: 4 million points, ~100 MB of arrays per elbow
ELBOWS = (+1, -1)
APPENDIX1_SAMPLES = 501  # t ∈ [0, 5] s


def _settings(quick: bool, overrides: dict | None) -> dict:
    settings = {
        "grid_points": QUICK_GRID_POINTS if quick else GRID_POINTS,
        "placement": ws.HEADLINE,
    }
    for key, value in (overrides or {}).items():
        if key not in settings:
            raise bad_value("override", key, f"unknown; valid keys: {', '.join(settings)}")
        settings[key] = value
    n = settings["grid_points"]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 2 <= n <= MAX_GRID:
        raise bad_value(
            "grid_points", n, f"an integer in [2, {MAX_GRID}] (points per side; n² in all)"
        )
    if settings["placement"] not in ws.square_placements():
        raise bad_value(
            "placement", settings["placement"], f"valid: {', '.join(ws.square_placements())}"
        )
    return settings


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
    """Computes every metric, then writes the study folder `out_dir` whole (or not at all)."""
    from workbench.studies.mango_workspace_plots import plot_base_frame, plot_square

    del progress, executor, workers, dask
    settings = _settings(quick, overrides)
    placements = ws.square_placements()
    square = placements[settings["placement"]]
    x, y = ws.square_grid(square, settings["grid_points"])
    headline = {e: ws.coverage(x, y, e) for e in ELBOWS}
    summary = {
        "study": NAME,
        "quick": quick,
        "parameters": {
            **settings,
            "square_m": {"x": square.x, "y": square.y},
            "mount_m": {"a": mango.A, "b": mango.B, "m": mango.M, "n": mango.N},
            "retracted_m": mango.RETRACTED,
            "stroke_m": mango.STROKE,
            "link_m": mango.L,
            "stated_travel_deg": np.degrees(mango.JOINT_TRAVEL),
        },
        "joint_ranges_from_strokes": _joint_ranges(),
        "mount_design": mount_design(),
        "headline": {
            "placement": settings["placement"],
            **{f"elbow{e:+d}": _strip(headline[e]) for e in ELBOWS},
            "travel": {f"elbow{e:+d}": ws.travel_check(x, y, e) for e in ELBOWS},
            "rotation_window_deg": {
                f"elbow{e:+d}": _deg(ws.rotation_window(x, y, e)) for e in ELBOWS
            },
            "turned_to_fit": _turned_to_fit(square, settings["grid_points"]),
            **_beyond_reach(square),
        },
        "placements": placement_table(placements, settings["grid_points"]),
        "appendix1_path": _appendix1(),
        "provenance": provenance(),
    }
    with atomic_directory(out_dir) as tmp:
        write_csv(tmp / "grid.csv", _grid_columns(x, y, headline))
        plot_square(tmp / "workspace_square.png", square, settings, x, y, headline)
        plot_base_frame(tmp / "workspace_base_frame.png", placements, summary)
        write_json(tmp / "summary.json", summary)
    return summary


def _deg(window):
    return None if window is None else np.degrees(window)


def _strip(result: dict) -> dict:
    return {k: v for k, v in result.items() if k != "covered"}


def _joint_ranges() -> dict:
    return {
        "elbow+1_deg": np.degrees(mango.joint_limits(+1)),
        "elbow-1_deg": np.degrees(mango.joint_limits(-1)),
        "travel_deg": np.degrees(np.diff(mango.JOINT_LIMITS, axis=1)[:, 0]),
        "strokes_used_mm": 1e3 * mango.STROKE_LIMITS,
        "note": "θ2's upper end 180° is the fold (dead point of cylinder 2's triangle), where "
        "its stroke bottoms out at n − m − D2 > 0, not at q2 = 0",
    }


def mount_design() -> dict:
    """(27) against the text's a, b, m, n: round trip, and the 95°/130° travel family."""
    h_min, h_max = mango.D1, mango.D1 + mango.STROKE
    limits = mango.JOINT_LIMITS
    out = {"h_min_m": h_min, "h_max_m": h_max}
    k, p = mango.solve_mount(h_min, h_max, limits[0, 1], limits[0, 0])
    out["joint1_from_stroke_limits"] = {
        "k_mm": 1e3 * k,
        "p_mm": 1e3 * p,
        "text_mm": [1e3 * mango.A, 1e3 * mango.B],
    }
    k, p = mango.solve_mount(h_min, h_max, limits[1, 1], limits[1, 0])
    out["joint2_from_stroke_limits_h_min_0.25"] = {
        "k_mm": 1e3 * k,
        "p_mm": 1e3 * p,
        "text_mm": [1e3 * mango.N, 1e3 * mango.M],
        "text_folded_length_mm": 1e3 * abs(mango.N - mango.M),
    }
    k, p = mango.solve_mount(abs(mango.N - mango.M), h_max, limits[1, 1], limits[1, 0])
    out["joint2_from_stroke_limits_h_min_n_minus_m"] = {"k_mm": 1e3 * k, "p_mm": 1e3 * p}
    for j, (travel, target) in enumerate(zip(mango.JOINT_TRAVEL, mango.MOUNTS)):
        best = ws.nearest_mount_for_travel(h_min, h_max, travel, target)
        out[f"joint{j + 1}_nearest_for_stated_travel"] = {
            "travel_deg": np.degrees(travel),
            "theta_retracted_deg": np.degrees(best["theta_retracted"]),
            "theta_extended_deg": np.degrees(best["theta_extended"]),
            "k_mm": 1e3 * best["k"],
            "p_mm": 1e3 * best["p"],
            "distance_from_text_mm": 1e3 * best["distance"],
        }
    return out


def _beyond_reach(square: ws.Square) -> dict:
    """Joint 2's shortest angle sets the farthest reach; the part of the square beyond it."""
    _, r_max = ws.reach_radii(mango.JOINT_LIMITS)
    area = ws.area_beyond_radius(square, r_max)
    far = np.abs(square.corners()[:4]).max(axis=0)
    return {
        "stroke_reach_m": r_max,
        "far_corner_distance_m": float(np.hypot(*far)),
        "area_beyond_stroke_reach_mm2": 1e6 * area,
        "fraction_beyond_stroke_reach": area
        / ((square.x[1] - square.x[0]) * (square.y[1] - square.y[0])),
    }


def _turned_to_fit(square: ws.Square, n: int) -> dict | None:
    """The as-built arm (elbow +1) against the square turned to the middle of its window."""
    x, y = ws.square_grid(square, n)
    window = ws.rotation_window(x, y, +1)
    if window is None:
        return None
    psi = float(np.mean(window))
    c, s = np.cos(psi), np.sin(psi)
    result = _strip(ws.coverage(c * x - s * y, s * x + c * y, +1))
    return {"psi_deg": np.degrees(psi), **result}


def placement_table(placements: dict[str, ws.Square], n: int) -> dict:
    """Coverage, travel and rotation window of every placement and elbow (grid n × n)."""
    table = {}
    for name, square in placements.items():
        x, y = ws.square_grid(square, n)
        for e in ELBOWS:
            c, t = ws.coverage(x, y, e, max_listed=5), ws.travel_check(x, y, e)
            table[f"{name} elbow{e:+d}"] = {
                "square_m": {"x": square.x, "y": square.y},
                "covered_fraction": c["covered_fraction"],
                "failing_by_joint": c["failing_by_joint"],
                "beyond_annulus_points": c["beyond_annulus_points"],
                "least_joint_margin_deg": c["least_joint_margin_deg"],
                "least_stroke_margin_mm": c["least_stroke_margin_mm"],
                "theta_range_deg": c["theta_range_deg"],
                "travel_span_deg": t["span_deg"],
                "travel_margin_deg": t["margin_deg"],
                "fits_stated_travel": t["fits"],
                "rotation_window_deg": _deg(ws.rotation_window(x, y, e)),
            }
    return table


def _appendix1() -> dict:
    t = np.linspace(0.0, 5.0, APPENDIX1_SAMPLES)
    p = ws.appendix1_path(t)
    c = _strip(ws.coverage(p[:, 0], p[:, 1], +1, max_listed=5))
    return {
        "start_m": p[0],
        "end_m": p[-1],
        "elbow": +1,
        **{
            k: c[k]
            for k in (
                "all_covered",
                "theta_range_deg",
                "stroke_range_mm",
                "least_joint_margin_deg",
                "least_stroke_margin_mm",
            )
        },
    }


def _grid_columns(x, y, headline) -> dict:
    columns = {"x_m": x.ravel(), "y_m": y.ravel(), "r_m": np.hypot(x, y).ravel()}
    for e in ELBOWS:
        need = ws.joint_requirements(x, y, e)
        tag = f"elbow{'p' if e > 0 else 'm'}"
        columns[f"theta1_deg_{tag}"] = np.degrees(need["theta"][..., 0]).ravel()
        columns[f"theta2_deg_{tag}"] = np.degrees(need["theta"][..., 1]).ravel()
        columns[f"q1_mm_{tag}"] = 1e3 * need["q"][..., 0].ravel()
        columns[f"q2_mm_{tag}"] = 1e3 * need["q"][..., 1].ravel()
        columns[f"covered_{tag}"] = headline[e]["covered"].ravel().astype(float)
    return columns


def _where(result: dict, joint: int) -> str:
    box = result["failing_box_by_joint"][joint]
    if box is None:
        return "no point"
    return f"x ∈ [{box[0]:.3f}, {box[1]:.3f}], y ∈ [{box[2]:.3f}, {box[3]:.3f}] m"


def _box(square: dict) -> str:
    (x0, x1), (y0, y1) = square["x"], square["y"]
    return f"[{x0:g}, {x1:g}] × [{y0:g}, {y1:g}] m"


def claims(summary: dict) -> list[ClaimResult]:
    """C6, split: the square against the stated 95°/130° travel, and against the 150 mm strokes."""
    return [_claim_c6_travel(summary), _claim_c6_strokes(summary)]


def _claim_c6_travel(summary: dict) -> ClaimResult:
    h = summary["headline"]
    travel = h["travel"]["elbow+1"]
    span, margin = np.asarray(travel["span_deg"]), np.asarray(travel["margin_deg"])
    stated = np.asarray(travel["travel_deg"])
    case = f"{h['placement']}, elbow +1"
    checks = [
        Check(case, f"θ{j + 1} span the square needs", float(span[j]), "<=", float(stated[j]), "°")
        for j in range(2)
    ]
    # A span over the reachable points alone would pass a square partly beyond r = 2l.
    checks.append(
        Check(
            case,
            "grid points beyond the arm's reach",
            h["elbow+1"]["beyond_annulus_points"],
            "==",
            0,
        )
    )
    mirror = np.asarray(h["travel"]["elbow-1"]["span_deg"])
    return ClaimResult(
        claim="C6 travel",
        ours=f"the square needs θ1 over {span[0]:.2f}°, θ2 over {span[1]:.2f}° "
        f"(≤ {stated[0]:g}°/{stated[1]:g}°; margins {margin[0]:.2f}°/{margin[1]:.2f}° each end)",
        criterion="Every grid point of the square is within the arm's reach, and the arc of each "
        "joint angle its IK needs (as-built arm, elbow +1) is no longer than the stated travel, "
        "the travel placed freely on the arc.",
        checks=checks,
        detail=f"Square {h['placement']} = {_box(summary['parameters']['square_m'])}, as-built "
        f"arm (elbow +1): θ1 over {span[0]:.2f}° (arc {_arc(travel, 0)}), θ2 over "
        f"{span[1]:.2f}° (arc {_arc(travel, 1)}); with the travel centred on each arc the "
        f"margins are {margin[0]:.2f}° / {margin[1]:.2f}° at each end; "
        f"{h['elbow+1']['beyond_annulus_points']} of {h['elbow+1']['points']} grid points "
        f"beyond the arm's reach. The mirror-image arm (elbow −1) needs {mirror[0]:.2f}° and "
        f"{mirror[1]:.2f}°.",
        links=[f"{NAME}/grid.csv", f"{NAME}/summary.json"],
        note="Placed freely: the text states the travel, not where it starts; where the 0–150 mm "
        "strokes of its mount put it is C6 strokes.",
    )


def _claim_c6_strokes(summary: dict) -> ClaimResult:
    h = summary["headline"]
    plus = h["elbow+1"]
    r1, r2 = np.asarray(summary["joint_ranges_from_strokes"]["elbow+1_deg"])
    turned = h["turned_to_fit"]
    lower = np.asarray(plus["joint_margin_lower_deg"])
    least = np.asarray(plus["least_joint_margin_deg"])
    case = f"{h['placement']}, elbow +1"
    checks = [
        Check(case, "covered fraction of the square's grid", plus["covered_fraction"], "==", 1.0),
        *(
            Check(
                case, f"least θ{j + 1} margin to its stroke range", float(least[j]), ">=", 0.0, "°"
            )
            for j in range(2)
        ),
        # Turning the square about joint 1 moves no point nearer the base: this part is out of
        # reach whatever the placement's angle.
        Check(
            f"{h['placement']}, any turn",
            "fraction beyond the strokes' reach",
            h["fraction_beyond_stroke_reach"],
            "==",
            0.0,
        ),
    ]
    if turned is not None:
        checks.append(
            Check(
                f"{h['placement']} turned by ψ = {turned['psi_deg']:.2f}°, elbow +1",
                "covered fraction of the square's grid",
                turned["covered_fraction"],
                "==",
                1.0,
            )
        )
    detail = (
        f"Square {h['placement']} = {_box(summary['parameters']['square_m'])}, as-built arm "
        "(elbow +1). "
        f"Strokes 0–150 mm with the text's a, b, m, n give θ1 ∈ [{r1[0]:.2f}°, {r1[1]:.2f}°] "
        f"({r1[1] - r1[0]:.2f}°) and θ2 ∈ [{r2[0]:.2f}°, {r2[1]:.2f}°] ({r2[1] - r2[0]:.2f}°): "
        f"covered {plus['covered_fraction']:.2%} of {plus['points']} grid points; θ1 falls "
        f"short by {max(-lower[0], 0):.2f}° (q1 margin "
        f"{plus['stroke_margin_extended_mm'][0]:.2f} mm) in {_where(plus, 0)} and θ2 by "
        f"{max(-lower[1], 0):.2f}° (q2 margin {plus['stroke_margin_extended_mm'][1]:.2f} mm) "
        f"in {_where(plus, 1)}: the far corner, r = {h['far_corner_distance_m']:.4f} m > "
        f"{h['stroke_reach_m']:.4f} m "
        f"reach ({h['area_beyond_stroke_reach_mm2']:.0f} mm², "
        f"{h['fraction_beyond_stroke_reach']:.2%} of the square, out of reach at any turn)."
    )
    if turned is not None:
        detail += (
            f" Turned by ψ = {turned['psi_deg']:.2f}° joint 1 fits (least margin "
            f"{turned['least_joint_margin_deg'][0]:.2f}°); {turned['covered_fraction']:.2%} "
            "covered."
        )
    return ClaimResult(
        claim="C6 strokes",
        ours=f"covered {plus['covered_fraction']:.2%} (θ1 short {max(-lower[0], 0):.2f}°, "
        f"θ2 {max(-lower[1], 0):.2f}°); far corner {h['far_corner_distance_m']:.3f} m > "
        f"{h['stroke_reach_m']:.3f} m strokes' reach",
        criterion="With the 0–150 mm strokes of the text's mount, every point of the square has "
        "an IK solution inside both joints' stroke ranges: the headline square, its part beyond "
        "the strokes' reach (none may be), and the square turned to fit joint 1.",
        checks=checks,
        detail=detail,
        links=[
            f"{NAME}/workspace_square.png",
            f"{NAME}/workspace_base_frame.png",
            f"{NAME}/grid.csv",
            f"{NAME}/summary.json",
        ],
        note="The text's mount does not match its own travel figures: (21) with a, b and "
        "q1 ∈ [0, 150] mm gives 89.89° (not 95°); n − m = 256.89 mm > D2 = 250 mm, so "
        "cylinder 2 never retracts fully and θ2 stops at the fold (180°), 131.56°. "
        "The square's place against the mount is not stated; the headline is the one "
        "Appendix 1's path crosses (other readings in summary.json, 'placements').",
    )


def _arc(travel: dict, joint: int) -> str:
    start, end = travel["arc_deg"][joint]
    return f"[{start:.2f}°, {end:.2f}°]"


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=2,
    scenarios=(),
    run=run,
    claims=claims,
    typical_seconds=(7, 1),
)
