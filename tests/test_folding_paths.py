"""Folding paths of chapter 3 (3.2, step 5): from the straight initial arm into the tunnel, C¹,
every link clear of every wall, joint velocities without jumps (claim C8)."""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from workbench.errors import WorkbenchInputError
from workbench.kinematics.snake import follow_the_leader
from workbench.planning.folding import FoldedPath, default_initial_pose, plan_folded_path
from workbench.planning.tangent_arc import (
    Arc,
    Segment,
    TangentArcPath,
    appendix2_radii,
    join_paths,
    path_wall_clearance,
    plan_path,
)
from workbench.planning.time_laws import quintic_blend
from workbench.planning.tunnel import load_tunnel, scaled, segment_segment_distance

SNAKEMAN = np.full(7, 0.1)  # the lab arm: 7 links of 0.1 m
UM_ARM = np.full(17, 1.0)  # the UM run of 3.3: 17 links of 1 m in the tunnel ×10


@pytest.fixture(scope="module")
def appendix2():
    return load_tunnel("appendix2")


@pytest.fixture(scope="module")
def appendix2_x10(appendix2):
    return scaled(appendix2, 10.0)


# --- independent geometry (no planner code) -------------------------------------------------


def _piece_ends(piece):
    """(start point, start heading, end point, end heading) from the piece's own data."""
    if isinstance(piece, Segment):
        h = (piece.end - piece.start) / np.linalg.norm(piece.end - piece.start)
        return piece.start, h, piece.end, h
    ends = []
    for theta in (piece.angle0, piece.angle0 + piece.sense * piece.sweep):
        radial = np.array([math.cos(theta), math.sin(theta)])
        heading = piece.sense * np.array([-radial[1], radial[0]])
        ends += [piece.center + piece.radius * radial, heading]
    return tuple(ends)


def _walls(tunnel):
    return [
        (np.asarray(w[i], float), np.asarray(w[i + 1], float))
        for w in (tunnel.wall_a, tunnel.wall_b)
        for i in range(len(w) - 1)
    ]


def _least_link_wall_distance(joints, tunnel) -> tuple[float, int]:
    """The least `segment_segment_distance` (tunnel.py's plain one) between any link and any wall
    segment over all samples, and the sample it occurs at. Exact: pairs are visited in order of a
    bounding-box lower bound on their distance, stopping once that bound exceeds the best found."""
    walls = _walls(tunnel)
    p, q = joints[:, :-1], joints[:, 1:]
    lo, hi = np.minimum(p, q)[:, :, None], np.maximum(p, q)[:, :, None]
    wall_lo = np.array([np.minimum(a, b) for a, b in walls])[None, None]
    wall_hi = np.array([np.maximum(a, b) for a, b in walls])[None, None]
    gap = np.maximum(0.0, np.maximum(lo - wall_hi, wall_lo - hi))
    bound = np.hypot(gap[..., 0], gap[..., 1])  # ≤ the true distance
    best, best_sample = math.inf, -1
    for flat in np.argsort(bound, axis=None):
        t, k, w = np.unravel_index(flat, bound.shape)
        if bound[t, k, w] > best:
            break
        distance = segment_segment_distance(p[t, k], q[t, k], *walls[w])
        if distance < best:
            best, best_sample = distance, int(t)
    return best, best_sample


