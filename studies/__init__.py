"""Registered studies: each runs scenarios, writes CSV, PNG and summary.json into a folder.

A study module defines NAME, DESCRIPTION, `run(out_dir, *, quick, overrides, progress) ->
summary dict`, and `claims(summary) -> list[ClaimResult]` for the reproduction report.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from workbench.errors import bad_value

_MODULES = [
    "workbench.studies.puma_position",
    "workbench.studies.puma_force",
    "workbench.studies.puma_force_gains",
    "workbench.studies.puma_knots",
    "workbench.studies.puma_tissue",
    "workbench.studies.puma_breathing",
    "workbench.studies.mango_workspace",
    "workbench.studies.mango_carry",
    "workbench.studies.mango_sweep",
    "workbench.studies.snake_tunnel",
    "workbench.studies.snake_links",
]


def studies() -> dict[str, ModuleType]:
    """All registered study modules by NAME."""
    modules = [importlib.import_module(m) for m in _MODULES]
    return {m.NAME: m for m in modules}


def get_study(name: str) -> ModuleType:
    registry = studies()
    if name not in registry:
        raise bad_value("study", name, f"unknown; valid names: {', '.join(sorted(registry))}")
    return registry[name]
