"""Chapter 2's station: N ManGo robots, the box on its table and the drives, as a Diagram of
its own (2.2–2.3), and the planning that fixes its layout and its starting pose.

    mango.desired_state [θ*, θ̇*] (8N) ──► mango{i}.desired_state [θ1, θ2, d3, θ̇1, θ̇2, ḋ3]
        ──► plant: the implicit PD (SAP) on d3 under both drive kinds, and on θ1, θ2 under
            drive.kind = ideal (a drive with no dynamics); θ4 passive
    drive.kind = ideal:      rod weight on d3 (constant) ──► plant actuation
    drive.kind = pneumatic:  drive.stroke_reference [q*, q̇*] (4N) ──► PneumaticDrive
                             plant.state ──θ, θ̇──► PneumaticDrive ──τ + rod weight──► plant
        (one system: linkage q(θ) (21)–(22), StrokeController ──u──► PneumaticCylinder ──F──►
        τ = F·dq/dθ; a `drive_builder` puts another drive in its place, tests/composed_drive.py)

    outputs: plant.state, mango{i}.state, box.pose_state, plant.reaction_forces,
             plant.body_poses, plant.contact_results, scene_graph.query,
             drive.signals (pneumatic: `DRIVE_SIGNALS` side by side)

The plant is discrete (SAP): the grasps are ball constraints (`workbench.grasp`), the box is
rigid-hydroelastic on the compliant half-space table (`workbench.mango_model`); its output
ports are unsampled (`mango_plant_config`), so the drive's update reads the state the plant's
step starts from. What the robots are told to do (the programmes) is wired around the station
(`workbench.diagrams.mango_controllers`), as are the sensor and the loggers (`mango_monitors`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain
from pydrake.trajectories import PiecewisePolynomial

from workbench.diagrams.mango_scenario import MangoScenario
from workbench.drake_configs import planar_pose_of
from workbench.errors import WorkbenchInputError, bad_value
from workbench.grasp import AddMangoCarryScene, MangoCarryScene
from workbench.mango_model import BOX_SIZE
from workbench.planning.cooperative import (
    BodyPath,
    CooperativePlan,
    appendix1_bases,
    appendix1_grasps,
    plan_cooperative_carry,
)
from workbench.pneumatic_params import PneumaticDriveParams
from workbench.systems.linkage import mango_mounts
from workbench.systems.pneumatic_cylinder import balanced_pressures
from workbench.systems.pneumatic_drive import PneumaticDrive
from workbench.systems.stroke_controller import check_stroke_reference

PLAN_PERIOD = 0.01
"""[s] Knot spacing of the planned references (cubic Hermite through exact (θ, θ̇) samples)."""

DRIVE_SIGNALS = ("chamber_pressures", "supply_mass_flow", "cumulative_air_mass", "valve_command")
"""The pneumatic drive's logged outputs, in the order of its ``signals`` port."""


def robot_name(i: int) -> str:
    return f"mango{i + 1}"


# ---------------------------------------------------------------------------- planning


@dataclass(frozen=True)
class MangoCarryPlan:
    """The scenario's body path, layout and the planner's references."""

    body_path: BodyPath
    bases: tuple[RigidTransform, ...]
    grasps: tuple[np.ndarray, ...]
    plan: CooperativePlan

    @property
    def num_robots(self) -> int:
        return len(self.bases)


def _body_path(scenario: MangoScenario) -> BodyPath:
    path = scenario.path
    R = RotationMatrix.MakeZRotation(scenario.yaw_rad())
    z = BOX_SIZE[2] / 2 + path.lift
    p0 = np.array([path.start[0], path.start[1], z])
    p1 = p0 + np.array([path.travel[0], path.travel[1], 0.0])
    return BodyPath(RigidTransform(R, p0), RigidTransform(R, p1), path.duration, path.start_time)


