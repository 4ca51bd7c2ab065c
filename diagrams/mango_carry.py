"""Chapter 2's Diagram: N ManGo robots carry one box along a planned straight line (2.2–2.3).

    cooperative planner (28)–(30) + IK (23), (25), (26) ──► θ*(t), q*(t) (strokes (21)–(22))
      joint_command [θ*, θ̇*] ─────────────────────────────► plant desired state (SAP PD)
          d3: position servo (PD + rod weight) under both drive kinds; θ4 passive
      drive.kind = ideal:      θ1, θ2 under the same implicit PD (a drive with no dynamics)
      drive.kind = pneumatic:  stroke_programme [q*, q̇*] ──► PneumaticDrive ──τ──► plant
                               plant state [q; v] ──θ, θ̇──► PneumaticDrive
          (one system: linkage q(θ) (21)–(22), StrokeController ──u──► PneumaticCylinder
          ──F──► τ = F·dq/dθ; `composed_drive=True` builds those three systems instead)
    plant ──reaction forces, body poses──► GraspForces ──f_i in {S}

The plant is discrete (SAP): the grasps are ball constraints (`workbench.grasp`), the box is
rigid-hydroelastic on the compliant half-space table (`workbench.mango_model`). The desired
state of the SAP PD leads the programme by one step (as in chapter 1's Diagram) so the servo
does not trail it by h·θ̇*; the logged tracking errors are against the programme itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    TrajectorySource,
    VectorLogSink,
)
from pydrake.trajectories import PiecewisePolynomial

from workbench.diagrams.chapter import Chapter
from workbench.diagrams.mango_scenario import MangoScenario
from workbench.errors import WorkbenchInputError, bad_value
from workbench.grasp import AddMangoCarryScene, GraspForces, MangoCarryScene
from workbench.kinematics import mango
from workbench.mango_metrics import pose_tracking_error, signed_peak
from workbench.mango_model import BOX_MASS, BOX_SIZE
from workbench.planning.cooperative import (
    BodyPath,
    CooperativePlan,
    appendix1_bases,
    appendix1_grasps,
    plan_cooperative_carry,
)
from workbench.pneumatic_params import PneumaticDriveParams
from workbench.systems.linkage import CylinderLinkage, mango_mounts
from workbench.systems.pneumatic_cylinder import PneumaticCylinder, balanced_pressures
from workbench.systems.pneumatic_drive import PneumaticDrive
from workbench.systems.stroke_controller import StrokeController, check_stroke_reference
from workbench.viz.meshcat_tools import AddMeshcatVisualization, MeshcatHandles

PLAN_PERIOD = 0.01
"""[s] Knot spacing of the planned references (cubic Hermite through exact (θ, θ̇) samples)."""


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
    bases = [
        RigidTransform(
            RotationMatrix.MakeZRotation(np.radians(r.base[2])), [r.base[0], r.base[1], 0.0]
        )
        for r in scenario.robots
    ]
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


# ---------------------------------------------------------------------------- station


@dataclass
class MangoStation:
    """Everything that acts on the plant, as added to a builder by `AddMangoStation`."""

    plant: MultibodyPlant
    scene_graph: object
    scene: MangoCarryScene
    carry: MangoCarryPlan
    programme: TrajectorySource  # [θ*, θ̇*] of every robot (4 + 4 per robot), for logging
    command: TrajectorySource  # the same, one step ahead: what the SAP PD is fed
    linkage: CylinderLinkage | None = None
    cylinders: PneumaticCylinder | None = None
    controller: StrokeController | None = None
    stroke_programme: TrajectorySource | None = None  # [q*, q̇*] of the 2N cylinders
    drive_params: PneumaticDriveParams | None = None
    drive: PneumaticDrive | None = None  # the pneumatic drive as one system (the default)

    @property
    def pneumatic(self) -> bool:
        return self.drive is not None or self.cylinders is not None

    def drive_output(self, name: str):
        """The pneumatic drive's output port `name` (``chamber_pressures``,
        ``supply_mass_flow``, ``cumulative_air_mass``, ``valve_command``), merged or composed."""
        if self.drive is not None:
            return self.drive.GetOutputPort(name)
        owner = self.controller if name == "valve_command" else self.cylinders
        return owner.GetOutputPort(name)

    def AddDriveSignals(self, builder: DiagramBuilder):
        """One port with the four `DRIVE_SIGNALS` side by side (sizes 2c, c, 2c, c for the
        c = 2N cylinders): the merged drive's own ``signals`` (one Python call per sample),
        or a Multiplexer of the composed systems' outputs."""
        if self.drive is not None:
            return self.drive.GetOutputPort("signals")
        c = 2 * self.carry.num_robots
        mux = builder.AddNamedSystem("drive_signals", Multiplexer([2 * c, c, 2 * c, c]))
        for k, name in enumerate(DRIVE_SIGNALS):
            builder.Connect(self.drive_output(name), mux.get_input_port(k))
        return mux.get_output_port()

    def initialize(self, root_context: Context) -> None:
        """Pre-charges the chambers to zero piston force at the starting strokes (no-op for
        the ideal drive); positions and the box pose are the plant's defaults already."""
        if not self.pneumatic:
            return
        params = self.drive_params
        q0 = self.carry.plan.strokes[:, 0, :].reshape(-1)
        p1, p2 = balanced_pressures(params)
        owner = self.drive if self.drive is not None else self.cylinders
        owner.SetChamberPressures(root_context, p1, p2, np.clip(q0, 0.0, None))


