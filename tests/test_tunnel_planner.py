"""The tunnel (limits, YAML) and the tangent-and-arc planner of chapter 3 (3.2, (34), App. 2)."""

import dataclasses
import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import fsolve

from workbench.errors import WorkbenchInputError
from workbench.planning.tangent_arc import (
    Arc,
    Segment,
    appendix2_radii,
    path_wall_clearance,
    piece_segment_distance,
    plan_path,
    tangent_points,
)
from workbench.planning.tunnel import LEFT, RIGHT, TunnelConfig, check_tunnel, load_tunnel, scaled

# Appendix 2, as printed in the dissertation [m].
WALL_A = [(-0.16, 0.16), (-0.16, 0), (0, 0), (0, 0.22), (0.16, 0.22), (0.16, 0)]
WALL_B = [(0.08, 0.14), (0.08, -0.08), (0.24, -0.08), (0.24, 0.3), (-0.08, 0.3), (-0.08, 0.08)]
CORNERS = [(0.08, 0), (0.08, 0.14), (0.16, 0), (0.16, 0.22), (0, 0.22), (-0.08, 0.08)]
WIDTH = 0.08  # the serpentine corridor's width in the dissertation's reading


def _distance_to_walls(points: np.ndarray, walls) -> np.ndarray:
    """Plain point–segment distance to every wall segment (independent of the planner)."""
    result = np.full(len(points), np.inf)
    for wall in walls:
        wall = np.asarray(wall, float)
        for a, b in zip(wall[:-1], wall[1:]):
            t = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
            result = np.minimum(result, np.linalg.norm(points - a - t[:, None] * (b - a), axis=1))
    return result


def _cross(u, v) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


@pytest.fixture(scope="module")
def appendix2() -> TunnelConfig:
    return load_tunnel("appendix2")


def test_appendix2_yaml_is_the_printed_table(appendix2):
    assert_allclose(appendix2.wall_a, WALL_A, atol=0)
    assert_allclose(appendix2.wall_b, WALL_B, atol=0)
    assert_allclose(appendix2.corners, CORNERS, atol=0)
    assert appendix2.link_length == 0.1
    x10 = load_tunnel("appendix2_x10")
    expected = scaled(appendix2, 10.0)
    for name in ("wall_a", "wall_b", "corners"):
        assert_allclose(getattr(x10, name), getattr(expected, name), rtol=1e-15)
    assert x10.link_length == 1.0


def test_appendix2_radii_family():
    r = appendix2_radii(0.1)
    assert_allclose(r, [0.1 / 2 + 0.001 + (i - 1) * 0.002 for i in range(1, 10)], rtol=1e-14)
    assert_allclose(r[[0, -1]], [0.051, 0.067], rtol=1e-14)
    assert_allclose(appendix2_radii(1.0), 10 * r, rtol=1e-14)


def test_appendix2_turns_match_the_printed_reading(appendix2):
    # Up, U-turn right over B's end (0.08, 0.14), U-turn left under A's end (0.16, 0), left turns
    # at (0.16, 0.22) and (0, 0.22), U-turn right under B's end (−0.08, 0.08).
    assert check_tunnel(appendix2).tolist() == [RIGHT, RIGHT, LEFT, LEFT, LEFT, RIGHT]


TURN_CASES = list(itertools.product((LEFT, RIGHT), repeat=2))


def _equations_34(x, c1, c2, r, sign=+1.0):
    X1, Y1, X2, Y2 = x
    return [
        (X1 - c1[0]) * (X2 - c1[0]) + sign * (Y1 - c1[1]) * (Y2 - c1[1]) - r * r,
        (X2 - c2[0]) * (X1 - c2[0]) + sign * (Y2 - c2[1]) * (Y1 - c2[1]) - r * r,
        (X1 - c1[0]) ** 2 + (Y1 - c1[1]) ** 2 - r * r,
        (X2 - c2[0]) ** 2 + (Y2 - c2[1]) ** 2 - r * r,
    ]


