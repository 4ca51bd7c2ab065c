"""Chapter 1's Diagram: the PUMA 560 massage arm on compliant tissue.

    ┌ controllers ──────────────┐      ┌ puma_station ─────────────────┐
    │ programme, command lead,  │ ───► │ plant + scene graph, tissue,  │
    │ tool preload or law (14)  │ ◄─── │ drives (implicit PD, (8))     │
    │ behind S, S′              │      └───────────────┬───────────────┘
    └────────────┬──────────────┘                      │
                 └──────────► ┌ monitors ──────────────▼───────────────┐
                              │ PdRegulator → DcMotor (M of (8)),      │
                              │ ToolContactForce, the run's loggers    │
                              └────────────────────────────────────────┘

Each block is a Diagram of its own (`puma_station`, `puma_controllers`, `puma_monitors`);
`workbench diagram` draws the three. Swapping the force law or the monitors is passing a
different builder, with no edit here.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from workbench.diagrams.chapter import AddStationAndControllers, Chapter, ConnectByName
from workbench.diagrams.puma_controllers import (
    ForceLawFactory,
    MakePumaControllers,
    PumaControllers,
)
from workbench.diagrams.puma_monitors import DRIVE_HOLD, MakePumaMonitors, PumaMonitors
from workbench.diagrams.puma_scenario import PumaScenario
from workbench.diagrams.puma_station import MakePumaStation, PlanPumaPath, PumaStation
from workbench.force_metrics import relative_force_error
from workbench.metrics import max_tracking_error, peak_abs, signal_stats
from workbench.planning.surface_paths import SurfacePathPlan
from workbench.puma_model import PumaModel
from workbench.viz.meshcat_tools import AddMeshcatVisualization, MeshcatHandles


@dataclass
class PumaMassageDiagram:
    """What `MakePumaMassageDiagram` built, with handles to read a run."""

    diagram: Diagram
    station: PumaStation
    controllers: PumaControllers
    monitors: PumaMonitors | None
    meshcat: MeshcatHandles | None
    scenario: PumaScenario

    @property
    def plant(self) -> MultibodyPlant:
        return self.station.plant

    @property
    def puma(self) -> PumaModel:
        return self.station.puma

    @property
    def plan(self) -> SurfacePathPlan:
        return self.station.plan

    @property
    def loggers(self) -> dict[str, VectorLogSink]:
        return self.monitors.loggers

    def CreateInitialContext(self):
        """The Diagram's default context: the arm at rest on the path's first sample, and the
        drive monitor's hold latched to the programme's first desired state (a hold at zero
        would log the PD torque of a zero programme at t = 0, some 1e6 N·m)."""
        context = self.diagram.CreateDefaultContext()
        monitors = self.monitors.diagram
        if monitors.HasSubsystemNamed(DRIVE_HOLD):
            hold = monitors.GetSubsystemByName(DRIVE_HOLD)
            hold_context = hold.GetMyMutableContextFromRoot(context)
            hold.SetVectorState(hold_context, hold.get_input_port().Eval(hold_context))
        return context


def _AddStationAndControllers(
    builder: DiagramBuilder, scenario: PumaScenario, force_law: ForceLawFactory | None
) -> tuple[PumaStation, PumaControllers]:
    station = MakePumaStation(scenario)
    controllers = MakePumaControllers(scenario, station, force_law=force_law)
    AddStationAndControllers(builder, station.diagram, controllers.diagram)
    return station, controllers


def MakeBarePumaDiagram(
    scenario: PumaScenario, *, force_law: ForceLawFactory | None = None
) -> tuple[Diagram, PumaStation]:
    """The station and its controllers, no monitors or loggers: the benchmarks' baseline."""
    builder = DiagramBuilder()
    station, _ = _AddStationAndControllers(builder, scenario, force_law)
    diagram = builder.Build()
    diagram.set_name("puma_bare")
    return diagram, station


