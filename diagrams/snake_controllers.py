"""Chapter 3's controllers, a Diagram wired around the station: the planner-fed reference and
the drive law of drive.kind.

    reference (plan, cubic Hermite of [q*, q̇*]) ──► reference_split ──► reference.state [q*, q̇*]
                                                                    └─► reference.acceleration q̈*
    computed_torque: snake.state, q*, q̇*, q̈* ──► InverseDynamicsController (control plant)
                     ──► snake.actuation
    pd:              [q*, q̇*] one step ahead ──► snake.desired_state (the station's PD servo)
                     zero ──► snake.actuation

The reference outputs are for the monitors (the logged desired state and acceleration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, TrajectorySource

from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.diagrams.snake_station import MakeSnakeControlPlant, SnakeStation


@dataclass
class SnakeControllers:
    """The controllers' Diagram and handles to its parts."""

    diagram: Diagram
    control_plant: MultibodyPlant
    """A continuous copy of the arm without geometry: the computed-torque model."""
    reference: TrajectorySource
    """[q*, q̇*, q̇*′, q̈*′] (the spline and its derivative)."""
    reference_split: Demultiplexer
    """Outputs 0: x* = [q*, q̇*], 2: q̈*."""
    controller: InverseDynamicsController | None = None
    """The computed-torque law (drive.kind = computed_torque), else None."""


def MakeSnakeControllers(scenario: SnakeScenario, station: SnakeStation) -> SnakeControllers:
    """The controllers of one scenario for `station` (whose plan they follow).

    Inputs (computed_torque only): snake.state. Outputs: snake.actuation, snake.desired_state
    (pd only), reference.state, reference.acceleration.
    """
    builder = DiagramBuilder()
    control, _ = MakeSnakeControlPlant(scenario)
    nq = station.plan.q.shape[1]
    trajectory = station.plan.trajectory()
    reference = builder.AddNamedSystem(
        "reference", TrajectorySource(trajectory, output_derivative_order=1)
    )
    split = builder.AddNamedSystem("reference_split", Demultiplexer([2 * nq, nq, nq]))
    builder.Connect(reference.get_output_port(), split.get_input_port())
    controllers = SnakeControllers(None, control, reference, split)
    drive = scenario.drive
    if drive.kind == "computed_torque":
        w, zeta = drive.natural_frequency, drive.damping_ratio
        controller = builder.AddNamedSystem(
            "computed_torque",
            InverseDynamicsController(
                control, np.full(nq, w**2), np.zeros(nq), np.full(nq, 2 * zeta * w), True
            ),
        )
        builder.ExportInput(controller.get_input_port_estimated_state(), "snake.state")
        builder.Connect(split.get_output_port(0), controller.get_input_port_desired_state())
        builder.Connect(split.get_output_port(2), controller.get_input_port_desired_acceleration())
        builder.ExportOutput(controller.get_output_port_control(), "snake.actuation")
        controllers.controller = controller
    else:
        # The discrete plant's PD aims at the desired state read at the start of a step, so the
        # arm would trail by one step; the command leads the reference by h (as in chapter 1).
        lead = trajectory.Clone()
        lead.shiftRight(-scenario.time_step)
        command = builder.AddNamedSystem("pd_command", TrajectorySource(lead))
        feedforward = builder.AddNamedSystem("feedforward", ConstantVectorSource(np.zeros(nq)))
        builder.ExportOutput(command.get_output_port(), "snake.desired_state")
        builder.ExportOutput(feedforward.get_output_port(), "snake.actuation")
    builder.ExportOutput(split.get_output_port(0), "reference.state")
    builder.ExportOutput(split.get_output_port(2), "reference.acceleration")
    controllers.diagram = builder.Build()
    controllers.diagram.set_name("controllers")
    return controllers


__all__ = ["MakeSnakeControllers", "SnakeControllers"]