def _csc_by_root_finding(p0, theta0, p1, theta1, radius, sense1, sense2):
    """Arc–straight–arc from pose (p0, θ0) to (p1, θ1) found independently of the planner: the
    straight's heading ψ solves w(ψ) ∥ (cos ψ, sin ψ), w(ψ) = p1 − p0 − σ1R(n(θ0) − n(ψ))
    − σ2R(n(ψ) − n(θ1)) (an arc of sense σ from heading a to b moves by σR(n(a) − n(b)), n the left
    normal). Returns (length, sampled points) or None."""

    def n(a):
        return np.array([-math.sin(a), math.cos(a)])

    def u(a):
        return np.array([math.cos(a), math.sin(a)])

    def w(a):
        return p1 - p0 - sense1 * radius * (n(theta0) - n(a)) - sense2 * radius * (n(a) - n(theta1))

    def f(a):
        return float(u(a)[0] * w(a)[1] - u(a)[1] * w(a)[0])

    grid = np.linspace(0, 2 * math.pi, 7201)
    values = [f(a) for a in grid]
    roots = [
        brentq(f, a, b, xtol=1e-15)
        for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:])
        if fa * fb < 0
    ]
    solutions = []
    for psi in roots:
        straight = float(u(psi) @ w(psi))
        if straight < 0:
            continue
        t = (sense1 * (psi - theta0)) % (2 * math.pi)
        q = (sense2 * (theta1 - psi)) % (2 * math.pi)
        solutions.append((radius * (t + q) + straight, psi, t, q, straight))
    if not solutions:
        return None
    assert len(solutions) == 1  # one CSC per word
    length, psi, t, q, straight = solutions[0]
    c1 = p0 + sense1 * radius * n(theta0)
    arc1 = [c1 - sense1 * radius * n(theta0 + sense1 * x) for x in np.linspace(0, t, 400)]
    start2 = arc1[-1] + straight * u(psi)
    c2 = start2 + sense2 * radius * n(psi)
    arc2 = [c2 - sense2 * radius * n(psi + sense2 * x) for x in np.linspace(0, q, 400)]
    assert_allclose(arc2[-1], p1, atol=1e-9)  # the construction closes on the goal
    return length, np.array(arc1 + arc2)


def _polyline_touches(points, tunnel) -> bool:
    return any(
        segment_segment_distance(points[i], points[i + 1], a, b) == 0.0
        for i in range(len(points) - 1)
        for a, b in _walls(tunnel)
    )


WORDS = {"LSL": (1, 1), "RSR": (-1, -1), "LSR": (1, -1), "RSL": (-1, 1)}


def _fold_length(folded: FoldedPath, entry_length: float) -> float:
    return folded.s_mouth - entry_length - folded.s_start


# --- shape of the path -------------------------------------------------------------------------


def _assert_c1(path: TangentArcPath, radii) -> None:
    scale = path.length
    for before, after in zip(path.pieces[:-1], path.pieces[1:]):
        _, _, end, end_heading = _piece_ends(before)
        start, start_heading, _, _ = _piece_ends(after)
        assert_allclose(end, start, atol=1e-12 * scale)
        assert_allclose(end_heading, start_heading, atol=1e-12)
        assert after.s0 == before.s1
    eps = 1e-9 * scale
    for s in path.breaks[1:-1]:
        assert_allclose(path.point(s - eps), path.point(s + eps), atol=3 * eps)
        assert_allclose(path.tangent(s - eps), path.tangent(s + eps), atol=1e-7)
    s = np.linspace(0, path.length, 20001)
    kappa = np.abs(path.curvature(s))
    allowed = [0.0] + [1 / r for r in radii]
    off = np.min(np.abs(kappa[:, None] - np.array(allowed)[None]), axis=1)
    assert np.all(off <= 1e-12 * kappa.max())
    heading = np.unwrap(np.arctan2(*path.tangent(s).T[::-1]))  # curvature = dθ/ds, from tangents
    ds = s[1] - s[0]
    mid = 0.5 * (s[1:] + s[:-1])
    far = np.min(np.abs(mid[:, None] - path.breaks[None, :]), axis=1) > ds
    assert_allclose((np.diff(heading) / ds)[far], path.curvature(mid)[far], atol=1e-6 / scale)


