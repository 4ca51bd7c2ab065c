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

import numbers
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml as _pyyaml  # PyYAML ships with drake; its C loader reads large files fast
from pydrake.common.yaml import yaml_load, yaml_load_typed

from workbench.errors import WorkbenchInputError, bad_value
from workbench.fields import check_fields, field_range, quantity
from workbench.scenario_io import YAMLError, check_yaml_shape, read_yaml_text, yaml_error

TUNNELS = Path(__file__).resolve().parent / "tunnels"
LEFT, RIGHT = +1, -1
"""Turn senses: +1 = left (counter-clockwise), −1 = right (clockwise)."""
LINK_LENGTHS = (1e-3, 10.0)
"""[m] The range of a link's length: the tunnel's `link_length` and the arm's links
(`workbench.diagrams.snake_scenario`)."""
EXTENT = 1000.0
"""[m] |x|, |y| bound of every wall vertex and corner: a kilometre-wide site for links of at
most 10 m; far enough from overflow that every distance and tolerance stays finite."""
MAX_POINTS = 200
"""The most vertices of a wall (and corners): Appendix 2 has 6; the checks compare every pair
of segments and the planner every wall segment with every path piece."""
POINT_LISTS = ("wall_a", "wall_b", "corners")
MAX_BYTES = 100_000
"""The largest tunnel file read: MAX_POINTS points in each list, in full precision, take 26 kB.
100 kB of short numbers take 2 s to parse in Python, 0.2 s in libyaml (`_plain_yaml`)."""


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
    """Direction (x, y) of the path after the last corner (any length > 0, each entry within
    ±`EXTENT`)."""
    link_length: float = quantity(
        0.1, "m", at_least=LINK_LENGTHS[0], at_most=LINK_LENGTHS[1], noun="length"
    )
    """The longest link l the tunnel is checked against [m] (Appendix 2: 0.1)."""


def load_tunnel(filename: Path | str) -> TunnelConfig:
    """Reads a tunnel YAML file (a name without a directory means one shipped in `TUNNELS`),
    checks it with `check_tunnel`, and returns it."""
    filename = _tunnel_path(filename)
    text = read_yaml_text(filename, "tunnel file")
    if len(text.encode()) > MAX_BYTES:
        raise bad_value("tunnel file", filename.name, f"a file of at most {MAX_BYTES} bytes")
    if text.strip():  # depth and alias expansion bounded before any parser builds values
        check_yaml_shape(text, "tunnel file", filename.name)
    try:
        _check_data(_plain_yaml(text) if text.strip() else None, filename)
        tunnel = yaml_load_typed(schema=TunnelConfig, data=text)
    except YAMLError as e:
        raise yaml_error("tunnel file", filename, e) from None
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        if isinstance(e, WorkbenchInputError):
            raise
        message = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise WorkbenchInputError(f"tunnel file {filename.name}: {message}") from None
    check_tunnel(tunnel)
    return tunnel


def _tunnel_path(filename: Path | str) -> Path:
    """The file a tunnel name or path means; one line for a name no file can have (empty, a
    folder's name, too long for the file system)."""
    try:
        filename = Path(filename)
        if not filename.suffix:
            filename = filename.with_suffix(".yaml")
        if filename.parent == Path(".") and not filename.exists():
            filename = TUNNELS / filename
        exists = filename.exists()
    except (OSError, ValueError) as e:
        reason = getattr(e, "strerror", None) or str(e)
        raise bad_value("tunnel file", str(filename)[:200], f"not a file name ({reason})") from None
    if not exists:
        raise bad_value("tunnel file", str(filename), "no such file")
    return filename


def _plain_yaml(text: str):
    """The file's YAML as plain data, by libyaml when PyYAML has it (10× faster on a file of
    many numbers); a file it rejects is read again by Drake's parser, whose message names the
    error as every other file's does."""
    loader = getattr(_pyyaml, "CSafeLoader", None)
    if loader is not None:
        try:
            return _pyyaml.load(text, Loader=loader)
        except _pyyaml.YAMLError:
            pass
    return yaml_load(data=text)


def _check_data(data, filename: Path) -> None:
    """The plain YAML of a tunnel file, before the typed loader reads it: a mapping whose point
    lists are lists of [x, y] numbers, so that what the loader's messages would leave vague
    (a null, a ragged point, 10⁵ points) is named by key and index. Unknown keys and the
    scalars' types are left to the loader."""
    if not isinstance(data, dict):
        raise bad_value(
            "tunnel file",
            filename.name,
            f"{'empty: ' if data is None else ''}a YAML mapping of {', '.join(POINT_LISTS)}, "
            "exit_heading, link_length",
        )
    for key in POINT_LISTS:
        if key not in data:
            continue
        value = data[key]
        if not isinstance(value, list):
            raise bad_value(f"tunnel.{key}", value, "a list of points [x, y] [m]")
        _check_count(f"tunnel.{key}", len(value))
        for i, point in enumerate(value):
            _check_point(f"tunnel.{key}[{i}]", point)
    if "exit_heading" in data:
        _check_point("tunnel.exit_heading", data["exit_heading"])
    if "link_length" in data and _number(data["link_length"]) is None:
        bounds = field_range(TunnelConfig, "link_length")
        raise bad_value("tunnel.link_length", data["link_length"], bounds.describe())


