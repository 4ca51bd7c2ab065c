"""Follow-the-leader IK and FK (31)–(33) of the snake arm, and the planner's correctness claim
(3.2.3, claim C7): for any tunnel within the limits, every link stays clear of every wall."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from workbench.errors import WorkbenchInputError
from workbench.kinematics.snake import (
    follow_the_leader,
    forward_kinematics,
    forward_kinematics_planar,
)
from workbench.planning.tangent_arc import appendix2_radii, plan_path
from workbench.planning.tunnel import TunnelConfig, check_tunnel, load_tunnel

# --- independent geometry (no planner code) -------------------------------------------------


def _point_segment(p, a, b):
    """Distance from points p (..., 2) to segments a–b (broadcast)."""
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0, 1)
    return np.linalg.norm(p - a - t[..., None] * ab, axis=-1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segment_segment(a, b, c, d):
    """Distance between segments a–b and c–d (broadcast): 0 if they cross, else the least of the
    four endpoint–segment distances."""
    crossing = (_cross(b - a, c - a) * _cross(b - a, d - a) < 0) & (
        _cross(d - c, a - c) * _cross(d - c, b - c) < 0
    )
    nearest = np.minimum.reduce(
        [
            _point_segment(a, c, d),
            _point_segment(b, c, d),
            _point_segment(c, a, b),
            _point_segment(d, a, b),
        ]
    )
    return np.where(crossing, 0.0, nearest)


def _wall_segments(tunnel):
    walls = [np.asarray(w, float) for w in (tunnel.wall_a, tunnel.wall_b)]
    return np.concatenate([w[:-1] for w in walls]), np.concatenate([w[1:] for w in walls])


def _link_wall_clearance(joints, tunnel):
    """Least distance between any link (consecutive joints) and any wall segment, per sample."""
    a, b = _wall_segments(tunnel)
    p, q = joints[:, :-1, None, :], joints[:, 1:, None, :]
    return _segment_segment(p, q, a[None, None], b[None, None]).min(axis=(1, 2))


def _distance_to_path(points, path, samples=200001):
    """Distance to a dense polyline through the path; on arcs of radius r the polyline lies
    within the sagitta ds²/(8r) of the curve (`_sagitta`)."""
    s = np.linspace(0, path.length, samples)
    curve = path.point(s)
    seg = _point_segment(points[:, None, :], curve[None, :-1], curve[None, 1:])
    return seg.min(axis=1)


def _sagitta(path, samples, radius):
    return (path.length / (samples - 1)) ** 2 / (8 * radius)


# --- FK (31)–(33) -----------------------------------------------------------------------------


def test_fk_planar_closed_form_two_links():
    phi = np.array([[0.3, -1.1], [2.0, 0.4]])
    l1, l2 = 0.7, 0.4
    joints = forward_kinematics_planar(phi, [l1, l2], base=(0.1, -0.2))
    for k in range(2):
        a, b = phi[k]
        tip = np.array([0.1, -0.2]) + l1 * np.array([math.cos(a), math.sin(a)])
        tip += l2 * np.array([math.cos(a + b), math.sin(a + b)])
        assert_allclose(joints[k, -1], tip, atol=1e-15)
        assert_allclose(joints[k, 1], [0.1 + l1 * math.cos(a), -0.2 + l1 * math.sin(a)], atol=1e-15)


@pytest.mark.parametrize("psi1", [0.0, 0.4, -1.2])
def test_fk_31_33_tilts_the_planar_chain(psi1):
    rng = np.random.default_rng(3)
    phi = rng.uniform(-1, 1, size=(5, 6))
    lengths = rng.uniform(0.05, 0.2, size=6)
    base = np.array([0.2, 0.1, 0.5])
    spatial = forward_kinematics(psi1, phi, lengths, base=base)
    planar = forward_kinematics_planar(phi, lengths)
    # (31)–(33): px = sin ψ1·Σ l cos Φ, py = Σ l sin Φ, pz = cos ψ1·Σ l cos Φ.
    Phi = np.cumsum(phi, axis=1)
    tip_u, tip_v = (lengths * np.cos(Phi)).sum(1), (lengths * np.sin(Phi)).sum(1)
    expected = base + np.stack([math.sin(psi1) * tip_u, tip_v, math.cos(psi1) * tip_u], axis=1)
    assert_allclose(spatial[:, -1], expected, atol=1e-15)
    # A rotation of the plane about y keeps every link length.
    link_lengths = np.linalg.norm(np.diff(spatial, axis=1), axis=-1)
    assert_allclose(link_lengths, np.broadcast_to(lengths, (5, 6)), rtol=1e-14)
    assert_allclose(spatial[..., 1] - base[1], planar[..., 1], atol=1e-15)


# --- FTL on the Appendix 2 tunnel --------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("radius", appendix2_radii(0.1)[[0, 4, 8]])
def test_ftl_on_appendix2(radius):
    tunnel = load_tunnel("appendix2")
    lengths = np.full(7, 0.1)  # the lab SnakeMan: 7 links of 0.1 m
    path = plan_path(tunnel, radius, lead_in=lengths.sum(), lead_out=0.05)
    s_tip = np.linspace(lengths.sum(), path.length, 600)
    solution = follow_the_leader(path, s_tip, lengths)
    joints = solution.joint_positions
    assert joints.shape == (600, 8, 2) and solution.phi.shape == (600, 7)
    # Consecutive joints exactly l_i apart (chord), ordered backwards along the path.
    assert_allclose(np.linalg.norm(np.diff(joints, axis=1), axis=-1), 0.1, rtol=1e-13)
    assert np.all(np.diff(solution.arc_lengths, axis=1) >= 0.1 * (1 - 1e-12))
    assert_allclose(solution.arc_lengths[:, -1], s_tip, atol=0)
    # Every joint on the path: distance to a dense polyline of the path itself.
    sample = joints[::75].reshape(-1, 2)
    assert _distance_to_path(sample, path).max() < _sagitta(path, 200001, radius) + 1e-12
    # FK of the IK angles returns the joints (base = the moving first joint).
    fk = forward_kinematics_planar(solution.phi, lengths, base=joints[:, 0])
    assert_allclose(fk, joints, atol=1e-13)
    # Links clear of both walls (3.2.3), never nearer the inner corner than √(r² − l²/4).
    clearance = _link_wall_clearance(joints, tunnel)
    assert clearance.min() > 0
    assert clearance.min() >= min(math.sqrt(radius**2 - 0.05**2), 0.08 - radius) * (1 - 1e-9)
    # Joint positions and angles continuous in the tip's arc length (C8): halving the sampling
    # step halves the largest change between samples (a jump would not shrink).
    fine = follow_the_leader(path, np.linspace(lengths.sum(), path.length, 1199), lengths)
    for coarse_values, fine_values in ((joints, fine.joint_positions), (solution.phi, fine.phi)):
        coarse_step = np.abs(np.diff(coarse_values, axis=0)).max()
        assert np.abs(np.diff(fine_values, axis=0)).max() < 0.6 * coarse_step


def test_ftl_straight_path_closed_form():
    tunnel = load_tunnel("appendix2")
    path = plan_path(tunnel, 0.06, lead_in=0.5)
    lengths = np.array([0.03, 0.05, 0.1])
    solution = follow_the_leader(path, [0.5], lengths)  # the whole arm on the straight lead-in
    assert_allclose(solution.arc_lengths[0], [0.5 - 0.18, 0.5 - 0.15, 0.5 - 0.1, 0.5], atol=1e-15)
    assert_allclose(solution.phi[0], [math.pi / 2, 0, 0], atol=1e-15)


def test_ftl_on_one_arc_closed_form():
    # Both joints of a link on one circle: the chord subtends 2·asin(l / 2r).
    tunnel = load_tunnel("appendix2")
    r, l = 0.06, 0.1
    path = plan_path(tunnel, r)
    arc = path.pieces[1]
    s_tip = arc.s0 + 0.95 * (arc.s1 - arc.s0)
    solution = follow_the_leader(path, [s_tip], [l])
    assert_allclose(s_tip - solution.arc_lengths[0, 0], 2 * r * math.asin(l / (2 * r)), rtol=1e-12)


def test_ftl_needs_path_behind_the_tip():
    path = plan_path(load_tunnel("appendix2"), 0.06)
    with pytest.raises(WorkbenchInputError, match="s_tip = .*too short for the arm"):
        follow_the_leader(path, [0.1, 0.2], [0.1, 0.1, 0.1])
    with pytest.raises(WorkbenchInputError, match="link_lengths"):
        follow_the_leader(path, [0.5], [0.1, 0.0])


# --- random tunnels within the limits (hypothesis) ---------------------------------------------


def _zigzag_tunnel(l, width, headings, extras):
    """A corridor of `width` around a centreline with the given stretch headings [rad] (the
    first one 0), walls offset ±width/2 with miter joins; corners = the inner miter vertices,
    plus an anchor at the mouth on the first bend's inner side. `extras` = straight length of
    each stretch's inner wall between its corners."""
    h = np.array([[math.cos(a), math.sin(a)] for a in headings])
    n = np.stack([-h[:, 1], h[:, 0]], axis=1)
    turns = np.sign(_cross(h[:-1], h[1:]))
    half = width / 2
    shift = half * np.tan(np.abs(np.diff(headings)) / 2)  # the inner wall's retreat at each bend
    lengths = [shift[0] + extras[0]]
    lengths += [shift[i - 1] + shift[i] + extras[i] for i in range(1, len(headings) - 1)]
    lengths += [shift[-1] + extras[-1]]
    centre = np.vstack([np.zeros(2), np.cumsum(np.array(lengths)[:, None] * h, axis=0)])
    miter = [half * (n[i] + n[i + 1]) / (1 + n[i] @ n[i + 1]) for i in range(len(turns))]
    offsets = [half * n[0]] + miter + [half * n[-1]]
    wall_a = [centre[i] + offsets[i] for i in range(len(centre))]
    wall_b = [centre[i] - offsets[i] for i in range(len(centre))]
    corners = [centre[0] + turns[0] * half * n[0]]
    corners += [centre[i + 1] + turns[i] * miter[i] for i in range(len(turns))]
    return TunnelConfig(
        wall_a=[p.tolist() for p in wall_a],
        wall_b=[p.tolist() for p in wall_b],
        corners=[c.tolist() for c in corners],
        exit_heading=h[-1].tolist(),
        link_length=l,
    )


