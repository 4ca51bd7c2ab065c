"""Folding paths: from the arm's initial pose into the tunnel (chapter 3, 3.2 step 5).

"Separate folding paths take the links from the initial pose into the tunnel, also arcs and
tangents, to avoid velocity jumps." The model (ours, the dissertation gives no more): every joint, the
base J_0 included, moves along one path (follow the leader, `workbench.kinematics.snake`). In
the initial pose the arm lies straight, J_0 at `initial_base`, links along `initial_heading` h,
tip at J_0 + L·h, L = Σ l_i. The path is

1. the straight segment under the initial arm, J_0 → tip (so the tip starts at s = L);
2. a Dubins-style arc–tangent–arc connection (CSC) from the tip's initial pose to the start of a
   straight stub of length `entry_length` on the tunnel's entry line (the line of the first
   tangent segment of (34)); both circles have radius `fold_radius` and the tangent between them
   is `tangent_points` of the planner, for the turn senses chosen (LSL, RSR, LSR, RSL). We take
   the shortest of the four whose path misses the walls and whose arm motion stays clear of them;
3. the stub and the tunnel's own tangent-and-arc path (`plan_path`, with `lead_in` = the stub),
   then its `lead_out`.

Every junction joins a straight and an arc tangentially, so the path is C¹ with curvature 0 or
±1/radius: under a smooth time law s(t) the joints' velocities are continuous (3.3, claim C8),
their accelerations jump where a joint passes from a straight onto an arc.

Clearance of the fold (ours: 3.2.3's argument covers the corridor, not the free space before the
mouth): sampled follow-the-leader motion, made conservative. Between two samples joint k moves
along the path by at most |Δs_k| (arc length ≥ distance), so every point of every link stays
within d = max |Δs_k| of where it was at the sample; a sampled least link–wall distance above d
proves the whole motion clear. The sampling is refined until it proves it or finds a contact.
"""

import math
from dataclasses import dataclass

import numpy as np

from workbench.errors import WorkbenchInputError, bad_value
from workbench.kinematics.snake import follow_the_leader
from workbench.planning.tangent_arc import (
    Arc,
    Segment,
    TangentArcPath,
    join_paths,
    piece_segment_distance,
    plan_path,
    tangent_points,
)
from workbench.planning.tunnel import (
    LEFT,
    RIGHT,
    Quantity,
    TunnelConfig,
    check_tunnel,
    segment_segment_distance,
)

CANDIDATES = {
    "LSL": (LEFT, LEFT),
    "RSR": (RIGHT, RIGHT),
    "LSR": (LEFT, RIGHT),
    "RSL": (RIGHT, LEFT),
}
"""The four arc–tangent–arc (CSC) connections: turn senses of the first and second arc."""

_MAX_SAMPLES = 20000  # sampled arm poses per candidate before a too-close call is given up


@dataclass(frozen=True)
class FoldedPath:
    """The whole path of the arm's joints, from the initial pose through the tunnel."""

    path: TangentArcPath
    """Starts at the initial base J_0 with the initial heading; C¹ to the end."""
    s_start: float
    """The tip's arc length in the initial pose, Σ l_i [m]."""
    s_mouth: float
    """Arc length where the tunnel's own path (first tangent point on circle 1) begins [m]."""
    s_end: float
    """Arc length of the path's end (after the tunnel's lead_out) [m]."""