@pytest.mark.parametrize("sense1,sense2", TURN_CASES)
@pytest.mark.parametrize("c2", [(1.0, 0.3), (-0.4, 0.9), (0.2, -0.7)])
def test_tangent_points_four_cases(sense1, sense2, c2):
    c1, c2, r = np.array([0.1, -0.05]), np.array(c2), 0.2
    T1, T2 = tangent_points(c1, c2, r, sense1, sense2)
    # On the circles, and the segment perpendicular to the radius at both ends.
    assert abs(np.linalg.norm(T1 - c1) - r) < 1e-12
    assert abs(np.linalg.norm(T2 - c2) - r) < 1e-12
    h = (T2 - T1) / np.linalg.norm(T2 - T1)
    assert abs(h @ (T1 - c1)) < 1e-12 and abs(h @ (T2 - c2)) < 1e-12
    # (34) with "+": the residual vanishes; the printed "−" form does not hold in general.
    assert np.max(np.abs(_equations_34([*T1, *T2], c1, c2, r))) < 1e-12
    # The chosen tangent is the one the senses select: each centre lies σ-left of the heading.
    assert np.sign(_cross(h, c1 - T1)) == sense1 and np.sign(_cross(h, c2 - T2)) == sense2
    assert h @ (c2 - c1) > 0  # travel runs from c1 towards c2
    # Outer tangents are parallel to the centre line; crossing ones cut it between the centres.
    if sense1 == sense2:
        assert abs(_cross(h, c2 - c1)) < 1e-12
    else:
        mid = _cross(c2 - c1, T1 - c1) / _cross(c2 - c1, T1 - T2)
        assert 0 < mid < 1
    # An independent solve of (34) from a perturbed guess lands on the same tangent.
    guess = np.array([*T1, *T2]) + 0.02 * np.array([1, -1, -1, 1])
    solved = fsolve(_equations_34, guess, args=(c1, c2, r), xtol=1e-13)
    assert_allclose(solved, [*T1, *T2], atol=1e-10)


def test_printed_minus_signs_are_a_misprint():
    c1, c2, r = np.array([0.0, 0.0]), np.array([1.0, 0.3]), 0.2
    T1, T2 = tangent_points(c1, c2, r, LEFT, RIGHT)
    assert np.max(np.abs(_equations_34([*T1, *T2], c1, c2, r, sign=-1.0))) > 1e-3


def test_crossing_tangent_needs_centres_2r_apart():
    with pytest.raises(WorkbenchInputError, match="crossing tangent"):
        tangent_points(np.zeros(2), np.array([0.3, 0.0]), 0.16, LEFT, RIGHT)


@pytest.mark.parametrize("radius", appendix2_radii(0.1))
def test_appendix2_path_is_c1_with_curvature_0_or_1_over_r(appendix2, radius):
    path = plan_path(appendix2, radius, lead_in=0.2, lead_out=0.2)
    eps = 1e-9
    for boundary in path.breaks[1:-1]:
        assert_allclose(path.point(boundary - eps), path.point(boundary + eps), atol=3 * eps)
        assert_allclose(path.tangent(boundary - eps), path.tangent(boundary + eps), atol=1e-7)
    s = np.linspace(0, path.length, 20001)
    kappa = path.curvature(s)
    assert np.all(np.isclose(kappa, 0) | np.isclose(np.abs(kappa), 1 / radius, rtol=1e-14))
    # Curvature = d(heading)/ds, from the tangents alone (midpoints away from the breaks).
    heading = np.unwrap(np.arctan2(*path.tangent(s).T[::-1]))
    ds = s[1] - s[0]
    mid = 0.5 * (s[1:] + s[:-1])
    far = np.min(np.abs(mid[:, None] - path.breaks[None, :]), axis=1) > ds
    assert_allclose((np.diff(heading) / ds)[far], path.curvature(mid)[far], atol=1e-6)
    # Unit speed: |dp/ds| = 1.
    assert_allclose(np.linalg.norm(np.diff(path.point(s), axis=0), axis=1)[far], ds, rtol=1e-6)
    kinds = [kind for kind, _, _ in path.piece_ranges()]
    # lead-in, 5 tangents each followed by an arc, lead-out
    assert kinds == ["segment"] + ["segment", "arc"] * 5 + ["segment"]
    assert sum(isinstance(p, Arc) for p in path.pieces) == 5


