"""The tangent-and-arc path through a tunnel: the dissertation's own planner (3.2, eq. 34).

1. A circle of radius r > l/2 around each corner point (the inner corner of each bend).
2. Common tangents of adjacent circles, from (34) with the printed minus signs read as "+"
   (Appendix 2's code): (T − c_j)·(T′ − c_j) = r², (T′ − c_{j+1})·(T − c_{j+1}) = r²,
   |T − c_j| = r, |T′ − c_{j+1}| = r. Of its four solutions we take the one the turn senses
   select: two turns the same way (left–left, right–right) → the outer tangent on that side;
   alternating turns (left–right, right–left) → the crossing (inner) tangent. The turn sense of
   each corner is the wall it lies on (A: left, B: right), cross-checked against the corner
   sequence in `workbench.planning.tunnel.check_tunnel`.
3. The path = tangent segments + arcs on each circle between its two tangent points, traversed
   in the corner's turn sense (so an arc may exceed π: a U-turn around a wall tip).

Start and end (ours): the first corner only anchors the first segment (docs/dissertation.md, step 1 of the planner), so the path
starts at the first tangent point on circle 1, preceded by an optional straight `lead_in` along
the first segment's heading (outside the tunnel mouth: room for the arm before its tip enters).
At the last corner the arc turns until the path heads along `tunnel.exit_heading`, followed by an
optional straight `lead_out`. The folding paths of step 5 (from an initial pose into the mouth)
are built in `workbench.planning.folding` and joined to this path with `join_paths`.

Limits the dissertation leaves implicit, checked here because they involve r: a crossing tangent
needs adjacent centres more than 2r apart (the dissertation's "more than l" is not enough when
l < |c_j c_{j+1}| ≤ 2r), and r must stay below the tunnel's narrowest width, or the path touches
the outer wall on a straight stretch (it runs r from the inner wall). Last, the built path is
checked against every wall segment exactly (`piece_segment_distance`), so a path that leaves the
corridor (a wrong exit heading, a lead-out into a wall) is an input error, not a silent result.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from workbench.errors import bad_value
from workbench.planning.tunnel import (
    Quantity,
    TunnelConfig,
    check_tunnel,
    point_segment_distance,
    segment_segment_distance,
    wall_distance,
)


def appendix2_radii(link_length: float = 0.1) -> np.ndarray:
    """The nine radii of Appendix 2, r_i = l/2 + 0.001 + (i − 1)·0.002, i = 1…9 [m].

    Written relative to l (0.51 l + 0.02 l·(i − 1)), so that the ×10 tunnel with l = 1 m gets
    the same family scaled (0.51 … 0.67 m)."""
    return link_length * (0.51 + 0.02 * np.arange(9))


def _left(h: np.ndarray) -> np.ndarray:
    return np.array([-h[1], h[0]])


def tangent_points(
    c1: np.ndarray, c2: np.ndarray, radius: float, sense1: int, sense2: int
) -> tuple[np.ndarray, np.ndarray]:
    """The common tangent of two equal circles that a path turning `sense1` around c1 and then
    `sense2` around c2 (+1 left, −1 right) runs along: its tangent points (T on c1, T′ on c2).

    On a circle turned with sense σ the centre lies σ-left of the heading h, T = c − σ·r·n(h)
    with n(h) the left normal. Then c2 − c1 = L·h + r(σ2 − σ1)·n(h): same senses give h along
    c2 − c1 (outer tangent), opposite senses give L = √(|c2 − c1|² − 4r²) and h turned from
    c2 − c1 by −atan2(2rσ2, L) (crossing tangent). Both satisfy (34).
    """
    c1, c2 = np.asarray(c1, float), np.asarray(c2, float)
    d = c2 - c1
    distance = math.hypot(*d)
    if sense1 == sense2:
        h = d / distance
    else:
        if distance <= 2 * radius:
            raise bad_value(
                "radius",
                radius,
                f"a crossing tangent between corners {c1.tolist()} and {c2.tolist()} "
                f"({distance:.4g} m apart) needs r < {distance / 2:.4g} m",
            )
        along = math.sqrt(distance**2 - 4 * radius**2)
        angle = -math.atan2(2 * radius * sense2, along)
        cos, sin = math.cos(angle), math.sin(angle)
        u = d / distance
        h = np.array([cos * u[0] - sin * u[1], sin * u[0] + cos * u[1]])
    return c1 - sense1 * radius * _left(h), c2 - sense2 * radius * _left(h)


@dataclass(frozen=True)
class Segment:
    """A straight piece from `start` to `end`, arc lengths s0…s1 [m]."""

    start: np.ndarray
    end: np.ndarray
    s0: float
    s1: float

    @property
    def heading(self) -> np.ndarray:
        return (self.end - self.start) / (self.s1 - self.s0)


@dataclass(frozen=True)
class Arc:
    """A circular piece: centre, radius [m], sense (+1 counter-clockwise), the polar angle of
    its start about the centre and its sweep [rad] (≥ 0, in the sense), arc lengths s0…s1 [m]."""

    center: np.ndarray
    radius: float
    sense: int
    angle0: float
    sweep: float
    s0: float
    s1: float


class TangentArcPath:
    """An arc-length-parametrised planar C¹ curve of `Segment` and `Arc` pieces.

    `point(s)`, `tangent(s)` (unit heading) and `curvature(s)` (0 on segments, σ/r on arcs, with
    σ = +1 for left turns) take scalars or arrays of s ∈ [0, length].
    """

    def __init__(self, pieces: list):
        self.pieces = pieces
        self.breaks = np.array([pieces[0].s0] + [p.s1 for p in pieces])
        self.length = float(self.breaks[-1])

    def piece_ranges(self) -> list[tuple[str, float, float]]:
        """("segment" | "arc", s0, s1) for each piece."""
        return [("segment" if isinstance(p, Segment) else "arc", p.s0, p.s1) for p in self.pieces]

    def _index(self, s: np.ndarray) -> np.ndarray:
        tolerance = 1e-12 * max(self.length, 1.0)
        if np.any(s < -tolerance) or np.any(s > self.length + tolerance):
            bad = s[(s < -tolerance) | (s > self.length + tolerance)][0]
            allowed = f"must lie in [0, {self.length:.6g}] m"
            raise bad_value("path arc length s", float(bad), allowed)
        return np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0, len(self.pieces) - 1)

    def _evaluate(self, s, what: str) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        flat = s.reshape(-1)
        index = self._index(flat)
        out = np.zeros((flat.size, 2) if what != "curvature" else flat.size)
        for k, piece in enumerate(self.pieces):
            mask = index == k
            if not mask.any():
                continue
            t = flat[mask] - piece.s0
            if isinstance(piece, Segment):
                h = piece.heading
                if what == "point":
                    out[mask] = piece.start + t[:, None] * h
                elif what == "tangent":
                    out[mask] = h  # curvature stays 0
            else:
                theta = piece.angle0 + piece.sense * t / piece.radius
                radial = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
                if what == "point":
                    out[mask] = piece.center + piece.radius * radial
                elif what == "tangent":
                    out[mask] = piece.sense * np.stack([-radial[:, 1], radial[:, 0]], axis=-1)
                else:
                    out[mask] = piece.sense / piece.radius
        return out.reshape(s.shape + ((2,) if what != "curvature" else ()))

    def point(self, s) -> np.ndarray:
        """Position p(s), shape s.shape + (2,) [m]."""
        return self._evaluate(s, "point")

    def tangent(self, s) -> np.ndarray:
        """Unit heading dp/ds, shape s.shape + (2,)."""
        return self._evaluate(s, "tangent")

    def curvature(self, s) -> np.ndarray:
        """Signed curvature [1/m]: 0 on segments, ±1/r on arcs (+ = turning left)."""
        return self._evaluate(s, "curvature")


def join_paths(paths: list[TangentArcPath]) -> TangentArcPath:
    """One path of `paths` end to end, arc length running on from 0 (e.g. a folding path of
    step 5 followed by the tunnel's own path).

    Each path must start where the previous one ends, with its heading, so the joined path stays
    C¹; a mismatch is a bug in the caller (ValueError), not bad user input.
    """
    pieces: list = []
    s = 0.0
    for k, path in enumerate(paths):
        if pieces:
            previous = TangentArcPath(pieces)
            scale = max(previous.length, path.length, 1.0)
            gap = np.linalg.norm(previous.point(previous.length) - path.point(path.breaks[0]))
            turn = np.linalg.norm(previous.tangent(previous.length) - path.tangent(path.breaks[0]))
            if gap > 1e-9 * scale or turn > 1e-9:
                raise ValueError(
                    f"path {k} starts {gap:.3g} m and {turn:.3g} (heading) off the end of path "
                    f"{k - 1}: the joined path would not be C¹"
                )
        shift = s - path.breaks[0]
        pieces += [dataclasses.replace(p, s0=p.s0 + shift, s1=p.s1 + shift) for p in path.pieces]
        s = pieces[-1].s1
    return TangentArcPath(pieces)


def _polar(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


def plan_path(
    tunnel: TunnelConfig, radius: float, lead_in: float = 0.0, lead_out: float = 0.0
) -> TangentArcPath:
    """The tangent-and-arc path through `tunnel` with circles of `radius` r [m] (3.2, (34)).

    Args:
        tunnel: the tunnel (checked with `check_tunnel`).
        radius: r, with l/2 < r < the narrowest width.
        lead_in: straight length before the first tangent point, along the first segment [m].
        lead_out: straight length after the last arc, along `tunnel.exit_heading` [m].

    Raises:
        WorkbenchInputError: the tunnel outside its limits, r outside (l/2, width), adjacent
            alternating-turn corners ≤ 2r apart, or the path touching a wall.
    """
    turns = check_tunnel(tunnel)
    l = tunnel.link_length
    if not (np.isfinite(radius) and radius > l / 2):
        raise bad_value("radius", radius, f"must exceed half the longest link, l/2 = {l / 2:.4g} m")
    width = wall_distance(np.asarray(tunnel.wall_a, float), np.asarray(tunnel.wall_b, float))
    if radius >= width:
        raise bad_value(
            "radius",
            radius,
            f"must stay below the tunnel's narrowest width {width:.4g} m "
            "(the path runs r from the inner wall)",
        )
    for name, value in (("lead_in", lead_in), ("lead_out", lead_out)):
        if not (np.isfinite(value) and value >= 0):
            raise bad_value(name, value, "must be a length ≥ 0 m")
    corners = np.asarray(tunnel.corners, float)
    tangents = [
        tangent_points(corners[j], corners[j + 1], radius, turns[j], turns[j + 1])
        for j in range(len(corners) - 1)
    ]

    pieces: list = []
    s = 0.0

    def add_segment(start, end):
        nonlocal s
        length = float(np.linalg.norm(end - start))
        if length > 0:
            pieces.append(Segment(np.array(start, float), np.array(end, float), s, s + length))
            s += length

    def add_arc(j, start, angle_end):
        nonlocal s
        angle0 = _polar(start - corners[j])
        sweep = (turns[j] * (angle_end - angle0)) % (2 * math.pi)
        if sweep > 2 * math.pi - 1e-12:  # a zero sweep that round-off wrapped
            sweep = 0.0
        if sweep > 0:
            end = s + radius * sweep
            arc = Arc(corners[j].copy(), float(radius), int(turns[j]), angle0, sweep, s, end)
            pieces.append(arc)
            s += radius * sweep

    first_start, first_end = tangents[0]
    h_in = (first_end - first_start) / np.linalg.norm(first_end - first_start)
    add_segment(first_start - lead_in * h_in, first_start)
    for j, (start, end) in enumerate(tangents):
        add_segment(start, end)
        if j + 1 < len(tangents):
            add_arc(j + 1, end, _polar(tangents[j + 1][0] - corners[j + 1]))
    last = len(corners) - 1
    h_out = np.asarray(tunnel.exit_heading, float) / np.hypot(*tunnel.exit_heading)
    exit_point = corners[last] - turns[last] * radius * _left(h_out)
    add_arc(last, tangents[-1][1], _polar(exit_point - corners[last]))
    add_segment(exit_point, exit_point + lead_out * h_out)
    path = TangentArcPath(pieces)
    _check_clearance(path, tunnel)
    return path


def _check_clearance(path: TangentArcPath, tunnel: TunnelConfig) -> None:
    for wall_name in ("wall_a", "wall_b"):
        wall = np.asarray(getattr(tunnel, wall_name), float)
        for i in range(len(wall) - 1):
            for k, piece in enumerate(path.pieces):
                if piece_segment_distance(piece, wall[i], wall[i + 1]) <= 0.0:
                    raise bad_value(
                        f"path piece {k} ({type(piece).__name__.lower()}, s = {piece.s0:.4g}…"
                        f"{piece.s1:.4g} m)",
                        Quantity(f"touches tunnel.{wall_name} segment {i}"),
                        "the path must stay inside the corridor (check the corners, "
                        "exit_heading, radius and lead lengths)",
                    )


def path_wall_clearance(path: TangentArcPath, tunnel: TunnelConfig) -> float:
    """Least distance between the path and the walls [m] (exact, piece by piece)."""
    segments = [
        (wall[i], wall[i + 1])
        for wall in (np.asarray(tunnel.wall_a, float), np.asarray(tunnel.wall_b, float))
        for i in range(len(wall) - 1)
    ]
    return min(piece_segment_distance(p, a, b) for p in path.pieces for a, b in segments)


def _arc_point(arc: Arc, u: float) -> np.ndarray:
    theta = arc.angle0 + arc.sense * u
    return arc.center + arc.radius * np.array([math.cos(theta), math.sin(theta)])


def _on_arc(arc: Arc, point: np.ndarray) -> bool:
    u = (arc.sense * (_polar(point - arc.center) - arc.angle0)) % (2 * math.pi)
    return u <= arc.sweep


def _point_arc_distance(point: np.ndarray, arc: Arc) -> float:
    if _on_arc(arc, point):
        return abs(math.hypot(*(point - arc.center)) - arc.radius)
    ends = (_arc_point(arc, 0.0), _arc_point(arc, arc.sweep))
    return min(math.hypot(*(point - end)) for end in ends)


def piece_segment_distance(piece, a: np.ndarray, b: np.ndarray) -> float:
    """Least distance between a path piece and the segment a–b [m]."""
    if isinstance(piece, Segment):
        return segment_segment_distance(piece.start, piece.end, a, b)
    ends = (_arc_point(piece, 0.0), _arc_point(piece, piece.sweep))
    candidates = [_point_arc_distance(a, piece), _point_arc_distance(b, piece)]
    candidates += [float(point_segment_distance(end, a, b)) for end in ends]
    ab = b - a
    t = float((piece.center - a) @ ab / (ab @ ab))  # the centre's foot on the line a–b
    foot = a + t * ab
    rho = math.hypot(*(foot - piece.center))
    if 0 < t < 1 and rho > piece.radius:  # interior critical point: radial and normal to a–b
        nearest = piece.center + piece.radius * (foot - piece.center) / rho
        if _on_arc(piece, nearest):
            candidates.append(rho - piece.radius)
    if rho <= piece.radius:  # the line cuts the circle: do the cuts lie on segment and arc?
        half_chord = math.sqrt(piece.radius**2 - rho**2) / math.sqrt(ab @ ab)
        for cut in (t - half_chord, t + half_chord):
            if 0 <= cut <= 1 and _on_arc(piece, a + cut * ab):
                candidates.append(0.0)
    return min(candidates)
