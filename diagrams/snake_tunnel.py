"""Chapter 3's Diagram: the SnakeMan arm follows the tunnel planner's path (3.2–3.3).

    PlanSnakePath: tunnel ─► tangent-and-arc path (34) (+ folding into the mouth) ─► tip law
        s(t) ─► FTL IK with exact rates ─► q*, q̇*, q̈* sampled every reference_period
    reference (TrajectorySource, cubic Hermite of [q*, q̇*] with derivatives [q̇*, q̈*])
        ├─ computed_torque: InverseDynamicsController(q*, q̇*, q̈*, state) ─► plant actuation
        └─ pd: [q*, q̇*] one step ahead ─► plant desired_state (PD-controlled actuators)
    plant (SAP, hydroelastic) ─query─► ClearanceMonitor ─► clearance (min link–wall distance)
                              ─contact results─► ContactForceMonitor ─► contact force, its max

Why a precomputed reference: FTL with rates is vectorised (≈ 2·10⁴ samples/s for 17 links,
benchmarks/bench_snake.py), so the whole programme costs a fraction of a second up front, and
a C++ TrajectorySource then costs nothing per step, where a Python system solving FTL at each
1 ms step would dominate the run. The cubic Hermite spline matches q* and q̇* at every sample
and its derivative of the q̇* rows matches q̈* there (quadratic between samples), so the
desired acceleration is consistent with the desired velocity; across a piece junction it
spreads the acceleration jump over one sampling period.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    LogVectorOutput,
    TrajectorySource,
    VectorLogSink,
)
from pydrake.trajectories import PiecewisePolynomial

from workbench.clearance import ClearanceMonitor, ContactForceMonitor, centerline_clearance
from workbench.diagrams.chapter import Chapter
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.errors import bad_value
from workbench.kinematics.snake import FtlMotion, follow_the_leader_rates
from workbench.metrics import max_tracking_error
from workbench.planning.tangent_arc import TangentArcPath, plan_path
from workbench.planning.time_laws import quintic_blend
from workbench.planning.tunnel import TunnelConfig, load_tunnel, wall_distance
from workbench.snake_metrics import peak_efforts
from workbench.snake_model import (
    AddSnake,
    AddTunnelWalls,
    FilterLinkCollisions,
    SnakeContactProperties,
    SnakeModel,
    snake_positions,
)
from workbench.viz.meshcat_tools import AddMeshcatVisualization, MeshcatHandles

KGF = 9.80665
"""1 kgf [N] (the dissertation states torques in kgf·m and kgf·cm)."""


# --- the plan -------------------------------------------------------------------------------


@dataclass
class SnakePlan:
    """The planned path and the sampled FTL reference of one scenario."""

    tunnel: TunnelConfig
    path: TangentArcPath
    radius: float
    s_start: float
    """The tip's arc length at rest at the start (Σl: the arm on the path behind it) [m]."""
    s_mouth: float
    """Arc length of the tunnel mouth (the first tangent point) [m]."""
    s_end: float
    """The tip's arc length at the end [m]."""
    folded: bool
    """True: the path starts with workbench.planning.folding's folding path; False: a straight
    lead-in of the arm's length."""
    times: np.ndarray
    """Reference sample times (T,) [s]."""
    s_tip: np.ndarray
    """(T, 3): the tip's s, ṡ, s̈ [m, m/s, m/s²]."""
    motion: FtlMotion
    q: np.ndarray
    """(T, n + 3) positions [x0, y0, ψ1, φ1 … φn] [m, rad]."""
    v: np.ndarray
    """(T, n + 3) velocities [m/s, rad/s]."""
    a: np.ndarray
    """(T, n + 3) accelerations [m/s², rad/s²]."""
    link_lengths: np.ndarray
    planned_clearance: float
    """Least centre-line distance of any link to any wall over the samples [m]."""

    @property
    def peak_tip_speed(self) -> float:
        return float(np.abs(self.s_tip[:, 1]).max())

    @property
    def tunnel_width(self) -> float:
        """The corridor's narrowest width [m]: the clearance monitor's range."""
        return wall_distance(*self.walls)

    @property
    def walls(self) -> list[np.ndarray]:
        return [np.asarray(self.tunnel.wall_a, float), np.asarray(self.tunnel.wall_b, float)]

    def trajectory(self) -> PiecewisePolynomial:
        """Cubic Hermite spline of x* = [q*, q̇*] with derivative [q̇*, q̈*]."""
        x = np.hstack([self.q, self.v]).T
        x_dot = np.hstack([self.v, self.a]).T
        return PiecewisePolynomial.CubicHermite(self.times, x, x_dot)