@pytest.mark.parametrize("radius", appendix2_radii(0.1))
def test_default_fold_is_c1_starts_at_the_arm_and_ends_in_plan_path(appendix2, radius):
    base, heading = default_initial_pose(appendix2, radius, SNAKEMAN)
    folded = plan_folded_path(appendix2, radius, SNAKEMAN, base, heading, lead_out=0.05)
    path = folded.path
    _assert_c1(path, [radius])
    assert_allclose(path.point(0.0), base, atol=0)
    assert_allclose(path.tangent(0.0), heading, atol=1e-15)
    assert folded.s_start == pytest.approx(0.7, rel=1e-15)
    assert_allclose(path.point(folded.s_start), base + 0.7 * heading, atol=1e-15)
    # The part from s_mouth on is plan_path's, point for point; before it the straight stub.
    tunnel_path = plan_path(appendix2, radius, lead_out=0.05)
    assert folded.s_end == path.length
    assert folded.s_end - folded.s_mouth == pytest.approx(tunnel_path.length, rel=1e-13)
    u = np.linspace(0, tunnel_path.length, 2001)
    assert_allclose(path.point(folded.s_mouth + u), tunnel_path.point(u), atol=1e-14)
    assert_allclose(path.tangent(folded.s_mouth + u), tunnel_path.tangent(u), atol=1e-12)
    stub = np.linspace(folded.s_mouth - 0.1, folded.s_mouth, 11)
    on_entry_line = tunnel_path.point(0.0) + np.outer(stub - folded.s_mouth, [0, 1])
    assert_allclose(path.point(stub), on_entry_line, atol=1e-14)
    # The default pose (our reading of the dissertation's mouth): the arm lies horizontal below the mouth,
    # heading +x, under wall A (left of x = 0), and one left quarter arc of r turns it up.
    assert_allclose(heading, [1, 0], atol=0)
    assert base[1] < 0 and base[0] + 0.7 < 0  # the tip too lies left of x = 0
    folds = [p for p in path.pieces if folded.s_start <= p.s0 < folded.s_mouth - 0.1]
    assert len(folds) == 1 and isinstance(folds[0], Arc)
    assert folds[0].sense == 1 and folds[0].radius == radius
    assert folds[0].sweep == pytest.approx(math.pi / 2, rel=1e-12)


def test_fold_radius_other_than_r_and_its_curvature(appendix2):
    radius, fold_radius, entry = 0.055, 0.09, 0.15
    folded = plan_folded_path(
        appendix2,
        radius,
        SNAKEMAN,
        [-0.9, -0.3],
        [1, 0],
        fold_radius=fold_radius,
        entry_length=entry,
    )
    _assert_c1(folded.path, [radius, fold_radius])
    fold = np.linspace(0, folded.s_mouth, 5001)
    kappa = np.abs(folded.path.curvature(fold))
    assert np.all(np.isclose(kappa, 0, atol=0) | np.isclose(kappa, 1 / fold_radius, rtol=1e-14))
    assert np.any(np.isclose(kappa, 1 / fold_radius))
    # The entry stub: entry_length straight along the first segment, ending at the mouth.
    stub = folded.path.pieces[[p.s1 for p in folded.path.pieces].index(folded.s_mouth)]
    assert isinstance(stub, Segment) and stub.s1 - stub.s0 == pytest.approx(entry, rel=1e-12)
    assert_allclose(stub.end, [0.08 - radius, 0.0], atol=1e-15)


# --- the initial pose and the choice among LSL, RSR, LSR, RSL --------------------------------


def test_ftl_at_s_start_is_the_initial_straight_arm(appendix2):
    lengths = np.array([0.1, 0.07, 0.05, 0.1, 0.03])
    base, heading = np.array([-0.6, -0.25]), np.array([0.8, 0.6])
    folded = plan_folded_path(appendix2, 0.06, lengths, base, 3 * heading)
    assert folded.s_start == pytest.approx(lengths.sum(), rel=1e-15)
    solution = follow_the_leader(folded.path, folded.s_start, lengths)
    expected = base + np.concatenate([[0], np.cumsum(lengths)])[:, None] * heading
    assert_allclose(solution.joint_positions[0], expected, atol=1e-15)
    assert_allclose(solution.arc_lengths[0], np.concatenate([[0], np.cumsum(lengths)]), atol=1e-15)


@pytest.mark.slow
def test_free_space_fold_is_the_shortest_of_the_four_csc(appendix2):
    # Far below the tunnel (a 1 m entry stub), nothing blocks any word: the planner must give
    # the least of the four lengths found by independent root finding.
    radius, entry = 0.06, 1.0
    rng = np.random.default_rng(11)
    entry_point = np.array([0.08 - radius, -entry])
    for _ in range(6):
        tip = entry_point + rng.uniform([-0.6, -0.8], [0.6, -0.3])
        theta = rng.uniform(-math.pi, math.pi)
        heading = np.array([math.cos(theta), math.sin(theta)])
        base = tip - 0.7 * heading
        folded = plan_folded_path(appendix2, radius, SNAKEMAN, base, heading, entry_length=entry)
        words = [
            _csc_by_root_finding(tip, theta, entry_point, math.pi / 2, radius, *senses)
            for senses in WORDS.values()
        ]
        lengths = [word[0] for word in words if word is not None]
        assert _fold_length(folded, entry) == pytest.approx(min(lengths), rel=1e-9)


