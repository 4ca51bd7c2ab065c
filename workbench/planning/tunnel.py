"""A planar tunnel for the hyper-redundant arm (chapter 3), its YAML form and its limits.

The dissertation bounds the tunnel by straight wall segments (3.2: x = a_i t + b_i,
y = c_i t + d_i) and plans through the *inner corner* of each bend. Here a tunnel is

* two wall polylines, A and B. Walls may be thin, double-sided fins (Appendix 2's walls end in
  free tips that the corridor U-turns around), so they are not a closed polygon; what holds in
  Appendix 2 and what we require is that **wall A lies on the path's left and wall B on its
  right** in the direction of travel, all the way from the mouth to the exit;
* the ordered corner (circle-centre) points, each lying on one wall. A corner on wall A is a
  left (counter-clockwise) turn of the path, one on wall B a right turn. For interior corners
  the turn also follows from the corner sequence, sign((c_j − c_{j−1}) × (c_{j+1} − c_j));
  the two must agree, which is how corners given out of order are caught (a tunnel where
  they disagree — a slight turn next to a wide, short crossing — is rejected as ambiguous);
* the exit heading: the direction the path leaves the last corner in (the corner list alone does
  not fix how far the last arc turns; the first corner only anchors the first segment, digest
  note on Appendix 2).

Limits (3.2, "The tunnel and its limits") against the longest link l: adjacent corner points more
than l apart, the narrowest width (least distance between wall A and wall B) above l/2. The
radius limits (r > l/2, and the ones the digest leaves implicit) belong to the planner,
`workbench.planning.tangent_arc`.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from workbench.errors import WorkbenchInputError, bad_value
from workbench.scenario_io import YAMLError, read_yaml_text, yaml_error

TUNNELS = Path(__file__).resolve().parent / "tunnels"
LEFT, RIGHT = +1, -1
"""Turn senses: +1 = left (counter-clockwise), −1 = right (clockwise)."""


@dataclass
class TunnelConfig:
    """A planar tunnel: two walls, the ordered corner points, the exit heading [m]."""

    wall_a: list[list[float]] = field(default_factory=list)
    """Wall A, the path's left wall: polyline vertices (x, y) [m]."""
    wall_b: list[list[float]] = field(default_factory=list)
    """Wall B, the path's right wall: polyline vertices (x, y) [m]."""
    corners: list[list[float]] = field(default_factory=list)
    """Corner (circle-centre) points (x, y) in path order [m]; each lies on wall A or B. The
    first only anchors the first straight segment."""
    exit_heading: list[float] = field(default_factory=lambda: [0.0, 1.0])
    """Direction (x, y) of the path after the last corner (any length > 0)."""
    link_length: float = 0.1
    """The longest link l the tunnel is checked against [m] (Appendix 2: 0.1)."""


def load_tunnel(filename: Path | str) -> TunnelConfig:
    """Reads a tunnel YAML file (a name without a directory means one shipped in `TUNNELS`),
    checks it with `check_tunnel`, and returns it."""
    filename = Path(filename)
    if not filename.suffix:
        filename = filename.with_suffix(".yaml")
    if filename.parent == Path(".") and not filename.exists():
        filename = TUNNELS / filename
    if not filename.exists():
        raise bad_value("tunnel file", str(filename), "no such file")
    text = read_yaml_text(filename, "tunnel file")
    try:
        tunnel = yaml_load_typed(schema=TunnelConfig, data=text)
    except YAMLError as e:
        raise yaml_error("tunnel file", filename, e) from None
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        message = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise WorkbenchInputError(f"tunnel file {filename.name}: {message}") from None
    check_tunnel(tunnel)
    return tunnel


def scaled(tunnel: TunnelConfig, factor: float) -> TunnelConfig:
    """The same tunnel with every length multiplied by `factor`."""
    return TunnelConfig(
        wall_a=[[factor * x, factor * y] for x, y in tunnel.wall_a],
        wall_b=[[factor * x, factor * y] for x, y in tunnel.wall_b],
        corners=[[factor * x, factor * y] for x, y in tunnel.corners],
        exit_heading=list(tunnel.exit_heading),
        link_length=factor * tunnel.link_length,
    )


class Quantity(str):
    """A value with its unit, shown without quotes in `bad_value` messages."""

    def __repr__(self) -> str:
        return str(self)


def _points(name: str, value, minimum: int) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim != 2 or array.shape[1] != 2 or len(array) < minimum:
        raise bad_value(name, value, f"must be a list of at least {minimum} points [x, y]")
    if not np.all(np.isfinite(array)):
        raise bad_value(name, value, "must be finite")
    return array


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from points `p` (..., 2) to the segment a–b."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _cross(u: np.ndarray, v: np.ndarray):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segments_intersect(a, b, c, d) -> bool:
    """Whether closed segments a–b and c–d share a point (orientation test)."""
    o1, o2 = _cross(b - a, c - a), _cross(b - a, d - a)
    o3, o4 = _cross(d - c, a - c), _cross(d - c, b - c)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    for p, q, r, o in ((a, b, c, o1), (a, b, d, o2), (c, d, a, o3), (c, d, b, o4)):
        if o == 0 and point_segment_distance(r, p, q) == 0.0:
            return True
    return False