def _tip_law(t: np.ndarray, duration: float, s0: float, s1: float) -> np.ndarray:
    """s, ṡ, s̈ of the quintic rest-to-rest blend (time_laws.quintic_blend) from s0 to s1."""
    u = np.clip(t / duration, 0.0, 1.0)
    ds = s1 - s0
    s = s0 + ds * quintic_blend(u)
    s_dot = ds * 30 * u**2 * (1 - u) ** 2 / duration
    s_ddot = ds * 60 * u * (1 - u) * (1 - 2 * u) / duration**2
    return np.stack([s, s_dot, s_ddot], axis=1)


def _load_tunnel(scenario: SnakeScenario) -> TunnelConfig:
    tunnel = load_tunnel(scenario.tunnel.name)
    # The limits hold against this arm's longest link, not the file's design value.
    return dataclasses.replace(tunnel, link_length=float(scenario.arm.lengths().max()))


def _plan_geometry(scenario: SnakeScenario, tunnel: TunnelConfig):
    """(path, s_start, s_mouth, s_end, folded): the one place that picks the folding path
    (when workbench.planning.folding exists and path.fold) or the straight lead-in."""
    lengths = scenario.arm.lengths()
    settings = scenario.path
    try:
        from workbench.planning import folding
    except ImportError:
        folding = None
    if folding is not None and settings.fold:
        base, heading = folding.default_initial_pose(tunnel, settings.radius, lengths)
        plan = folding.plan_folded_path(
            tunnel, settings.radius, lengths, base, heading, lead_out=settings.lead_out
        )
        return plan.path, float(plan.s_start), float(plan.s_mouth), float(plan.s_end), True
    total = float(lengths.sum())
    path = plan_path(tunnel, settings.radius, lead_in=total, lead_out=settings.lead_out)
    return path, total, total, path.length, False


def PlanSnakePath(scenario: SnakeScenario) -> SnakePlan:
    """The scenario's path and FTL reference (validates; raises WorkbenchInputError on a
    tunnel outside its limits for this arm, a bad radius, …)."""
    scenario.validate()
    tunnel = _load_tunnel(scenario)
    path, s_start, s_mouth, s_end, folded = _plan_geometry(scenario, tunnel)
    motion_settings = scenario.motion
    horizon = max(scenario.sim_duration, motion_settings.traverse_time + motion_settings.hold_time)
    period = motion_settings.reference_period
    count = int(np.ceil(horizon / period - 1e-9)) + 1
    times = np.arange(count) * period
    s_tip = _tip_law(times, motion_settings.traverse_time, s_start, s_end)
    lengths = scenario.arm.lengths()
    motion = follow_the_leader_rates(path, s_tip[:, 0], s_tip[:, 1], s_tip[:, 2], lengths)
    joints = motion.solution.joint_positions
    zeros = np.zeros((count, 1))
    q = snake_positions(joints[:, 0], motion.solution.phi)
    v = np.hstack([motion.joint_velocities[:, 0], zeros, motion.phi_dot])
    a = np.hstack([motion.joint_accelerations[:, 0], zeros, motion.phi_ddot])
    walls = [np.asarray(tunnel.wall_a, float), np.asarray(tunnel.wall_b, float)]
    planned_clearance = float(centerline_clearance(joints, walls).min())
    # The planner keeps the links' centre lines clear; the capsules and fins have thickness.
    thickness = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    if thickness >= planned_clearance:
        raise bad_value(
            "arm.link_radius + tunnel.wall_thickness/2",
            round(thickness, 6),
            f"must stay below the planned centre-line clearance {planned_clearance:.4g} m "
            f"(r = {scenario.path.radius:g} m), or the links start inside the walls",
        )
    return SnakePlan(
        tunnel=tunnel,
        path=path,
        radius=scenario.path.radius,
        s_start=s_start,
        s_mouth=s_mouth,
        s_end=s_end,
        folded=folded,
        times=times,
        s_tip=s_tip,
        motion=motion,
        q=q,
        v=v,
        a=a,
        link_lengths=lengths,
        planned_clearance=planned_clearance,
    )