@pytest.mark.slow
def test_a_blocked_shortest_word_is_passed_over(appendix2):
    # Tip under wall B's foot, heading up-right: the shortest word (LSR) runs its straight
    # through wall B; the planner takes the shortest clear one instead (RSR).
    radius = 0.06
    base, theta = np.array([-0.3, -0.32]), math.radians(15)
    heading = np.array([math.cos(theta), math.sin(theta)])
    tip, entry_point = base + 0.7 * heading, np.array([0.08 - radius, -0.1])
    words = {
        name: _csc_by_root_finding(tip, theta, entry_point, math.pi / 2, radius, *senses)
        for name, senses in WORDS.items()
    }
    shortest = min((w for w in words if words[w]), key=lambda w: words[w][0])
    assert _polyline_touches(words[shortest][1], appendix2)
    folded = plan_folded_path(appendix2, radius, SNAKEMAN, base, heading)
    chosen = _fold_length(folded, 0.1)
    assert chosen > words[shortest][0] * (1 + 1e-6)
    clear = [w for w in words if words[w] and not _polyline_touches(words[w][1], appendix2)]
    assert chosen == pytest.approx(min(words[w][0] for w in clear), rel=1e-9)


# --- clearance (3.2.3 carried over to the fold) and velocity continuity (C8) -----------------


def _clearance_over_motion(tunnel, radius, lengths, samples):
    base, heading = default_initial_pose(tunnel, radius, lengths)
    folded = plan_folded_path(tunnel, radius, lengths, base, heading)
    s_tip = np.linspace(folded.s_start, folded.s_end, samples)
    solution = follow_the_leader(folded.path, s_tip, lengths)
    clearance, _ = _least_link_wall_distance(solution.joint_positions, tunnel)
    # Between samples a joint moves at most its arc-length step, and so does every link point:
    # a least sampled distance above the largest step proves the continuous motion clear.
    drift = np.abs(np.diff(solution.arc_lengths, axis=0)).max()
    return clearance, drift, folded