def _layout(scenario: MangoScenario, body_path: BodyPath):
    if not scenario.robots:
        return appendix1_bases(body_path), appendix1_grasps()
    bases = [planar_pose_of(f"robots[{i}].base", r.base) for i, r in enumerate(scenario.robots)]
    return bases, [np.asarray(r.grasp, dtype=float) for r in scenario.robots]


def PlanMangoCarry(scenario: MangoScenario) -> MangoCarryPlan:
    """Validates the scenario and plans every robot's references over the whole run.

    Raises:
        WorkbenchInputError: a bad field; grasp points the robots cannot reach together; the
            body path taking a grasp point out of a robot's workspace (the planner names the
            robot, the time and the point); a stroke reference outside the cylinder's stroke.
    """
    scenario.validate()
    body_path = _body_path(scenario)
    bases, grasps = _layout(scenario, body_path)
    times = np.arange(0.0, scenario.sim_duration + PLAN_PERIOD / 2, PLAN_PERIOD)
    if times[-1] < scenario.sim_duration:
        times = np.append(times, scenario.sim_duration)
    elbows = [r.elbow for r in scenario.robots] or None
    plan = plan_cooperative_carry(body_path, grasps, bases, times, elbows=elbows)
    stroke = scenario.drive.pneumatic.cylinder.stroke
    try:
        check_stroke_reference(plan.strokes.reshape(-1, 2), [(0.0, stroke)] * 2)
    except WorkbenchInputError:
        bad = (plan.strokes < 0.0) | (plan.strokes > stroke)
        i, k, j = np.unravel_index(int(np.argmax(bad)), bad.shape)
        raise WorkbenchInputError(
            f"stroke reference q{j + 1} of robot {plan.robot_names[i]} at t = {times[k]:.4g} s "
            f"= {plan.strokes[i, k, j] * 1e3:.4g} mm: outside drive.pneumatic.cylinder.stroke "
            f"[0, {stroke * 1e3:g}] mm"
        ) from None
    return MangoCarryPlan(body_path, tuple(bases), tuple(grasps), plan)


def joint_programme(carry: MangoCarryPlan) -> PiecewisePolynomial:
    """θ of robots 0..N−1 (4 rows each) as one cubic Hermite trajectory through (θ, θ̇)."""
    plan = carry.plan
    theta = np.concatenate(list(plan.theta), axis=1).T  # (4N, T)
    theta_dot = np.concatenate(list(plan.theta_dot), axis=1).T
    return PiecewisePolynomial.CubicHermite(plan.times, theta, theta_dot)


def stroke_programme(carry: MangoCarryPlan) -> PiecewisePolynomial:
    """q1, q2 of robots 0..N−1 (2 rows each) as one cubic Hermite trajectory through (q, q̇)."""
    plan = carry.plan
    q = np.concatenate(list(plan.strokes), axis=1).T  # (2N, T): q1, q2 of robot 0, ...
    q_dot = np.concatenate(list(plan.stroke_rates), axis=1).T
    return PiecewisePolynomial.CubicHermite(plan.times, q, q_dot)


# ---------------------------------------------------------------------------- station


@dataclass
class DriveHandles:
    """A pneumatic drive as its builder added it to the station's builder."""

    stroke_reference: InputPort
    """[q*, q̇*] of the 2N cylinders (exported as ``drive.stroke_reference``)."""
    signals: OutputPort
    """The four `DRIVE_SIGNALS` side by side, sizes 2c, c, 2c, c for the c = 2N cylinders
    (exported as ``drive.signals``, which the monitors log)."""
    outputs: dict[str, OutputPort]
    """Each of `DRIVE_SIGNALS` by name."""
    chambers: object
    """The system whose `SetChamberPressures(context, p_cap, p_rod, stroke)` pre-charges them."""
    params: PneumaticDriveParams
    system: PneumaticDrive | None = None
    """The merged drive (None for a drive built of other systems)."""


DriveBuilder = Callable[
    [DiagramBuilder, MangoScenario, MultibodyPlant, MangoCarryScene, np.ndarray], DriveHandles
]
"""(builder, scenario, finalised plant, scene, u0) → the handles of a pneumatic drive it added
and wired: plant state → drive → the plant's whole actuation input, plus the constant
actuation u0 (the rod weight on d3)."""


