"""Chapter 1's station: the PUMA 560 with its drives on compliant tissue, as a Diagram of its own.

    puma.desired_state [φ*, φ̇*] (12) ──► plant: joints 1–6 under the implicit PD + back-EMF
                                          damping = drive law (8)
    puma.feedforward_torque (6) ─┐
    tool.force (1) ──────────────┴──► plant actuation (joints 1–6, prismatic tool joint)
    breathing (optional, inside): Sine ──► PD on the tissue body's prismatic joint

    outputs: plant.state, puma.state, plant.contact_results, plant.body_poses,
             plant.body_spatial_velocities, scene_graph.query

The plant realises the drive + PD law implicitly (SAP), because the text's gains make the
wrist loops far too stiff for an explicit controller at a 1 ms step (numerical note to (8)).
The tool joint is not locked in position mode: Drake 1.51's SAP crashes (segfault) once a body
on a locked joint touches anything, so the tool rests on its joint limit instead. Everything
that decides what the arm and the tool do (the programme, law (14) and its switch) is wired
around the station (`workbench.diagrams.puma_controllers`), as are the monitors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, Multiplexer, Sine

from workbench.contact.tissue import AddTissue, AddToolSphereContact
from workbench.diagrams.puma_scenario import PumaScenario
from workbench.drake_configs import pose_of
from workbench.planning.surface_paths import (
    PlanSurfacePath,
    SurfacePathPlan,
    ToolGeometry,
    make_surface,
    surface_normal_function,
)
from workbench.puma_model import TOOL_CYLINDER_LENGTH, TOOL_SPHERE_RADIUS, AddPuma, PumaModel
from workbench.reuse import ReprCache
from workbench.systems.drive import ApplyDrivePdGains

TOOL = ToolGeometry(sphere_center_offset=TOOL_CYLINDER_LENGTH, sphere_radius=TOOL_SPHERE_RADIUS)
BREATHING_BODY_MASS = 5.0  # [kg] the moving tissue block; its PD makes the motion stiff
BREATHING_STIFFNESS = 1.0e8  # [N/m] implicit: a 20 N contact moves it 0.2 µm off its law


@dataclass
class PumaStation:
    """The station Diagram and handles to what is inside it."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    puma: PumaModel
    arm_actuators: list
    surface: object
    plan: SurfacePathPlan
    tissue_body: object = None
    """The body carrying the tissue when it breathes, else None (the world)."""


def PlanPumaPath(scenario: PumaScenario) -> SurfacePathPlan:
    """The scenario's planned path alone (validates; raises naming an unreachable knot)."""
    return _Plan(scenario)[2]


def _Plan(scenario: PumaScenario):
    scenario.validate()
    surface = make_surface(scenario.path.surface)
    X_WB = pose_of("robot_base", scenario.robot_base)
    # Under force control the programme leaves the tool `standoff` of travel to retract.
    standoff = scenario.tool.standoff if scenario.force_control.enabled else 0.0
    tool = ToolGeometry(TOOL.sphere_center_offset + standoff, TOOL.sphere_radius)
    return surface, X_WB, _PLANS(surface, scenario.path, tool, X_WB.GetAsMatrix4())


#: Plans by what they are made from: a sweep over gains, contact or breathing plans once a
#: worker (`workbench.reuse`).
_PLANS = ReprCache(PlanSurfacePath)


def MakePumaStation(scenario: PumaScenario) -> PumaStation:
    """Plans the scenario's path and builds the station: the PUMA with its drives, the tool
    joint and the (optionally breathing) tissue, with the ports of the module docstring."""
    surface, X_WB, plan = _Plan(scenario)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -scenario.gravity])
    puma = AddPuma(plant, X_WB=X_WB)
    breathing = (
        _AddBreathingBody(plant, plan, surface) if scenario.breathing.amplitude > 0 else None
    )
    tissue_body = breathing.child_body() if breathing is not None else None
    AddTissue(plant, surface, scenario.contact, body=tissue_body, near=plan.p_WTip)
    AddToolSphereContact(
        plant,
        puma.tool_body,
        puma.tool_sphere_center_frame.GetFixedPoseInBodyFrame(),
        TOOL_SPHERE_RADIUS,
        scenario.contact,
    )
    arm_actuators = list(puma.arm_actuators)
    ApplyDrivePdGains(plant, arm_actuators, scenario.drive)
    # The tool travels from its retracted stop d = 0 (position mode rests there).
    puma.tool_joint.set_position_limits([0.0], [scenario.tool.stroke])
    plant.Finalize()
    plant.SetDefaultPositions(puma.model_instance, np.append(plan.q[0], 0.0))

    # The plant's desired state is ordered by actuator: [φ1..φ6, d7, φ̇1..φ̇6, ḋ7]; the tool
    # actuator has no PD (its entries are ignored).
    S = np.zeros((14, 12))
    S[0:6, 0:6] = np.eye(6)
    S[7:13, 6:12] = np.eye(6)
    desired = builder.AddNamedSystem("desired_state", MatrixGain(S))
    builder.Connect(
        desired.get_output_port(), plant.get_desired_state_input_port(puma.model_instance)
    )
    actuation = builder.AddNamedSystem("actuation", Multiplexer([6, 1]))
    builder.Connect(
        actuation.get_output_port(), plant.get_actuation_input_port(puma.model_instance)
    )
    if breathing is not None:
        _ConnectBreathing(builder, scenario, plant, breathing)

    builder.ExportInput(desired.get_input_port(), "puma.desired_state")
    builder.ExportInput(actuation.get_input_port(0), "puma.feedforward_torque")
    builder.ExportInput(actuation.get_input_port(1), "tool.force")
    for port, name in [
        (plant.get_state_output_port(), "plant.state"),
        (plant.get_state_output_port(puma.model_instance), "puma.state"),
        (plant.get_contact_results_output_port(), "plant.contact_results"),
        (plant.get_body_poses_output_port(), "plant.body_poses"),
        (plant.get_body_spatial_velocities_output_port(), "plant.body_spatial_velocities"),
        (scene_graph.get_query_output_port(), "scene_graph.query"),
    ]:
        builder.ExportOutput(port, name)
    diagram = builder.Build()
    diagram.set_name("puma_station")
    return PumaStation(diagram, plant, scene_graph, puma, arm_actuators, surface, plan, tissue_body)


def _AddBreathingBody(plant, plan, surface):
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


def _ConnectBreathing(builder, scenario, plant, joint) -> None:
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


__all__ = ["TOOL", "MakePumaStation", "PlanPumaPath", "PumaStation"]
