"""Chapter 2's monitors, a Diagram that only reads the station: the grasp-force sensor and the
loggers of a run.

    plant.reaction_forces, plant.body_poses ──► GraspForces ──► grasp.forces (f_i in {S})
    loggers (every log_period, on the plant steps' own grid): plant.state, grasp.forces,
                                                              drive.signals (pneumatic)

Each input feeds one system, so the inputs are exported straight to it (no PassThrough).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from workbench.diagrams.mango_scenario import MangoScenario
from workbench.diagrams.mango_station import MangoStation
from workbench.grasp import GraspForces


@dataclass
class MangoMonitors:
    diagram: Diagram
    grasp_sensor: GraspForces
    loggers: dict[str, VectorLogSink]


def MakeMangoMonitors(scenario: MangoScenario, station: MangoStation) -> MangoMonitors:
    """The monitors of one scenario: inputs plant.reaction_forces, plant.body_poses,
    plant.state and (pneumatic) drive.signals; output grasp.forces."""
    builder = DiagramBuilder()
    sensor = builder.AddNamedSystem("grasp_forces", GraspForces(station.scene.grasps))
    builder.ExportInput(sensor.GetInputPort("reaction_forces"), "plant.reaction_forces")
    builder.ExportInput(sensor.GetInputPort("body_poses"), "plant.body_poses")

    period = scenario.steps_per_log * scenario.time_step  # on the steps' own grid

    def logged_input(name: str) -> VectorLogSink:
        """A logger of the station's output `name`, as the monitors' input of that name."""
        logger = builder.AddSystem(
            VectorLogSink(station.diagram.GetOutputPort(name).size(), period)
        )
        builder.ExportInput(logger.get_input_port(), name)
        return logger

    loggers = {
        "state": logged_input("plant.state"),
        "grasp": LogVectorOutput(sensor.get_output_port(), builder, period),
    }
    if station.pneumatic:
        loggers["drive"] = logged_input("drive.signals")
    for name, logger in loggers.items():
        logger.set_name(f"log.{name}")
    builder.ExportOutput(sensor.get_output_port(), "grasp.forces")
    diagram = builder.Build()
    diagram.set_name("monitors")
    return MangoMonitors(diagram, sensor, loggers)


__all__ = ["MakeMangoMonitors", "MangoMonitors"]
