"""Registered studies: every module of this package that defines a `STUDY` record.

A study runs scenarios and writes CSV, PNG and summary.json into a folder of its own
(`workbench.studies.study.Study`); adding one is adding a module with its record.
"""

from __future__ import annotations

if not __name__.startswith("workbench."):
    raise ImportError("import this folder as workbench.studies (pyproject.toml maps it there)")

import functools
import importlib
import pkgutil

from workbench.errors import bad_value
from workbench.studies.study import Study, StudyCases


@functools.cache
def studies() -> dict[str, Study]:
    """All registered studies by name, in the order `reproduce` runs them: by chapter, then
    by name."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        if isinstance(getattr(module, "STUDY", None), Study):
            found.append(module.STUDY)
    return {s.name: s for s in sorted(found, key=lambda s: (s.chapter, s.name))}


def get_study(name: str) -> Study:
    """The study called `name`: its own module first (study `a-b` lives in `a_b.py`), so a
    command on one study imports only that one; the whole registry only to list the names."""
    if isinstance(name, str) and name.replace("-", "_").isidentifier():
        try:
            module = importlib.import_module(f"{__name__}.{name.replace('-', '_')}")
        except ModuleNotFoundError:
            module = None
        study = getattr(module, "STUDY", None)
        if isinstance(study, Study) and study.name == name:
            return study
    registry = studies()
    if name not in registry:
        raise bad_value("study", name, f"unknown; valid names: {', '.join(sorted(registry))}")
    return registry[name]


__all__ = ["Study", "StudyCases", "get_study", "studies"]
