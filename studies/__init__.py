"""Registered studies: each runs scenarios, writes CSV, PNG and summary.json into a folder.

A study module defines NAME, DESCRIPTION, `run(out_dir, *, quick, overrides, progress) ->
summary dict`, and `claims(summary) -> list[ClaimResult]` for the reproduction report.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from workbench.errors import bad_value

_MODULES = [
    "studies.puma_position",
    "studies.puma_force",
    "studies.puma_force_gains",
    "studies.puma_knots",
    "studies.puma_tissue",
    "studies.puma_breathing",
    "studies.mango_workspace",
    "studies.mango_carry",
    "studies.mango_sweep",
    "studies.snake_tunnel",
    "studies.snake_links",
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
