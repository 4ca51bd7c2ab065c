"""The pneumatic drive built of the three systems the merged `PneumaticDrive` replaces, for the
tests that hold it to them (tests/test_pneumatic_drive.py).

    plant state ──► [θ1, θ2; θ̇1, θ̇2] ──► CylinderLinkage ──q, q̇──► PneumaticCylinder ──F──┐
    drive.stroke_reference ──► StrokeController ──u──┘   ◄──q, q̇, chamber pressures      │
    τ = F·dq/dθ (joints 1–2) + u0 (rod weight) ──► plant actuation ◄──────────────────────┘

A `workbench.diagrams.mango_station.DriveBuilder`: pass it as `drive_builder` to
`MakeMangoCarryDiagram` (or `MakeMangoStation`). Slower, the same trajectories.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import Adder, ConstantVectorSource, MatrixGain, Multiplexer

from workbench.diagrams.mango_station import DRIVE_SIGNALS, DriveHandles
from workbench.errors import bad_value
from workbench.systems.linkage import CylinderLinkage, mango_mounts
from workbench.systems.pneumatic_cylinder import PneumaticCylinder
from workbench.systems.stroke_controller import StrokeController


def _check_timing(scenario) -> None:
    """The separate systems sample the controller at every plant step and hold the strokes
    over the substeps: PneumaticDrive's timing only for one substep and T_c = h."""
    drive = scenario.drive
    if drive.substeps != 1:
        raise bad_value(
            "drive.substeps",
            drive.substeps,
            "1 for the composed drive (the merged PneumaticDrive takes any)",
        )
    if abs(drive.control_period - scenario.time_step) > 1e-12:
        raise bad_value(
            "drive.control_period",
            drive.control_period,
            f"= time_step = {scenario.time_step} for the composed drive (the "
            "merged PneumaticDrive takes any whole multiple of its flow step)",
        )


def AddComposedPneumaticDrive(builder, scenario, plant, scene, u0) -> DriveHandles:
    """Adds CylinderLinkage, StrokeController and PneumaticCylinder for the 2N joints θ1, θ2
    and wires them between the plant's state and its actuation (module docstring)."""
    _check_timing(scenario)
    drive, n = scenario.drive, len(scene.robots)
    # [θ1, θ2 of every robot; their rates] out of the plant's full state [q; v].
    nq = plant.num_positions()
    S = np.zeros((4 * n, nq + plant.num_velocities()))
    for i, robot in enumerate(scene.robots):
        for j in range(2):
            S[2 * i + j, robot.joints[j].position_start()] = 1.0
            S[2 * n + 2 * i + j, nq + robot.joints[j].velocity_start()] = 1.0
    joint_state = builder.AddNamedSystem("driven_joint_state", MatrixGain(S))
    linkage = builder.AddNamedSystem("linkage", CylinderLinkage(mango_mounts(n)))
    cylinders = builder.AddNamedSystem(
        "cylinders",
        PneumaticCylinder(drive.pneumatic, 2 * n, time_step=scenario.time_step),
    )
    controller = builder.AddNamedSystem(
        "stroke_controller",
        StrokeController(drive.stroke_gains, drive.pneumatic, 2 * n, time_step=scenario.time_step),
    )
    estimated = builder.AddNamedSystem("stroke_state", Multiplexer([2 * n, 2 * n]))
    # τ (2N, joints 1–2) into the plant's actuation vector (3N, by actuator input_start).
    T = np.zeros((plant.num_actuators(), 2 * n))
    for i, robot in enumerate(scene.robots):
        for j in range(2):
            T[robot.actuators[j].input_start(), 2 * i + j] = 1.0
    torque = builder.AddNamedSystem("joint_torque", MatrixGain(T))
    feedforward = builder.AddNamedSystem("z_feedforward", ConstantVectorSource(u0))
    actuation = builder.AddNamedSystem("actuation", Adder(2, plant.num_actuators()))

    connections = [
        (plant.get_state_output_port(), joint_state.get_input_port()),
        (joint_state.get_output_port(), linkage.GetInputPort("joint_state")),
        (linkage.GetOutputPort("stroke"), cylinders.GetInputPort("stroke")),
        (linkage.GetOutputPort("stroke_velocity"), cylinders.GetInputPort("stroke_velocity")),
        (cylinders.GetOutputPort("force"), linkage.GetInputPort("cylinder_force")),
        (linkage.GetOutputPort("stroke"), estimated.get_input_port(0)),
        (linkage.GetOutputPort("stroke_velocity"), estimated.get_input_port(1)),
        (estimated.get_output_port(), controller.GetInputPort("estimated_state")),
        (
            cylinders.GetOutputPort("chamber_pressures"),
            controller.GetInputPort("chamber_pressures"),
        ),
        (controller.GetOutputPort("valve_command"), cylinders.GetInputPort("valve_command")),
        (linkage.GetOutputPort("joint_torque"), torque.get_input_port()),
        (torque.get_output_port(), actuation.get_input_port(0)),
        (feedforward.get_output_port(), actuation.get_input_port(1)),
        (actuation.get_output_port(), plant.get_actuation_input_port()),
    ]
    for source, sink in connections:
        builder.Connect(source, sink)

    outputs = {
        name: (controller if name == "valve_command" else cylinders).GetOutputPort(name)
        for name in DRIVE_SIGNALS
    }
    c = 2 * n
    signals = builder.AddNamedSystem("drive_signals", Multiplexer([2 * c, c, 2 * c, c]))
    for k, name in enumerate(DRIVE_SIGNALS):
        builder.Connect(outputs[name], signals.get_input_port(k))
    return DriveHandles(
        stroke_reference=controller.GetInputPort("desired_state"),
        signals=signals.get_output_port(),
        outputs=outputs,
        chambers=cylinders,
        params=drive.pneumatic,
    )