@dataclass
class MangoStation:
    """The station Diagram and handles to what is inside it."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    scene: MangoCarryScene
    carry: MangoCarryPlan
    drive: DriveHandles | None = None
    """The pneumatic drive (None under drive.kind = ideal)."""

    @property
    def pneumatic(self) -> bool:
        return self.drive is not None

    def drive_output(self, name: str) -> OutputPort:
        """The pneumatic drive's output port `name` (one of `DRIVE_SIGNALS`)."""
        return self.drive.outputs[name]

    def initialize(self, root_context: Context) -> None:
        """Pre-charges the chambers to zero piston force at the starting strokes (no-op for
        the ideal drive); positions and the box pose are the plant's defaults already."""
        if self.drive is None:
            return
        q0 = self.carry.plan.strokes[:, 0, :].reshape(-1)
        p1, p2 = balanced_pressures(self.drive.params)
        self.drive.chambers.SetChamberPressures(root_context, p1, p2, np.clip(q0, 0.0, None))


def MakeMangoStation(
    scenario: MangoScenario, *, drive_builder: DriveBuilder | None = None
) -> MangoStation:
    """Plans the scenario and builds the station: the plant (robots, box, table, grasps) and
    the drives, with the ports of the module docstring.

    `drive_builder`: the pneumatic drive in place of the merged `PneumaticDrive`
    (`AddPneumaticDrive`), under drive.kind = pneumatic only."""
    carry = PlanMangoCarry(scenario)
    plan, drive = carry.plan, scenario.drive
    pneumatic = drive.kind == "pneumatic"
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -scenario.gravity])
    scene = AddMangoCarryScene(plant, carry.bases, carry.grasps)
    for robot in scene.robots:
        if not pneumatic:
            for actuator, kp, kd in zip(robot.actuators[:2], drive.ideal.kp, drive.ideal.kd):
                actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
        robot.actuators[2].set_controller_gains(PdControllerGains(p=drive.z.kp, d=drive.z.kd))
    plant.Finalize()
    for i, robot in enumerate(scene.robots):
        plant.SetDefaultPositions(robot.model_instance, plan.theta[i, 0])
    plant.SetDefaultFloatingBaseBodyPose(scene.box_body, plan.X_SG[0])

    _AddDesiredStates(builder, plant, scene)
    # Feedforward on the actuators: the rod's weight on d3 (and τ = F·dq/dθ when pneumatic;
    # the merged drive adds it to its own actuation output).
    u0 = np.zeros(plant.num_actuators())
    if drive.z.gravity_feedforward:
        for robot in scene.robots:
            u0[robot.actuators[2].input_start()] = _rod_weight(plant, robot, scenario.gravity)
    handles = None
    if pneumatic:
        handles = (drive_builder or AddPneumaticDrive)(builder, scenario, plant, scene, u0)
        builder.ExportInput(handles.stroke_reference, "drive.stroke_reference")
    else:
        feedforward = builder.AddNamedSystem("z_feedforward", ConstantVectorSource(u0))
        builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port())
    _ExportOutputs(builder, plant, scene_graph, scene, handles)
    diagram = builder.Build()
    diagram.set_name("mango_station")
    return MangoStation(diagram, plant, scene_graph, scene, carry, handles)


def _AddDesiredStates(builder: DiagramBuilder, plant: MultibodyPlant, scene) -> None:
    """``mango.desired_state`` [θ (4N); θ̇ (4N)] → each robot's [θ1, θ2, d3, θ̇1, θ̇2, ḋ3]."""
    n = len(scene.robots)
    for i, robot in enumerate(scene.robots):
        S = np.zeros((6, 8 * n))
        for j in range(3):
            S[j, 4 * i + j] = 1.0
            S[3 + j, 4 * n + 4 * i + j] = 1.0
        select = builder.AddNamedSystem(f"{robot_name(i)}.desired_state", MatrixGain(S))
        if i == 0:
            builder.ExportInput(select.get_input_port(), "mango.desired_state")
        else:
            builder.ConnectInput("mango.desired_state", select.get_input_port())
        builder.Connect(
            select.get_output_port(), plant.get_desired_state_input_port(robot.model_instance)
        )


