"""Workspace metrics of ManGo (ch. 2.1, claim C6): does the arm cover the 500 × 500 mm square?

2.1: the links "cover the 500 × 500 mm workspace with joint 1's axis fixed at a point 100 mm
from the two intersecting lines bounding it", with a 150 mm cylinder stroke, "so joint 1 travels
95° and joint 2 130°". The wording leaves the square's place open; `square_placements` lists
the readings, in the base frame 0 of `workbench.kinematics.mango` (x0 is where θ1 = 0, fixed by
the cylinder-1 mount):

- "outside": the axis 100 mm outside both bounding lines, the square in one quadrant, e.g.
  [0.1, 0.6]² ("Q1"), [−0.6, −0.1] × [0.1, 0.6] ("Q2"), … Q2 is the one Appendix 1's path runs
  through corner to corner (`appendix1_path`), so it is the headline placement.
- "inside": the axis 100 mm inside both lines ([−0.1, 0.4]²): the axis is in the square.
- "mixed": outside one line, inside the other ([0.1, 0.6] × [−0.1, 0.4]).

Every reading's turn about the axis is free too (the text fixes no angle between the square and
the cylinder mount): `rotation_window` gives the turns ψ that keep joint 1 in range; joint 2's
angle depends only on the distance r from the axis, so no turn changes it.

Two checks per placement and arm (`elbow`: the as-built arm is +1, its mirror image −1):

- `coverage`: every grid point has an IK solution inside the joint ranges the 0–150 mm strokes
  allow (`mango.joint_limits`), with the least margins to each range end (deg) and each stroke
  end (mm), and the failing points;
- `travel_check`: the joint angles needed over the square span no more than the stated travel
  (95°, 130°), the range's position left free (the least arc holding every angle).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import integrate

from workbench.errors import bad_value
from workbench.kinematics import mango

SIDE = 0.500
"""Side of the square [m] (2.1)."""
OFFSET = 0.100
"""Distance of joint 1's axis from each of the two bounding lines [m] (2.1)."""
HEADLINE = "outside Q2"
"""The placement Appendix 1's path lies in: [−0.6, −0.1] × [0.1, 0.6] m."""


@dataclasses.dataclass(frozen=True)
class Square:
    """An axis-aligned square in the base frame 0, [x_lo, x_hi] × [y_lo, y_hi] [m]."""

    x: tuple[float, float]
    y: tuple[float, float]

    def corners(self) -> np.ndarray:
        """(5, 2) closed outline, counter-clockwise."""
        (x0, x1), (y0, y1) = self.x, self.y
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])


def square_placements(side: float = SIDE, offset: float = OFFSET) -> dict[str, Square]:
    """Every square with joint 1's axis `offset` from two of its edges (module docstring)."""
    near, far = offset, offset + side
    placements = {}
    for q, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)), start=1):
        placements[f"outside Q{q}"] = Square(_span(sx, near, far), _span(sy, near, far))
    for q, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)), start=1):
        placements[f"inside Q{q}"] = Square(
            _span(sx, -offset, side - offset), _span(sy, -offset, side - offset)
        )
    for q, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)), start=1):
        # outside the line across x, inside the line across y, and the transposed reading
        placements[f"mixed Q{q}"] = Square(_span(sx, near, far), _span(sy, -offset, side - offset))
        placements[f"mixed Q{q}'"] = Square(_span(sx, -offset, side - offset), _span(sy, near, far))
    return placements


def _span(sign: int, lo: float, hi: float) -> tuple[float, float]:
    return (lo, hi) if sign > 0 else (-hi, -lo)