@pytest.mark.slow
@pytest.mark.parametrize("radius", appendix2_radii(0.1))
def test_snakeman_clears_every_wall_from_the_initial_pose_to_the_exit(appendix2, radius):
    clearance, drift, _ = _clearance_over_motion(appendix2, radius, SNAKEMAN, 1500)
    assert clearance > drift > 0
    # Inside the tunnel a link comes no nearer than √(r² − l²/4) (the inner corner) or 0.08 − r
    # (the outer wall on a straight), so the fold must not be the bottleneck.
    assert clearance == pytest.approx(min(math.sqrt(radius**2 - 0.05**2), 0.08 - radius), rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("radius", appendix2_radii(1.0))
def test_um_arm_clears_every_wall_in_the_x10_tunnel(appendix2_x10, radius):
    clearance, drift, folded = _clearance_over_motion(appendix2_x10, radius, UM_ARM, 1500)
    assert clearance > drift > 0
    assert clearance == pytest.approx(min(math.sqrt(radius**2 - 0.25), 0.8 - radius), rel=1e-9)
    assert folded.s_start == 17.0


def test_default_pose_scales_with_the_tunnel(appendix2, appendix2_x10):
    small = default_initial_pose(appendix2, 0.057, SNAKEMAN)
    large = default_initial_pose(appendix2_x10, 0.57, np.full(7, 1.0))
    assert_allclose(large[0], 10 * small[0], rtol=1e-14)
    assert_allclose(large[1], small[1], atol=0)
    a = plan_folded_path(appendix2, 0.057, SNAKEMAN, *small)
    b = plan_folded_path(appendix2_x10, 0.57, np.full(7, 1.0), *large)
    assert b.s_mouth == pytest.approx(10 * a.s_mouth, rel=1e-13)
    s = np.linspace(0, a.s_end, 301)
    assert_allclose(b.path.point(10 * s), 10 * a.path.point(s), atol=1e-12)


def _velocity_step(path, s_start, s_end, lengths, samples):
    """Largest change between consecutive finite-difference joint velocities (positions and
    angles) under the quintic time law s(t) over 1 s."""
    t = np.linspace(0, 1, samples)
    solution = follow_the_leader(path, s_start + (s_end - s_start) * quintic_blend(t), lengths)
    dt = t[1] - t[0]
    steps = []
    for values in (solution.joint_positions, solution.phi):
        velocity = np.diff(values, axis=0) / dt
        steps.append(np.abs(np.diff(velocity, axis=0)).max())
    return np.array(steps)


def test_joint_velocities_have_no_jumps(appendix2):
    base, heading = default_initial_pose(appendix2, 0.055, SNAKEMAN)
    folded = plan_folded_path(appendix2, 0.055, SNAKEMAN, base, heading)
    coarse = _velocity_step(folded.path, folded.s_start, folded.s_end, SNAKEMAN, 2001)
    fine = _velocity_step(folded.path, folded.s_start, folded.s_end, SNAKEMAN, 4001)
    # Halving the step halves the largest velocity change (bounded accelerations); a velocity
    # jump would keep it.
    assert np.all(fine < 0.6 * coarse)


def test_velocity_jump_check_sees_a_kinked_fold(appendix2):
    # The control: the same arm and time law on a fold with a corner (a straight meeting the
    # entry stub at 90°, not C¹): the largest velocity change does not shrink with the step.
    tunnel_path = plan_path(appendix2, 0.055, lead_in=0.3)
    corner = tunnel_path.point(0.0)
    start = corner - np.array([0.7, 0.0])
    pieces = [dataclasses.replace(p, s0=p.s0 + 0.7, s1=p.s1 + 0.7) for p in tunnel_path.pieces]
    kinked = TangentArcPath([Segment(start, corner, 0.0, 0.7)] + pieces)
    coarse = _velocity_step(kinked, 0.7, kinked.length, SNAKEMAN, 2001)
    fine = _velocity_step(kinked, 0.7, kinked.length, SNAKEMAN, 4001)
    assert np.all(fine > 0.9 * coarse)


# --- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (
            {"fold_radius": 0.05},
            r"fold_radius = 0\.05: must exceed half the longest link, l/2 = 0\.05 m",
        ),
        ({"fold_radius": math.nan}, r"fold_radius = nan"),
        ({"initial_base": [math.nan, 0.0]}, r"initial_base = \[nan, 0\.0\]: must be .* finite"),
        ({"initial_heading": [math.inf, 0.0]}, r"initial_heading = \[inf, 0\.0\]"),
        ({"initial_heading": [0.0, 0.0]}, r"initial_heading = \[0\.0, 0\.0\]: must be a direction"),
        ({"initial_heading": [1.0]}, r"initial_heading = \[1\.0\]"),
        ({"entry_length": -0.1}, r"entry_length = -0\.1: must be a length ≥ 0 m"),
        ({"lead_out": math.inf}, r"lead_out = inf"),
        (
            {"link_lengths": [0.1, 0.12]},
            r"link_lengths = \[0\.1, 0\.12\]: the longest link must not exceed "
            r"tunnel\.link_length = 0\.1 m",
        ),
        ({"link_lengths": []}, r"link_lengths = \[\]"),
        ({"radius": 0.05}, r"radius = 0\.05: must exceed half the longest link"),
        ({"radius": math.nan}, r"radius = nan"),
        # Lying across wall A's vertical x = 0 inside the tunnel.
        (
            {"initial_base": [-0.05, 0.1]},
            r"initial_base = \[-0\.05, 0\.1\]: the initial arm .* crosses or touches "
            r"tunnel\.wall_a segment 2",
        ),
        # The base on wall B's vertical x = 0.08, the arm lying left of it: touching.
        (
            {"initial_base": [0.08, -0.06], "initial_heading": [-1.0, 0.0]},
            r"crosses or touches tunnel\.wall_b segment 0",
        ),
    ],
)
def test_bad_input_names_the_parameter(appendix2, kwargs, message):
    arguments = {
        "tunnel": appendix2,
        "radius": 0.06,
        "link_lengths": SNAKEMAN,
        "initial_base": [-0.8, -0.2],
        "initial_heading": [1.0, 0.0],
    }
    arguments.update(kwargs)
    with pytest.raises(WorkbenchInputError, match=message):
        plan_folded_path(**arguments)


