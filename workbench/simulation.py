"""Running a closed Diagram: a Simulator advanced in chunks, with progress and a NaN guard."""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Diagram

from workbench.errors import SimulationDiverged
from workbench.progress import Progress


def RunDiagram(
    diagram: Diagram,
    duration: float,
    *,
    context=None,
    label: str = "simulate",
    progress: bool | None = None,
    chunks: int = 50,
    recording=None,
    config: SimulatorConfig | None = None,
) -> Simulator:
    """Simulates `diagram` from `context` (default: its default context) for `duration` s.

    `config` (Drake's SimulatorConfig, the scenario's `simulator:` field): the integrator and
    the real-time pacing; None leaves the Simulator's defaults.

    `recording` (workbench.viz.meshcat_tools.MeshcatHandles or None): Meshcat handles whose
    recording starts after Initialize, so a replay holds exactly the simulated run.
    Progress goes to stderr when it is a terminal (or when `progress` is True).
    """
    simulator = Simulator(diagram, context) if context is not None else Simulator(diagram)
    if config is not None:
        ApplySimulatorConfig(config, simulator)
    simulator.Initialize()
    if recording is not None:
        from workbench.viz.meshcat_tools import start_recording

        start_recording(recording)
    root = simulator.get_context()
    bar = Progress(label, total=duration, unit="s", enabled=progress)
    t0 = root.get_time()
    for k in range(1, chunks + 1):
        t = t0 + duration * k / chunks
        try:
            simulator.AdvanceTo(t)
        except RuntimeError as e:
            bar.close()
            raise SimulationDiverged(
                f"{label}: solver failed at t = {root.get_time():.4f} s: {e}"
            ) from e
        if not _state_is_finite(root):
            bar.close()
            raise SimulationDiverged(f"{label}: state is not finite at t = {t:.4f} s")
        bar.update(t - t0)
    bar.close()
    return simulator


def _state_is_finite(context) -> bool:
    groups = context.get_discrete_state()
    for i in range(context.num_discrete_state_groups()):
        if not np.all(np.isfinite(groups.get_vector(i).value())):
            return False
    return bool(np.all(np.isfinite(context.get_continuous_state_vector().CopyToVector())))
