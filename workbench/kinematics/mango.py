"""ManGo kinematics (dissertation ch. 2.1): FK (16)–(18), IK (23), (25), (26), the cylinder
strokes (19)–(22) with their moment arms, and the mount design (27).

The arm (Table 3, modified DH α_{i−1}, a_{i−1}, d_i, θ_i; `link_transforms`): two equal links
l = 0.45 m on parallel vertical revolute joints θ1, θ2, a prismatic joint d3 (the Table prints
"3" for d3) and the passive rod rotation θ4. Point p is the origin of frame 4 in the base frame 0:

    px = l·cos θ1 + l·cos(θ1 + θ2),  py = l·sin θ1 + l·sin(θ1 + θ2),  pz = d3 + 2d + d_min,

and the tool's yaw about z is θ1 + θ2 + θ4 (θ3 = 0 is the prismatic joint's fixed angle). The
printed FK lists "a_x = 1" for a_z = 1, and the printed ³₄T has last row [0 0 0 0] (should be
[0 0 0 1]); both are typos the matrix product makes plain.

Elbow (the ± of (23)): `elbow = +1` takes sin θ2 ≥ 0, θ2 ∈ [0, π]. Seen from above (z up, looking
down), the elbow then lies to the *right* of the ray from the base to the tip: a right-handed
("righty") arm; for a tip on the +x axis the elbow is below it (y < 0), "elbow down" in a plot
with y up. `elbow = −1` (θ2 ∈ [−π, 0]) is the left-handed arm, "elbow up". Appendix 1's `mode`
in theta1/theta2 is this sign.

Cylinders (19)–(22): joint i is turned by a cylinder hinged at distance k from the joint axis on
the previous link and p on the next, with the triangle's angle at the joint α = π − θ, so the
pin-to-pin length is h(θ) = √(k² + p² + 2kp·cos θ) and the stroke q = h − D (D = 0.25 m, the
retracted length). (k, p) = (a, b) = (313.71, 110) mm for joint 1, (m, n) = (83.11, 340) mm for
joint 2. h is even in θ, so a stroke fixes |θ| only: the mechanism's branch is the side the
cylinder is hinged on. The as-built arm (`JOINT_LIMITS`) has θ1, θ2 ∈ (0, π]; its mirror image
(every angle negated) is the elbow −1 arm (`joint_limits(elbow)`).

The joint ranges follow from the 0–150 mm stroke (h ∈ [0.25, 0.40] m):

- joint 1: θ1 ∈ [44.19°, 134.08°], a travel of 89.89°, not the 95° the text states;
- joint 2: n − m = 256.89 mm > D2 = 250 mm, so the cylinder can never retract fully — its
  stroke bottoms out at q2 = 6.89 mm when the arm folds (θ2 = 180°, α = 0, the triangle's dead
  point, zero moment arm). θ2 ∈ [48.44°, 180°], 131.56° of travel ("130°" in the text). Beyond
  180° the triangle flips to the other side of the joint (the other branch), which the cylinder
  cannot drive through its dead point.

Appendix 1 writes the strokes as q_1 = mode1·(√(a² + b² + 2ab·cos θ1) − 0.25) and
q_2 = mode2·√(m² + n² + 2mn·cos θ2) − 0.25, with mode = ±1. The sign is the direction of the UM
slider coordinate along the cylinder (a cylinder modelled rod-to-body instead of body-to-rod
reads its extension as −q): it cannot pick the θ branch, since (21)–(22) are even in θ. Taken
literally, the q_2 line with mode2 = −1 gives q2 = −h − 0.25 ≤ −0.507 m, no stroke of a 150 mm
cylinder, so its parenthesis is read as misplaced and both strokes as mode·(h − D) (the same
for mode = +1). `cylinder_strokes`, `joint_angles` and `moment_arms` take that `mode`.

Mount design (27): h² = k² + p² + 2kp·cos θ at both ends. With the + sign, h falls as |θ| rises
on (0, π), so the retracted end h_min goes with the *larger* |θ|: (27) pairs h_min with "θ_min",
which must therefore be read as the joint angle at the retracted end, not the smaller angle.
The pair (k, p) enters only through k² + p² and kp, so (27) is symmetric under k ↔ p (the arms
swapped give the same lengths); `solve_mount` returns k ≥ p, i.e. (a, b) for joint 1 but (n, m)
for joint 2. Given only the travel Δθ (95°, 130°), (27) leaves a one-parameter family (the
angle at one end); with h ∈ [0.25, 0.40] m its nearest members to the text's mounts are
(312.10, 106.11) mm for joint 1 (ends 134.19°/39.19°, 4.21 mm from (a, b)) and (336.74, 86.81) mm
for joint 2 (178.07°/48.07°, 4.93 mm from (n, m)): the text's mounts are not members. The
text's (a, b) do follow from (27) with the ends its own strokes give, [44.19°, 134.08°]; its
(m, n) follow only with h_min = n − m = 256.89 mm at the fold, not with h_min = 250 mm (that
gives (336.97, 86.97) mm).
"""