def square_grid(square: Square, points_per_side: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y), each (n, n) [m]: a uniform grid including the boundary (rows along y)."""
    if int(points_per_side) != points_per_side or points_per_side < 2:
        raise bad_value("points_per_side", points_per_side, "need an integer ≥ 2")
    n = int(points_per_side)
    return np.meshgrid(np.linspace(*square.x, n), np.linspace(*square.y, n))


def joint_requirements(x, y, elbow: int) -> dict[str, np.ndarray]:
    """θ (..., 2) [rad] and strokes q (..., 2) [m] the arm needs at (x, y), no limits applied.

    θ1 is put on the branch nearest the middle of this elbow's stroke range (a 2π shift).
    """
    theta1, theta2, reachable = mango.planar_inverse_kinematics(x, y, elbow)
    middle = mango.joint_limits(elbow)[0].mean()
    theta1 = theta1 + 2.0 * np.pi * np.round((middle - theta1) / (2.0 * np.pi))
    theta = np.stack([theta1, theta2], axis=-1)
    return {
        "theta": theta,
        "q": mango.cylinder_strokes(np.nan_to_num(theta)),
        "reachable": reachable,
    }


def coverage(x, y, elbow: int, limits: np.ndarray | None = None, *, max_listed: int = 20) -> dict:
    """Whether each point (x, y) has an IK solution inside `limits` (default: the stroke ranges
    `mango.joint_limits(elbow)`), and by how much.

    `failing_box_by_joint` bounds the points each joint fails at. Margins are signed, least over
    all points, > 0 inside: per joint to the lower and upper range
    end [deg], per cylinder to the retracted (q = 0) and extended (q = stroke) end [mm]. The
    stroke margins use q(|θ|), the stroke the angle would need on its own branch. Points beyond
    r = 2l count as failing; their margins are left out (NaN when no point is reachable).
    The result holds `covered`, a boolean mask shaped like x, besides the numbers.
    """
    limits = mango.joint_limits(elbow) if limits is None else np.asarray(limits, dtype=float)
    need = joint_requirements(x, y, elbow)
    theta, q, reachable = need["theta"], need["q"], need["reachable"]
    to_lower, to_upper = theta - limits[:, 0], limits[:, 1] - theta
    inside = (to_lower >= -mango.LIMIT_TOL) & (to_upper >= -mango.LIMIT_TOL)
    covered = reachable & inside.all(axis=-1)
    retract_margin, extend_margin = q, mango.STROKE - q

    def least(values):
        v = values[reachable]
        return v.min(axis=0) if v.size else np.full(2, np.nan)

    failing = np.flatnonzero(~covered.ravel())
    listed = failing[:: max(1, len(failing) // max_listed)][:max_listed]  # spread out
    xr, yr = np.ravel(x), np.ravel(y)
    return {
        "elbow": elbow,
        "limits_deg": np.degrees(limits),
        "points": int(covered.size),
        "covered_points": int(covered.sum()),
        "covered_fraction": float(covered.mean()),
        "all_covered": bool(covered.all()),
        "beyond_annulus_points": int((~reachable).sum()),
        "failing_by_joint": [int((reachable & ~inside[..., j]).sum()) for j in range(2)],
        "failing_box_by_joint": [_box(x, y, reachable & ~inside[..., j]) for j in range(2)],
        "theta_range_deg": _nan_range(np.degrees(theta[reachable])),
        "stroke_range_mm": _nan_range(1e3 * q[reachable]),
        "joint_margin_lower_deg": np.degrees(least(to_lower)),
        "joint_margin_upper_deg": np.degrees(least(to_upper)),
        "least_joint_margin_deg": np.degrees(least(np.minimum(to_lower, to_upper))),
        "stroke_margin_retracted_mm": 1e3 * least(retract_margin),
        "stroke_margin_extended_mm": 1e3 * least(extend_margin),
        "least_stroke_margin_mm": 1e3 * least(np.minimum(retract_margin, extend_margin)),
        "failing_points_listed": [[float(xr[i]), float(yr[i])] for i in listed],
        "covered": covered,
    }


def _box(x, y, mask) -> list[float] | None:
    """[x_min, x_max, y_min, y_max] [m] of the points where mask holds, None if none."""
    if not np.any(mask):
        return None
    xs, ys = np.broadcast_to(x, mask.shape)[mask], np.broadcast_to(y, mask.shape)[mask]
    return [float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max())]


def _nan_range(values: np.ndarray) -> np.ndarray:
    if values.size == 0:
        return np.full((values.shape[-1], 2), np.nan)
    return np.stack([values.min(axis=0), values.max(axis=0)], axis=-1)


def angular_span(angles) -> tuple[float, float]:
    """(span, start) [rad] of the shortest arc holding every angle (mod 2π): 2π minus the widest
    gap between neighbours on the circle; the arc runs from `start` to start + span."""
    a = np.sort(np.mod(np.ravel(np.asarray(angles, dtype=float)), 2.0 * np.pi))
    a = a[np.isfinite(a)]
    if a.size == 0:
        raise bad_value("angles", "[]", "need at least one finite angle")
    gaps = np.diff(np.append(a, a[0] + 2.0 * np.pi))
    widest = int(np.argmax(gaps))
    return float(2.0 * np.pi - gaps[widest]), float(a[(widest + 1) % a.size])


def travel_check(x, y, elbow: int, travel=mango.JOINT_TRAVEL) -> dict:
    """Do the angles needed over (x, y) fit a travel of `travel` (rad, per joint), placed freely?

    margin = (travel − span)/2: the slack at each end with the range centred on the arc needed.
    Points beyond r = 2l make it fail outright.
    """
    theta1, theta2, reachable = mango.planar_inverse_kinematics(x, y, elbow)
    travel = np.asarray(travel, dtype=float)
    out = {"elbow": elbow, "travel_deg": np.degrees(travel), "all_reachable": bool(reachable.all())}
    spans, starts = [], []
    for angles in (theta1[reachable], theta2[reachable]):
        span, start = angular_span(angles)
        spans.append(span)
        starts.append(start)
    spans = np.array(spans)
    out["span_deg"] = np.degrees(spans)
    out["arc_deg"] = np.degrees(np.stack([_wrap_deg(starts), _wrap_deg(starts) + spans], axis=-1))
    out["margin_deg"] = np.degrees((travel - spans) / 2.0)
    out["fits"] = bool(out["all_reachable"] and np.all(spans <= travel + mango.LIMIT_TOL))
    return out


def _wrap_deg(angles) -> np.ndarray:
    return mango._wrap(np.asarray(angles, dtype=float))


def rotation_window(
    x, y, elbow: int, limits: np.ndarray | None = None
) -> tuple[float, float] | None:
    """Turns ψ [rad] of the point set about joint 1's axis (positive counter-clockwise) for which
    every θ1 lies in limits[0]; None if no turn does. Turning the points by ψ adds ψ to θ1 and
    leaves θ2 unchanged, so joint 2 is not part of this (see `reach_radii`)."""
    limits = mango.joint_limits(elbow) if limits is None else np.asarray(limits, dtype=float)
    theta1, _, reachable = mango.planar_inverse_kinematics(x, y, elbow)
    span, start = angular_span(theta1[reachable])
    if span > limits[0, 1] - limits[0, 0] + mango.LIMIT_TOL:
        return None
    lo = float(mango._wrap(limits[0, 0] - start))
    return lo, lo + float(limits[0, 1] - limits[0, 0] - span)


def reach_radii(limits: np.ndarray) -> tuple[float, float]:
    """(r_min, r_max) [m]: distances from joint 1's axis joint 2's range reaches, r = 2l·cos(θ2/2)
    (from (23): r² = 2l²(1 + cos θ2)), for |θ2| in the range of limits[1]."""
    theta2 = np.abs(np.asarray(limits, dtype=float)[1])
    r = reach_radius(theta2)
    return float(r.min()), float(r.max())


def reach_radius(theta2) -> np.ndarray:
    """r(θ2) = 2l·|cos(θ2/2)| [m], the tip's distance from joint 1's axis."""
    return 2.0 * mango.L * np.abs(np.cos(np.asarray(theta2, dtype=float) / 2.0))


def area_beyond_radius(square: Square, radius: float) -> float:
    """Area [m²] of the part of `square` farther than `radius` from the origin (exact quadrature:
    the circle's chord at each x, clipped to the square)."""
    (x0, x1), (y0, y1) = square.x, square.y

    def inside_length(x):  # length of {y ∈ [y0, y1] : x² + y² ≤ radius²}
        if abs(x) >= radius:
            return 0.0
        h = np.sqrt(radius * radius - x * x)
        return max(0.0, min(y1, h) - max(y0, -h))

    breaks = [v for v in (-radius, radius) if x0 < v < x1]
    breaks += [
        s * np.sqrt(radius**2 - v * v) for v in (y0, y1) for s in (-1, 1) if abs(v) <= radius
    ]
    breaks = sorted(b for b in breaks if x0 < b < x1)
    inside, _ = integrate.quad(
        inside_length, x0, x1, points=breaks or None, limit=200, epsabs=1e-13, epsrel=1e-12
    )
    return float((x1 - x0) * (y1 - y0) - inside)


def appendix1_path(t) -> np.ndarray:
    """Appendix 1's gripper path in the base frame, (..., 2) [m], t in [0, 5] s:
    p_x = −0.375 + (−0.17 + 0.0444t² − 0.00592t³), p_y = 0.375 + (−0.2 + 0.0444t² − 0.00592t³)."""
    t = np.asarray(t, dtype=float)
    s = 0.0444 * t * t - 0.00592 * t**3
    return np.stack([-0.375 + (-0.17 + s), 0.375 + (-0.2 + s)], axis=-1)


def mount_for_travel(h_min: float, h_max: float, travel: float, theta_retracted: float):
    """(k, p) [m] of (27) for a travel `travel` [rad] ending (retracted) at `theta_retracted`:
    the one-parameter family (27) leaves when only the travel is given."""
    return mango.solve_mount(h_min, h_max, theta_retracted, theta_retracted - travel)


def nearest_mount_for_travel(h_min: float, h_max: float, travel: float, target) -> dict:
    """The member of `mount_for_travel`'s family nearest `target` (k, p) [m] in the plane of
    mounts (either order of target, since (27) cannot tell k from p), found by a bounded scalar
    search over the retracted-end angle θ_r ∈ (travel, π]."""
    from scipy.optimize import minimize_scalar

    target = np.sort(np.asarray(target, dtype=float))[::-1]  # k ≥ p, as solve_mount returns

    def distance(theta_r):
        try:
            return float(
                np.hypot(*(np.array(mount_for_travel(h_min, h_max, travel, theta_r)) - target))
            )
        except ValueError:  # no real mount at this θ_r
            return np.inf

    grid = np.linspace(travel + 1e-6, np.pi, 721)
    values = np.array([distance(t) for t in grid])
    i = int(np.argmin(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = minimize_scalar(distance, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    theta_r = float(best.x) if best.fun <= values[i] else float(grid[i])
    k, p = mount_for_travel(h_min, h_max, travel, theta_r)
    return {
        "theta_retracted": theta_r,
        "theta_extended": theta_r - travel,
        "k": k,
        "p": p,
        "distance": distance(theta_r),
    }
