"""Chapter 3's station: the SnakeMan arm on its carriage in the tunnel, as a Diagram of its own.

    snake.desired_state [q*, q̇*] (pd only) ──► plant: the implicit PD servo of every drive
                                               (gains from M(q0), clamped at the limits)
    snake.actuation (n + 3) ──────────────────► plant actuation (carriage x, y, ψ1, φ1 … φn)

    outputs: plant.state, snake.state, snake.net_actuation, plant.contact_results,
             scene_graph.query

The plant (SAP, hydroelastic) holds the arm's capsule links on the carriage and the tunnel
walls. For drive.kind = pd the plant realises the servo itself, through its desired-state
input, so the station takes the desired state; for computed_torque it takes torques only.
What decides the motion (the reference, the computed-torque law, the PD command) is wired
around the station (`workbench.diagrams.snake_controllers`), as are the monitors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import Diagram, DiagramBuilder

from workbench.diagrams.snake_plan import PlanSnakePath, SnakePlan
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.snake_model import (
    AddSnake,
    AddTunnelWalls,
    FilterLinkCollisions,
    SnakeContactProperties,
    SnakeModel,
)


@dataclass
class SnakeStation:
    """The station Diagram and handles to what is inside it."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    snake: SnakeModel
    wall_geometries: list
    plan: SnakePlan


def MakeSnakeControlPlant(scenario: SnakeScenario) -> tuple[MultibodyPlant, SnakeModel]:
    """A continuous copy of the arm without geometry: the computed-torque model, and M(q0)
    for the PD gains."""
    plant = MultibodyPlant(0.0)
    snake = AddSnake(
        plant,
        link_lengths=scenario.arm.lengths(),
        link_masses=scenario.arm.masses(),
        link_radius=scenario.arm.link_radius,
        carriage_mass=scenario.arm.carriage_mass,
        contact=None,
    )
    plant.mutable_gravity_field().set_gravity_vector(scenario.gravity_vector)
    plant.Finalize()
    return plant, snake


def SnakePdGains(scenario: SnakeScenario, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k_p, k_d) per drive: ω² and 2ζω times the diagonal of M(q0) of the control model."""
    control, _ = MakeSnakeControlPlant(scenario)
    context = control.CreateDefaultContext()
    control.SetPositions(context, q0)
    inertia = np.diag(control.CalcMassMatrix(context)).copy()
    w, zeta = scenario.drive.natural_frequency, scenario.drive.damping_ratio
    return w**2 * inertia, 2 * zeta * w * inertia


def _contact_properties(scenario: SnakeScenario) -> SnakeContactProperties:
    c = scenario.contact
    return SnakeContactProperties(
        hydroelastic_modulus=c.hydroelastic_modulus, dissipation=c.dissipation, friction=c.friction
    )


def _effort_limits(scenario: SnakeScenario) -> list[float] | None:
    """The PD servo's clamps: carriage force ×2, then a torque per revolute joint."""
    drive = scenario.drive
    if drive.kind != "pd":
        return None
    force = np.inf if drive.force_limit is None else drive.force_limit
    torque = np.inf if drive.torque_limit is None else drive.torque_limit
    return [force, force] + [torque] * (scenario.arm.links + 1)


def MakeSnakeStation(scenario: SnakeScenario) -> SnakeStation:
    """Plans the scenario and builds the station: the arm on its carriage, the walls and (for
    drive.kind = pd) the plant's PD servo, with the ports of the module docstring."""
    plan = PlanSnakePath(scenario)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name("plant")
    plant.mutable_gravity_field().set_gravity_vector(scenario.gravity_vector)
    q0 = plan.q[0]
    contact = _contact_properties(scenario)
    snake = AddSnake(
        plant,
        link_lengths=plan.link_lengths,
        link_masses=scenario.arm.masses(),
        link_radius=scenario.arm.link_radius,
        carriage_mass=scenario.arm.carriage_mass,
        contact=contact,
        effort_limits=_effort_limits(scenario),
    )
    walls = AddTunnelWalls(
        plant,
        plan.walls,
        thickness=scenario.tunnel.wall_thickness,
        height=scenario.tunnel.wall_height,
        contact=contact,
    )
    if scenario.drive.kind == "pd":
        kp, kd = SnakePdGains(scenario, q0)
        for actuator, p, d in zip(snake.actuators, kp, kd):
            actuator.set_controller_gains(PdControllerGains(p=p, d=d))
    plant.Finalize()
    FilterLinkCollisions(plant, scene_graph, snake)
    plant.SetDefaultPositions(snake.model_instance, q0)

    instance = snake.model_instance
    if scenario.drive.kind == "pd":
        builder.ExportInput(plant.get_desired_state_input_port(instance), "snake.desired_state")
    builder.ExportInput(plant.get_actuation_input_port(instance), "snake.actuation")
    for port, name in [
        (plant.get_state_output_port(), "plant.state"),
        (plant.get_state_output_port(instance), "snake.state"),
        (plant.get_net_actuation_output_port(instance), "snake.net_actuation"),
        (plant.get_contact_results_output_port(), "plant.contact_results"),
        (scene_graph.get_query_output_port(), "scene_graph.query"),
    ]:
        builder.ExportOutput(port, name)
    diagram = builder.Build()
    diagram.set_name("snake_station")
    return SnakeStation(diagram, plant, scene_graph, snake, walls, plan)


__all__ = ["MakeSnakeControlPlant", "MakeSnakeStation", "SnakePdGains", "SnakeStation"]
