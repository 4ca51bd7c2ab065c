"""Chapter 2's Diagram: N ManGo robots carry one box along a planned straight line (2.2–2.3).

    ┌ controllers ───────────────┐      ┌ mango_station ─────────────────────────┐
    │ joint programme, command   │ ───► │ plant + scene graph, box, table, grasps │
    │ lead, stroke programme     │      │ drives: SAP PD on d3 (and θ1, θ2 when   │
    │ (planner (28)–(30), IK)    │      │ ideal), PneumaticDrive, rod weight      │
    └────────────────────────────┘      └────────────────────┬────────────────────┘
                                  ┌ monitors ────────────────▼─────────────────────┐
                                  │ GraspForces (f_i in {S}), the run's loggers    │
                                  └────────────────────────────────────────────────┘

Each block is a Diagram of its own (`mango_station`, `mango_controllers`, `mango_monitors`);
`workbench diagram` draws the three. The station's pneumatic drive is a parameter
(`drive_builder`, `mango_station.DriveBuilder`): tests/composed_drive.py builds it out of
`CylinderLinkage`, `StrokeController` and `PneumaticCylinder`, the reference the merged
`PneumaticDrive` is held to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from workbench.diagrams.chapter import AddStationAndControllers, Chapter, ConnectByName
from workbench.diagrams.mango_controllers import MakeMangoControllers, MangoControllers
from workbench.diagrams.mango_monitors import MakeMangoMonitors, MangoMonitors
from workbench.diagrams.mango_scenario import MangoScenario
from workbench.diagrams.mango_station import (
    DRIVE_SIGNALS,
    DriveBuilder,
    MakeMangoStation,
    MangoCarryPlan,
    MangoStation,
    PlanMangoCarry,
    joint_programme,
    robot_name,
)
from workbench.grasp import GraspForces
from workbench.kinematics import mango
from workbench.mango_metrics import pose_tracking_error, signed_peak
from workbench.mango_model import BOX_MASS
from workbench.viz.meshcat_tools import AddMeshcatVisualization, MeshcatHandles

# ---------------------------------------------------------------------------- diagrams


@dataclass
class MangoCarryDiagram:
    """What `MakeMangoCarryDiagram` built, with handles to read a run."""

    diagram: Diagram
    station: MangoStation
    controllers: MangoControllers
    monitors: MangoMonitors
    meshcat: MeshcatHandles | None
    scenario: MangoScenario

    @property
    def plant(self) -> MultibodyPlant:
        return self.station.plant

    @property
    def carry(self) -> MangoCarryPlan:
        return self.station.carry

    @property
    def grasp_sensor(self) -> GraspForces:
        return self.monitors.grasp_sensor

    @property
    def loggers(self) -> dict[str, VectorLogSink]:
        return self.monitors.loggers

    def CreateInitialContext(self) -> Context:
        """The Diagram's default context with the chambers pre-charged (`initialize`)."""
        context = self.diagram.CreateDefaultContext()
        self.station.initialize(context)
        return context


def _AddStationAndControllers(
    builder: DiagramBuilder, scenario: MangoScenario, drive_builder: DriveBuilder | None
) -> tuple[MangoStation, MangoControllers]:
    """The station and its controllers, every station input fed by the controllers' output
    of the same name."""
    station = MakeMangoStation(scenario, drive_builder=drive_builder)
    controllers = MakeMangoControllers(scenario, station)
    AddStationAndControllers(builder, station.diagram, controllers.diagram)
    return station, controllers


def MakeBareMangoDiagram(
    scenario: MangoScenario, *, drive_builder: DriveBuilder | None = None
) -> tuple[Diagram, MangoStation]:
    """The station and its controllers, no sensor or loggers: the benchmarks' baseline."""
    builder = DiagramBuilder()
    station, _ = _AddStationAndControllers(builder, scenario, drive_builder)
    diagram = builder.Build()
    diagram.set_name("mango_bare")
    return diagram, station


