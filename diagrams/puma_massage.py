"""Chapter 1's Diagram: the PUMA 560 massage arm on compliant tissue.

    programme ──► command (one step ahead) ──[φ*, φ̇*]──► plant: joints 1–6 under the implicit
        │                                                 PD + back-EMF damping = drive law (8)
        └──► PdRegulator ──u──► DcMotor ──M  (monitor: the torque of Fig. 1.10's blocks)

    plant ──contact results──► ToolContactForce ──[F, |F|, F_n, |F_t|]
    tool joint (7th, prismatic):
      position control:        preload ──► tool on its retracted stop (rigid)
      position–force control:  F_n, ẋ (ToolNormalVelocity), f_d ──► ForceControlLaw (14)
                               + weight along the tool axis ──► ToolModeSwitch (S, S′) ──► joint
    breathing (optional): Sine ──► PD on the tissue body's prismatic joint

The plant realises the drive + PD law implicitly (SAP), because the text's gains make the
wrist loops far too stiff for an explicit controller at a 1 ms step (digest, numerical note to
(8)); the PdRegulator → DcMotor chain mirrors the Simulink blocks of Fig. 1.10 and reports the
torque M they would command, which equals what the plant applies (tests/test_drive_systems.py).
The tool joint is not locked in position mode: Drake 1.51's SAP crashes (segfault) once a body
on a locked joint touches anything, so the tool rests on its joint limit instead.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    TrajectorySource,
    VectorLogSink,
)

from workbench.contact.tissue import AddTissue, AddToolSphereContact
from workbench.diagrams.chapter import Chapter
from workbench.diagrams.puma_scenario import PumaScenario
from workbench.diagrams.puma_tool import (
    AddBreathingBody,
    AddContactSensor,
    AddForceLoop,
    ConnectBreathing,
)
from workbench.force_metrics import relative_force_error
from workbench.metrics import max_tracking_error, peak_abs, signal_stats
from workbench.planning.surface_paths import (
    PlanSurfacePath,
    SurfacePathPlan,
    ToolGeometry,
    make_surface,
)
from workbench.puma_model import (
    TOOL_CYLINDER_LENGTH,
    TOOL_SPHERE_RADIUS,
    AddPuma,
    PumaModel,
)
from workbench.systems.drive import AddDriveMonitor, ApplyDrivePdGains
from workbench.systems.tool_contact_force import ToolContactForce
from workbench.systems.tool_mode_switch import ToolModeSwitch
from workbench.viz.meshcat_tools import AddMeshcatVisualization, MeshcatHandles

TOOL = ToolGeometry(sphere_center_offset=TOOL_CYLINDER_LENGTH, sphere_radius=TOOL_SPHERE_RADIUS)


@dataclass
class PumaMassageDiagram:
    """What `MakePumaMassageDiagram` built, with handles to read a run."""

    diagram: Diagram
    plant: MultibodyPlant
    puma: PumaModel
    plan: SurfacePathPlan
    loggers: dict[str, VectorLogSink]
    meshcat: MeshcatHandles | None
    station: "PumaStation" = None
    scenario: PumaScenario = None

    def CreateInitialContext(self):
        """The Diagram's default context: the arm at rest on the path's first sample."""
        return self.diagram.CreateDefaultContext()


@dataclass
class PumaStation:
    """The plant, its contact and the commanded programme, as added to a builder."""

    plant: MultibodyPlant
    scene_graph: object
    puma: PumaModel
    arm_actuators: list
    surface: object
    plan: SurfacePathPlan
    programme: TrajectorySource
    """[φ*, φ̇*] of the plan (for logging and tracking errors)."""
    command: TrajectorySource
    """[φ*, φ̇*] one step ahead: what the plant's implicit PD is fed."""
    sensor: ToolContactForce | None = None
    """The contact-force sensor, when the force loop uses it."""
    switch: ToolModeSwitch | None = None
    """The switches S, S′, with position–force control."""
    tissue_body: object = None
    """The body carrying the tissue when it breathes, else None (the world)."""