def MakePumaMassageDiagram(
    scenario: PumaScenario,
    *,
    meshcat: Meshcat | None = None,
    force_law: ForceLawFactory | None = None,
) -> PumaMassageDiagram:
    """Builds the named Diagram of one chapter-1 scenario (plans its path first).

    `force_law`: (scenario, tool mass) → a system with ForceControlLaw's ports, in place of
    law (14) (`puma_controllers.DefaultForceLaw`). Its default context starts the arm at rest
    on the path's first sample, so a Simulator on the Diagram alone reproduces the run.
    Exported: puma.state, puma.drive_torque, tool.contact_force.
    """
    builder = DiagramBuilder()
    station, controllers = _AddStationAndControllers(builder, scenario, force_law)
    monitors = MakePumaMonitors(scenario, station)
    builder.AddSystem(monitors.diagram)
    ConnectByName(builder, [station.diagram, controllers.diagram], monitors.diagram)
    builder.ExportOutput(station.diagram.GetOutputPort("puma.state"), "puma.state")
    builder.ExportOutput(monitors.diagram.GetOutputPort("drive_torque"), "puma.drive_torque")
    builder.ExportOutput(monitors.diagram.GetOutputPort("tool.contact_force"), "tool.contact_force")

    handles = None
    if meshcat is not None:
        handles = AddMeshcatVisualization(
            builder,
            station.diagram.GetOutputPort("scene_graph.query"),
            meshcat,
            contact_results=station.diagram.GetOutputPort("plant.contact_results"),
        )
        # The programmed tip path and a view of the arm over the work surface.
        plan = station.plan
        meshcat.SetLine(
            "/plan/tip_path", np.asfortranarray(plan.p_WTip.T), 3.0, Rgba(0.1, 0.3, 0.9, 1.0)
        )
        target = plan.knots.mean(axis=0)
        meshcat.SetCameraPose(target + np.array([0.9, -1.3, 0.8]), target)
    diagram = builder.Build()
    mode = "position-force" if scenario.force_control.enabled else "position"
    diagram.set_name(f"puma_massage[{scenario.path.surface}, {scenario.contact.model}, {mode}]")
    return PumaMassageDiagram(
        diagram=diagram,
        station=station,
        controllers=controllers,
        monitors=monitors,
        meshcat=handles,
        scenario=scenario,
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

    def arrays(self) -> dict[str, np.ndarray]:
        """Every logged signal by field name (rows = samples): a sweep case's series, from
        which `from_arrays` rebuilds the run."""
        return {name: getattr(self, name) for name in _LOGGED}

    @classmethod
    def from_arrays(cls, arrays, plan: SurfacePathPlan, wall_time: float) -> "PumaRun":
        """The run whose `arrays()` (or a sweep series of them, (N, k) arrays split into
        columns) are `arrays`; `plan` is the scenario's, which the run does not log."""
        from workbench.sweeps.results import series_array

        fields = {name: series_array(arrays, name) for name in _LOGGED}
        switch_time = _first_time(fields["t"], fields["mode"] == 1.0)
        return cls(**fields, plan=plan, wall_time=wall_time, switch_time=switch_time)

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


_LOGGED = (
    "t",
    "q",
    "v",
    "q_desired",
    "v_desired",
    "torque",
    "contact",
    "tool_joint",
    "tool_force",
    "mode",
)


def ReadPumaRun(built: PumaMassageDiagram, context, wall_time: float = 0.0) -> PumaRun:
    """The logged signals of a run of `built` (its loggers read from the root `context`)."""

    def log(name):
        logger = built.loggers[name]
        return logger.FindLog(context).sample_times(), logger.FindLog(context).data().T

    t, state = log("state")
    _, desired = log("desired")
    _, torque = log("torque")
    _, contact = log("contact")
    _, tool_force = log("tool_force")
    _, mode = log("mode")
    n = min(len(t), len(desired), len(torque), len(contact), len(tool_force), len(mode))
    tool_force, mode_log = tool_force[:n, 0], mode[:n, 0]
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