@st.composite
def _tunnels(draw):
    l = 0.1
    width = draw(st.floats(0.56 * l, 1.5 * l))
    radius = draw(st.floats(0.52 * l, width - 0.02 * l))
    bends = draw(st.integers(1, 5))
    headings = [0.0]
    for _ in range(bends):
        # Turns of 45°…150°, headings within ±75°: x-monotone corridors, either turn sense.
        last, u = headings[-1], draw(st.floats(0, 1))
        low, high = (-75.0, math.degrees(last) - 45.0), (math.degrees(last) + 45.0, 75.0)
        span_low, span_high = max(low[1] - low[0], 0), max(high[1] - high[0], 0)
        x = u * (span_low + span_high)
        degrees = low[0] + x if x < span_low else high[0] + (x - span_low)
        headings.append(math.radians(degrees))
    floor = max(3 * width, 2 * radius, l) + 0.01 * l
    extras = [draw(st.floats(floor, floor + 2 * l)) for _ in range(bends + 1)]
    links = draw(st.lists(st.floats(0.3 * l, l), min_size=2, max_size=8))
    links[draw(st.integers(0, len(links) - 1))] = l  # the longest link is l
    return _zigzag_tunnel(l, width, headings, extras), radius, np.array(links)


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_tunnels())
def test_every_link_clears_every_wall_in_random_tunnels(case):
    tunnel, radius, links = case
    check_tunnel(tunnel)
    path = plan_path(tunnel, radius, lead_in=links.sum(), lead_out=links.sum())
    s_tip = np.linspace(links.sum(), path.length, 400)
    solution = follow_the_leader(path, s_tip, links)
    joints = solution.joint_positions
    link_lengths = np.linalg.norm(np.diff(joints, axis=1), axis=-1)
    assert_allclose(link_lengths, np.broadcast_to(links, link_lengths.shape), rtol=1e-12)
    on_path = _distance_to_path(joints[::50].reshape(-1, 2), path, samples=50001)
    assert on_path.max() < _sagitta(path, 50001, radius) + 1e-12
    fk = forward_kinematics_planar(solution.phi, links, base=joints[:, 0])
    assert_allclose(fk, joints, atol=1e-12)
    # The claim of 3.2.3: no link ever touches a wall.
    assert _link_wall_clearance(joints, tunnel).min() > 0