def AddPumaStation(builder: DiagramBuilder, scenario: PumaScenario) -> PumaStation:
    """Plans the scenario's path and adds the PUMA, tissue, drives and programme to `builder`.

    This is everything that acts on the plant; `MakePumaMassageDiagram` adds the monitors,
    sensors and loggers that only read it (and `MakeBarePumaDiagram` nothing more).
    """
    surface, X_WB, plan = _Plan(scenario)

    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -scenario.gravity])
    puma = AddPuma(plant, X_WB=X_WB)
    breathing = (
        AddBreathingBody(plant, scenario, plan, surface)
        if scenario.breathing.amplitude > 0
        else None
    )
    AddTissue(plant, surface, scenario.contact, body=breathing.child_body() if breathing else None)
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

    programme = builder.AddNamedSystem(
        "joint_trajectory", TrajectorySource(plan.trajectory, output_derivative_order=1)
    )
    # The discrete plant's implicit PD aims at the desired state it reads at the start of a
    # step, so the arm would trail the programme by one step (h·φ̇*). The command leads the
    # programme by h to cancel that; the logged tracking error is against the programme.
    lead = plan.trajectory.Clone()
    lead.shiftRight(-scenario.time_step)
    command = builder.AddNamedSystem(
        "joint_command", TrajectorySource(lead, output_derivative_order=1)
    )
    # The plant's desired state is ordered by actuator: [φ1..φ6, d7, φ̇1..φ̇6, ḋ7]; the tool
    # actuator has no PD (its entries are ignored).
    S = np.zeros((14, 12))
    S[0:6, 0:6] = np.eye(6)
    S[7:13, 6:12] = np.eye(6)
    desired = builder.AddNamedSystem("desired_state", MatrixGain(S))
    builder.Connect(command.get_output_port(), desired.get_input_port())
    builder.Connect(
        desired.get_output_port(), plant.get_desired_state_input_port(puma.model_instance)
    )
    actuation = builder.AddNamedSystem("actuation", Multiplexer([6, 1]))
    arm_feedforward = builder.AddNamedSystem("arm_feedforward", ConstantVectorSource(np.zeros(6)))
    builder.Connect(arm_feedforward.get_output_port(), actuation.get_input_port(0))
    builder.Connect(
        actuation.get_output_port(), plant.get_actuation_input_port(puma.model_instance)
    )
    station = PumaStation(
        plant, scene_graph, puma, arm_actuators, surface, plan, programme, command
    )
    if breathing is not None:
        station.tissue_body = breathing.child_body()
        ConnectBreathing(builder, scenario, plant, breathing)
    if scenario.force_control.enabled:
        AddForceLoop(builder, scenario, station, actuation.get_input_port(1))
    else:
        hold = builder.AddNamedSystem(
            "tool_preload", ConstantVectorSource(np.array([-scenario.tool.preload]))
        )
        builder.Connect(hold.get_output_port(), actuation.get_input_port(1))
    return station


def _Plan(scenario: PumaScenario):
    scenario.validate()
    surface = make_surface(scenario.path.surface)
    X_WB = RigidTransform(np.asarray(scenario.robot_base, dtype=float))
    # Under force control the programme leaves the tool `standoff` of travel to retract.
    standoff = scenario.tool.standoff if scenario.force_control.enabled else 0.0
    tool = ToolGeometry(TOOL.sphere_center_offset + standoff, TOOL.sphere_radius)
    return surface, X_WB, PlanSurfacePath(surface, scenario.path, tool, X_WB.GetAsMatrix4())


def PlanPumaPath(scenario: PumaScenario) -> SurfacePathPlan:
    """The scenario's planned path alone (validates; raises naming an unreachable knot)."""
    return _Plan(scenario)[2]


def MakeBarePumaDiagram(scenario: PumaScenario) -> tuple[Diagram, PumaStation]:
    """Only what acts on the plant (no monitors, sensors, loggers): the benchmarks' baseline."""
    builder = DiagramBuilder()
    station = AddPumaStation(builder, scenario)
    diagram = builder.Build()
    diagram.set_name("puma_bare")
    return diagram, station