def plan_folded_path(
    tunnel: TunnelConfig,
    radius: float,
    link_lengths,
    initial_base,
    initial_heading,
    *,
    fold_radius: float | None = None,
    entry_length: float | None = None,
    lead_out: float = 0.0,
) -> FoldedPath:
    """The folding path from the straight initial arm into `tunnel`, joined to the tunnel's path.

    Args:
        tunnel: the tunnel (checked with `check_tunnel`).
        radius: r of the tunnel's circles, as for `plan_path` [m].
        link_lengths: l_1 … l_n from the base [m]; none longer than `tunnel.link_length`.
        initial_base: J_0 (x, y) in the initial pose [m].
        initial_heading: direction (x, y) of the straight initial arm, base → tip (any length > 0).
        fold_radius: radius of the two folding arcs [m], > l/2 (l the longest link); default r.
        entry_length: straight stub on the entry line before the tunnel's first tangent point
            [m], ≥ 0; default the longest link, so the tip reaches the mouth on a straight.
        lead_out: straight length after the tunnel's last arc [m], as for `plan_path`.

    Raises:
        WorkbenchInputError: bad numbers, the tunnel or r outside the limits (`plan_path`), an
            initial arm crossing or touching a wall, or no folding connection clear of the walls.
    """
    lengths = _check_link_lengths(link_lengths, tunnel)
    base = _finite_vector("initial_base", initial_base)
    heading = _finite_vector("initial_heading", initial_heading)
    if math.hypot(*heading) == 0.0:
        raise bad_value("initial_heading", list(initial_heading), "must be a direction ≠ 0")
    heading = heading / math.hypot(*heading)
    longest = float(lengths.max())
    fold_radius = float(radius) if fold_radius is None else fold_radius
    if not (np.isfinite(fold_radius) and fold_radius > longest / 2):
        allowed = f"must exceed half the longest link, l/2 = {longest / 2:.4g} m"
        raise bad_value("fold_radius", fold_radius, allowed)
    entry_length = longest if entry_length is None else entry_length
    if not (np.isfinite(entry_length) and entry_length >= 0):
        raise bad_value("entry_length", entry_length, "must be a length ≥ 0 m")
    tunnel_path = plan_path(tunnel, radius, lead_in=entry_length, lead_out=lead_out)
    walls = _wall_segments(tunnel)
    total = float(lengths.sum())
    tip = base + total * heading
    _check_initial_arm(base, tip, walls)

    entry_point, entry_heading = tunnel_path.point(0.0), tunnel_path.tangent(0.0)
    wall_points = np.array([w[2] for w in walls] + [w[3] for w in walls])
    scale = max(total, fold_radius, float(np.ptp(wall_points, axis=0).max()))
    rejected = []
    candidates = []
    for name, senses in CANDIDATES.items():
        pieces = _csc_pieces(
            tip, heading, entry_point, entry_heading, fold_radius, senses, total, scale
        )
        if pieces is None:
            rejected.append(f"{name}: circles too close for a crossing tangent")
            continue
        fold_length = (pieces[-1].s1 if pieces else total) - total
        candidates.append((fold_length, name, pieces))
    for fold_length, name, pieces in sorted(candidates, key=lambda c: c[0]):
        initial = Segment(base.copy(), tip.copy(), 0.0, total)
        fold = TangentArcPath([initial] + pieces)
        touching = _first_piece_touching(pieces, walls)
        if touching is not None:
            rejected.append(f"{name}: its {touching}")
            continue
        path = join_paths([fold, tunnel_path])
        s_mouth = fold.length + entry_length
        verdict = _arm_motion_verdict(path, lengths, walls, total, s_mouth)
        if verdict is None:
            return FoldedPath(path=path, s_start=total, s_mouth=s_mouth, s_end=path.length)
        rejected.append(f"{name} ({fold_length:.4g} m): {verdict}")
    raise bad_value(
        "initial pose (initial_base, initial_heading)",
        Quantity(f"{base.tolist()}, {heading.tolist()}"),
        f"no arc–tangent–arc folding path with fold_radius = {fold_radius:.4g} m takes the arm "
        f"into the tunnel clear of the walls ({'; '.join(rejected)}); start the arm elsewhere "
        "or change fold_radius / entry_length",
    )


def default_initial_pose(
    tunnel: TunnelConfig, radius: float, link_lengths
) -> tuple[np.ndarray, np.ndarray]:
    """A straight initial arm from which one folding arc turns the tip onto the entry stub.

    The tip lies one `radius` back from the stub's start and one `radius` to the side of the
    entry line, heading across it, so a quarter arc of `radius` turns it onto the stub (the
    defaults of `plan_folded_path`: fold_radius = r, entry_length = the longest link). The arm
    lies on the side away from the first corner's wall first (Appendix 2: left of the mouth,
    under wall A, heading +x, then one left arc turns it up); the other side, and poses pushed
    farther back along the entry line, are tried if that one is blocked. Lengths scale with the
    tunnel, so the ×10 tunnel with 17 × 1 m gets the same picture.

    Returns:
        (initial_base, initial_heading): J_0 (x, y) [m] and the unit heading base → tip.

    Raises:
        WorkbenchInputError: as `plan_folded_path`, or if no such pose is clear of the walls.
    """
    lengths = _check_link_lengths(link_lengths, tunnel)
    turns = check_tunnel(tunnel)
    tunnel_path = plan_path(tunnel, radius)
    h_in = tunnel_path.tangent(0.0)
    longest, total = float(lengths.max()), float(lengths.sum())
    entry_point = tunnel_path.point(0.0) - longest * h_in
    for back in (0.0, longest, 2 * longest, 4 * longest):
        for sense in (-turns[0], turns[0]):
            # A σ quarter turn takes this heading to h_in (+ 0.0: no −0 in the result).
            heading = -sense * np.array([-h_in[1], h_in[0]]) + 0.0
            tip = entry_point - (back + radius) * h_in - radius * heading
            base = tip - total * heading
            try:
                plan_folded_path(tunnel, radius, lengths, base, heading)
            except WorkbenchInputError:  # this pose is blocked: try the next
                continue
            return base, heading
    raise bad_value(
        "tunnel",
        Quantity(f"entry at {tunnel_path.point(0.0).tolist()} heading {h_in.tolist()}"),
        "no straight initial arm beside the entry line folds into the tunnel clear of the walls; "
        "give initial_base and initial_heading to plan_folded_path",
    )