# --- the Diagram ----------------------------------------------------------------------------


@dataclass
class SnakeStation:
    """The plant, its control model and the reference, as added to a builder."""

    plant: MultibodyPlant
    scene_graph: object
    snake: SnakeModel
    wall_geometries: list
    control_plant: MultibodyPlant
    """A continuous copy of the arm without geometry: the computed-torque model, and M(q0)
    for the PD gains."""
    reference: TrajectorySource
    """[q*, q̇*, q̇*′, q̈*′] (the spline and its derivative)."""
    reference_split: Demultiplexer
    """Outputs 0: x* = [q*, q̇*], 2: q̈*."""
    plan: SnakePlan
    controller: InverseDynamicsController | None = None


def _contact_properties(scenario: SnakeScenario) -> SnakeContactProperties:
    c = scenario.contact
    return SnakeContactProperties(
        hydroelastic_modulus=c.hydroelastic_modulus, dissipation=c.dissipation, friction=c.friction
    )


def _control_plant(scenario: SnakeScenario) -> tuple[MultibodyPlant, SnakeModel]:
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


def _pd_gains(scenario: SnakeScenario, control: MultibodyPlant, q0: np.ndarray):
    context = control.CreateDefaultContext()
    control.SetPositions(context, q0)
    inertia = np.diag(control.CalcMassMatrix(context)).copy()
    w, zeta = scenario.drive.natural_frequency, scenario.drive.damping_ratio
    return w**2 * inertia, 2 * zeta * w * inertia


def AddSnakeStation(builder: DiagramBuilder, scenario: SnakeScenario) -> SnakeStation:
    """Plans the scenario and adds the plant (arm, carriage, walls), the reference and the
    drives to `builder`: everything that acts on the plant."""
    plan = PlanSnakePath(scenario)
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name("plant")
    plant.mutable_gravity_field().set_gravity_vector(scenario.gravity_vector)
    control, _ = _control_plant(scenario)
    q0 = plan.q[0]
    drive = scenario.drive
    limits = None
    if drive.kind == "pd":
        n = scenario.arm.links
        force = np.inf if drive.force_limit is None else drive.force_limit
        torque = np.inf if drive.torque_limit is None else drive.torque_limit
        limits = [force, force] + [torque] * (n + 1)
    contact = _contact_properties(scenario)
    snake = AddSnake(
        plant,
        link_lengths=plan.link_lengths,
        link_masses=scenario.arm.masses(),
        link_radius=scenario.arm.link_radius,
        carriage_mass=scenario.arm.carriage_mass,
        contact=contact,
        effort_limits=limits,
    )
    walls = AddTunnelWalls(
        plant,
        plan.walls,
        thickness=scenario.tunnel.wall_thickness,
        height=scenario.tunnel.wall_height,
        contact=contact,
    )
    if drive.kind == "pd":
        kp, kd = _pd_gains(scenario, control, q0)
        for actuator, p, d in zip(snake.actuators, kp, kd):
            actuator.set_controller_gains(PdControllerGains(p=p, d=d))
    plant.Finalize()
    FilterLinkCollisions(plant, scene_graph, snake)
    plant.SetDefaultPositions(snake.model_instance, q0)

    nq = q0.size
    trajectory = plan.trajectory()
    reference = builder.AddNamedSystem(
        "reference", TrajectorySource(trajectory, output_derivative_order=1)
    )
    split = builder.AddNamedSystem("reference_split", Demultiplexer([2 * nq, nq, nq]))
    builder.Connect(reference.get_output_port(), split.get_input_port())
    station = SnakeStation(plant, scene_graph, snake, walls, control, reference, split, plan)
    actuation = plant.get_actuation_input_port(snake.model_instance)
    if drive.kind == "computed_torque":
        w, zeta = drive.natural_frequency, drive.damping_ratio
        controller = builder.AddNamedSystem(
            "computed_torque",
            InverseDynamicsController(
                control, np.full(nq, w**2), np.zeros(nq), np.full(nq, 2 * zeta * w), True
            ),
        )
        builder.Connect(
            plant.get_state_output_port(snake.model_instance),
            controller.get_input_port_estimated_state(),
        )
        builder.Connect(split.get_output_port(0), controller.get_input_port_desired_state())
        builder.Connect(split.get_output_port(2), controller.get_input_port_desired_acceleration())
        builder.Connect(controller.get_output_port_control(), actuation)
        station.controller = controller
    else:
        # The discrete plant's PD aims at the desired state read at the start of a step, so the
        # arm would trail by one step; the command leads the reference by h (as in chapter 1).
        lead = trajectory.Clone()
        lead.shiftRight(-scenario.time_step)
        command = builder.AddNamedSystem("pd_command", TrajectorySource(lead))
        builder.Connect(
            command.get_output_port(), plant.get_desired_state_input_port(snake.model_instance)
        )
        feedforward = builder.AddNamedSystem("feedforward", ConstantVectorSource(np.zeros(nq)))
        builder.Connect(feedforward.get_output_port(), actuation)
    return station


