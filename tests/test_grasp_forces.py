"""Grasp reaction forces (workbench.grasp) against the box's statics and Newton's second law.

Two ManGo robots hold the 0.6 kg box off the table through ball constraints and follow the
cooperative plan under Drake's PD actuators (stiff enough to track it). The box's own dynamics
fix what the grasps must transmit: Σ f_i + m·g = m·a. With the grasps symmetric about the box's
centre of mass and ball constraints carrying no moment, moment balance splits that sum equally
(up to I·α / r, ~1e-6 N here): each f_i = m·(a − g)/2.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, TrajectorySource

from workbench.grasp import AddMangoCarryScene, GraspForces, SetCarryState, grasp_forces
from workbench.mango_model import BOX_MASS, BOX_SIZE, mango_plant_config
from workbench.planning.cooperative import (
    BodyPath,
    appendix1_bases,
    appendix1_body_path,
    appendix1_grasps,
    plan_cooperative_carry,
    turned_base,
)

G = 9.81
LIFT = 0.02  # [m] the box's centre this far above its resting height: off the table
GAINS = [(2000.0, 40.0), (2000.0, 40.0), (5000.0, 100.0)]  # PD per actuated joint (θ1, θ2, d3)


def _simulate(body_path, grasps, bases, sample_times):
    """Runs the carry; returns per sample (grasp forces (N, 3), box acceleration, port value)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(mango_plant_config(1e-3), builder)
    scene = AddMangoCarryScene(plant, bases, grasps)
    for robot in scene.robots:
        for actuator, (kp, kd) in zip(robot.actuators, GAINS):
            actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    times = np.linspace(0.0, body_path.end_time + 0.2, 301)
    plan = plan_cooperative_carry(body_path, grasps, bases, times)
    select = np.eye(8)[[0, 1, 2, 4, 5, 6]]  # (θ, θ̇) → desired state of the actuated joints
    for i, robot in enumerate(scene.robots):
        source = builder.AddSystem(TrajectorySource(plan.joint_trajectory(i), 1))
        gain = builder.AddSystem(MatrixGain(select))
        builder.Connect(source.get_output_port(), gain.get_input_port())
        builder.Connect(
            gain.get_output_port(), plant.get_desired_state_input_port(robot.model_instance)
        )
    sensor = builder.AddSystem(GraspForces(scene.grasps))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    context = plant.GetMyMutableContextFromRoot(root)
    for robot in scene.robots:
        plant.get_actuation_input_port(robot.model_instance).FixValue(context, np.zeros(3))
    SetCarryState(plant, context, scene, plan.theta[:, 0], plan.X_SG[0])
    box_index = int(scene.box_body.index())
    out = []
    for t in sample_times:
        simulator.AdvanceTo(t)
        port = sensor.get_output_port().Eval(sensor.GetMyContextFromRoot(root)).reshape(-1, 3)
        a = plant.get_body_spatial_accelerations_output_port().Eval(context)[box_index]
        contacts = plant.get_contact_results_output_port().Eval(context)
        n_contacts = contacts.num_hydroelastic_contacts() + contacts.num_point_pair_contacts()
        out.append(
            (grasp_forces(plant, context, scene.grasps), a.translational(), port, n_contacts)
        )
    return out


def test_at_rest_the_grasps_carry_the_box_weight_equally():
    path = appendix1_body_path(z=BOX_SIZE[2] / 2 + LIFT, start_time=10.0)  # held still
    samples = _simulate(path, appendix1_grasps(), appendix1_bases(path), [0.3, 0.6])
    for forces, a, port, n_contacts in samples:
        assert n_contacts == 0  # lifted off the table
        assert_allclose(port, forces, atol=1e-15)  # the LeafSystem and the function agree
        # At rest SAP's iterations stop at its relative tolerance (~1e-6 of the impulses): the
        # balance is exact to a few µN (moving, below, it is 1e-10 N), the box's acceleration
        # to that over its mass (measured 1.8e-6 m/s², worked out for the step from this state:
        # the plant's ports are unsampled, `mango_plant_config`).
        assert_allclose(a, 0.0, atol=1e-5 / BOX_MASS)
        assert_allclose(forces.sum(axis=0), [0, 0, BOX_MASS * G], atol=1e-5)
        assert_allclose(forces[:, 2], [BOX_MASS * G / 2] * 2, atol=1e-5)  # upwards, on the box
        assert_allclose(forces[:, :2], 0.0, atol=1e-5)


def _ox_layout():
    """Box centre mid-square, yaw 0, grasps on its ±y faces; robot 1 on the −y side, its base
    turned −45° so its gripper sits at (−0.36, 0.36) of its base frame; robot 2 = robot 1 turned
    by π about the box's vertical. The box moves 0.08 m along +Ox in 0.8 s after 0.3 s at rest."""
    c0 = np.array([-0.36, 0.36, BOX_SIZE[2] / 2 + LIFT])
    grasps = [np.array([0.0, -BOX_SIZE[1] / 2, 0.0]), np.array([0.0, BOX_SIZE[1] / 2, 0.0])]
    path = BodyPath(
        RigidTransform(c0 - [0.04, 0, 0]),
        RigidTransform(c0 + [0.04, 0, 0]),
        duration=0.8,
        start_time=0.3,
    )
    R = RotationMatrix.MakeZRotation(-np.pi / 4)
    p_B = np.array([-0.36, 0.36, 0.0])
    q1 = c0 + grasps[0]
    X_SB1 = RigidTransform(R, np.r_[q1[:2] - (R @ p_B)[:2], 0.0])
    return path, grasps, [X_SB1, turned_base(X_SB1, path)]


def test_accelerated_along_ox_the_grasp_forces_obey_newton():
    path, grasps, bases = _ox_layout()
    times = [0.45, 0.6, 0.9, 1.0]  # accelerating, accelerating, braking, braking
    samples = _simulate(path, grasps, bases, times)
    planned_a = path.sample(times)[3]
    for (forces, a, _, n_contacts), a_plan in zip(samples, planned_a):
        assert n_contacts == 0
        # Newton on the box: the force the grippers apply = m·(a − g), every component.
        assert_allclose(forces.sum(axis=0), BOX_MASS * (a - [0, 0, -G]), atol=1e-7)
        # The drive follows the plan: the box's Ox acceleration is the planned one (±10 %).
        assert a[0] == pytest.approx(a_plan[0], rel=0.1)
        # Each grasp: half of m·a_x, with a_x's sign (pulling forwards, then braking).
        assert_allclose(forces[:, 0], [BOX_MASS * a[0] / 2] * 2, rtol=1e-3)
        assert np.all(np.sign(forces[:, 0]) == np.sign(a_plan[0]))
        assert abs(BOX_MASS * a_plan[0]) > 0.05  # a real load: 0.6 kg · ≥ 0.1 m/s²


def test_grasp_forces_system_ports():
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(1e-3)
    scene = AddMangoCarryScene(plant, appendix1_bases(), appendix1_grasps(), table=False)
    plant.Finalize()
    system = GraspForces(scene.grasps)
    assert [system.get_input_port(i).get_name() for i in range(2)] == [
        "reaction_forces",
        "body_poses",
    ]
    assert system.get_output_port().get_name() == "grasp_forces"
    assert system.get_output_port().size() == 6
    assert plant.num_constraints() == 2
    # The sensors are massless: they add no weight of their own to what the welds report.
    assert all(g.sensor_body.default_mass() == 0.0 for g in scene.grasps)