def _check_link_lengths(link_lengths, tunnel: TunnelConfig) -> np.ndarray:
    try:
        lengths = np.asarray(link_lengths, dtype=float)
    except (TypeError, ValueError):
        lengths = np.array([])
    if lengths.ndim != 1 or lengths.size == 0 or not np.all(np.isfinite(lengths) & (lengths > 0)):
        raise bad_value("link_lengths", link_lengths, "must be a nonempty list of lengths > 0 m")
    if lengths.max() > tunnel.link_length:
        raise bad_value(
            "link_lengths",
            lengths.tolist(),
            f"the longest link must not exceed tunnel.link_length = {tunnel.link_length:.4g} m "
            "(the tunnel's limits are checked against it)",
        )
    return lengths


def _finite_vector(name: str, value) -> np.ndarray:
    try:
        vector = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise bad_value(name, value, "must be a point/direction (x, y) of finite numbers") from None
    if vector.shape != (2,) or not np.all(np.isfinite(vector)):
        raise bad_value(name, value, "must be a point/direction (x, y) of finite numbers")
    return vector


def _wall_segments(tunnel: TunnelConfig) -> list[tuple[str, int, np.ndarray, np.ndarray]]:
    segments = []
    for name in ("wall_a", "wall_b"):
        wall = np.asarray(getattr(tunnel, name), float)
        segments += [(name, i, wall[i], wall[i + 1]) for i in range(len(wall) - 1)]
    return segments


def _check_initial_arm(base: np.ndarray, tip: np.ndarray, walls) -> None:
    for name, i, a, b in walls:
        if segment_segment_distance(base, tip, a, b) <= 0.0:
            raise bad_value(
                "initial_base",
                base.tolist(),
                f"the initial arm from {base.tolist()} to its tip {tip.tolist()} crosses or "
                f"touches tunnel.{name} segment {i}: it must lie clear of the walls",
            )


def _left(h: np.ndarray) -> np.ndarray:
    return np.array([-h[1], h[0]])


def _arc(center, radius, sense, start, end, s0, scale):
    """The arc from `start` to `end` about `center` in turn sense `sense`, or None if it has no
    length (round-off may wrap a zero sweep to 2π; such a sweep is read as 0)."""
    angle0 = math.atan2(*(start - center)[::-1])
    sweep = (sense * (math.atan2(*(end - center)[::-1]) - angle0)) % (2 * math.pi)
    if radius * min(sweep, 2 * math.pi - sweep) <= 1e-12 * scale:
        return None
    s1 = s0 + radius * sweep
    return Arc(np.array(center, float), float(radius), int(sense), angle0, sweep, s0, s1)


def _csc_pieces(p0, h0, p1, h1, radius, senses, s0, scale):
    """Arc–tangent–arc pieces from pose (p0, h0) to (p1, h1), arc length from `s0`.

    The circles' centres lie σ-left of each heading, c = p + σ·R·n(h); the tangent between them
    is `tangent_points` (34). Returns None if a crossing tangent does not exist (|c2 − c1| ≤ 2R).
    """
    sense1, sense2 = senses
    c1 = p0 + sense1 * radius * _left(h0)
    c2 = p1 + sense2 * radius * _left(h1)
    distance = math.hypot(*(c2 - c1))
    tolerance = 1e-12 * scale
    if sense1 == sense2 and distance <= tolerance:
        t1 = t2 = p1  # one circle: a single arc does it
    elif sense1 != sense2 and distance <= 2 * radius + tolerance:
        return None
    else:
        t1, t2 = tangent_points(c1, c2, radius, sense1, sense2)
    pieces = []
    s = s0
    arc1 = _arc(c1, radius, sense1, p0, t1, s, scale)
    if arc1 is not None:
        pieces.append(arc1)
        s = arc1.s1
    straight = math.hypot(*(t2 - t1))
    if straight > tolerance:
        pieces.append(Segment(np.array(t1, float), np.array(t2, float), s, s + straight))
        s += straight
    arc2 = _arc(c2, radius, sense2, t2, p1, s, scale)
    if arc2 is not None:
        pieces.append(arc2)
    return pieces