@dataclass
class SnakeTunnelDiagram:
    """What `MakeSnakeTunnelDiagram` built, with handles to read a run."""

    diagram: Diagram
    plant: MultibodyPlant
    snake: SnakeModel
    plan: SnakePlan
    loggers: dict[str, VectorLogSink]
    meshcat: MeshcatHandles | None
    station: SnakeStation
    clearance: ClearanceMonitor
    contact: ContactForceMonitor
    scenario: SnakeScenario = None

    def CreateInitialContext(self):
        """The Diagram's default context: the arm at rest on the reference's first sample."""
        return self.diagram.CreateDefaultContext()


def MakeBareSnakeDiagram(scenario: SnakeScenario) -> tuple[Diagram, SnakeStation]:
    """Only what acts on the plant (no monitors, loggers): the benchmarks' baseline."""
    builder = DiagramBuilder()
    station = AddSnakeStation(builder, scenario)
    diagram = builder.Build()
    diagram.set_name("snake_bare")
    return diagram, station


def MakeSnakeTunnelDiagram(
    scenario: SnakeScenario, *, meshcat: Meshcat | None = None
) -> SnakeTunnelDiagram:
    """Builds the named Diagram of one chapter-3 scenario (plans its path first).

    Its default context starts the arm at rest on the reference's first sample.
    """
    builder = DiagramBuilder()
    station = AddSnakeStation(builder, scenario)
    plant, snake, plan = station.plant, station.snake, station.plan
    clearance = builder.AddNamedSystem(
        "clearance_monitor",
        ClearanceMonitor(snake.link_geometries, station.wall_geometries, plan.tunnel_width),
    )
    builder.Connect(
        station.scene_graph.get_query_output_port(), clearance.get_query_object_input_port()
    )
    contact = builder.AddNamedSystem("contact_monitor", ContactForceMonitor(scenario.time_step))
    builder.Connect(
        plant.get_contact_results_output_port(), contact.get_contact_results_input_port()
    )

    period = scenario.log_period
    loggers = {
        "state": LogVectorOutput(
            plant.get_state_output_port(snake.model_instance), builder, period
        ),
        "desired": LogVectorOutput(station.reference_split.get_output_port(0), builder, period),
        "desired_acceleration": LogVectorOutput(
            station.reference_split.get_output_port(2), builder, period
        ),
        "torque": LogVectorOutput(
            plant.get_net_actuation_output_port(snake.model_instance), builder, period
        ),
        "clearance": LogVectorOutput(clearance.clearance, builder, period),
        "contact_force": LogVectorOutput(contact.contact_force, builder, period),
        "max_contact_force": LogVectorOutput(contact.max_contact_force, builder, period),
    }
    for name, logger in loggers.items():
        logger.set_name(f"log.{name}")
    for port, name in [
        (plant.get_state_output_port(snake.model_instance), "snake.state"),
        (plant.get_net_actuation_output_port(snake.model_instance), "snake.actuation"),
        (clearance.clearance, "snake.clearance"),
        (contact.max_contact_force, "snake.max_contact_force"),
    ]:
        builder.ExportOutput(port, name)

    handles = None
    if meshcat is not None:
        handles = AddMeshcatVisualization(
            builder,
            station.scene_graph.get_query_output_port(),
            meshcat,
            contact_results=plant.get_contact_results_output_port(),
        )
        s = np.linspace(0.0, plan.path.length, 2000)
        points = np.hstack([plan.path.point(s), np.zeros((s.size, 1))])
        meshcat.SetLine("/plan/path", np.asfortranarray(points.T), 3.0, Rgba(0.1, 0.3, 0.9, 1.0))
        centre = np.append(np.vstack(plan.walls).mean(axis=0), 0.0)
        span = float(np.ptp(np.vstack(plan.walls), axis=0).max())
        meshcat.SetCameraPose(centre + np.array([0.0, -0.6 * span, 1.4 * span]), centre)
    diagram = builder.Build()
    diagram.set_name(
        f"snake_tunnel[{scenario.arm.links} links, {scenario.drive.kind}, gravity {scenario.gravity_setting}]"
    )
    return SnakeTunnelDiagram(
        diagram=diagram,
        plant=plant,
        snake=snake,
        plan=plan,
        loggers=loggers,
        meshcat=handles,
        station=station,
        clearance=clearance,
        contact=contact,
        scenario=scenario,
    )