@settings(max_examples=30, deadline=None)
@given(_tunnels())
def test_random_tunnels_just_outside_the_limits_are_rejected(case):
    tunnel, _, _ = case
    corners = np.asarray(tunnel.corners)
    gap = np.linalg.norm(np.diff(corners, axis=0), axis=1).min()
    walls_a = np.asarray(tunnel.wall_a)
    walls_b = np.asarray(tunnel.wall_b)
    width = _segment_segment(
        walls_a[:-1, None], walls_a[1:, None], walls_b[None, :-1], walls_b[None, 1:]
    ).min()
    limit = min(gap, 2 * width)  # the largest l the tunnel admits
    inside = TunnelConfig(**{**tunnel.__dict__, "link_length": limit * (1 - 1e-6)})
    check_tunnel(inside)
    outside = TunnelConfig(**{**tunnel.__dict__, "link_length": limit * (1 + 1e-6)})
    corner_message = r"tunnel\.corners\[\d+\]–\[\d+\] = .* m apart"
    expected = corner_message if gap < 2 * width else "narrowest width"
    with pytest.raises(WorkbenchInputError, match=expected):
        check_tunnel(outside)


def test_clearance_check_sees_a_link_cutting_a_corner():
    # The control for 3.2.3: with r < l/2 (the limit bypassed by planning for a shorter l), a
    # 0.1 m link does cut an inner corner of the Appendix 2 tunnel, and the wall check sees it.
    tunnel = load_tunnel("appendix2")
    lengths = np.full(7, 0.1)
    cheat = TunnelConfig(**{**tunnel.__dict__, "link_length": 0.06})
    path = plan_path(cheat, 0.035, lead_in=lengths.sum())
    s_tip = np.linspace(lengths.sum(), path.length, 400)
    joints = follow_the_leader(path, s_tip, lengths).joint_positions
    assert _link_wall_clearance(joints, tunnel).min() == 0.0


@pytest.mark.parametrize("radius", appendix2_radii(1.0)[[0, 8]])
def test_ftl_17_links_of_1m_in_the_x10_tunnel(radius):
    # The UM run of 3.3: 17 equal links of 1 m through the Appendix 2 geometry ×10.
    tunnel = load_tunnel("appendix2_x10")
    lengths = np.full(17, 1.0)
    path = plan_path(tunnel, radius, lead_in=lengths.sum(), lead_out=1.0)
    solution = follow_the_leader(path, np.linspace(lengths.sum(), path.length, 300), lengths)
    joints = solution.joint_positions
    assert_allclose(np.linalg.norm(np.diff(joints, axis=1), axis=-1), 1.0, rtol=1e-13)
    assert _link_wall_clearance(joints, tunnel).min() > 0
    assert_allclose(
        forward_kinematics_planar(solution.phi, lengths, base=joints[:, 0]), joints, atol=1e-12
    )