from __future__ import annotations

import numpy as np

from workbench.errors import UnreachablePoseError, bad_value

_DEG = np.pi / 180.0

L = 0.450
"""Link length l [m], both links (Table 3)."""
D = 0.035
"""Joint offset d along z [m] (Table 3, rows 1 and 2)."""
D_MIN = -0.060
"""d_min [m], offset of the tool frame 4 (Table 3, row 4)."""

A, B = 0.31371, 0.110
"""Cylinder 1 mount distances a, b [m] from joint 1's axis, on link 0 and link 1 ((19), (21))."""
M, N = 0.08311, 0.340
"""Cylinder 2 mount distances m, n [m] from joint 2's axis, on link 1 and link 2 ((20), (22))."""
D1 = D2 = 0.250
"""Retracted pin-to-pin length of each cylinder D1, D2 [m] ((21)–(22))."""
STROKE = 0.150
"""Cylinder stroke [m] (2.1): q ∈ [0, STROKE]."""
JOINT_TRAVEL = np.array([95.0, 130.0]) * _DEG
"""Joint travel stated in 2.1 [rad]: 95° (joint 1), 130° (joint 2)."""
REACH_MAX = 2.0 * L
"""Outer radius of the annulus of reachable points [m]; the inner radius is 0 (equal links)."""

MOUNTS = np.array([[A, B], [M, N]])
"""(k, p) of each cylinder [m]: row 0 joint 1 (a, b), row 1 joint 2 (m, n)."""
RETRACTED = np.array([D1, D2])
"""(D1, D2) [m]."""

REACH_TOL = 1e-9
"""[m] Points this far beyond r = 2l are put on the boundary, not rejected (round-off)."""
LIMIT_TOL = 1e-9
"""[rad] Slack on the joint limits (round-off of an IK of a point on the boundary)."""


def _triangle_cos(h, k, p):
    """cos θ of the triangle with sides k, p about the joint and h across ((19)–(20), α = π − θ)."""
    return (h * h - k * k - p * p) / (2.0 * k * p)


def _limits_from_strokes() -> tuple[np.ndarray, np.ndarray]:
    """Joint ranges [rad] and reachable strokes [m] of the as-built branch, θ ∈ (0, π]."""
    limits, strokes = np.empty((2, 2)), np.empty((2, 2))
    for i, ((k, p), d_ret) in enumerate(zip(MOUNTS, RETRACTED)):
        h_lo = max(d_ret, abs(k - p))  # a cylinder shorter than |k − p| would need α < 0
        h_hi = min(d_ret + STROKE, k + p)
        limits[i] = np.arccos(np.clip(_triangle_cos(np.array([h_hi, h_lo]), k, p), -1.0, 1.0))
        strokes[i] = (h_lo - d_ret, h_hi - d_ret)
    return limits, strokes


