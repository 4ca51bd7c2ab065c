"""The tool-side parts of chapter 1's Diagram: the contact sensor, the force loop behind the
switches S, S′ (Fig. 1.16–1.17), and the breathing tissue body."""

import numpy as np
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    MatrixGain,
    Multiplexer,
    Sine,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from workbench.planning.surface_paths import surface_normal_function
from workbench.systems.force_control import ForceControlLaw
from workbench.systems.tool_contact_force import ToolContactForce
from workbench.systems.tool_mode_switch import ToolModeSwitch
from workbench.systems.tool_normal_velocity import ToolNormalVelocity

BREATHING_BODY_MASS = 5.0  # [kg] the moving tissue block; its PD makes the motion stiff
BREATHING_STIFFNESS = 1.0e8  # [N/m] implicit: a 20 N contact moves it 0.2 µm off its law


def AddBreathingBody(plant, scenario, plan, surface):
    """A body for the tissue on a prismatic joint along the normal at the path's middle knot."""
    instance = plant.AddModelInstance("breathing")
    body = plant.AddRigidBody(
        "tissue_body",
        instance,
        SpatialInertia(BREATHING_BODY_MASS, np.zeros(3), UnitInertia.SolidSphere(0.1)),
    )
    axis = surface_normal_function(surface)(plan.knots[len(plan.knots) // 2])
    joint = plant.AddJoint(
        PrismaticJoint("breathing_joint", plant.world_frame(), body.body_frame(), axis)
    )
    actuator = plant.AddJointActuator("breathing_actuator", joint)
    damping = 2.0 * np.sqrt(BREATHING_STIFFNESS * BREATHING_BODY_MASS)
    actuator.set_controller_gains(PdControllerGains(p=BREATHING_STIFFNESS, d=damping))
    return joint


def ConnectBreathing(builder, scenario, plant, joint) -> None:
    b = scenario.breathing
    omega = 2.0 * np.pi * b.frequency
    instance = joint.model_instance()
    # Sine's outputs: a·sin(ωt) and its derivative a·ω·cos(ωt), the PD's desired state.
    sine = builder.AddNamedSystem("breathing", Sine(b.amplitude, omega, 0.0, 1, True))
    desired = builder.AddNamedSystem("breathing_desired_state", Multiplexer([1, 1]))
    builder.Connect(sine.get_output_port(0), desired.get_input_port(0))
    builder.Connect(sine.get_output_port(1), desired.get_input_port(1))
    builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(instance))
    zero = builder.AddNamedSystem("breathing_feedforward", ConstantVectorSource(np.zeros(1)))
    builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(instance))


def AddForceLoop(builder, scenario, station, tool_actuation_input) -> None:
    """Law (14) on the tool joint behind the switches S, S′ (Fig. 1.16, 1.17)."""
    fc = scenario.force_control
    plant, puma, plan = station.plant, station.puma, station.plan
    station.sensor = AddContactSensor(builder, station)
    mass = puma.tool_body.default_mass()
    law = builder.AddNamedSystem(
        "force_control_law",
        ForceControlLaw(
            mass, fc.environment_stiffness or scenario.contact.stiffness, fc.k_pf, fc.k_vf
        ),
    )
    desired_force = builder.AddNamedSystem(
        "desired_force", ConstantVectorSource(np.array([fc.desired_force]))
    )
    builder.Connect(desired_force.get_output_port(), law.GetInputPort("desired_force"))
    normal_force = builder.AddNamedSystem("normal_force", MatrixGain(np.eye(6)[4:5]))
    builder.Connect(station.sensor.get_output_port(), normal_force.get_input_port())
    builder.Connect(normal_force.get_output_port(), law.GetInputPort("measured_force"))
    # ẋ: the tool's velocity into the tissue along the normal (Fig. 1.17's velocity sensor).
    tool_velocity = builder.AddNamedSystem(
        "tool_normal_velocity",
        ToolNormalVelocity(
            plant,
            puma.tool_body,
            puma.tool_sphere_center_frame.GetFixedPoseInBodyFrame().translation(),
            surface_normal_function(station.surface),
            surface_body=station.tissue_body if fc.velocity_sensor == "relative" else None,
        ),
    )
    builder.Connect(plant.get_body_poses_output_port(), tool_velocity.GetInputPort("body_poses"))
    builder.Connect(
        plant.get_body_spatial_velocities_output_port(),
        tool_velocity.GetInputPort("body_spatial_velocities"),
    )
    builder.Connect(tool_velocity.get_output_port(), law.GetInputPort("tool_velocity"))
    command = builder.AddNamedSystem("tool_force_command", Adder(2, 1))
    builder.Connect(law.GetOutputPort("tool_force"), command.get_input_port(0))
    # The tool's weight along its axis, from the planned orientation: u_g = −m·(g·z_T).
    z_T = plan.X_WF[:, :3, 2]
    weight = mass * scenario.gravity * z_T[:, 2] if fc.gravity_compensation else 0 * z_T[:, 2]
    compensation = builder.AddNamedSystem(
        "tool_gravity_compensation",
        TrajectorySource(PiecewisePolynomial.FirstOrderHold(plan.times, weight[None, :])),
    )
    builder.Connect(compensation.get_output_port(), command.get_input_port(1))
    switch = builder.AddNamedSystem(
        "mode_switch",
        ToolModeSwitch(
            scenario.time_step,
            fc.switch,
            fc.contact_threshold,
            fc.switch_time,
            hold_force=-scenario.tool.preload,
        ),
    )
    builder.Connect(command.get_output_port(), switch.GetInputPort("force_command"))
    builder.Connect(normal_force.get_output_port(), switch.GetInputPort("measured_force"))
    builder.Connect(switch.GetOutputPort("tool_actuation"), tool_actuation_input)
    station.switch = switch


def AddContactSensor(builder, station) -> ToolContactForce:
    sensor = builder.AddNamedSystem(
        "tool_contact_force",
        ToolContactForce(
            station.plant, station.puma.tool_body, surface_normal_function(station.surface)
        ),
    )
    builder.Connect(
        station.plant.get_contact_results_output_port(), sensor.GetInputPort("contact_results")
    )
    return sensor
