"""Chapter 1's monitors, a Diagram that only reads the station and the controllers: the drive
blocks of Fig. 1.10, the tool's contact force, and the loggers of a run.

    plant.state, puma.desired_state ──► PdRegulator ──u──► DcMotor ──► drive_torque (M of (8))
    plant.contact_results ──► ToolContactForce ──► tool.contact_force [F, |F|, F_n, |F_t|]
    loggers (every log_period): puma.state, programme, drive_torque, tool.contact_force,
                                tool.force, tool.mode

The PdRegulator → DcMotor chain mirrors the Simulink blocks and reports the torque M they
would command, which equals what the station's implicit PD applies
(tests/test_drive_systems.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, PassThrough, VectorLogSink

from workbench.diagrams.puma_scenario import PumaScenario
from workbench.diagrams.puma_station import PumaStation
from workbench.planning.surface_paths import surface_normal_function
from workbench.systems.drive import AddDriveMonitor
from workbench.systems.tool_contact_force import ToolContactForce

INPUTS = {
    "plant.state": None,
    "puma.state": None,
    "puma.desired_state": 12,
    "programme": 12,
    "tool.force": 1,
    "tool.mode": 1,
}
"""The monitors' vector inputs (None: the size of the station's port)."""

DRIVE_HOLD = "drive.desired_state_hold"
"""The drive monitor's zero-order hold of the programme (`AddDriveMonitor` names it so)."""


@dataclass
class PumaMonitors:
    diagram: Diagram
    loggers: dict[str, VectorLogSink]


def MakePumaMonitors(scenario: PumaScenario, station: PumaStation) -> PumaMonitors:
    """The monitors of one scenario: inputs as in `INPUTS` plus plant.contact_results;
    outputs drive_torque and tool.contact_force."""
    builder = DiagramBuilder()
    plant, puma = station.plant, station.puma
    sizes = {
        "plant.state": plant.num_multibody_states(),
        "puma.state": plant.num_multibody_states(puma.model_instance),
    }
    inputs = {}
    for name, size in INPUTS.items():
        inputs[name] = builder.AddNamedSystem(name, PassThrough(size or sizes[name]))
        builder.ExportInput(inputs[name].get_input_port(), name)
    monitor = AddDriveMonitor(
        builder,
        plant,
        station.arm_actuators,
        inputs["puma.desired_state"].get_output_port(),
        scenario.drive,
        state=inputs["plant.state"].get_output_port(),
    )
    sensor = builder.AddNamedSystem(
        "tool_contact_force",
        ToolContactForce(plant, puma.tool_body, surface_normal_function(station.surface)),
    )
    builder.ExportInput(sensor.GetInputPort("contact_results"), "plant.contact_results")

    logged = {
        "state": inputs["puma.state"].get_output_port(),
        "desired": inputs["programme"].get_output_port(),
        "torque": monitor.torque,
        "contact": sensor.get_output_port(),
        "tool_force": inputs["tool.force"].get_output_port(),
        "mode": inputs["tool.mode"].get_output_port(),
    }
    loggers = {}
    for name, port in logged.items():
        loggers[name] = LogVectorOutput(port, builder, scenario.log_period)
        loggers[name].set_name(f"log.{name}")
    builder.ExportOutput(monitor.torque, "drive_torque")
    builder.ExportOutput(sensor.get_output_port(), "tool.contact_force")
    diagram = builder.Build()
    diagram.set_name("monitors")
    return PumaMonitors(diagram, loggers)


__all__ = ["DRIVE_HOLD", "MakePumaMonitors", "PumaMonitors"]