def _first_piece_touching(pieces, walls) -> str | None:
    for piece in pieces:
        for name, i, a, b in walls:
            if piece_segment_distance(piece, a, b) <= 0.0:
                kind = "arc" if isinstance(piece, Arc) else "tangent"
                where = f"s = {piece.s0:.4g}…{piece.s1:.4g} m"
                return f"{kind} ({where}) touches tunnel.{name} segment {i}"
    return None


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _point_segment(p, a, b):
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    return np.linalg.norm(p - a - t[..., None] * ab, axis=-1)


def link_wall_distances(joints: np.ndarray, tunnel_or_walls) -> np.ndarray:
    """Least distance between any link (consecutive joints) and any wall segment, per sample,
    and the wall segment index it is to: arrays (T,), (T,) for joints (T, n + 1, 2) [m].

    The plain segment–segment distance (0 where two segments cross, else the least
    endpoint–segment distance), vectorised; `tunnel_or_walls` is a `TunnelConfig` or the list
    of `_wall_segments`."""
    walls = (
        _wall_segments(tunnel_or_walls)
        if isinstance(tunnel_or_walls, TunnelConfig)
        else tunnel_or_walls
    )
    a = np.array([w[2] for w in walls])[None, None]
    b = np.array([w[3] for w in walls])[None, None]
    p, q = joints[:, :-1, None, :], joints[:, 1:, None, :]
    crossing = (_cross(q - p, a - p) * _cross(q - p, b - p) < 0) & (
        _cross(b - a, p - a) * _cross(b - a, q - a) < 0
    )
    nearest = np.minimum.reduce(
        [
            _point_segment(p, a, b),
            _point_segment(q, a, b),
            _point_segment(a, p, q),
            _point_segment(b, p, q),
        ]
    )
    distance = np.where(crossing, 0.0, nearest).min(axis=1)  # (T, walls)
    return distance.min(axis=1), distance.argmin(axis=1)


def _arm_motion_verdict(path, lengths, walls, s_start: float, s_mouth: float) -> str | None:
    """None if the follow-the-leader motion, tip from `s_start` until the base has reached
    `s_mouth`, keeps every link clear of every wall (proved by sampling, see the module
    docstring); else why not."""
    total = float(lengths.sum())
    s_stop = min(path.length, s_mouth + 0.5 * math.pi * total)  # chord l ↔ arc ≤ πl/2 for r > l/2
    count = max(200, math.ceil((s_stop - s_start) / (0.25 * lengths.min())))
    while True:
        s_tip = np.linspace(s_start, s_stop, count)
        solution = follow_the_leader(path, s_tip, lengths)
        if solution.arc_lengths[-1, 0] < s_mouth and s_stop < path.length:
            s_stop = path.length  # the base has not reached the mouth yet: look farther
            continue
        clearance = np.empty(count)
        nearest_wall = np.empty(count, dtype=int)
        for chunk in range(0, count, 2000):
            part = slice(chunk, chunk + 2000)
            clearance[part], nearest_wall[part] = link_wall_distances(
                solution.joint_positions[part], walls
            )
        worst = int(clearance.argmin())
        name, i = walls[nearest_wall[worst]][:2]
        if clearance[worst] <= 0.0:
            return (
                f"a link touches tunnel.{name} segment {i} with the tip at s = {s_tip[worst]:.4g} m"
            )
        drift = float(np.abs(np.diff(solution.arc_lengths, axis=0)).max())
        if clearance[worst] > drift:
            return None
        if count >= _MAX_SAMPLES:
            return (
                f"a link comes within {clearance[worst]:.3g} m of tunnel.{name} segment {i} "
                f"(tip at s = {s_tip[worst]:.4g} m), too close to prove clear"
            )
        count = min(_MAX_SAMPLES, math.ceil(2 * count * drift / clearance[worst]) + 1)
