"""Joint velocities and accelerations of follow-the-leader IK from the exact geometry (chord
constraints differentiated twice, `follow_the_leader_rates`), against finite differences of the
IK itself away from the path's piece junctions; and claim C8 of 3.3: velocities continuous,
accelerations jumping where a joint passes from a segment onto an arc."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.kinematics.snake import follow_the_leader, follow_the_leader_rates
from workbench.planning.tangent_arc import Segment, plan_path
from workbench.planning.tunnel import load_tunnel


def _quintic(t, duration, s0, s1):
    """Rest-to-rest quintic law and its two derivatives (independent of time_laws.py)."""
    u = t / duration
    ds = s1 - s0
    return (
        s0 + ds * (10 * u**3 - 15 * u**4 + 6 * u**5),
        ds * (30 * u**2 - 60 * u**3 + 30 * u**4) / duration,
        ds * (60 * u - 180 * u**2 + 120 * u**3) / duration**2,
    )


def _lab():
    tunnel = load_tunnel("appendix2")
    lengths = np.full(7, 0.1)
    return plan_path(tunnel, 0.057, lead_in=lengths.sum(), lead_out=0.05), lengths


def _near_junction(path, s, window):
    """Samples where some joint lies within `window` of a break between pieces."""
    breaks = path.breaks[1:-1]
    return (np.abs(s[..., None] - breaks).min(axis=-1) < window).any(axis=-1)


@pytest.mark.parametrize("links", [7, 3])
def test_rates_match_finite_differences_away_from_junctions(links):
    path, lengths = _lab()
    lengths = lengths[:links]
    duration = 10.0
    t = np.linspace(0.5, 9.5, 400)
    law = lambda time: _quintic(time, duration, lengths.sum(), path.length)  # noqa: E731
    motion = follow_the_leader_rates(path, *law(t), lengths)

    def central(h):
        """Central differences at t ± h of the IK (→ φ̇, ṡ, ṗ) and of the rates (→ φ̈, s̈)."""
        ik = [follow_the_leader(path, law(t + sign * h)[0], lengths) for sign in (-1, 1)]
        rates = [follow_the_leader_rates(path, *law(t + sign * h), lengths) for sign in (-1, 1)]
        return {
            "phi_dot": np.angle(np.exp(1j * (ik[1].phi - ik[0].phi))) / (2 * h),
            "s_dot": (ik[1].arc_lengths - ik[0].arc_lengths) / (2 * h),
            "joint_velocities": (ik[1].joint_positions - ik[0].joint_positions) / (2 * h),
            "phi_ddot": (rates[1].phi_dot - rates[0].phi_dot) / (2 * h),
            "s_ddot": (rates[1].s_dot - rates[0].s_dot) / (2 * h),
        }

    # Richardson's extrapolation of two steps cancels the O(h²) truncation: O(h⁴) ≈ 1e-12.
    h = 1e-4
    coarse, fine = central(2 * h), central(h)
    # Samples whose joints stay on one piece over [t − 2h, t + 2h]: the IK is smooth there.
    window = 2 * 2 * h * np.abs(motion.s_dot).max()
    smooth = ~_near_junction(path, motion.solution.arc_lengths, window)
    assert smooth.sum() > 300  # the test looks at most samples
    for name in coarse:
        exact = getattr(motion, name)
        estimate = (4 * fine[name] - coarse[name]) / 3
        scale = np.abs(exact).max()
        assert_allclose(exact[smooth], estimate[smooth], rtol=0, atol=1e-8 * scale, err_msg=name)


def test_straight_arm_moves_rigidly():
    # The whole arm on the straight lead-in: every joint has the tip's ṡ and s̈, no rotation.
    path, lengths = _lab()
    motion = follow_the_leader_rates(path, [0.72], [0.3], [2.0], lengths)
    assert_allclose(motion.s_dot, 0.3, rtol=1e-14)
    assert_allclose(motion.s_ddot, 2.0, rtol=1e-13)
    assert_allclose(motion.phi_dot, 0.0, atol=1e-14)
    assert_allclose(motion.phi_ddot, 0.0, atol=1e-12)


def test_one_link_on_one_arc_closed_form():
    # Both joints of a link on one circle of radius r: the link turns at Φ̇ = ṡ/r and
    # Φ̈ = s̈/r, and its base joint keeps the tip's speed (the chord subtends a fixed angle).
    path, _ = _lab()
    arc = path.pieces[2]
    assert not isinstance(arc, Segment)
    r, l = arc.radius, 0.1
    s_tip = arc.s0 + 0.9 * (arc.s1 - arc.s0)
    motion = follow_the_leader_rates(path, [s_tip], [0.4], [1.5], [l])
    assert s_tip - motion.solution.arc_lengths[0, 0] < arc.s1 - arc.s0  # both joints on the arc
    assert_allclose(motion.s_dot[0], [0.4, 0.4], rtol=1e-12)
    assert_allclose(motion.s_ddot[0], [1.5, 1.5], rtol=1e-12)
    assert_allclose(motion.phi_dot[0, 0], arc.sense * 0.4 / r, rtol=1e-12)
    assert_allclose(motion.phi_ddot[0, 0], arc.sense * 1.5 / r, rtol=1e-12)
    # Centripetal: the joints' accelerations have the normal part ṡ²/r toward the centre.
    p = motion.solution.joint_positions[0]
    a = motion.joint_accelerations[0]
    inward = (arc.center - p) / r
    assert_allclose(np.einsum("ij,ij->i", a, inward), 0.4**2 / r, rtol=1e-12)


def test_accelerations_jump_at_segment_arc_transitions_velocities_do_not():
    # C8 (3.3): the tip crosses the first segment → arc junction at constant ṡ, s̈ = 0.
    path, lengths = _lab()
    junction = path.pieces[1].s1  # first tunnel segment ends, first arc begins
    assert isinstance(path.pieces[1], Segment) and not isinstance(path.pieces[2], Segment)
    eps = np.array([-1e-9, 1e-9])
    speed = 0.5
    motion = follow_the_leader_rates(path, junction + eps, speed, 0.0, lengths)
    # Velocities continuous: the two sides agree to the step (1e-9 m) times the rate's slope.
    assert_allclose(motion.phi_dot[0], motion.phi_dot[1], atol=1e-6)
    assert_allclose(motion.s_dot[0], motion.s_dot[1], atol=1e-6)
    # The tip link's acceleration jumps by the centripetal term: ΔΦ̈_n ≈ the arc's κ·ṡ² times
    # the tip's normal lever, i.e. the tip point acceleration jumps by ṡ²/r exactly.
    tip_jump = motion.joint_accelerations[1, -1] - motion.joint_accelerations[0, -1]
    r = path.pieces[2].radius
    assert_allclose(np.linalg.norm(tip_jump), speed**2 / r, rtol=1e-6)
    phi_ddot_jump = np.abs(motion.phi_ddot[1] - motion.phi_ddot[0])
    assert phi_ddot_jump[-1] > 0.1 * speed**2 / (r * 0.1)  # a jump of order ṡ²/(r·l)
    # Away from a junction (tip mid-segment, all joints on the lead-in) no jump at all.
    mid = follow_the_leader_rates(path, 0.75 + eps, speed, 0.0, lengths)
    assert_allclose(mid.phi_ddot[0], mid.phi_ddot[1], atol=1e-9)


def test_rates_for_17_links_stay_on_the_path():
    tunnel = load_tunnel("appendix2_x10")
    lengths = np.full(17, 1.0)
    path = plan_path(tunnel, 0.57, lead_in=17.0)
    s = np.linspace(17.0, path.length, 500)
    motion = follow_the_leader_rates(path, s, 1.0, 0.0, lengths)
    # Every joint's velocity is tangent to the path with |ṗ_k| = ṡ_k and ṡ_k ≤ ṡ_tip·(1 + …):
    t = path.tangent(motion.solution.arc_lengths)
    assert_allclose(
        np.linalg.norm(motion.joint_velocities, axis=-1), np.abs(motion.s_dot), rtol=1e-12
    )
    assert_allclose(
        np.einsum("...i,...i->...", motion.joint_velocities, t), motion.s_dot, rtol=1e-12
    )
    # Rigid links: ḋ ⟂ d for every link.
    d = np.diff(motion.solution.joint_positions, axis=1)
    d_dot = np.diff(motion.joint_velocities, axis=1)
    assert np.abs(np.einsum("...i,...i->...", d, d_dot)).max() < 1e-12
    assert np.all(motion.s_dot > 0) and math.isfinite(np.abs(motion.phi_ddot).max())