def test_links_cutting_a_wall_beside_a_clear_path_are_rejected(appendix2):
    # No entry stub (entry_length = 0) and a quarter arc of R = 0.06 whose centre lies on wall A's
    # foot y = 0: the path itself misses every wall, but a link spanning the arc and the first
    # segment cuts wall A just left of the mouth. Shown here by FTL on the path built by hand.
    r, fold_radius = 0.067, 0.06
    tunnel_path = plan_path(appendix2, r)
    tip = tunnel_path.point(0.0) - np.array([fold_radius, fold_radius])
    base = tip - np.array([0.7, 0.0])
    quarter = Arc(
        tip + [0, fold_radius],
        fold_radius,
        1,
        -math.pi / 2,
        math.pi / 2,
        0.7,
        0.7 + fold_radius * math.pi / 2,
    )
    shift = quarter.s1
    pieces = [Segment(base, tip, 0.0, 0.7), quarter] + [
        dataclasses.replace(p, s0=p.s0 + shift, s1=p.s1 + shift) for p in tunnel_path.pieces
    ]
    by_hand = TangentArcPath(pieces)
    _assert_c1(by_hand, [r, fold_radius])
    assert path_wall_clearance(by_hand, appendix2) > 0.01
    s_tip = np.linspace(0.7, shift + 0.8, 400)
    joints = follow_the_leader(by_hand, s_tip, SNAKEMAN).joint_positions
    assert _least_link_wall_distance(joints, appendix2)[0] == 0.0
    message = r"LSL \(0\.09425 m\): a link touches tunnel\.wall_a segment 1"
    with pytest.raises(WorkbenchInputError, match=message) as error:
        plan_folded_path(
            appendix2, r, SNAKEMAN, base, [1, 0], fold_radius=fold_radius, entry_length=0.0
        )
    assert "RSR: its tangent" in str(error.value)  # the other way round runs into the wall


def test_a_fold_that_cannot_clear_the_walls_is_rejected(appendix2):
    # A two-link arm lying in the top channel (y ∈ [0.22, 0.3]): no arc of r = 0.06 turns within
    # a 0.08 m channel, so every word runs into a wall.
    message = (
        r"initial pose \(initial_base, initial_heading\) = \[-0\.02, 0\.26\], \[1\.0, 0\.0\]: "
        r"no arc–tangent–arc folding path with fold_radius = 0\.06 m .* clear of the walls"
    )
    with pytest.raises(WorkbenchInputError, match=message) as error:
        plan_folded_path(appendix2, 0.06, [0.1, 0.1], [-0.02, 0.26], [1.0, 0.0])
    for word in WORDS:  # each word is accounted for
        assert f"{word}: its arc" in str(error.value)


def test_default_pose_rejects_bad_input(appendix2):
    with pytest.raises(WorkbenchInputError, match=r"link_lengths = \[0\.2\]"):
        default_initial_pose(appendix2, 0.06, [0.2])
    with pytest.raises(WorkbenchInputError, match=r"radius = 0\.08: must stay below"):
        default_initial_pose(appendix2, 0.08, SNAKEMAN)


def test_join_paths_keeps_arc_length_and_refuses_a_gap(appendix2):
    first = TangentArcPath([Segment(np.array([0.0, -1.0]), np.array([0.0, -0.5]), 0.0, 0.5)])
    second = TangentArcPath([Segment(np.array([0.0, -0.5]), np.array([0.0, 0.0]), 3.0, 3.5)])
    joined = join_paths([first, second])
    assert joined.length == 1.0 and joined.breaks.tolist() == [0.0, 0.5, 1.0]
    assert_allclose(joined.point([0.25, 0.75]), [[0, -0.75], [0, -0.25]], atol=1e-15)
    shifted = TangentArcPath([Segment(np.array([1e-6, -0.5]), np.array([0.0, 0.0]), 0.0, 0.5)])
    with pytest.raises(ValueError, match="not be C¹"):
        join_paths([first, shifted])
