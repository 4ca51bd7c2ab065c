"""One Diagram per chapter, and the registry of named scenarios.

A scenario is a YAML file in `scenarios/` whose `chapter:` key names its chapter (`puma`,
`mango` or `snake`); its other keys are fields of that chapter's typed schema. The registry
is the folder's listing: adding a scenario is adding a file.
"""

from __future__ import annotations

if not __name__.startswith("workbench."):
    raise ImportError("import this folder as workbench.diagrams (pyproject.toml maps it there)")

import functools
import importlib
from dataclasses import dataclass
from pathlib import Path

from workbench.errors import bad_value
from workbench.scenario_io import load_scenario, read_header

SCENARIO_DIR = Path(__file__).with_name("scenarios")

CHAPTER_MODULES = {
    "puma": "workbench.diagrams.puma_massage",
    "mango": "workbench.diagrams.mango_carry",
    "snake": "workbench.diagrams.snake_tunnel",
}
"""Each chapter's module, which defines its `CHAPTER` record (`workbench.diagrams.chapter`)."""


@functools.cache
def get_chapter(name: str):
    """The `Chapter` record of a chapter by the word a scenario file names it with."""
    if name not in CHAPTER_MODULES:
        raise bad_value("chapter", name, f"one of {', '.join(CHAPTER_MODULES)}")
    return importlib.import_module(CHAPTER_MODULES[name]).CHAPTER


@dataclass(frozen=True)
class ScenarioEntry:
    """A scenario file and its chapter: load it, plan it, build it, run it."""

    name: str
    file: Path
    chapter_name: str
    description: str = ""

    @property
    def chapter(self):
        """The chapter's `Chapter` record (imports its module on first use)."""
        return get_chapter(self.chapter_name)

    @property
    def schema(self) -> type:
        return self.chapter.schema

    def load(self, overrides: dict | None = None):
        """The scenario read from its file, with dotted overrides applied and validated."""
        return load_scenario(self.schema, self.file, overrides)

    def plan(self, scenario):
        """The planned path (raises naming an unreachable knot or a tunnel past its limits)."""
        return self.chapter.plan(scenario)

    def check(self, overrides: dict | None = None):
        """The scenario loaded and its path planned (raises on bad input), without a Diagram:
        studies call it before they start workers."""
        scenario = self.load(overrides)
        self.plan(scenario)
        return scenario

    def build(self, scenario, *, meshcat=None):
        """The scenario's full Diagram (station, controllers, monitors, loggers)."""
        return self.chapter.make_diagram(scenario, meshcat=meshcat)

    def simulate(self, scenario, *, meshcat=None, record=False, progress=None):
        """Builds and runs the scenario: (the chapter's run record, the built Diagram)."""
        from workbench.diagrams.chapter import Simulate

        return Simulate(self.chapter, scenario, meshcat=meshcat, record=record, progress=progress)


def _entry(file: Path) -> ScenarioEntry:
    header = read_header(file)
    return ScenarioEntry(
        name=file.stem,
        file=file,
        chapter_name=str(header.get("chapter", "")),
        description=str(header.get("description", "")),
    )


def scenarios() -> dict[str, ScenarioEntry]:
    """All registered scenarios by name: every `*.yaml` file in `SCENARIO_DIR`."""
    return {f.stem: _entry(f) for f in sorted(SCENARIO_DIR.glob("*.yaml"))}


def get_scenario(name: str) -> ScenarioEntry:
    registry = scenarios()
    if name not in registry:
        raise bad_value("scenario", name, f"unknown; valid names: {', '.join(sorted(registry))}")
    return registry[name]


__all__ = [
    "CHAPTER_MODULES",
    "SCENARIO_DIR",
    "ScenarioEntry",
    "get_chapter",
    "get_scenario",
    "scenarios",
]