JOINT_LIMITS, STROKE_LIMITS = _limits_from_strokes()
"""JOINT_LIMITS: (2, 2) [rad], θ1 ∈ [44.19°, 134.08°], θ2 ∈ [48.44°, 180°] — the as-built
(elbow +1) arm's ranges implied by q ∈ [0, 0.150] m. STROKE_LIMITS: (2, 2) [m], the strokes
those ranges use: q1 ∈ [0, 0.150], q2 ∈ [0.00689, 0.150] (cylinder 2 cannot retract fully)."""


def joint_limits(elbow: int = +1) -> np.ndarray:
    """(2, 2) joint ranges [rad] of the arm with this elbow: JOINT_LIMITS for +1, its mirror
    image (every angle negated: both cylinders hinged on the other side) for −1."""
    elbow = _check_elbow(elbow)
    return JOINT_LIMITS.copy() if elbow > 0 else -JOINT_LIMITS[:, ::-1]


def _check_elbow(elbow) -> int:
    if elbow not in (1, -1) or isinstance(elbow, bool):
        raise bad_value("elbow", elbow, "must be +1 (θ2 ≥ 0, right-handed) or −1 (θ2 ≤ 0)")
    return int(elbow)


def _check_mode(mode) -> np.ndarray:
    mode_arr = np.asarray(mode, dtype=float)
    if mode_arr.shape != (2,) or not np.all(np.abs(mode_arr) == 1.0):
        raise bad_value("mode", mode, "need two signs (mode1, mode2), each +1 or −1")
    return mode_arr


def _finite(x, parameter: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):
        raise bad_value(parameter, x.tolist() if x.size <= 6 else x.shape, "must be finite")
    return x


def _pairs(x, parameter: str, unit: str) -> np.ndarray:
    x = _finite(x, parameter)
    if x.shape[-1:] != (2,):
        raise bad_value(parameter, x.shape, f"need shape (..., 2) [{unit}], one per cylinder")
    return x


def link_transforms(theta1, theta2, d3, theta4=0.0) -> list[np.ndarray]:
    """The four ^{i−1}_iT of Table 3 (modified DH: Rx(α)·Tx(a)·Rz(θ)·Tz(d)), scalars only."""
    rows = (
        (0.0, 0.0, D, theta1),
        (0.0, L, D, theta2),
        (0.0, L, d3, 0.0),
        (0.0, 0.0, D_MIN, theta4),
    )
    out = []
    for alpha, a, d, theta in rows:
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        out.append(
            np.array(
                [
                    [ct, -st, 0.0, a],
                    [st * ca, ct * ca, -sa, -d * sa],
                    [st * sa, ct * sa, ca, d * ca],
                    [0.0, 0.0, 0.0, 1.0],
                ]
            )
        )
    return out