@pytest.mark.parametrize("radius", appendix2_radii(0.1))
def test_appendix2_path_stays_inside_the_corridor(appendix2, radius):
    path = plan_path(appendix2, radius)
    s = np.linspace(0, path.length, 40001)
    points = path.point(s)
    clearance = _distance_to_walls(points, [WALL_A, WALL_B])
    # The path runs r from the inner wall on each straight stretch of the 0.08 m corridor.
    assert_allclose(clearance.min(), WIDTH - radius, rtol=1e-9)
    # Samples closer than the clearance: the path cannot cross a wall between them.
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).max() < clearance.min()
    # It enters through the mouth y = 0, 0 < x < 0.08, heading up, and leaves up the exit channel.
    assert_allclose(points[0], [0.08 - radius, 0.0], atol=1e-15)
    assert_allclose(path.tangent(0.0), [0, 1], atol=1e-15)
    assert_allclose(points[-1], [-0.08 - radius, 0.08], atol=1e-12)
    assert_allclose(path.tangent(path.length), [0, 1], atol=1e-12)
    # The dissertation's reading: up x∈(0, .08), down x∈(.08, .16), up x∈(.16, .24), left y∈(.22, .3),
    # down x∈(−.08, 0), up x∈(−.16, −.08) — the vertical and horizontal straight pieces in order.
    straight = [p for p in path.pieces if isinstance(p, Segment)]
    axis_aligned = [(p.start + p.end) / 2 for p in straight if np.isclose(abs(p.heading).max(), 1)]
    assert_allclose([c[0] for c in axis_aligned[:2]], [0.08 - radius, 0.16 + radius], atol=1e-12)
    assert 0.22 < axis_aligned[2][1] < 0.3
    crossings = [(p.start + p.end) / 2 for p in straight if not np.isclose(abs(p.heading).max(), 1)]
    assert 0.08 < crossings[0][0] < 0.16 and -0.08 < crossings[1][0] < 0


def _lists(points) -> list[list[float]]:
    return [list(p) for p in points]


def _appendix2_with(**changes) -> TunnelConfig:
    base = TunnelConfig(wall_a=_lists(WALL_A), wall_b=_lists(WALL_B), corners=_lists(CORNERS))
    return dataclasses.replace(base, **changes)


@pytest.mark.parametrize(
    "changes,message",
    [
        (
            {"link_length": 0.15},
            r"tunnel\.corners\[0\]–\[1\] = 0\.14 m apart: must exceed the longest link l = 0\.15 m",
        ),
        (
            {"link_length": 0.161},
            r"narrowest width = 0\.08 m: must exceed half the longest link, l/2 = 0\.0805 m",
        ),
        ({"link_length": 0.0}, r"tunnel\.link_length = 0\.0: a length in \[0\.001, 10\] m"),
        ({"link_length": -0.1}, r"tunnel\.link_length = -0\.1"),
        ({"corners": _lists(CORNERS[:2] + [(0.08, 0.2)] + CORNERS[2:])}, r"corners\[1\]–\[2\]"),
        ({"corners": _lists([CORNERS[i] for i in (0, 1, 3, 2, 4, 5)])}, "out of path order"),
        ({"corners": _lists(CORNERS[:-1] + [(-0.04, 0.08)])}, r"corners\[5\].*exactly one wall"),
        ({"wall_b": _lists(WALL_B[:-1] + [(-0.08, -0.05)])}, "walls A and B must bound a corridor"),
        ({"wall_a": _lists(WALL_A + [(0.1, 0.3), (-0.1, -0.1)])}, "must not cross itself"),
        ({"wall_a": _lists(WALL_A[:2] + [(-0.16, 0.0)] + WALL_A[2:])}, "length > 0"),
        ({"exit_heading": [0.0, 0.0]}, "exit_heading"),
    ],
)
def test_tunnels_outside_the_limits_are_rejected(changes, message):
    with pytest.raises(WorkbenchInputError, match=message):
        check_tunnel(_appendix2_with(**changes))