def MakeMangoCarryDiagram(
    scenario: MangoScenario,
    *,
    meshcat: Meshcat | None = None,
    drive_builder: DriveBuilder | None = None,
) -> MangoCarryDiagram:
    """Builds the named Diagram of one chapter-2 scenario (plans it first).

    Exported ports: ``mango{i}.state``, ``box.pose_state`` (the plant's state of the box)
    and ``grasp.forces`` (f_i in {S}, 3 per robot). The default context starts everything at
    rest on the plan's first sample; `MangoCarryDiagram.CreateInitialContext` also
    pre-charges the chambers. `drive_builder`: the pneumatic drive in place of the merged
    `PneumaticDrive` (`mango_station.MakeMangoStation`).
    """
    builder = DiagramBuilder()
    station, controllers = _AddStationAndControllers(builder, scenario, drive_builder)
    monitors = MakeMangoMonitors(scenario, station)
    builder.AddSystem(monitors.diagram)
    ConnectByName(builder, [station.diagram, controllers.diagram], monitors.diagram)
    for i in range(station.carry.num_robots):
        name = f"{robot_name(i)}.state"
        builder.ExportOutput(station.diagram.GetOutputPort(name), name)
    builder.ExportOutput(station.diagram.GetOutputPort("box.pose_state"), "box.pose_state")
    builder.ExportOutput(monitors.diagram.GetOutputPort("grasp.forces"), "grasp.forces")

    handles = None
    if meshcat is not None:
        handles = AddMeshcatVisualization(
            builder,
            station.diagram.GetOutputPort("scene_graph.query"),
            meshcat,
            contact_results=station.diagram.GetOutputPort("plant.contact_results"),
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
    return MangoCarryDiagram(diagram, station, controllers, monitors, handles, scenario)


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

    def arrays(self) -> dict[str, np.ndarray]:
        """Every logged signal by field name, time-major (T, …) with robot i's values in
        block i: a sweep case's series, from which `from_arrays` rebuilds the run."""
        out = {name: getattr(self, name) for name in _BOX_LOGGED}
        for name in _ROBOT_LOGGED:
            a = getattr(self, name)
            out[name] = np.moveaxis(a, 1, 0).reshape(len(self.t), -1)
        return out

    @classmethod
    def from_arrays(
        cls, arrays, carry: MangoCarryPlan, drive_kind: str, wall_time: float
    ) -> MangoRun:
        """The run whose `arrays()` (or a sweep series of them, 2-D arrays split into
        columns) are `arrays`; `carry` is the scenario's plan, which the run does not log."""
        from workbench.sweeps.results import series_array

        names = carry.plan.robot_names
        fields = {name: series_array(arrays, name) for name in _BOX_LOGGED}
        fields["t"] = fields["t"].ravel()
        for name, shape in _ROBOT_LOGGED.items():
            a = series_array(arrays, name).reshape(len(fields["t"]), len(names), *shape)
            fields[name] = np.ascontiguousarray(np.moveaxis(a, 0, 1))
        return cls(
            **fields,
            robot_names=names,
            drive_kind=drive_kind,
            box_mass=BOX_MASS,
            wall_time=wall_time,
        )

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


_BOX_LOGGED = ("t", "box_pose", "box_pose_planned", "box_velocity")
#: Per-robot signals and the shape of one robot's sample.
_ROBOT_LOGGED = {
    "theta": (4,),
    "theta_dot": (4,),
    "theta_planned": (4,),
    "strokes": (2,),
    "stroke_speeds": (2,),
    "strokes_planned": (2,),
    "grasp_forces": (3,),
    "chamber_pressures": (2, 2),
    "supply_mass_flow": (2,),
    "air_mass_supplied": (2,),
    "valve_command": (2,),
}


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
    traj = joint_programme(carry)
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
    "DRIVE_SIGNALS",
    "MakeBareMangoDiagram",
    "MakeMangoCarryDiagram",
    "MangoCarryDiagram",
    "MangoCarryPlan",
    "MangoRun",
    "MangoStation",
    "PlanMangoCarry",
    "ReadMangoRun",
    "robot_name",
    "MangoRunMetrics",
    "CHAPTER",
]