# --- a run ----------------------------------------------------------------------------------


@dataclass
class SnakeRun:
    """Logged signals of one run, sampled every `log_period` (rows = samples).

    Joint order everywhere: carriage_x, carriage_y [m], ψ1, φ1 … φn [rad]; `torque` holds the
    carriage forces [N] in its first two columns and the joint torques [N·m] after them.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_desired: np.ndarray
    v_desired: np.ndarray
    a_desired: np.ndarray
    torque: np.ndarray
    clearance: np.ndarray
    """(N,) least signed distance of any link (capsule) to any wall at each sample [m], read
    up to the tunnel's narrowest width (beyond it: that width)."""
    contact_force: np.ndarray
    """(N,) largest contact force at each sample [N]."""
    max_contact_force: float
    """Largest contact force at any plant step of the run [N]."""
    tip: np.ndarray
    """(N, 3) the tip's position in the world (from the measured q) [m]."""
    tip_desired: np.ndarray
    """(N, 3) the planned tip position [m]."""
    gravity: str
    """The gravity setting in words (SnakeScenario.gravity_label)."""
    drive: str
    joint_names: list[str]
    plan: SnakePlan
    wall_time: float

    @property
    def tracking_error(self) -> np.ndarray:
        return self.q - self.q_desired

    @property
    def tip_error(self) -> np.ndarray:
        """(N,) distance of the tip from its planned position [m]."""
        return np.linalg.norm(self.tip - self.tip_desired, axis=1)

    def peak_torques(self) -> dict[str, float]:
        """Largest |torque| per revolute joint [N·m] and |force| per carriage axis [N]."""
        return {
            name: float(np.abs(self.torque[:, i]).max()) for i, name in enumerate(self.joint_names)
        }

    def summary(self) -> dict:
        """The run's headline numbers (units in the keys), gravity setting included."""
        peaks = self.peak_torques()
        revolute = [name for name in self.joint_names if not name.startswith("carriage")]
        return {
            "gravity": self.gravity,
            "drive": self.drive,
            "folded_start": self.plan.folded,
            "radius_m": self.plan.radius,
            "peak_tip_speed_m_per_s": self.plan.peak_tip_speed,
            "planned_centerline_clearance_m": self.plan.planned_clearance,
            "min_clearance_m": float(self.clearance.min()),
            "max_contact_force_N": self.max_contact_force,
            "max_tip_error_m": float(self.tip_error.max()),
            "peak_torque_N_m": {k: peaks[k] for k in revolute},
            "peak_torque_kgf_m": {k: peaks[k] / KGF for k in revolute},
            "peak_carriage_force_N": {k: v for k, v in peaks.items() if k.startswith("carriage")},
            "simulated_s": float(self.t[-1]),
            "wall_time_s": self.wall_time,
        }

    def columns(self) -> dict[str, np.ndarray]:
        """Named columns for timeseries.csv."""
        cols = {"t": self.t}
        for prefix, data in [
            ("q", self.q),
            ("v", self.v),
            ("q_desired", self.q_desired),
            ("v_desired", self.v_desired),
            ("a_desired", self.a_desired),
            ("torque", self.torque),
            ("error", self.tracking_error),
        ]:
            for i, name in enumerate(self.joint_names):
                cols[f"{prefix}_{name}"] = data[:, i]
        cols["clearance"] = self.clearance
        cols["contact_force"] = self.contact_force
        for i, axis in enumerate("xyz"):
            cols[f"tip_{axis}"] = self.tip[:, i]
            cols[f"tip_desired_{axis}"] = self.tip_desired[:, i]
        cols["tip_error"] = self.tip_error
        return cols


