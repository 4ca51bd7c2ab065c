"""Chapter 3's Diagram end to end: the lab SnakeMan through the Appendix 2 tunnel stays clear of
the walls with no contact force and tracks its tip (C7), holds the closed-form static torque
at rest, stays inside the lab claim's drive bound (C9, at this scenario's speed); the PD drive;
determinism; the CLI's `run` with the entry the registry will hold; a Meshcat replay."""

import csv

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.diagrams import SCENARIO_DIR, ScenarioEntry, get_scenario
from workbench.diagrams.chapter import Simulate
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.diagrams.snake_tunnel import CHAPTER, KGF
from workbench.kinematics.snake import forward_kinematics_planar
from workbench.scenario_io import load_scenario


def _scenario(name="snake-tunnel-lab", **overrides) -> SnakeScenario:
    return load_scenario(SnakeScenario, SCENARIO_DIR / f"{name}.yaml", overrides)


def _entry(name="snake-tunnel-lab") -> ScenarioEntry:
    return get_scenario(name)


def _simulate(scenario: SnakeScenario, **kwargs):
    return Simulate(CHAPTER, scenario, **kwargs)


@pytest.fixture(scope="module")
def lab_run():
    return _simulate(_scenario())


def test_lab_run_clears_every_wall_without_contact(lab_run):
    run, built = lab_run
    scenario = _scenario()
    assert run.t[-1] == pytest.approx(scenario.sim_duration)
    # The tip really went through: it ends at the path's end, past the exit.
    assert_allclose(run.tip_desired[-1, :2], built.plan.path.point(built.plan.s_end), atol=1e-6)
    assert run.tip_error.max() < 1e-3
    # C7 in Drake: the capsules never touch the walls, and no contact force ever appears.
    assert run.clearance.min() > 0
    assert run.max_contact_force == 0.0 and np.all(run.contact_force == 0.0)
    # The least clearance is the plan's centre-line clearance less ρ and w/2, up to the
    # tracking error (and Drake's distance accuracy, test_snake_model.py).
    inflation = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    expected = built.plan.planned_clearance - inflation
    assert run.clearance.min() == pytest.approx(expected, abs=1e-3)
    assert "in_plane" in run.gravity and run.summary()["gravity"] == run.gravity


def test_lab_run_holds_the_static_torque_at_rest(lab_run):
    # At t → 0 the arm rests (s̈(0) = 0): the base joint holds Σ m_k g (x_k − x_0).
    run, built = lab_run
    scenario = _scenario()
    q0 = built.plan.q[0]
    joints = forward_kinematics_planar(q0[3:], scenario.arm.lengths(), base=q0[:2])
    centres = (joints[:-1] + joints[1:]) / 2
    static = np.sum(scenario.arm.masses() * 9.81 * (centres[:, 0] - joints[0, 0]))
    early = (run.t > 0) & (run.t <= 0.05)
    assert abs(static) > 1.0  # the folding start lays the arm out sideways: a real moment
    assert_allclose(run.torque[early, 3], static, rtol=2e-3)


def test_lab_torques_within_the_claimed_drive(lab_run):
    # C9, lab arm: drives of at most 45 kgf·cm suffice (at this scenario's 0.33 m/s tip speed).
    run, _ = lab_run
    revolute = run.torque[:, 2:]
    assert np.abs(revolute).max() < 0.45 * KGF
    peaks = run.peak_torques()
    assert list(peaks) == run.joint_names
    # The base carries the most, the tip link the least (weight of everything distal).
    phi = [peaks[f"phi{k}"] for k in range(1, 8)]
    assert phi == sorted(phi, reverse=True)


def test_accelerations_jump_velocities_do_not_in_the_reference(lab_run):
    # C8 on the programme fed to Drake: the largest sample-to-sample change of q̈* is far larger
    # relative to its scale than that of q̇* (a jump stays put as the sampling gets finer).
    _, built = lab_run
    plan = built.plan
    dv = np.abs(np.diff(plan.v[:, 3:], axis=0)).max() / np.abs(plan.v[:, 3:]).max()
    da = np.abs(np.diff(plan.a[:, 3:], axis=0)).max() / np.abs(plan.a[:, 3:]).max()
    assert da > 20 * dv


def test_columns_for_timeseries(lab_run):
    run, _ = lab_run
    columns = run.columns()
    assert {"t", "torque_phi1", "q_carriage_x", "clearance", "tip_error", "a_desired_phi7"} <= set(
        columns
    )
    assert all(len(c) == len(run.t) for c in columns.values())