def _trajectory(times, values, rates) -> PiecewisePolynomial:
    return PiecewisePolynomial.CubicHermite(times, values, rates)


def _joint_programme(carry: MangoCarryPlan) -> PiecewisePolynomial:
    """θ of robots 0..N−1 (4 rows each) as one cubic Hermite trajectory through (θ, θ̇)."""
    plan = carry.plan
    theta = np.concatenate(list(plan.theta), axis=1).T  # (4N, T)
    theta_dot = np.concatenate(list(plan.theta_dot), axis=1).T
    return _trajectory(plan.times, theta, theta_dot)


def _stroke_programme(carry: MangoCarryPlan) -> PiecewisePolynomial:
    plan = carry.plan
    q = np.concatenate(list(plan.strokes), axis=1).T  # (2N, T): q1, q2 of robot 0, ...
    q_dot = np.concatenate(list(plan.stroke_rates), axis=1).T
    return _trajectory(plan.times, q, q_dot)


def _rod_weight(plant: MultibodyPlant, robot, gravity: float) -> float:
    """Weight carried by d3: the bodies outboard of joint 3 (link3, link4, grasp sensor)."""
    bodies = plant.GetBodiesKinematicallyAffectedBy([robot.joints[2].index()])
    return gravity * sum(plant.get_body(b).default_mass() for b in bodies)


def AddMangoStation(
    builder: DiagramBuilder, scenario: MangoScenario, *, composed_drive: bool = False
) -> MangoStation:
    """Plans the scenario and adds the plant (robots, box, table, grasps), the programme and
    the drives to `builder` — everything that acts on the plant.

    The pneumatic drive is one `PneumaticDrive`; `composed_drive` builds the same drive out
    of `CylinderLinkage`, `StrokeController` and `PneumaticCylinder` (slower, the same
    trajectories; kept as the reference the tests hold the merged system to)."""
    carry = PlanMangoCarry(scenario)
    plan, n = carry.plan, carry.num_robots
    drive = scenario.drive
    pneumatic = drive.kind == "pneumatic"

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

    # Programme and its one-step lead (module docstring).
    programme_traj = _joint_programme(carry)
    programme = builder.AddNamedSystem(
        "joint_programme", TrajectorySource(programme_traj, output_derivative_order=1)
    )
    lead = programme_traj.Clone()
    lead.shiftRight(-scenario.time_step)
    command = builder.AddNamedSystem(
        "joint_command", TrajectorySource(lead, output_derivative_order=1)
    )
    # Desired state per robot: [θ1, θ2, d3, θ̇1, θ̇2, ḋ3] out of [θ (4N); θ̇ (4N)].
    for i, robot in enumerate(scene.robots):
        S = np.zeros((6, 8 * n))
        for j in range(3):
            S[j, 4 * i + j] = 1.0
            S[3 + j, 4 * n + 4 * i + j] = 1.0
        select = builder.AddNamedSystem(f"{robot_name(i)}.desired_state", MatrixGain(S))
        builder.Connect(command.get_output_port(), select.get_input_port())
        builder.Connect(
            select.get_output_port(), plant.get_desired_state_input_port(robot.model_instance)
        )

    # Feedforward on the actuators: the rod's weight on d3 (and τ = F·dq/dθ when pneumatic;
    # the merged drive adds it to its own actuation output).
    u0 = np.zeros(plant.num_actuators())
    if drive.z.gravity_feedforward:
        for robot in scene.robots:
            u0[robot.actuators[2].input_start()] = _rod_weight(plant, robot, scenario.gravity)
    station = MangoStation(plant, scene_graph, scene, carry, programme, command)
    if pneumatic and not composed_drive:
        _AddPneumaticDrive(builder, scenario, station, u0)
        return station
    feedforward = builder.AddNamedSystem("z_feedforward", ConstantVectorSource(u0))
    if pneumatic:
        _AddComposedPneumaticDrive(builder, scenario, station, feedforward)
    else:
        builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port())
    return station