def forward_kinematics(theta1, theta2, d3, theta4=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(p, yaw): p (..., 3) [m] by (16)–(18) and yaw = θ1 + θ2 + θ4 [rad] (not wrapped).

    Inputs broadcast against each other; angles in rad, d3 in m.
    """
    theta1, theta2, d3, theta4 = np.broadcast_arrays(
        *(
            _finite(x, name)
            for x, name in ((theta1, "theta1"), (theta2, "theta2"), (d3, "d3"), (theta4, "theta4"))
        )
    )
    t12 = theta1 + theta2
    p = np.stack(
        [
            L * np.cos(theta1) + L * np.cos(t12),
            L * np.sin(theta1) + L * np.sin(t12),
            d3 + 2.0 * D + D_MIN,
        ],
        axis=-1,
    )
    return p, t12 + theta4


def _wrap(angle):
    return np.pi - np.remainder(np.pi - angle, 2.0 * np.pi)


def planar_inverse_kinematics(px, py, elbow: int = +1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ1, θ2, reachable) by (23) and (25), without joint limits; NaN where out of reach.

    θ2 ∈ [0, π]·elbow, θ1 ∈ (−π, π]. (23) is evaluated as sin θ2 = ±√((1 − c2)(1 + c2)) with
    1 + c2 = r²/(2l²), which keeps its digits near the fold and the stretch. At r = 0 (the tip
    on joint 1's axis, θ2 = ±π) θ1 is free; θ1 = 0 is returned there.
    """
    elbow = _check_elbow(elbow)
    px, py = np.broadcast_arrays(_finite(px, "px"), _finite(py, "py"))
    r2 = px * px + py * py
    one_plus_c2 = r2 / (2.0 * L * L)
    reachable = np.sqrt(r2) <= REACH_MAX + REACH_TOL
    one_plus_c2 = np.minimum(one_plus_c2, 2.0)  # a point within REACH_TOL goes on the boundary
    c2 = one_plus_c2 - 1.0
    s2 = elbow * np.sqrt((2.0 - one_plus_c2) * one_plus_c2)
    theta2 = np.arctan2(s2, c2)
    if elbow < 0:  # keep θ2 = −π (folded) on this branch rather than atan2's +π
        theta2 = np.where(theta2 > 0.0, -theta2, theta2)
    k1, k2 = L * one_plus_c2, L * s2  # (24): k1 = l(1 + cos θ2), k2 = l·sin θ2
    theta1 = _wrap(np.arctan2(py, px) - np.arctan2(k2, k1))
    theta1, theta2 = np.where(reachable, theta1, np.nan), np.where(reachable, theta2, np.nan)
    return theta1, theta2, reachable


def _into_limits(theta1: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """θ1 + 2πk inside limits[0] where one exists (so ranges beyond ±π still work)."""
    out = theta1.copy()
    for k in (-1, 1):
        candidate = theta1 + 2.0 * np.pi * k
        inside = (candidate >= limits[0, 0] - LIMIT_TOL) & (candidate <= limits[0, 1] + LIMIT_TOL)
        out = np.where(inside, candidate, out)
    return out


def _resolve_limits(limits, elbow: int) -> np.ndarray | None:
    if limits is None:
        return None
    if isinstance(limits, str):
        if limits != "strokes":
            raise bad_value("limits", limits, "'strokes', None, or a (2, 2) array [rad]")
        return joint_limits(elbow)
    limits = np.asarray(limits, dtype=float)
    if limits.shape != (2, 2) or not np.all(limits[:, 0] <= limits[:, 1]):
        raise bad_value("limits", limits.tolist(), "need [[θ1_lo, θ1_hi], [θ2_lo, θ2_hi]] [rad]")
    return limits


def inverse_kinematics(p, elbow: int = +1, yaw=None, *, limits="strokes"):
    """(θ1, θ2, d3) — and θ4 when `yaw` is given — for points p (..., 3) [m], by (23), (25), (26).

    elbow: the sign of (23) (module docstring: +1 right-handed, θ2 ≥ 0). yaw: the tool's angle
    about z [rad], broadcast against p[..., 0]; then θ4 = yaw − θ1 − θ2 wrapped into (−π, π]
    (joint 4 is passive, so any yaw is reachable). limits: "strokes" (default) checks the joint
    ranges that the 0–150 mm cylinder strokes allow on this elbow's branch (`joint_limits`);
    None skips the check; or a (2, 2) array of ranges [rad]. θ1 is returned inside the range when
    a 2π shift puts it there, else in (−π, π]. d3 has no range in the text and is not checked.

    Raises UnreachablePoseError naming the first failing point: beyond the annulus r ≤ 2l, or
    outside a joint's range (with the cylinder stroke that angle would need).
    """
    elbow = _check_elbow(elbow)
    p = _finite(p, "p")
    if p.shape[-1:] != (3,):
        raise bad_value("p", p.shape, "need points of shape (..., 3) [m]")
    bounds = _resolve_limits(limits, elbow)
    theta1, theta2, reachable = planar_inverse_kinematics(p[..., 0], p[..., 1], elbow)
    if not np.all(reachable):
        i = _first(~reachable)
        r = float(np.hypot(p[..., 0], p[..., 1])[i])
        raise UnreachablePoseError(
            f"{_point_text(p, i, elbow)} is unreachable: it is {r:.6g} m from joint 1's axis, "
            f"beyond the annulus r ≤ 2l = {REACH_MAX:g} m ({int((~reachable).sum())} of {reachable.size} "
            "points are)"
        )
    if bounds is not None:
        theta1 = _into_limits(theta1, bounds)
        theta = np.stack([theta1, theta2], axis=-1)
        inside = (theta >= bounds[:, 0] - LIMIT_TOL) & (theta <= bounds[:, 1] + LIMIT_TOL)
        if not np.all(inside):
            raise UnreachablePoseError(_why_outside(p, theta, inside, bounds, elbow))
    d3 = p[..., 2] - 2.0 * D - D_MIN  # (26)
    if yaw is None:
        return theta1, theta2, d3
    theta4 = _wrap(np.broadcast_to(_finite(yaw, "yaw"), theta1.shape) - theta1 - theta2)
    return theta1, theta2, d3, theta4


def _first(mask: np.ndarray):
    return np.unravel_index(int(np.argmax(mask)), mask.shape) if mask.ndim else ()


def _point_text(p: np.ndarray, index, elbow: int) -> str:
    x, y, z = p[index] if p.ndim > 1 else p
    where = f"p[{', '.join(str(int(j)) for j in index)}]" if p.ndim > 1 else "p"
    return f"{where} = ({x:.6g}, {y:.6g}, {z:.6g}) m (elbow {elbow:+d})"


def _why_outside(p, theta, inside, bounds, elbow) -> str:
    point_inside = inside.all(axis=-1)
    i = _first(~point_inside)
    q = cylinder_strokes(np.abs(theta[i]))  # the stroke |θ| needs (h is even in θ)
    reasons = []
    for j in np.flatnonzero(~inside[i]):
        angle = theta[i][j]
        if angle * elbow < 0.0:
            why = f"the mirror branch: cylinder {j + 1} hinged on the other side"
        else:
            why = (
                f"it needs stroke q{j + 1} = {q[j] * 1e3:.4g} mm, allowed [0, {STROKE * 1e3:g}] mm"
            )
        reasons.append(
            f"θ{j + 1} = {angle / _DEG:.4g}° is outside its range [{bounds[j, 0] / _DEG:.4g}°, "
            f"{bounds[j, 1] / _DEG:.4g}°] ({why})"
        )
    return (
        f"{_point_text(p, i, elbow)} is unreachable: {'; '.join(reasons)}; "
        f"{int((~point_inside).sum())} of {point_inside.size} points are outside the joint ranges"
    )


def cylinder_lengths(theta) -> np.ndarray:
    """Pin-to-pin lengths h = q + D (..., 2) [m] of both cylinders for θ (..., 2) [rad]."""
    theta = _pairs(theta, "theta", "rad")
    k, p = MOUNTS[:, 0], MOUNTS[:, 1]
    return np.sqrt(k * k + p * p + 2.0 * k * p * np.cos(theta))


def cylinder_strokes(theta, *, mode=(1, 1)) -> np.ndarray:
    """Strokes q (..., 2) [m] by (21)–(22) for θ = (θ1, θ2) (..., 2) [rad]:
    q1 = √(a² + b² + 2ab·cos θ1) − D1, q2 = √(m² + n² + 2mn·cos θ2) − D2, times Appendix 1's
    `mode` signs (module docstring). No range check: see STROKE_LIMITS."""
    return _check_mode(mode) * (cylinder_lengths(theta) - RETRACTED)


def joint_angles(q, *, elbow: int = +1, mode=(1, 1)) -> np.ndarray:
    """θ (..., 2) [rad] for strokes q (..., 2) [m], the inverse of `cylinder_strokes` on the
    mechanism's branch: θ ∈ [0, π] for the as-built arm (elbow +1), [−π, 0] for its mirror image.

    Raises WorkbenchInputError for a stroke no triangle closes on (h outside [|k − p|, k + p]).
    """
    elbow = _check_elbow(elbow)
    q = _pairs(q, "q", "m")
    h = _check_mode(mode) * q + RETRACTED
    k, p = MOUNTS[:, 0], MOUNTS[:, 1]
    c = _triangle_cos(h, k, p)
    bad = (h < 0.0) | (np.abs(c) > 1.0 + 1e-12)
    if np.any(bad):
        index = _first(bad)  # over every axis, the last one naming the cylinder
        j = int(index[-1])
        lo, hi = np.abs(k - p) - RETRACTED, k + p - RETRACTED
        raise bad_value(
            f"q{j + 1}",
            float(q[index]),
            f"cylinder {j + 1} closes its triangle only for strokes in [{lo[j]:.6g}, {hi[j]:.6g}] "
            "m (h between |k − p| and k + p)",
        )
    return elbow * np.arccos(np.clip(c, -1.0, 1.0))


def moment_arms(theta, *, mode=(1, 1)) -> np.ndarray:
    """dq/dθ (..., 2) [m/rad] = −k·p·sin θ / h, so that joint torque τ = F·dq/dθ for a cylinder
    force F [N] (positive extending; virtual work F·δq = τ·δθ). |dq/dθ| is the distance from the
    joint axis to the cylinder's line (twice the triangle's area over h); it vanishes at the fold
    θ = ±π and the stretch θ = 0 (dead points)."""
    theta = _pairs(theta, "theta", "rad")
    k, p = MOUNTS[:, 0], MOUNTS[:, 1]
    return _check_mode(mode) * (-k * p * np.sin(theta) / cylinder_lengths(theta))


def solve_mount(
    h_min: float, h_max: float, theta_min: float, theta_max: float
) -> tuple[float, float]:
    """Mount distances (k, p) [m], k ≥ p, from (27): h² = k² + p² + 2kp·cos θ at both ends.

    h_min, h_max: retracted and extended pin-to-pin lengths [m]; theta_min, theta_max: the joint
    angles [rad] at those two ends, paired as (27) pairs them (module docstring: the retracted end
    is the larger |θ|). Subtracting the equations gives kp, either one then k² + p², and
    k ± p = √(k² + p² ± 2kp). Of the two roots (k, p) and (p, k) the larger-first is returned.
    Raises WorkbenchInputError when no real, positive mount closes both triangles.
    """
    values = {"h_min": h_min, "h_max": h_max, "theta_min": theta_min, "theta_max": theta_max}
    for name, value in values.items():
        if not np.isfinite(value):
            raise bad_value(name, value, "must be finite")
    if not 0.0 < h_min < h_max:
        raise bad_value("h_min, h_max", (h_min, h_max), "need 0 < h_min < h_max [m]")
    dcos = np.cos(theta_max) - np.cos(theta_min)
    kp = (h_max**2 - h_min**2) / (2.0 * dcos) if dcos != 0.0 else -1.0
    sum_sq = h_min**2 - 2.0 * kp * np.cos(theta_min)
    diff_sq = sum_sq - 2.0 * kp  # (k − p)²
    if kp <= 0.0 or diff_sq < -1e-15:
        raise bad_value(
            "theta_min, theta_max",
            (float(theta_min), float(theta_max)),
            "no real mount: need cos θ_max > cos θ_min (the extended end at the smaller |θ|) and "
            f"h_min ≥ |k − p| (here (k − p)² = {diff_sq:.6g} m²)",
        )
    s, d = np.sqrt(sum_sq + 2.0 * kp), np.sqrt(max(diff_sq, 0.0))
    return float((s + d) / 2.0), float((s - d) / 2.0)