def test_radius_limits(appendix2):
    message = r"radius = 0\.05: must exceed half the longest link, l/2 = 0\.05 m"
    with pytest.raises(WorkbenchInputError, match=message):
        plan_path(appendix2, 0.05)
    with pytest.raises(WorkbenchInputError, match="narrowest width 0.08 m"):
        plan_path(appendix2, 0.08)
    with pytest.raises(WorkbenchInputError, match="lead_in"):
        plan_path(appendix2, 0.06, lead_in=-1.0)


def test_scaled_tunnel_gives_the_scaled_path(appendix2):
    small = plan_path(appendix2, 0.055, lead_in=0.1)
    large = plan_path(load_tunnel("appendix2_x10"), 0.55, lead_in=1.0)
    assert_allclose(large.length, 10 * small.length, rtol=1e-13)
    s = np.linspace(0, small.length, 101)
    assert_allclose(large.point(10 * s), 10 * small.point(s), atol=1e-12)


def test_arc_length_outside_the_path_is_rejected(appendix2):
    path = plan_path(appendix2, 0.06)
    with pytest.raises(WorkbenchInputError, match="path arc length s"):
        path.point(path.length + 1e-3)


def test_tunnel_yaml_errors_are_input_errors(tmp_path):
    (tmp_path / "bad.yaml").write_text("wall_a: [[0, 0], [1, 0]]\nwalls: 3\n")
    with pytest.raises(WorkbenchInputError, match="tunnel file bad.yaml"):
        load_tunnel(tmp_path / "bad.yaml")
    with pytest.raises(WorkbenchInputError, match="no such file"):
        load_tunnel(tmp_path / "missing.yaml")


def test_piece_segment_distance_against_dense_sampling():
    rng = np.random.default_rng(7)
    for _ in range(200):
        sense = int(rng.choice([-1, 1]))
        arc = Arc(
            rng.uniform(-1, 1, 2),
            rng.uniform(0.2, 1),
            sense,
            rng.uniform(-4, 4),
            rng.uniform(0.1, 6.2),
            0.0,
            1.0,
        )
        a, b = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        u = np.linspace(0, arc.sweep, 20001)
        theta = arc.angle0 + sense * u
        points = arc.center + arc.radius * np.stack([np.cos(theta), np.sin(theta)], axis=1)
        t = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        sampled = np.linalg.norm(points - a - t[:, None] * (b - a), axis=1).min()
        exact = piece_segment_distance(arc, a, b)
        assert exact <= sampled + 1e-12
        # Distance is 1-Lipschitz: the nearest arc point is within half a sample spacing.
        assert sampled - exact <= 0.5 * arc.radius * arc.sweep / 20000 + 1e-12


def test_appendix2_exact_clearance_is_width_minus_r(appendix2):
    for radius in appendix2_radii(0.1):
        path = plan_path(appendix2, radius, lead_in=0.7, lead_out=0.5)
        assert_allclose(path_wall_clearance(path, appendix2), WIDTH - radius, rtol=1e-12)


def test_path_leaving_the_corridor_is_rejected(appendix2):
    # Exit heading −x: after the last U-turn the lead-out runs into wall A at x = −0.16.
    tunnel = dataclasses.replace(appendix2, exit_heading=[-1.0, 0.0])
    plan_path(tunnel, 0.06, lead_out=0.05)  # short of the wall: fine
    message = r"path piece 10 \(segment.*touches tunnel\.wall_a"
    with pytest.raises(WorkbenchInputError, match=message):
        plan_path(tunnel, 0.06, lead_out=0.2)