def MakePumaMassageDiagram(
    scenario: PumaScenario, *, meshcat: Meshcat | None = None
) -> PumaMassageDiagram:
    """Builds the named Diagram of one chapter-1 scenario (plans its path first).

    Its default context starts the arm at rest on the path's first sample, so a Simulator on
    the Diagram alone reproduces the run.
    """
    builder = DiagramBuilder()
    station = AddPumaStation(builder, scenario)
    plant, puma, plan = station.plant, station.puma, station.plan
    arm_actuators = station.arm_actuators
    trajectory, command = station.programme, station.command
    scene_graph = station.scene_graph

    monitor = AddDriveMonitor(
        builder, plant, arm_actuators, command.get_output_port(), scenario.drive
    )
    sensor = station.sensor or AddContactSensor(builder, station)

    period = scenario.log_period
    loggers = {
        "state": LogVectorOutput(plant.get_state_output_port(puma.model_instance), builder, period),
        "desired": LogVectorOutput(trajectory.get_output_port(), builder, period),
        "torque": LogVectorOutput(monitor.torque, builder, period),
        "contact": LogVectorOutput(sensor.get_output_port(), builder, period),
    }
    if station.switch is not None:
        loggers["tool_force"] = LogVectorOutput(
            station.switch.GetOutputPort("tool_actuation"), builder, period
        )
        loggers["mode"] = LogVectorOutput(station.switch.GetOutputPort("mode"), builder, period)
    for name, logger in loggers.items():
        logger.set_name(f"log.{name}")

    for port, name in [
        (plant.get_state_output_port(puma.model_instance), "puma.state"),
        (monitor.torque, "puma.drive_torque"),
        (sensor.get_output_port(), "tool.contact_force"),
    ]:
        builder.ExportOutput(port, name)

    handles = None
    if meshcat is not None:
        handles = AddMeshcatVisualization(builder, plant, scene_graph, meshcat)
        # The programmed tip path and a view of the arm over the work surface.
        meshcat.SetLine(
            "/plan/tip_path", np.asfortranarray(plan.p_WTip.T), 3.0, Rgba(0.1, 0.3, 0.9, 1.0)
        )
        target = plan.knots.mean(axis=0)
        meshcat.SetCameraPose(target + np.array([0.9, -1.3, 0.8]), target)
    diagram = builder.Build()
    mode = "position-force" if scenario.force_control.enabled else "position"
    diagram.set_name(f"puma_massage[{scenario.path.surface}, {scenario.contact.model}, {mode}]")
    return PumaMassageDiagram(
        scenario=scenario,
        diagram=diagram,
        plant=plant,
        puma=puma,
        plan=plan,
        loggers=loggers,
        meshcat=handles,
        station=station,
    )


@dataclass
class PumaRun:
    """Logged signals of one run, sampled every `log_period` (rows = samples)."""

    t: np.ndarray
    q: np.ndarray  # (N, 6) joint angles [rad]
    v: np.ndarray  # (N, 6) joint velocities [rad/s]
    q_desired: np.ndarray  # (N, 6) programme φ* [rad]
    v_desired: np.ndarray  # (N, 6) programme φ̇* [rad/s]
    torque: np.ndarray  # (N, 6) drive torque M of (8) [N·m]
    contact: np.ndarray  # (N, 6) [Fx, Fy, Fz, |F|, F_n, |F_t|] on the tool [N]
    tool_joint: np.ndarray  # (N, 2) prismatic tool joint position [m], velocity [m/s]
    tool_force: np.ndarray  # (N,) force applied to the tool joint [N] (−preload on the stop)
    mode: np.ndarray  # (N,) 0 = position mode (tool on its stop), 1 = force mode
    plan: SurfacePathPlan
    wall_time: float
    switch_time: float | None = None
    """When the tool joint went to force mode [s], or None."""

    @property
    def tracking_error(self) -> np.ndarray:
        return self.q - self.q_desired

    def columns(self) -> dict[str, np.ndarray]:
        """Named columns for timeseries.csv."""
        cols = {"t": self.t}
        for name, data in [
            ("q", self.q),
            ("v", self.v),
            ("torque", self.torque),
            ("error", self.tracking_error),
        ]:
            for i in range(6):
                cols[f"{name}{i + 1}"] = data[:, i]
        cols["tool_d"] = self.tool_joint[:, 0]
        cols["tool_d_dot"] = self.tool_joint[:, 1]
        cols["tool_force"] = self.tool_force
        cols["mode"] = self.mode
        for i, name in enumerate(["fx", "fy", "fz", "f_total", "f_normal", "f_friction"]):
            cols[name] = self.contact[:, i]
        return cols