def _ExportOutputs(builder, plant, scene_graph, scene, handles: DriveHandles | None) -> None:
    ports = [(plant.get_state_output_port(), "plant.state")]
    for i, robot in enumerate(scene.robots):
        ports.append((plant.get_state_output_port(robot.model_instance), f"{robot_name(i)}.state"))
    ports += [
        (plant.get_state_output_port(scene.box_body.model_instance()), "box.pose_state"),
        (plant.get_reaction_forces_output_port(), "plant.reaction_forces"),
        (plant.get_body_poses_output_port(), "plant.body_poses"),
        (plant.get_contact_results_output_port(), "plant.contact_results"),
        (scene_graph.get_query_output_port(), "scene_graph.query"),
    ]
    if handles is not None:
        ports.append((handles.signals, "drive.signals"))
    for port, name in ports:
        builder.ExportOutput(port, name)


def _rod_weight(plant: MultibodyPlant, robot, gravity: float) -> float:
    """Weight carried by d3: the bodies outboard of joint 3 (link3, link4, grasp sensor)."""
    bodies = plant.GetBodiesKinematicallyAffectedBy([robot.joints[2].index()])
    return gravity * sum(plant.get_body(b).default_mass() for b in bodies)


def AddPneumaticDrive(
    builder: DiagramBuilder,
    scenario: MangoScenario,
    plant: MultibodyPlant,
    scene: MangoCarryScene,
    u0: np.ndarray,
) -> DriveHandles:
    """The default `DriveBuilder`: the merged `PneumaticDrive`, one system for the linkage,
    the stroke controllers and the cylinders of all 2N joints θ1, θ2, adding u0 itself."""
    if plant.has_sampled_output_ports():
        # The drive's update and its actuation must read the same state (mango_plant_config).
        raise bad_value(
            "plant.use_sampled_output_ports", True, "False under the merged pneumatic drive"
        )
    drive = scenario.drive
    nq = plant.num_positions()
    q_index, v_index, u_index = [], [], []
    for robot in scene.robots:
        for j in range(2):
            q_index.append(robot.joints[j].position_start())
            v_index.append(nq + robot.joints[j].velocity_start())
            u_index.append(robot.actuators[j].input_start())
    system = builder.AddNamedSystem(
        "drive",
        PneumaticDrive(
            drive.pneumatic,
            drive.stroke_gains,
            mango_mounts(len(scene.robots)),
            time_step=scenario.time_step,
            substeps=drive.substeps,
            control_period=drive.control_period,
            state_size=nq + plant.num_velocities(),
            position_indices=q_index,
            velocity_indices=v_index,
            actuation_size=plant.num_actuators(),
            actuation_indices=u_index,
            actuation_offset=u0,
        ),
    )
    builder.Connect(plant.get_state_output_port(), system.GetInputPort("joint_state"))
    builder.Connect(system.GetOutputPort("actuation"), plant.get_actuation_input_port())
    return DriveHandles(
        stroke_reference=system.GetInputPort("desired_state"),
        signals=system.GetOutputPort("signals"),
        outputs={name: system.GetOutputPort(name) for name in DRIVE_SIGNALS},
        chambers=system,
        params=drive.pneumatic,
        system=system,
    )


__all__ = [
    "DRIVE_SIGNALS",
    "PLAN_PERIOD",
    "AddPneumaticDrive",
    "DriveBuilder",
    "DriveHandles",
    "MakeMangoStation",
    "MangoCarryPlan",
    "MangoStation",
    "PlanMangoCarry",
    "joint_programme",
    "robot_name",
    "stroke_programme",
]
