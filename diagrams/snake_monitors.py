"""Chapter 3's monitors, a Diagram that only reads the station and the controllers: the
link–wall clearance, the contact force, and the loggers of a run.

    scene_graph.query ──► ClearanceMonitor ──► snake.clearance (least link–wall distance)
    plant.contact_results ──► ContactForceMonitor ──► snake.contact_force,
                                                      snake.max_contact_force (every step)
    loggers (every log_period): snake.state, reference.state, reference.acceleration,
                                snake.net_actuation, clearance, contact force, its maximum
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, PassThrough, VectorLogSink

from workbench.clearance import ClearanceMonitor, ContactForceMonitor
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.diagrams.snake_station import SnakeStation

INPUTS = ("snake.state", "reference.state", "reference.acceleration", "snake.net_actuation")
"""The monitors' vector inputs (besides the abstract scene_graph.query, plant.contact_results)."""


@dataclass
class SnakeMonitors:
    diagram: Diagram
    clearance: ClearanceMonitor
    contact: ContactForceMonitor
    loggers: dict[str, VectorLogSink]


def MakeSnakeMonitors(scenario: SnakeScenario, station: SnakeStation) -> SnakeMonitors:
    """The monitors of one scenario: inputs as in `INPUTS` plus scene_graph.query and
    plant.contact_results; outputs snake.clearance, snake.contact_force,
    snake.max_contact_force."""
    builder = DiagramBuilder()
    nq = station.plan.q.shape[1]
    sizes = {
        "snake.state": station.plant.num_multibody_states(station.snake.model_instance),
        "reference.state": 2 * nq,
        "reference.acceleration": nq,
        "snake.net_actuation": nq,
    }
    inputs = {}
    for name in INPUTS:
        inputs[name] = builder.AddNamedSystem(name, PassThrough(sizes[name]))
        builder.ExportInput(inputs[name].get_input_port(), name)
    clearance = builder.AddNamedSystem(
        "clearance_monitor",
        ClearanceMonitor(
            station.snake.link_geometries, station.wall_geometries, station.plan.tunnel_width
        ),
    )
    builder.ExportInput(clearance.get_query_object_input_port(), "scene_graph.query")
    contact = builder.AddNamedSystem("contact_monitor", ContactForceMonitor(scenario.time_step))
    builder.ExportInput(contact.get_contact_results_input_port(), "plant.contact_results")

    logged = {
        "state": inputs["snake.state"].get_output_port(),
        "desired": inputs["reference.state"].get_output_port(),
        "desired_acceleration": inputs["reference.acceleration"].get_output_port(),
        "torque": inputs["snake.net_actuation"].get_output_port(),
        "clearance": clearance.clearance,
        "contact_force": contact.contact_force,
        "max_contact_force": contact.max_contact_force,
    }
    loggers = {}
    for name, port in logged.items():
        loggers[name] = LogVectorOutput(port, builder, scenario.log_period)
        loggers[name].set_name(f"log.{name}")
    builder.ExportOutput(clearance.clearance, "snake.clearance")
    builder.ExportOutput(contact.contact_force, "snake.contact_force")
    builder.ExportOutput(contact.max_contact_force, "snake.max_contact_force")
    diagram = builder.Build()
    diagram.set_name("monitors")
    return SnakeMonitors(diagram, clearance, contact, loggers)


__all__ = ["INPUTS", "MakeSnakeMonitors", "SnakeMonitors"]
