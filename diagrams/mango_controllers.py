"""Chapter 2's controllers, a Diagram wired around the station: the programmes the cooperative
planner (28)–(30) and the IK (23), (25), (26) fix for every robot.

    joint programme θ*(t) ──► programme [θ*, θ̇*] (8N)                (for the monitors)
        └─ one step ahead ──► mango.desired_state                     (the station's SAP PD)
    drive.kind = pneumatic: stroke programme q*(t) (21)–(22) ──► drive.stroke_reference [q*, q̇*]

The station's implicit PD aims at the desired state it reads at the start of a step, so the
servo would trail the programme by one step (h·θ̇*); the command leads the programme by h to
cancel that (as in chapter 1). The logged tracking errors are against the programme itself.
The stroke controllers themselves sit in the station's pneumatic drive (one system with the
cylinders, `PneumaticDrive`): this Diagram holds what decides where the robots go.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource

from workbench.diagrams.mango_scenario import MangoScenario
from workbench.diagrams.mango_station import MangoStation, joint_programme, stroke_programme


@dataclass
class MangoControllers:
    """The controllers' Diagram and handles to its parts (None where the drive has none)."""

    diagram: Diagram
    programme: TrajectorySource
    """[θ*, θ̇*] of every robot (4 + 4 per robot)."""
    command: TrajectorySource
    """The same, one step ahead: what the SAP PD is fed."""
    stroke_programme: TrajectorySource | None = None
    """[q*, q̇*] of the 2N cylinders (drive.kind = pneumatic)."""


def MakeMangoControllers(scenario: MangoScenario, station: MangoStation) -> MangoControllers:
    """The controllers of one scenario for `station` (whose plan they play).

    No inputs. Outputs: mango.desired_state, programme, and drive.stroke_reference when the
    station has a pneumatic drive.
    """
    builder = DiagramBuilder()
    carry = station.carry
    programme_trajectory = joint_programme(carry)
    programme = builder.AddNamedSystem(
        "joint_programme", TrajectorySource(programme_trajectory, output_derivative_order=1)
    )
    lead = programme_trajectory.Clone()
    lead.shiftRight(-scenario.time_step)
    command = builder.AddNamedSystem(
        "joint_command", TrajectorySource(lead, output_derivative_order=1)
    )
    builder.ExportOutput(command.get_output_port(), "mango.desired_state")
    builder.ExportOutput(programme.get_output_port(), "programme")
    controllers = MangoControllers(diagram=None, programme=programme, command=command)
    if station.pneumatic:
        strokes = builder.AddNamedSystem(
            "stroke_programme",
            TrajectorySource(stroke_programme(carry), output_derivative_order=1),
        )
        builder.ExportOutput(strokes.get_output_port(), "drive.stroke_reference")
        controllers.stroke_programme = strokes
    controllers.diagram = builder.Build()
    controllers.diagram.set_name("controllers")
    return controllers


__all__ = ["MakeMangoControllers", "MangoControllers"]
