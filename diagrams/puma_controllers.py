"""Chapter 1's controllers, a Diagram wired around the station: the joint programme, and the
tool joint's position mode or law (14) behind the switches S, S′ (Fig. 1.16–1.17).

    programme (plan) ──► programme [φ*, φ̇*]                         (for the monitors)
        └─ one step ahead ──► puma.desired_state                     (the station's PD)
    zero ──► puma.feedforward_torque
    position control:       preload ──► tool.force (the tool on its retracted stop)
    position–force control: contact_results ──► ToolContactForce ──F_n──┐
                            body poses, velocities ──► ToolNormalVelocity ──ẋ──┤
                            f_d ─────────────────────────────► force law (14) ──► + weight
                            ──► ToolModeSwitch (S, S′) ──► tool.force, tool.mode

The force law is a parameter: `MakePumaControllers(..., force_law=...)` takes any system
with ForceControlLaw's ports (inputs desired_force, measured_force, tool_velocity; output
tool_force), so a different law is tried without editing this file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    MatrixGain,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from workbench.diagrams.puma_scenario import PumaScenario
from workbench.diagrams.puma_station import PumaStation
from workbench.planning.surface_paths import surface_normal_function
from workbench.systems.force_control import ForceControlLaw
from workbench.systems.tool_contact_force import ToolContactForce
from workbench.systems.tool_mode_switch import ToolModeSwitch
from workbench.systems.tool_normal_velocity import ToolNormalVelocity

ForceLawFactory = Callable[[PumaScenario, float], LeafSystem]
"""(scenario, tool mass [kg]) → a system with ForceControlLaw's ports."""


def DefaultForceLaw(scenario: PumaScenario, tool_mass: float) -> ForceControlLaw:
    """Law (14) with the scenario's gains; k_p is the contact model's c unless set."""
    fc = scenario.force_control
    stiffness = fc.environment_stiffness or scenario.contact.stiffness
    return ForceControlLaw(tool_mass, stiffness, fc.k_pf, fc.k_vf)


@dataclass
class PumaControllers:
    """The controllers' Diagram and handles to its parts (None where the mode has none)."""

    diagram: Diagram
    programme: TrajectorySource
    law: LeafSystem | None = None
    switch: ToolModeSwitch | None = None


def MakePumaControllers(
    scenario: PumaScenario, station: PumaStation, *, force_law: ForceLawFactory | None = None
) -> PumaControllers:
    """The controllers of one scenario for `station` (whose plant the sensors read).

    Inputs (position–force control only): plant.contact_results, plant.body_poses,
    plant.body_spatial_velocities. Outputs: puma.desired_state, puma.feedforward_torque,
    tool.force, tool.mode (0 position, 1 force mode), programme.
    """
    builder = DiagramBuilder()
    plan = station.plan
    programme = builder.AddNamedSystem(
        "joint_trajectory", TrajectorySource(plan.trajectory, output_derivative_order=1)
    )
    # The discrete plant's implicit PD aims at the desired state it reads at the start of a
    # step, so the arm would trail the programme by one step (h·φ̇*). The command leads the
    # programme by h to cancel that; the logged tracking error is against the programme.
    lead = plan.trajectory.Clone()
    lead.shiftRight(-scenario.time_step)
    command = builder.AddNamedSystem(
        "joint_command", TrajectorySource(lead, output_derivative_order=1)
    )
    feedforward = builder.AddNamedSystem("arm_feedforward", ConstantVectorSource(np.zeros(6)))
    builder.ExportOutput(command.get_output_port(), "puma.desired_state")
    builder.ExportOutput(feedforward.get_output_port(), "puma.feedforward_torque")
    controllers = PumaControllers(diagram=None, programme=programme)
    if scenario.force_control.enabled:
        _AddForceLoop(builder, scenario, station, controllers, force_law or DefaultForceLaw)
    else:
        hold = builder.AddNamedSystem(
            "tool_preload", ConstantVectorSource(np.array([-scenario.tool.preload]))
        )
        mode = builder.AddNamedSystem("tool_mode", ConstantVectorSource(np.zeros(1)))
        builder.ExportOutput(hold.get_output_port(), "tool.force")
        builder.ExportOutput(mode.get_output_port(), "tool.mode")
    builder.ExportOutput(programme.get_output_port(), "programme")
    controllers.diagram = builder.Build()
    controllers.diagram.set_name("controllers")
    return controllers


def _AddForceLoop(builder, scenario, station, controllers, force_law) -> None:
    """Law (14) on the tool joint behind the switches S, S′ (Fig. 1.16, 1.17)."""
    fc = scenario.force_control
    plant, puma, plan = station.plant, station.puma, station.plan
    mass = puma.tool_body.default_mass()
    sensor = builder.AddNamedSystem(
        "tool_contact_force",
        ToolContactForce(plant, puma.tool_body, surface_normal_function(station.surface)),
    )
    builder.ExportInput(sensor.GetInputPort("contact_results"), "plant.contact_results")
    law = builder.AddNamedSystem("force_control_law", force_law(scenario, mass))
    desired_force = builder.AddNamedSystem(
        "desired_force", ConstantVectorSource(np.array([fc.desired_force]))
    )
    builder.Connect(desired_force.get_output_port(), law.GetInputPort("desired_force"))
    normal_force = builder.AddNamedSystem("normal_force", MatrixGain(np.eye(6)[4:5]))
    builder.Connect(sensor.get_output_port(), normal_force.get_input_port())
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
    builder.ExportInput(tool_velocity.GetInputPort("body_poses"), "plant.body_poses")
    builder.ExportInput(
        tool_velocity.GetInputPort("body_spatial_velocities"), "plant.body_spatial_velocities"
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
    builder.ExportOutput(switch.GetOutputPort("tool_actuation"), "tool.force")
    builder.ExportOutput(switch.GetOutputPort("mode"), "tool.mode")
    controllers.law, controllers.switch = law, switch


__all__ = ["DefaultForceLaw", "ForceLawFactory", "MakePumaControllers", "PumaControllers"]