DRIVE_SIGNALS = ("chamber_pressures", "supply_mass_flow", "cumulative_air_mass", "valve_command")
"""The pneumatic drive's logged outputs, in the order of its ``signals`` port."""


def robot_name(i: int) -> str:
    return f"mango{i + 1}"


def _AddPneumaticDrive(builder, scenario, station: MangoStation, u0: np.ndarray) -> None:
    plant, scene, n = station.plant, station.scene, station.carry.num_robots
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
            mango_mounts(n),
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
    stroke_programme = builder.AddNamedSystem(
        "stroke_programme",
        TrajectorySource(_stroke_programme(station.carry), output_derivative_order=1),
    )
    builder.Connect(plant.get_state_output_port(), system.GetInputPort("joint_state"))
    builder.Connect(stroke_programme.get_output_port(), system.GetInputPort("desired_state"))
    builder.Connect(system.GetOutputPort("actuation"), plant.get_actuation_input_port())
    station.drive, station.stroke_programme = system, stroke_programme
    station.drive_params = drive.pneumatic


def _AddComposedPneumaticDrive(builder, scenario, station: MangoStation, feedforward) -> None:
    plant, scene, n = station.plant, station.scene, station.carry.num_robots
    drive = scenario.drive
    # The separate systems sample the controller at every plant step and hold the strokes
    # over the substeps: PneumaticDrive's timing only for one substep and T_c = h.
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
    stroke_programme = builder.AddNamedSystem(
        "stroke_programme",
        TrajectorySource(_stroke_programme(station.carry), output_derivative_order=1),
    )
    estimated = builder.AddNamedSystem("stroke_state", Multiplexer([2 * n, 2 * n]))
    # τ (2N, joints 1–2) into the plant's actuation vector (3N, by actuator input_start).
    T = np.zeros((plant.num_actuators(), 2 * n))
    for i, robot in enumerate(scene.robots):
        for j in range(2):
            T[robot.actuators[j].input_start(), 2 * i + j] = 1.0
    torque = builder.AddNamedSystem("joint_torque", MatrixGain(T))
    actuation = builder.AddNamedSystem("actuation", Adder(2, plant.num_actuators()))

    builder.Connect(plant.get_state_output_port(), joint_state.get_input_port())
    builder.Connect(joint_state.get_output_port(), linkage.GetInputPort("joint_state"))
    builder.Connect(linkage.GetOutputPort("stroke"), cylinders.GetInputPort("stroke"))
    builder.Connect(
        linkage.GetOutputPort("stroke_velocity"), cylinders.GetInputPort("stroke_velocity")
    )
    builder.Connect(cylinders.GetOutputPort("force"), linkage.GetInputPort("cylinder_force"))
    builder.Connect(linkage.GetOutputPort("stroke"), estimated.get_input_port(0))
    builder.Connect(linkage.GetOutputPort("stroke_velocity"), estimated.get_input_port(1))
    builder.Connect(estimated.get_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(stroke_programme.get_output_port(), controller.GetInputPort("desired_state"))
    builder.Connect(
        cylinders.GetOutputPort("chamber_pressures"), controller.GetInputPort("chamber_pressures")
    )
    builder.Connect(
        controller.GetOutputPort("valve_command"), cylinders.GetInputPort("valve_command")
    )
    builder.Connect(linkage.GetOutputPort("joint_torque"), torque.get_input_port())
    builder.Connect(torque.get_output_port(), actuation.get_input_port(0))
    builder.Connect(feedforward.get_output_port(), actuation.get_input_port(1))
    builder.Connect(actuation.get_output_port(), plant.get_actuation_input_port())
    station.linkage, station.cylinders, station.controller = linkage, cylinders, controller
    station.stroke_programme = stroke_programme
    station.drive_params = drive.pneumatic


# ---------------------------------------------------------------------------- diagrams


@dataclass
class MangoCarryDiagram:
    """What `MakeMangoCarryDiagram` built, with handles to read a run."""

    diagram: Diagram
    station: MangoStation
    grasp_sensor: GraspForces
    loggers: dict[str, VectorLogSink]
    meshcat: MeshcatHandles | None

    @property
    def plant(self) -> MultibodyPlant:
        return self.station.plant

    @property
    def carry(self) -> MangoCarryPlan:
        return self.station.carry

    def CreateInitialContext(self) -> Context:
        """The Diagram's default context with the chambers pre-charged (`initialize`)."""
        context = self.diagram.CreateDefaultContext()
        self.station.initialize(context)
        return context


def MakeBareMangoDiagram(
    scenario: MangoScenario, *, composed_drive: bool = False
) -> tuple[Diagram, MangoStation]:
    """Only what acts on the plant (no sensor, no loggers): the benchmarks' baseline."""
    builder = DiagramBuilder()
    station = AddMangoStation(builder, scenario, composed_drive=composed_drive)
    diagram = builder.Build()
    diagram.set_name("mango_bare")
    return diagram, station


def MakeMangoCarryDiagram(
    scenario: MangoScenario, *, meshcat: Meshcat | None = None, composed_drive: bool = False
) -> MangoCarryDiagram:
    """Builds the named Diagram of one chapter-2 scenario (plans it first).

    Exported ports: ``mango{i}.state``, ``box.pose_state`` (the plant's state of the box)
    and ``grasp.forces`` (f_i in {S}, 3 per robot). The default context starts everything at
    rest on the plan's first sample; `MangoCarryDiagram.CreateInitialContext` also
    pre-charges the chambers. `composed_drive`: as in `AddMangoStation`.
    """
    builder = DiagramBuilder()
    station = AddMangoStation(builder, scenario, composed_drive=composed_drive)
    plant, scene = station.plant, station.scene
    sensor = builder.AddNamedSystem("grasp_forces", GraspForces(scene.grasps))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))

    period = scenario.steps_per_log * scenario.time_step  # on the steps' own grid
    loggers = {
        "state": LogVectorOutput(plant.get_state_output_port(), builder, period),
        "grasp": LogVectorOutput(sensor.get_output_port(), builder, period),
    }
    if station.pneumatic:
        loggers["drive"] = LogVectorOutput(station.AddDriveSignals(builder), builder, period)
    for name, logger in loggers.items():
        logger.set_name(f"log.{name}")
    for i, robot in enumerate(scene.robots):
        builder.ExportOutput(
            plant.get_state_output_port(robot.model_instance), f"{robot_name(i)}.state"
        )
    builder.ExportOutput(
        plant.get_state_output_port(scene.box_body.model_instance()), "box.pose_state"
    )
    builder.ExportOutput(sensor.get_output_port(), "grasp.forces")

    handles = None
    if meshcat is not None:
        handles = AddMeshcatVisualization(
            builder,
            station.scene_graph.get_query_output_port(),
            meshcat,
            contact_results=plant.get_contact_results_output_port(),
        )
        p = np.array([X.translation() for X in station.carry.plan.X_SG])
        meshcat.SetLine("/plan/box_path", np.asfortranarray(p.T), 3.0, Rgba(0.1, 0.3, 0.9, 1.0))
        target = p.mean(axis=0)
        meshcat.SetCameraPose(target + np.array([0.6, -1.2, 1.0]), target)
    diagram = builder.Build()
    where = "lifted" if scenario.path.lift > 0 else "on table"
    diagram.set_name(
        f"mango_carry[{station.carry.num_robots} robots, {scenario.drive.kind}, {where}]"
    )
    return MangoCarryDiagram(diagram, station, sensor, loggers, handles)


