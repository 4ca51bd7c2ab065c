"""One Diagram builder per chapter, and the registry of named scenarios.

A scenario is a YAML file in `diagrams/scenarios/` read into its chapter's typed schema.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydrake.common.yaml import yaml_load

from workbench.errors import bad_value
from workbench.scenario_io import load_scenario

SCENARIO_DIR = Path(__file__).with_name("scenarios")


@dataclass(frozen=True)
class ScenarioEntry:
    """A named scenario: its file, schema, and the chapter's builder and runner."""

    name: str
    chapter: int
    schema: type
    build: Callable  # (scenario, *, meshcat) -> built diagram handles
    simulate: Callable  # (scenario, *, meshcat, record, progress) -> (run, built)
    plan: Callable  # (scenario) -> the planned path (raises on an unreachable one)

    @property
    def file(self) -> Path:
        return SCENARIO_DIR / f"{self.name}.yaml"

    @property
    def description(self) -> str:
        try:
            data = yaml_load(filename=str(self.file)) or {}
        except Exception as e:  # a broken file must not break `workbench list`
            return f"(unreadable: {' '.join(str(e).split())[:80]})"
        return str(data.get("description", "")) if isinstance(data, dict) else "(unreadable)"

    def check(self, overrides: dict | None = None):
        """The scenario loaded and its path planned (raises on bad input), without a Diagram:
        studies call it before they start workers."""
        scenario = self.load(overrides)
        self.plan(scenario)
        return scenario

    def load(self, overrides: dict | None = None):
        """The scenario read from its file, with dotted overrides applied and validated."""
        return load_scenario(self.schema, self.file, overrides)


def _puma_entries() -> list[ScenarioEntry]:
    from workbench.diagrams.puma_massage import (
        MakePumaMassageDiagram,
        PlanPumaPath,
        SimulatePumaMassage,
    )
    from workbench.diagrams.puma_scenario import PumaScenario

    names = [
        "puma-sphere-position",
        "puma-zsurface-position",
        "puma-sphere-force",
        "puma-zsurface-force",
        "puma-sphere-breathing",
    ]
    return [
        ScenarioEntry(n, 1, PumaScenario, MakePumaMassageDiagram, SimulatePumaMassage, PlanPumaPath)
        for n in names
    ]


def _mango_entries() -> list[ScenarioEntry]:
    from workbench.diagrams.mango_carry import (
        MakeMangoCarryDiagram,
        PlanMangoCarry,
        SimulateMangoCarry,
    )
    from workbench.diagrams.mango_scenario import MangoScenario

    return [
        ScenarioEntry(
            n, 2, MangoScenario, MakeMangoCarryDiagram, SimulateMangoCarry, PlanMangoCarry
        )
        for n in ("mango-carry", "mango-carry-3")
    ]


def _snake_entries() -> list[ScenarioEntry]:
    from workbench.diagrams.snake_scenario import SnakeScenario
    from workbench.diagrams.snake_tunnel import (
        MakeSnakeTunnelDiagram,
        PlanSnakePath,
        SimulateSnakeTunnel,
    )

    return [
        ScenarioEntry(
            n, 3, SnakeScenario, MakeSnakeTunnelDiagram, SimulateSnakeTunnel, PlanSnakePath
        )
        for n in ("snake-tunnel-lab", "snake-tunnel-um")
    ]


def scenarios() -> dict[str, ScenarioEntry]:
    """All registered scenarios by name."""
    return {e.name: e for e in [*_puma_entries(), *_mango_entries(), *_snake_entries()]}


def get_scenario(name: str) -> ScenarioEntry:
    registry = scenarios()
    if name not in registry:
        raise bad_value("scenario", name, f"unknown; valid names: {', '.join(sorted(registry))}")
    return registry[name]


__all__ = ["SCENARIO_DIR", "ScenarioEntry", "get_scenario", "scenarios"]