def ReadPumaRun(built: PumaMassageDiagram, context, wall_time: float = 0.0) -> PumaRun:
    """The logged signals of a run of `built` (its loggers read from the root `context`)."""

    def log(name):
        logger = built.loggers[name]
        return logger.FindLog(context).sample_times(), logger.FindLog(context).data().T

    t, state = log("state")
    _, desired = log("desired")
    _, torque = log("torque")
    _, contact = log("contact")
    n = min(len(t), len(desired), len(torque), len(contact))
    if built.station.switch is not None:
        tool_force, mode_log = log("tool_force")[1][:n, 0], log("mode")[1][:n, 0]
    else:
        tool_force, mode_log = np.full(n, -built.scenario.tool.preload), np.zeros(n)
    # Model-instance state is [q1..q6, d7, v1..v6, ḋ7].
    return PumaRun(
        t=t[:n],
        q=state[:n, 0:6],
        v=state[:n, 7:13],
        q_desired=desired[:n, 0:6],
        v_desired=desired[:n, 6:12],
        torque=torque[:n],
        contact=contact[:n],
        tool_joint=state[:n][:, [6, 13]],
        tool_force=tool_force,
        mode=mode_log,
        plan=built.plan,
        wall_time=wall_time,
        switch_time=_first_time(t[:n], mode_log == 1.0),
    )


def PumaRunMetrics(run: PumaRun, scenario: PumaScenario) -> dict:
    """Chapter 1's standard metrics of one run: the normal force over the traverse (all of
    the run when it ends before the traverse starts) and, under force control, its error
    against f_d; peak tracking errors and drive torques."""
    window = _clipped(run.plan.traverse_window, run.t)
    metrics = {
        "window_s": list(window),
        "normal_force_N": signal_stats(run.t, run.contact[:, 4], window),
        "max_tracking_error_rad": max_tracking_error(run.q, run.q_desired).tolist(),
        "peak_torque_Nm": peak_abs(run.torque[1:]).tolist() if len(run.t) > 1 else None,
    }
    if scenario.force_control.enabled:
        error = relative_force_error(
            run.t, run.contact[:, 4], scenario.force_control.desired_force, window
        )
        metrics["max_force_error_rel"] = error["max_rel"]
        metrics["rms_force_error_rel"] = error["rms_rel"]
    return metrics


def _clipped(window: tuple[float, float], t: np.ndarray) -> tuple[float, float]:
    t0, t1 = max(window[0], float(t[0])), min(window[1], float(t[-1]))
    return (t0, t1) if t0 <= t1 else (float(t[0]), float(t[-1]))


def _first_time(t: np.ndarray, flags: np.ndarray) -> float | None:
    """The first logged time at which flags hold (so accurate to one log period)."""
    return float(t[np.argmax(flags)]) if flags.any() else None


CHAPTER = Chapter(
    name="puma",
    number=1,
    title="PUMA 560 massage arm on compliant tissue, position and position-force control",
    schema=PumaScenario,
    plan=PlanPumaPath,
    make_station=MakeBarePumaDiagram,
    make_diagram=MakePumaMassageDiagram,
    read_run=ReadPumaRun,
    metrics=PumaRunMetrics,
)