def tip_positions(q: np.ndarray, link_lengths: np.ndarray) -> np.ndarray:
    """The tip in the world from plant positions q (N, n + 3) [m], ψ1 included: the arm's
    plane turned by ψ1 about y takes its in-plane x axis to (cos ψ1, 0, −sin ψ1)."""
    Phi = np.cumsum(q[:, 3:], axis=1)
    u = (link_lengths * np.cos(Phi)).sum(axis=1)
    w = (link_lengths * np.sin(Phi)).sum(axis=1)
    psi = q[:, 2]
    return np.stack([q[:, 0] + np.cos(psi) * u, q[:, 1] + w, -np.sin(psi) * u], axis=1)


def ReadSnakeRun(built: SnakeTunnelDiagram, context, wall_time: float = 0.0) -> SnakeRun:
    """The logged signals of a run of `built` (its loggers read from the root `context`)."""

    def log(name):
        data = built.loggers[name].FindLog(context)
        return data.sample_times(), data.data().T

    t, state = log("state")
    logs = {name: log(name)[1] for name in built.loggers if name != "state"}
    n = min(len(t), *(len(v) for v in logs.values()))
    nq = built.plan.q.shape[1]
    lengths = built.plan.link_lengths
    q, desired = state[:n, :nq], logs["desired"][:n]
    return SnakeRun(
        t=t[:n],
        q=q,
        v=state[:n, nq:],
        q_desired=desired[:, :nq],
        v_desired=desired[:, nq:],
        a_desired=logs["desired_acceleration"][:n],
        torque=logs["torque"][:n],
        clearance=logs["clearance"][:n, 0],
        contact_force=logs["contact_force"][:n, 0],
        max_contact_force=float(
            max(logs["max_contact_force"][:n, 0].max(), logs["contact_force"][:n, 0].max())
        ),
        tip=tip_positions(q, lengths),
        tip_desired=tip_positions(desired[:, :nq], lengths),
        gravity=built.scenario.gravity_label,
        drive=built.scenario.drive.kind,
        joint_names=built.snake.joint_names,
        plan=built.plan,
        wall_time=wall_time,
    )


def SnakeRunMetrics(run: SnakeRun, scenario: SnakeScenario) -> dict:
    """Chapter 3's standard metrics of one run: the least link–wall clearance (Drake's
    signed distance of the capsules to the walls), the largest contact force, the peak joint
    torques and the largest joint tracking error."""
    i = int(np.argmin(run.clearance))
    return {
        "min_clearance_m": float(run.clearance[i]),
        "min_clearance_time_s": float(run.t[i]),
        "max_contact_force_N": run.max_contact_force,
        "peak_torques": peak_efforts(run.t, run.torque, run.joint_names),
        "max_tracking_error": max_tracking_error(run.q, run.q_desired).tolist(),
    }


CHAPTER = Chapter(
    name="snake",
    number=3,
    title="Hyper-redundant planar arm through a tunnel on the tangent-and-arc planner",
    schema=SnakeScenario,
    plan=PlanSnakePath,
    make_station=MakeBareSnakeDiagram,
    make_diagram=MakeSnakeTunnelDiagram,
    read_run=ReadSnakeRun,
    metrics=SnakeRunMetrics,
)