# ---------------------------------------------------------------------------- a run


@dataclass
class MangoRun:
    """Logged signals of one run, sampled every `log_period`; index order (robot, time, …)."""

    t: np.ndarray  # (T,) [s]
    box_pose: np.ndarray  # (T, 4) box centre x, y, z [m] and yaw [rad] in {S}
    box_pose_planned: np.ndarray  # (T, 4) the planned pose at the same times
    box_velocity: np.ndarray  # (T, 6) [ω_SG; v_SG] of the box in {S} [rad/s; m/s]
    theta: np.ndarray  # (N, T, 4) θ1, θ2 [rad], d3 [m], θ4 [rad]
    theta_dot: np.ndarray  # (N, T, 4)
    theta_planned: np.ndarray  # (N, T, 4) the programme θ*
    strokes: np.ndarray  # (N, T, 2) cylinder strokes q1, q2 [m], (21)–(22) of θ
    stroke_speeds: np.ndarray  # (N, T, 2) q̇ [m/s]
    strokes_planned: np.ndarray  # (N, T, 2) q*
    grasp_forces: np.ndarray  # (N, T, 3) force of gripper i on the box, in {S} [N]
    chamber_pressures: np.ndarray  # (N, T, 2, 2) [cylinder, chamber (cap, rod)] [Pa abs]; NaN ideal
    supply_mass_flow: np.ndarray  # (N, T, 2) [kg/s] per cylinder; NaN for the ideal drive
    air_mass_supplied: np.ndarray  # (N, T, 2) cumulative air drawn from the supply [kg]
    valve_command: np.ndarray  # (N, T, 2) u ∈ [−1, 1]; NaN for the ideal drive
    robot_names: tuple[str, ...]
    drive_kind: str
    box_mass: float
    wall_time: float

    @property
    def num_robots(self) -> int:
        return self.theta.shape[0]

    @property
    def box_error(self) -> np.ndarray:
        """(T, 4) measured − planned pose (yaw difference wrapped into (−π, π])."""
        e = self.box_pose - self.box_pose_planned
        e[:, 3] = np.angle(np.exp(1j * e[:, 3]))
        return e

    def columns(self) -> dict[str, np.ndarray]:
        """Named columns for timeseries.csv (robot i's columns carry the suffix _{i+1})."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        for k, name in enumerate(("x", "y", "z", "yaw")):
            cols[f"box_{name}"] = self.box_pose[:, k]
            cols[f"box_{name}_planned"] = self.box_pose_planned[:, k]
        pneumatic = self.drive_kind == "pneumatic"
        for i in range(self.num_robots):
            s = f"_{i + 1}"
            for k, name in enumerate(("theta1", "theta2", "d3", "theta4")):
                cols[name + s] = self.theta[i, :, k]
            for k in range(2):
                cols[f"q{k + 1}{s}"] = self.strokes[i, :, k]
                cols[f"q{k + 1}_planned{s}"] = self.strokes_planned[i, :, k]
                cols[f"q{k + 1}_dot{s}"] = self.stroke_speeds[i, :, k]
            for k, name in enumerate(("fx", "fy", "fz")):
                cols[name + s] = self.grasp_forces[i, :, k]
            if pneumatic:
                for k in range(2):
                    cols[f"p_cap{k + 1}{s}"] = self.chamber_pressures[i, :, k, 0]
                    cols[f"p_rod{k + 1}{s}"] = self.chamber_pressures[i, :, k, 1]
                    cols[f"u{k + 1}{s}"] = self.valve_command[i, :, k]
                    cols[f"supply_flow{k + 1}{s}"] = self.supply_mass_flow[i, :, k]
                    cols[f"air_supplied{k + 1}{s}"] = self.air_mass_supplied[i, :, k]
        return cols


def _yaw(R: np.ndarray) -> np.ndarray:
    return np.arctan2(R[..., 1, 0], R[..., 0, 0])


def _quaternion_yaw(quat: np.ndarray) -> np.ndarray:
    """Yaw of unit quaternions (w, x, y, z) (T, 4), about z."""
    w, x, y, z = quat.T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def ReadMangoRun(built: MangoCarryDiagram, context: Context, wall_time: float = 0.0) -> MangoRun:
    """The logged signals of a run of `built` (its loggers read from the root `context`)."""
    station, plant = built.station, built.plant
    scene, carry = station.scene, station.carry
    n = carry.num_robots

    def log(name):
        found = built.loggers[name].FindLog(context)
        return found.sample_times(), found.data().T

    t, x = log("state")
    _, f = log("grasp")
    m = min(len(t), len(f))
    t, x, f = t[:m], x[:m], f[:m]
    nq = plant.num_positions()
    box = scene.box_body
    qb, vb = box.floating_positions_start(), box.floating_velocities_start_in_v()
    quat, p_box = x[:, qb : qb + 4], x[:, qb + 4 : qb + 7]
    box_pose = np.column_stack([p_box, np.unwrap(_quaternion_yaw(quat))])
    X_plan = carry.body_path.sample(t)[0]
    planned = np.array([np.r_[X.translation(), _yaw(X.rotation().matrix())] for X in X_plan])
    planned[:, 3] = np.unwrap(planned[:, 3])
    box_velocity = x[:, nq + vb : nq + vb + 6]

    theta = np.empty((n, m, 4))
    theta_dot = np.empty((n, m, 4))
    for i, robot in enumerate(scene.robots):
        for j, joint in enumerate(robot.joints):
            theta[i, :, j] = x[:, joint.position_start()]
            theta_dot[i, :, j] = x[:, nq + joint.velocity_start()]
    traj = _joint_programme(carry)
    ref = np.array([traj.value(ti).ravel() for ti in t])  # (T, 8N)
    theta_planned = np.stack([ref[:, 4 * i : 4 * i + 4] for i in range(n)])
    strokes = mango.cylinder_strokes(theta[..., :2])
    stroke_speeds = mango.moment_arms(theta[..., :2]) * theta_dot[..., :2]
    strokes_planned = mango.cylinder_strokes(theta_planned[..., :2])
    grasp = np.stack([f[:, 3 * i : 3 * i + 3] for i in range(n)])

    nan = np.full((n, m, 2), np.nan)
    pressures, flow, air, valve = np.full((n, m, 2, 2), np.nan), nan, nan.copy(), nan.copy()
    if station.pneumatic:
        _, signals = log("drive")
        k = 2 * n  # cylinders, cylinder index 2i + j
        p, w, c, u = np.split(signals[:m], np.cumsum([2 * k, k, 2 * k]), axis=1)
        pressures = np.stack(
            [np.stack([p[:, [2 * i + j, k + 2 * i + j]] for j in range(2)], 1) for i in range(n)]
        )
        flow = np.stack([w[:, 2 * i : 2 * i + 2] for i in range(n)])
        air = np.stack([c[:, 2 * i : 2 * i + 2] for i in range(n)])
        valve = np.stack([u[:, 2 * i : 2 * i + 2] for i in range(n)])
    return MangoRun(
        t=t,
        box_pose=box_pose,
        box_pose_planned=planned,
        box_velocity=box_velocity,
        theta=theta,
        theta_dot=theta_dot,
        theta_planned=theta_planned,
        strokes=strokes,
        stroke_speeds=stroke_speeds,
        strokes_planned=strokes_planned,
        grasp_forces=grasp,
        chamber_pressures=pressures,
        supply_mass_flow=flow,
        air_mass_supplied=air,
        valve_command=valve,
        robot_names=carry.plan.robot_names,
        drive_kind="pneumatic" if station.pneumatic else "ideal",
        box_mass=BOX_MASS,
        wall_time=wall_time,
    )


def MangoRunMetrics(run: MangoRun, scenario: MangoScenario) -> dict:
    """Chapter 2's standard metrics of one run: the box's position and yaw errors against its
    plan, and each robot's grasp-force peaks along Ox, Oy of {S} (the first sample, before
    any step, left out)."""
    peaks = {}
    for i, name in enumerate(run.robot_names):
        for k, axis in enumerate(("x", "y")):
            peaks[f"{name}_{axis}"] = signed_peak(run.t[1:], run.grasp_forces[i, 1:, k])
    return {
        "box_tracking": pose_tracking_error(run.box_pose, run.box_pose_planned),
        "grasp_force_peaks_N": peaks,
    }


CHAPTER = Chapter(
    name="mango",
    number=2,
    title="ManGo robots on pneumatic cylinders carrying one box",
    schema=MangoScenario,
    plan=PlanMangoCarry,
    make_station=MakeBareMangoDiagram,
    make_diagram=MakeMangoCarryDiagram,
    read_run=ReadMangoRun,
    metrics=MangoRunMetrics,
)


__all__ = [
    "AddMangoStation",
    "MakeBareMangoDiagram",
    "MakeMangoCarryDiagram",
    "MangoCarryDiagram",
    "MangoCarryPlan",
    "MangoRun",
    "MangoStation",
    "PlanMangoCarry",
    "ReadMangoRun",
    "MangoRunMetrics",
    "CHAPTER",
]
