"""One Diagram per chapter, and the registry of named scenarios.

A scenario is a YAML file in `scenarios/` whose `chapter:` key names its chapter (`puma`,
`mango` or `snake`); its other keys are fields of that chapter's typed schema. The registry
is the folder's listing: adding a scenario is adding a file. A scenario file elsewhere on disk
names its chapter the same way, or starts from a registered scenario with `base: NAME` and
changes some of its fields (`resolve_scenario`).
"""

from __future__ import annotations

if not __name__.startswith("workbench."):
    raise ImportError("import this folder as workbench.diagrams (pyproject.toml maps it there)")

import functools
import importlib
import os
from dataclasses import dataclass
from pathlib import Path

from workbench.errors import bad_value
from workbench.scenario_io import load_scenario, read_header, read_mapping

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
    base: ScenarioEntry | None = None
    """The registered scenario whose fields `file` changes (`base:` in the file), if any."""

    @property
    def chapter(self):
        """The chapter's `Chapter` record (imports its module on first use)."""
        return get_chapter(self.chapter_name)

    @property
    def schema(self) -> type:
        return self.chapter.schema

    def load(self, overrides: dict | None = None):
        """The scenario read from its file (over its base's fields, if it has a base), with
        dotted overrides applied and validated."""
        base = self.base.file if self.base is not None else None
        return load_scenario(self.schema, self.file, overrides, base=base)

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


def is_scenario_path(name_or_path: str) -> bool:
    """Whether a command-line scenario argument names a file rather than a registered scenario:
    it ends in .yaml or .yml, or holds a path separator."""
    separators = [os.sep, "/"] + ([os.altsep] if os.altsep else [])
    return name_or_path.endswith((".yaml", ".yml")) or any(c in name_or_path for c in separators)


def resolve_scenario(name_or_path: str) -> ScenarioEntry:
    """The scenario a command line names: a registered name, or a scenario file anywhere on disk
    (`is_scenario_path`). The file names its chapter (`chapter: puma|mango|snake`), or starts
    from a registered scenario (`base: NAME`) whose fields it changes: a mapping merges field
    by field into the base's, anything else (a list too) replaces the base's value. The
    entry's `load(overrides)` applies base, file and overrides in that order.

    Raises one line (`WorkbenchInputError`) for an unknown name, a missing or unreadable file,
    a file with neither `chapter` nor `base`, an unknown chapter or base, a `chapter` other
    than its base's, and a base that has a base of its own (bases do not chain).
    """
    if not is_scenario_path(name_or_path):
        return get_scenario(name_or_path)
    path = Path(name_or_path)
    if not path.exists():
        raise bad_value(
            "scenario file",
            name_or_path,
            "not found; a scenario is an existing .yaml file or a registered name "
            "(`workbench list`)",
        )
    data = read_mapping(path)
    chapter, base_name = data.get("chapter"), data.get("base")
    if chapter is None and base_name is None:
        raise bad_value(
            "scenario file",
            name_or_path,
            f"a file that names its chapter (chapter: {' | '.join(CHAPTER_MODULES)}) or the "
            "registered scenario it starts from (base: NAME); it has neither",
        )
    if chapter is not None and not (isinstance(chapter, str) and chapter in CHAPTER_MODULES):
        raise bad_value("chapter", chapter, f"one of {', '.join(CHAPTER_MODULES)}")
    base = None
    if base_name is not None:
        registry = scenarios()
        if not isinstance(base_name, str) or base_name not in registry:
            what = "a registered scenario, not a file" if _looks_like_file(base_name) else "unknown"
            raise bad_value(
                "base", base_name, f"{what}; valid names: {', '.join(sorted(registry))}"
            )
        base = registry[base_name]
        if "base" in read_header(base.file):
            raise bad_value("base", base_name, "a scenario without a base (bases do not chain)")
        if chapter is not None and chapter != base.chapter_name:
            raise bad_value(
                "chapter", chapter, f"{base.chapter_name}, the chapter of base {base_name}"
            )
    description = data.get("description", base.description if base is not None else "")
    return ScenarioEntry(
        name=name_or_path,
        file=path,
        chapter_name=chapter if chapter is not None else base.chapter_name,
        description=str(description),
        base=base,
    )


def _looks_like_file(value) -> bool:
    return isinstance(value, str) and is_scenario_path(value)


__all__ = [
    "CHAPTER_MODULES",
    "SCENARIO_DIR",
    "ScenarioEntry",
    "get_chapter",
    "get_scenario",
    "is_scenario_path",
    "resolve_scenario",
    "scenarios",
]
