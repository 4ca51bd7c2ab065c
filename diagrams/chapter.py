"""The chapter interface: what every chapter gives the workbench, and one way to run any of them.

Each chapter module (`puma_massage`, `mango_carry`, `snake_tunnel`) defines one `Chapter`
record, `CHAPTER`; the registry (`workbench.diagrams`) finds a scenario's chapter by the
`chapter:` key of its YAML file. The command line and the studies run a scenario through
`Simulate` and the record's `read_run`, so a new chapter is a new module with its record,
and a new scenario is a new YAML file. A chapter's Diagram is its station, controllers and
monitors, each a Diagram of its own, plugged together by port name (`ConnectByName`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, System


class BuiltDiagram(Protocol):
    """What a chapter's Diagram builder returns: the Diagram and the handles to read a run."""

    diagram: Diagram
    meshcat: Any
    """`workbench.viz.meshcat_tools.MeshcatHandles` when built with a Meshcat, else None."""

    def CreateInitialContext(self) -> Context:
        """The context a run starts from (the Diagram's default context, or one set up for it)."""


@dataclass(frozen=True)
class Chapter:
    """One model problem of the dissertation, as the workbench runs it.

    Attributes:
        name: the word a scenario file names it by (`chapter: puma`).
        number: the dissertation's chapter.
        title: one line for listings.
        schema: the typed scenario dataclass (fields with units and ranges).
        plan: scenario → the planned path or programme; raises `WorkbenchInputError` on an
            unreachable or infeasible one, before anything is built.
        make_station: scenario → (Diagram, station handles): the plant and everything that acts
            on it, and nothing that only watches (the benchmarks' bare Diagram).
        make_diagram: (scenario, *, meshcat) → `BuiltDiagram`: the station with its monitors,
            sensors and loggers.
        read_run: (built, context, wall_time) → the chapter's run record (logged arrays).
        metrics: (run, scenario) → the chapter's standard metrics of one run (plain data).
    """

    name: str
    number: int
    title: str
    schema: type
    plan: Callable
    make_station: Callable
    make_diagram: Callable
    read_run: Callable
    metrics: Callable


def ConnectByName(builder: DiagramBuilder, sources: Sequence[System], sink: System) -> None:
    """Feeds every input port of `sink` from the output port of the same name of the first of
    `sources` that has one: how a chapter's station, controllers and monitors plug together.

    Raises RuntimeError naming the port when no source has it (a wiring bug, not bad input).
    """
    for i in range(sink.num_input_ports()):
        port = sink.get_input_port(i)
        source = next((s for s in sources if s.HasOutputPort(port.get_name())), None)
        if source is None:
            raise RuntimeError(f"{sink.get_name()}: no output port named {port.get_name()!r}")
        builder.Connect(source.GetOutputPort(port.get_name()), port)


def AddStationAndControllers(builder: DiagramBuilder, station: Diagram, controllers: Diagram):
    """Adds a station Diagram and its controllers' Diagram, each one's inputs fed by name from
    the other's outputs (`ConnectByName`)."""
    builder.AddSystem(station)
    builder.AddSystem(controllers)
    ConnectByName(builder, [controllers], station)
    ConnectByName(builder, [station], controllers)


def Simulate(
    chapter: Chapter,
    scenario,
    *,
    meshcat: Meshcat | None = None,
    record: bool = False,
    progress: bool | None = None,
):
    """Builds `scenario`'s Diagram, runs it for the scenario's duration and reads the run.

    Returns (run, built): the chapter's run record and the `BuiltDiagram` it came from.
    `record` starts the Meshcat recording once the Simulator is initialised, so a replay holds
    exactly the simulated run.
    """
    from workbench.simulation import RunDiagram

    built = chapter.make_diagram(scenario, meshcat=meshcat)
    start = time.perf_counter()
    simulator = RunDiagram(
        built.diagram,
        scenario.sim_duration,
        context=built.CreateInitialContext(),
        label=built.diagram.get_name(),
        progress=progress,
        recording=built.meshcat if record else None,
        config=scenario.simulator,
    )
    wall = time.perf_counter() - start
    return chapter.read_run(built, simulator.get_context(), wall), built


__all__ = ["AddStationAndControllers", "BuiltDiagram", "Chapter", "ConnectByName", "Simulate"]