def test_two_runs_are_identical():
    scenario = _scenario(duration=0.5)
    first, _ = _simulate(scenario)
    second, _ = _simulate(scenario)
    for name, column in first.columns().items():
        assert np.array_equal(column, second.columns()[name]), name


def test_pd_drive_balances_gravity_by_its_error_and_clamps_at_the_limit():
    # The servo option: PD gains from each joint's inertia, no feedforward. Resting at the
    # start, each drive's torque must be the static moment of the weights at the arm's actual
    # pose, and the PD law τ = −k_p (q − q*) − k_d (q̇ − q̇*) then fixes the error: q − q* = −τ/k_p.
    scenario = _scenario(duration=1.0, **{"drive.kind": "pd", "drive.natural_frequency": 60.0})
    run, built = _simulate(scenario)
    assert run.drive == "pd" and run.clearance.min() > 0 and run.max_contact_force == 0.0
    kp = np.array([a.get_controller_gains().p for a in built.snake.actuators])
    kd = np.array([a.get_controller_gains().d for a in built.snake.actuators])
    law = -kp * run.tracking_error - kd * (run.v - run.v_desired)
    stepped = run.t > 0
    assert_allclose(run.torque[stepped], law[stepped], rtol=1e-6, atol=1e-9)
    # Without feedforward the error carries the weight: q − q* ≈ −τ_static/k_p, a few 0.01 rad.
    lengths, masses = scenario.arm.lengths(), scenario.arm.masses()
    settled = run.t >= 0.5  # the diagonal gains leave a slow wobble of the distal joints
    for q, tau in zip(run.q[settled], run.torque[settled]):
        joints = forward_kinematics_planar(q[3:], lengths, base=q[:2])
        centres = (joints[:-1] + joints[1:]) / 2
        static = [np.sum(masses[j:] * 9.81 * (centres[j:, 0] - joints[j, 0])) for j in range(7)]
        assert_allclose(tau[3:], static, atol=0.03 * abs(static[0]))
    assert 0.01 < np.abs(run.tracking_error[settled, 3:]).max() < 0.1
    # With a limit below the 3.6 N·m static moment the base drive saturates exactly at it.
    limited = _scenario(duration=0.3, **{"drive.kind": "pd", "drive.torque_limit": 2.0})
    run, _ = _simulate(limited)
    assert np.abs(run.torque[:, 2:]).max() <= 2.0 + 1e-9
    assert np.abs(run.torque[:, 3]).max() == pytest.approx(2.0)


def test_normal_gravity_loads_psi1_not_phi(lab_run):
    scenario = _scenario(duration=0.2, gravity_direction="normal")
    run, _ = _simulate(scenario)
    lab, _ = lab_run
    assert "normal" in run.gravity
    early = (run.t > 0) & (run.t <= 0.05)
    lab_early = (lab.t > 0) & (lab.t <= 0.05)
    # What φ1 held in-plane, ψ1 holds now (sign: the moment about +y of a weight along −z).
    assert_allclose(-run.torque[early, 2], lab.torque[lab_early, 3], rtol=2e-3)
    assert np.abs(run.torque[early, 3:]).max() < 1e-3


def test_cli_run_writes_timeseries(tmp_path):
    from workbench import cli

    assert cli.main(["run", "snake-tunnel-lab", "--duration", "0.2", "--out", str(tmp_path)]) == 0
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert (
        len(rows) == 21 and "torque_phi1" in rows[0] and float(rows[-1]["t"]) == pytest.approx(0.2)
    )


@pytest.mark.slow
def test_um_scenario_smoke():
    # The 17-link UM run builds, plans and simulates a short piece.
    run, built = _simulate(_scenario("snake-tunnel-um", duration=0.2))
    assert built.plant.num_positions() == 20
    assert run.clearance.min() > 0 and run.max_contact_force == 0.0
    assert run.tip_error.max() < 1e-3


def test_meshcat_replay_with_planned_path(tmp_path):
    from workbench.viz.meshcat_tools import StartMeshcat, write_replay

    meshcat = StartMeshcat(port=0)
    run, built = _simulate(_scenario(duration=0.1), meshcat=meshcat, record=True)
    assert built.meshcat is not None
    size = write_replay(built.meshcat, tmp_path / "snake.html")
    assert size > 1e5 and (tmp_path / "snake.html").exists()
    assert meshcat.HasPath("/plan/path")
