"""workbench/snake_metrics.py against constructed signals and closed forms: jump detection and
size, the exact jump of the tip at a segment → arc (ṡ²/r) and of an inner joint
(|Δκ|ṡ²/cos θ), continuity ratios, peak torques in kgf, the horizontal arm's static moment,
and the inverse dynamics against a simulated computed-torque run."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.kinematics.snake import follow_the_leader_rates
from workbench.planning.tangent_arc import Arc, Segment, TangentArcPath
from workbench.snake_metrics import (
    KGF,
    exact_jumps,
    find_jumps,
    horizontal_static_torques,
    peak_efforts,
    sampled_jump,
    step_continuity,
)


def _segment_then_arc(straight: float, radius: float, sweep: float = math.pi) -> TangentArcPath:
    """Along +x for `straight`, then a left arc of `radius` about (straight, radius)."""
    segment = Segment(np.array([0.0, 0.0]), np.array([straight, 0.0]), 0.0, straight)
    arc = Arc(
        np.array([straight, radius]),
        radius,
        +1,
        -math.pi / 2,
        sweep,
        straight,
        straight + radius * sweep,
    )
    return TangentArcPath([segment, arc])


# --- sampled jumps ---------------------------------------------------------------------------


def test_find_jumps_locates_and_sizes_a_step_on_a_smooth_signal():
    t = np.arange(0, 2, 0.01)
    t_jump, size = 0.7234, 0.37
    x = np.sin(3 * t) + 0.5 * t**2 + size * (t >= t_jump)
    jumps = find_jumps(t, x, threshold=0.01)
    assert len(jumps) == 1
    (jump,) = jumps
    assert t[jump["interval"]] < t_jump <= t[jump["interval"] + 1]
    # Re-measured at the true instant by the one-sided lines: exact to O(Δt²·ẍ).
    assert sampled_jump(t, x, jump["interval"], t_jump) == pytest.approx(size, abs=1e-3)
    assert jump["size"] == pytest.approx(size, abs=2e-3)


def test_find_jumps_sees_nothing_on_a_smooth_signal_and_each_column_apart():
    t = np.linspace(0, 3, 301)
    smooth = np.stack([np.sin(2 * t), np.exp(-t), t**3], axis=1)
    assert find_jumps(t, smooth, threshold=1e-3) == []
    stepped = smooth.copy()
    stepped[t >= 1.0, 1] -= 0.2
    stepped[t >= 2.0, 2] += 0.5
    jumps = find_jumps(t, stepped, threshold=1e-2)
    assert [(j["column"], round(j["time_s"], 3)) for j in jumps] == [(1, 0.995), (2, 1.995)]
    assert [round(j["size"], 2) for j in jumps] == [-0.2, 0.5]


# --- exact jumps from the geometry -----------------------------------------------------------


def _constant_speed_law(times, s0, speed):
    return np.stack([s0 + speed * times, np.full_like(times, speed), np.zeros_like(times)], axis=1)


def test_tip_jump_at_segment_to_arc_is_speed_squared_over_radius():
    radius, speed, lengths = 0.057, 0.3, np.array([0.1, 0.1])
    path = _segment_then_arc(0.5, radius, sweep=1.9 * math.pi)
    times = np.arange(0, 1.6, 0.0005)
    law = _constant_speed_law(times, 0.25, speed)
    motion = follow_the_leader_rates(path, law[:, 0], law[:, 1], law[:, 2], lengths)
    events = exact_jumps(path, lengths, times, law, motion.solution.arc_lengths)
    tip = [e for e in events if e["joint_point"] == 2]
    assert len(tip) == 1 and tip[0]["kind"] == "segment→arc"
    assert tip[0]["time_s"] == pytest.approx((0.5 - 0.25) / speed, abs=1e-12)
    assert tip[0]["point_jump_m_per_s2"] == pytest.approx(speed**2 / radius, rel=1e-9)
    assert tip[0]["predicted_point_jump_m_per_s2"] == pytest.approx(speed**2 / radius, rel=1e-12)
    # The sampled tip acceleration shows the same jump (normal component 0 → ṡ²/r).
    a_tip = motion.joint_accelerations[:, 2, 1]
    i = tip[0]["sample_interval"]
    assert sampled_jump(times, a_tip, i, tip[0]["time_s"]) == pytest.approx(
        speed**2 / radius, rel=1e-4
    )
    # Behind the tip the link ahead meets the arc at its chord angle: for J1 the link J1–J2
    # lies on the circle (both on the arc) at asin(l/2r) from the tangent.
    (inner,) = [e for e in events if e["joint_point"] == 1]
    theta = math.asin(0.1 / (2 * radius))
    assert inner["link_ahead_angle_rad"] == pytest.approx(theta, rel=1e-9)
    assert inner["point_jump_m_per_s2"] == pytest.approx(
        inner["joint_speed_m_per_s"] ** 2 / radius / math.cos(theta), rel=1e-8
    )
    # Every joint angle behind a crossing jumps; the jumps agree with the sampled reference.
    i = inner["sample_interval"]
    for j in range(2):
        measured = sampled_jump(times, motion.phi_ddot[:, j], i, inner["time_s"])
        assert measured == pytest.approx(inner["delta_qddot"][3 + j], rel=1e-3, abs=1e-6)


def test_exact_jumps_follow_a_quintic_time_law_exactly():
    # The rest-to-rest blend: the event time from the quintic Hermite equals the law's root.
    radius, lengths, T = 0.06, np.array([0.1]), 2.0
    path = _segment_then_arc(0.4, radius)
    times = np.arange(0, T + 1e-9, 0.05)  # coarse on purpose
    u = times / T
    s0, ds = 0.1, 0.4
    law = np.stack(
        [
            s0 + ds * (10 * u**3 - 15 * u**4 + 6 * u**5),
            ds * 30 * u**2 * (1 - u) ** 2 / T,
            ds * 60 * u * (1 - u) * (1 - 2 * u) / T**2,
        ],
        axis=1,
    )
    motion = follow_the_leader_rates(path, law[:, 0], law[:, 1], law[:, 2], lengths)
    events = exact_jumps(path, lengths, times, law, motion.solution.arc_lengths)
    tip = [e for e in events if e["joint_point"] == 1][0]
    # s(t) = 0.4 ⇒ blend(u) = 3/4.
    from scipy.optimize import brentq

    u_star = brentq(lambda v: 10 * v**3 - 15 * v**4 + 6 * v**5 - 0.75, 0, 1)
    assert tip["time_s"] == pytest.approx(u_star * T, abs=1e-10)
    speed = ds * 30 * u_star**2 * (1 - u_star) ** 2 / T
    assert tip["point_jump_m_per_s2"] == pytest.approx(speed**2 / radius, rel=1e-8)


def test_no_jumps_on_a_straight_path():
    path = TangentArcPath([Segment(np.array([0.0, 0.0]), np.array([1.0, 0.0]), 0.0, 1.0)])
    times = np.linspace(0, 1, 50)
    law = _constant_speed_law(times, 0.3, 0.5)
    motion = follow_the_leader_rates(path, law[:, 0], law[:, 1], law[:, 2], [0.1, 0.1])
    assert exact_jumps(path, [0.1, 0.1], times, law, motion.solution.arc_lengths) == []


# --- continuity, peaks, statics ---------------------------------------------------------------


def test_step_continuity_ratio_of_smooth_and_stepped_signals():
    t = np.linspace(0, 2 * math.pi, 2001)
    x = np.stack([np.sin(t), 2 * np.cos(3 * t)], axis=1)
    rate = np.stack([np.cos(t), -6 * np.sin(3 * t)], axis=1)
    c = step_continuity(t, x, rate)
    assert np.all(c["ratio"] <= 1.0 + 1e-6) and c["worst_ratio"] > 0.99
    assert_allclose(c["expected_step"], [1.0 * (t[1] - t[0]), 6.0 * (t[1] - t[0])], rtol=1e-6)
    x[1000:, 0] += 0.05  # a jump of 16 steps' worth
    assert step_continuity(t, x, rate)["ratio"][0] > 14


def test_peak_efforts_units_and_times():
    t = np.array([0.0, 1.0, 2.0])
    effort = np.array([[1.0, 0.0], [-3.0, 2.0 * KGF], [2.0, -1.0]])
    peaks = peak_efforts(t, effort, ["carriage_x", "phi1"])
    assert peaks["carriage_x"] == {"N": 3.0, "time_s": 1.0}
    assert peaks["phi1"]["kgf_m"] == pytest.approx(2.0)
    assert peaks["phi1"]["kgf_cm"] == pytest.approx(200.0)
    assert peaks["phi1"]["N_m"] == pytest.approx(2 * 9.80665)


def test_horizontal_static_torques_closed_form():
    torques = horizontal_static_torques(np.ones(17), np.full(17, 1.5), 9.81)
    # m g l Σ (k − ½) = m g l n²/2 = 2126.3 N·m = 216.8 kgf·m at the base.
    assert torques[0] == pytest.approx(1.5 * 9.81 * 17**2 / 2)
    assert torques[0] / KGF == pytest.approx(216.8, abs=0.05)
    assert torques[-1] == pytest.approx(1.5 * 9.81 * 0.5)
    # Joint j carries the n − j + 1 links beyond it.
    assert_allclose(torques, 1.5 * 9.81 * np.arange(17, 0, -1) ** 2 / 2)


# --- inverse dynamics against the simulated computed torque ----------------------------------


def test_inverse_dynamics_equals_the_simulated_computed_torque():
    from workbench.diagrams import SCENARIO_DIR
    from workbench.diagrams.chapter import Simulate
    from workbench.diagrams.snake_scenario import SnakeScenario
    from workbench.diagrams.snake_tunnel import CHAPTER
    from workbench.scenario_io import load_scenario
    from workbench.snake_metrics import inverse_dynamics_torques

    # The first 2 s: the arm starts folding (the tip runs along the fold's arc and leaves it),
    # at rising speed. Later, each large acceleration jump (spread by the reference spline over
    # one 2 ms period) is met by a 1 ms step with the torque held from its start, which leaves
    # a tracking transient the feedback then removes: there sim and ID differ by up to ~15 %
    # for ~50 ms (study snake-tunnel reports it), so the exact comparison is made before.
    scenario = load_scenario(
        SnakeScenario, SCENARIO_DIR / "snake-tunnel-lab.yaml", {"duration": 2.0}
    )
    run, built = Simulate(CHAPTER, scenario)
    plan = built.plan
    tau = inverse_dynamics_torques(built.controllers.control_plant, plan.q, plan.v, plan.a)
    rows = np.searchsorted(plan.times, run.t - 1e-9)
    assert_allclose(plan.times[rows], run.t, atol=1e-12)
    stepped = run.t > 0
    revolute = slice(2, None)
    simulated, inverse = run.torque[stepped][:, revolute], tau[rows][stepped][:, revolute]
    peak = np.abs(inverse).max()
    # The drive adds M(k_p e + k_d ė) to the inverse dynamics; the tracking error is ~1e-5 rad.
    assert_allclose(simulated, inverse, atol=1e-4 * peak)
    # Not only the static moment: the torques change by > 20× the tolerance (0.02 N·m).
    assert np.abs(inverse - inverse[0]).max() > 20 * 1e-4 * peak
    # At rest at the start, τ is the static moment only: check against the closed form there.
    joints = plan.motion.solution.joint_positions[0]
    centres = (joints[:-1] + joints[1:]) / 2
    static = np.sum(scenario.arm.masses() * 9.81 * (centres[:, 0] - joints[0, 0]))
    assert tau[0, 3] == pytest.approx(static, rel=1e-9)