def _number(x) -> float | None:
    """x as a float if it is a number (YAML 1.1 leaves 1e-3 a string), else None."""
    if isinstance(x, bool):
        return None
    if isinstance(x, numbers.Real):
        return float(x)
    if isinstance(x, str):
        try:
            return float(x)
        except ValueError:
            return None
    return None


def _check_count(name: str, count: int) -> None:
    if count > MAX_POINTS:
        raise bad_value(
            name, Quantity(f"{count} points"), f"must be a list of 2 to {MAX_POINTS} points [x, y]"
        )


def _check_point(name: str, point) -> np.ndarray:
    """A point [x, y] of finite numbers within ±EXTENT m, or one line naming it."""
    xy = [_number(x) for x in point] if isinstance(point, (list, tuple, np.ndarray)) else []
    if len(xy) != 2 or None in xy:
        raise bad_value(name, point, "must be a point [x, y] of two numbers [m]")
    if not all(np.isfinite(x) and abs(x) <= EXTENT for x in xy):
        raise bad_value(name, xy, f"must be finite, with |x|, |y| ≤ {EXTENT:g} m")
    return np.array(xy, dtype=float)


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
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) < minimum:
        raise bad_value(name, value, f"must be a list of at least {minimum} points [x, y]")
    _check_count(name, len(value))
    return np.array([_check_point(f"{name}[{i}]", p) for i, p in enumerate(value)]).reshape(-1, 2)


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


def _pairwise(wall_1: np.ndarray, wall_2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(touch, distance), each (n₁ − 1, n₂ − 1): whether segment i of `wall_1` and segment j
    of `wall_2` share a point (`segments_intersect`) and their least distance
    (`segment_segment_distance`), for every pair at once; the loops over pairs cost seconds
    for walls of a hundred vertices."""
    a, b = wall_1[:-1, None], wall_1[1:, None]
    c, d = wall_2[None, :-1], wall_2[None, 1:]
    o1, o2 = _cross(b - a, c - a), _cross(b - a, d - a)
    o3, o4 = _cross(d - c, a - c), _cross(d - c, b - c)
    with np.errstate(invalid="ignore", divide="ignore"):
        d_c, d_d = _pair_distance(c, a, b), _pair_distance(d, a, b)
        d_a, d_b = _pair_distance(a, c, d), _pair_distance(b, c, d)
    touch = ((o1 * o2 < 0) & (o3 * o4 < 0)) | (
        ((o1 == 0) & (d_c == 0))
        | ((o2 == 0) & (d_d == 0))
        | ((o3 == 0) & (d_a == 0))
        | ((o4 == 0) & (d_b == 0))
    )
    distance = np.where(touch, 0.0, np.minimum(np.minimum(d_a, d_b), np.minimum(d_c, d_d)))
    return touch, distance


def _pair_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """`point_segment_distance` broadcast over pairs of points and segments."""
    ab = b - a
    t = np.clip(((p - a) * ab).sum(axis=-1) / (ab * ab).sum(axis=-1), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def wall_distance(wall_1: np.ndarray, wall_2: np.ndarray) -> float:
    """Least distance between two polylines."""
    return float(_pairwise(np.asarray(wall_1, float), np.asarray(wall_2, float))[1].min())


def polyline_distance(p: np.ndarray, wall: np.ndarray) -> np.ndarray:
    """Distances from points `p` (..., 2) to a polyline."""
    distances = [point_segment_distance(p, wall[i], wall[i + 1]) for i in range(len(wall) - 1)]
    return np.min(distances, axis=0)


def check_tunnel(tunnel: TunnelConfig) -> np.ndarray:
    """Checks the tunnel against the planner's limits; returns the corners' turn senses.

    Raises:
        WorkbenchInputError: naming the offending field, index and numbers.
    """
    check_fields(tunnel, "tunnel.")
    l = tunnel.link_length
    a = _points("tunnel.wall_a", tunnel.wall_a, 2)
    b = _points("tunnel.wall_b", tunnel.wall_b, 2)
    corners = _points("tunnel.corners", tunnel.corners, 2)
    h_out = _check_point("tunnel.exit_heading", tunnel.exit_heading)
    if np.hypot(*h_out) == 0:
        raise bad_value("tunnel.exit_heading", tunnel.exit_heading, "must be a direction ≠ 0")
    scale = max(np.ptp(np.vstack([a, b]), axis=0).max(), l)
    tolerance = 1e-9 * scale
    for name, wall in (("wall_a", a), ("wall_b", b)):
        _check_wall(name, wall, tolerance)
    touch, distance = _pairwise(a, b)
    if touch.any():
        i, j = np.argwhere(touch)[0]
        raise bad_value(
            "tunnel walls",
            Quantity(f"wall_a segment {i} and wall_b segment {j}"),
            "cross or touch: walls A and B must bound a corridor between them",
        )
    width = float(distance.min())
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
    touch = _pairwise(wall, wall)[0]
    i, j = np.indices(touch.shape)
    crossing = np.argwhere(touch & (j >= i + 2))  # neighbours share their common vertex
    if len(crossing):
        i, j = crossing[0]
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
