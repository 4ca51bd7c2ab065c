"""Chapter 3's Diagram: the SnakeMan arm follows the tunnel planner's path (3.2–3.3).

    ┌ controllers ───────────────────┐      ┌ snake_station ───────────────────┐
    │ reference (FTL plan, spline),  │ ───► │ plant (SAP, hydroelastic) + scene │
    │ computed torque, or PD command │ ◄─── │ graph: arm, carriage, walls; the  │
    │ one step ahead + zero torque   │      │ PD servo (drive.kind = pd)        │
    └───────────────┬────────────────┘      └────────────────┬─────────────────┘
                    └──────────► ┌ monitors ──────────────────▼─────────────────┐
                                 │ ClearanceMonitor (least link–wall distance), │
                                 │ ContactForceMonitor, the run's loggers       │
                                 └──────────────────────────────────────────────┘

Each block is a Diagram of its own (`snake_station`, `snake_controllers`, `snake_monitors`);
`workbench diagram` draws the three. The plan (`snake_plan`: tunnel ─► tangent-and-arc path
(34) ─► tip law ─► FTL IK with exact rates ─► q*, q̇*, q̈*) is made before anything is built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from workbench.clearance import ClearanceMonitor, ContactForceMonitor
from workbench.diagrams.chapter import AddStationAndControllers, Chapter, ConnectByName
from workbench.diagrams.snake_controllers import MakeSnakeControllers, SnakeControllers
from workbench.diagrams.snake_monitors import MakeSnakeMonitors, SnakeMonitors
from workbench.diagrams.snake_plan import PlanSnakePath, SnakePlan
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.diagrams.snake_station import MakeSnakeStation, SnakeStation
from workbench.metrics import max_tracking_error
from workbench.snake_metrics import peak_efforts
from workbench.snake_model import SnakeModel
from workbench.viz.meshcat_tools import AddMeshcatVisualization, MeshcatHandles

KGF = 9.80665
"""1 kgf [N] (the dissertation states torques in kgf·m and kgf·cm)."""


# --- the Diagram ----------------------------------------------------------------------------


@dataclass
class SnakeTunnelDiagram:
    """What `MakeSnakeTunnelDiagram` built, with handles to read a run."""

    diagram: Diagram
    station: SnakeStation
    controllers: SnakeControllers
    monitors: SnakeMonitors | None
    meshcat: MeshcatHandles | None
    scenario: SnakeScenario

    @property
    def plant(self) -> MultibodyPlant:
        return self.station.plant

    @property
    def snake(self) -> SnakeModel:
        return self.station.snake

    @property
    def plan(self) -> SnakePlan:
        return self.station.plan

    @property
    def loggers(self) -> dict[str, VectorLogSink]:
        return self.monitors.loggers

    @property
    def clearance(self) -> ClearanceMonitor:
        return self.monitors.clearance

    @property
    def contact(self) -> ContactForceMonitor:
        return self.monitors.contact

    def CreateInitialContext(self):
        """The Diagram's default context: the arm at rest on the reference's first sample."""
        return self.diagram.CreateDefaultContext()


def _AddStationAndControllers(
    builder: DiagramBuilder, scenario: SnakeScenario
) -> tuple[SnakeStation, SnakeControllers]:
    """Adds both and connects every station input to the controllers' output of its name,
    and every controllers' input to the station's output of its name."""
    station = MakeSnakeStation(scenario)
    controllers = MakeSnakeControllers(scenario, station)
    AddStationAndControllers(builder, station.diagram, controllers.diagram)
    return station, controllers


def MakeBareSnakeDiagram(scenario: SnakeScenario) -> tuple[Diagram, SnakeStation]:
    """The station and its controllers, no monitors or loggers: the benchmarks' baseline."""
    builder = DiagramBuilder()
    station, _ = _AddStationAndControllers(builder, scenario)
    diagram = builder.Build()
    diagram.set_name("snake_bare")
    return diagram, station


def MakeSnakeTunnelDiagram(
    scenario: SnakeScenario, *, meshcat: Meshcat | None = None
) -> SnakeTunnelDiagram:
    """Builds the named Diagram of one chapter-3 scenario (plans its path first).

    Its default context starts the arm at rest on the reference's first sample. Exported:
    snake.state, snake.actuation (the net actuation), snake.clearance, snake.max_contact_force.
    """
    builder = DiagramBuilder()
    station, controllers = _AddStationAndControllers(builder, scenario)
    monitors = MakeSnakeMonitors(scenario, station)
    builder.AddSystem(monitors.diagram)
    ConnectByName(builder, [station.diagram, controllers.diagram], monitors.diagram)
    for port, name in [
        (station.diagram.GetOutputPort("snake.state"), "snake.state"),
        (station.diagram.GetOutputPort("snake.net_actuation"), "snake.net_actuation"),
        (monitors.diagram.GetOutputPort("snake.clearance"), "snake.clearance"),
        (monitors.diagram.GetOutputPort("snake.max_contact_force"), "snake.max_contact_force"),
    ]:
        builder.ExportOutput(port, name)

    handles = None
    if meshcat is not None:
        handles = AddMeshcatVisualization(
            builder,
            station.diagram.GetOutputPort("scene_graph.query"),
            meshcat,
            contact_results=station.diagram.GetOutputPort("plant.contact_results"),
        )
        _DrawPlan(meshcat, station.plan)
    diagram = builder.Build()
    diagram.set_name(
        f"snake_tunnel[{scenario.arm.links} links, {scenario.drive.kind}, gravity {scenario.gravity_setting}]"
    )
    return SnakeTunnelDiagram(
        diagram=diagram,
        station=station,
        controllers=controllers,
        monitors=monitors,
        meshcat=handles,
        scenario=scenario,
    )


def _DrawPlan(meshcat: Meshcat, plan: SnakePlan) -> None:
    """The planned path and a view from above the tunnel."""
    s = np.linspace(0.0, plan.path.length, 2000)
    points = np.hstack([plan.path.point(s), np.zeros((s.size, 1))])
    meshcat.SetLine("/plan/path", np.asfortranarray(points.T), 3.0, Rgba(0.1, 0.3, 0.9, 1.0))
    centre = np.append(np.vstack(plan.walls).mean(axis=0), 0.0)
    span = float(np.ptp(np.vstack(plan.walls), axis=0).max())
    meshcat.SetCameraPose(centre + np.array([0.0, -0.6 * span, 1.4 * span]), centre)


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


__all__ = [
    "CHAPTER",
    "KGF",
    "MakeBareSnakeDiagram",
    "MakeSnakeTunnelDiagram",
    "PlanSnakePath",
    "ReadSnakeRun",
    "SnakePlan",
    "SnakeRun",
    "SnakeRunMetrics",
    "SnakeTunnelDiagram",
    "tip_positions",
]