def segment_segment_distance(a, b, c, d) -> float:
    """Least distance between segments a–b and c–d."""
    if segments_intersect(a, b, c, d):
        return 0.0
    return float(
        min(
            point_segment_distance(a, c, d),
            point_segment_distance(b, c, d),
            point_segment_distance(c, a, b),
            point_segment_distance(d, a, b),
        )
    )


def wall_distance(wall_1: np.ndarray, wall_2: np.ndarray) -> float:
    """Least distance between two polylines."""
    return min(
        segment_segment_distance(wall_1[i], wall_1[i + 1], wall_2[j], wall_2[j + 1])
        for i in range(len(wall_1) - 1)
        for j in range(len(wall_2) - 1)
    )


def polyline_distance(p: np.ndarray, wall: np.ndarray) -> np.ndarray:
    """Distances from points `p` (..., 2) to a polyline."""
    distances = [point_segment_distance(p, wall[i], wall[i + 1]) for i in range(len(wall) - 1)]
    return np.min(distances, axis=0)


def check_tunnel(tunnel: TunnelConfig) -> np.ndarray:
    """Checks the tunnel against the planner's limits; returns the corners' turn senses.

    Raises:
        WorkbenchInputError: naming the offending field, index and numbers.
    """
    l = tunnel.link_length
    if not (np.isfinite(l) and l > 0):
        raise bad_value("tunnel.link_length", l, "must be a length > 0 m")
    a = _points("tunnel.wall_a", tunnel.wall_a, 2)
    b = _points("tunnel.wall_b", tunnel.wall_b, 2)
    corners = _points("tunnel.corners", tunnel.corners, 2)
    h_out = np.asarray(tunnel.exit_heading, dtype=float)
    if h_out.shape != (2,) or not np.isfinite(h_out).all() or np.hypot(*h_out) == 0:
        raise bad_value("tunnel.exit_heading", tunnel.exit_heading, "must be a direction ≠ 0")
    scale = max(np.ptp(np.vstack([a, b]), axis=0).max(), l)
    tolerance = 1e-9 * scale
    for name, wall in (("wall_a", a), ("wall_b", b)):
        _check_wall(name, wall, tolerance)
    for i in range(len(a) - 1):
        for j in range(len(b) - 1):
            if segments_intersect(a[i], a[i + 1], b[j], b[j + 1]):
                raise bad_value(
                    "tunnel walls",
                    Quantity(f"wall_a segment {i} and wall_b segment {j}"),
                    "cross or touch: walls A and B must bound a corridor between them",
                )
    width = wall_distance(a, b)
    if width <= l / 2:
        raise bad_value(
            "tunnel narrowest width",
            Quantity(f"{width:.4g} m"),
            f"must exceed half the longest link, l/2 = {l / 2:.4g} m",
        )
    gaps = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    for i in np.flatnonzero(gaps <= l):
        raise bad_value(
            f"tunnel.corners[{i}]–[{i + 1}]",
            Quantity(f"{gaps[i]:.4g} m apart"),
            f"must exceed the longest link l = {l:.4g} m",
        )
    return _corner_turns(corners, a, b, tolerance, scale)


def _check_wall(name: str, wall: np.ndarray, tolerance: float) -> None:
    lengths = np.linalg.norm(np.diff(wall, axis=0), axis=1)
    for i in np.flatnonzero(lengths <= tolerance):
        raise bad_value(
            f"tunnel.{name}[{i}]–[{i + 1}]",
            Quantity(f"{lengths[i]:.4g} m"),
            "a wall segment must have length > 0",
        )
    for i in range(len(wall) - 1):
        for j in range(i + 2, len(wall) - 1):
            if segments_intersect(wall[i], wall[i + 1], wall[j], wall[j + 1]):
                raise bad_value(
                    f"tunnel.{name}",
                    Quantity(f"segments {i} and {j}"),
                    "cross each other: a wall must not cross itself",
                )


def _corner_turns(corners, a, b, tolerance: float, scale: float) -> np.ndarray:
    """+1 for a corner on wall A (left turn), −1 on wall B; cross-checked with the corner
    sequence's own turn, sign((c_k − c_{k−1}) × (c_{k+1} − c_k)), at interior corners."""
    turns = np.empty(len(corners), dtype=int)
    for k, c in enumerate(corners):
        on_a = polyline_distance(c, a) <= tolerance
        on_b = polyline_distance(c, b) <= tolerance
        if on_a == on_b:
            raise bad_value(
                f"tunnel.corners[{k}]",
                c.tolist(),
                "must lie on exactly one wall (A: left turn, B: right turn)",
            )
        turns[k] = LEFT if on_a else RIGHT
    for k in range(1, len(corners) - 1):
        sense = _cross(corners[k] - corners[k - 1], corners[k + 1] - corners[k])
        if abs(sense) > tolerance * scale and np.sign(sense) != turns[k]:
            wall, turn = ("A", "left") if turns[k] == LEFT else ("B", "right")
            raise bad_value(
                f"tunnel.corners[{k}]",
                corners[k].tolist(),
                f"lies on wall {wall} ({turn} turn) but the corner sequence turns the other way "
                "there: corners out of path order?",
            )
    return turns
