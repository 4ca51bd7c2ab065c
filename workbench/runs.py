"""Run folders: what `workbench run ... --out DIR` writes, so a run can be rerun and compared.

A run folder holds

- ``timeseries.csv``: the run's logged columns (`run.columns()`);
- ``scenario.yaml``: the effective scenario with its ``chapter:`` and every field written out
  (Drake's ``plant:`` and ``simulator:`` configs, poses as schema Transforms), so that
  ``workbench run DIR/scenario.yaml --out DIR2`` writes the same ``timeseries.csv`` byte for
  byte;
- ``summary.json``: ``{"kind": "run", "scenario", "chapter", "duration_s", "wall_time_s",
  "real_time_factor", "metrics", "overrides", "provenance"}``, the metrics being the chapter's
  standard ones (`Chapter.metrics`).

The folder is written whole or not at all (see `write_run_folder`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from workbench.outputs import atomic_directory, provenance, remove_stale, write_csv, write_json
from workbench.scenario_io import dump_scenario, scenario_to_dict

RUN_FILES = ("timeseries.csv", "scenario.yaml", "summary.json")
"""The files of a run folder, in the order they are put in place (summary.json last)."""


def scenario_data(scenario, chapter) -> dict:
    """The effective scenario as plain data that `resolve_scenario` reads back: `chapter`
    first, then every field of the schema in its order."""
    data = {"chapter": chapter.name, **scenario_to_dict(scenario)}
    # `duration: null` means "the path's own length"; the number says how long this run was,
    # and a file whose path is edited afterwards still reruns that long.
    data["duration"] = float(scenario.sim_duration)
    return data


def scenario_text(scenario, chapter, *, source: str | None = None) -> str:
    """scenario.yaml's text: a comment on where it came from, then `scenario_data` as YAML."""
    origin = f"# (of `workbench run {source}`)\n" if source and "\n" not in source else ""
    return (
        "# The effective scenario of a run, every field written out: `workbench run THIS_FILE`\n"
        "# reruns it; a variant is shorter as a file with `base: NAME` and the fields it changes.\n"
        + origin
        + dump_scenario(scenario_data(scenario, chapter))
    )


def run_summary(entry_name: str, scenario, run, chapter, overrides: dict | None = None) -> dict:
    """summary.json's content for one run (the chapter's standard metrics computed here)."""
    simulated = float(run.t[-1])
    return {
        "kind": "run",
        "scenario": entry_name,
        "chapter": chapter.name,
        "duration_s": simulated,
        "wall_time_s": float(run.wall_time),
        "real_time_factor": simulated / max(float(run.wall_time), 1e-9),
        "metrics": chapter.metrics(run, scenario),
        "overrides": dict(overrides or {}),
        "provenance": provenance(),
    }


def write_run_folder(
    folder: Path | str,
    entry_name: str,
    scenario,
    run,
    chapter,
    overrides: dict | None = None,
) -> Path:
    """Writes a run folder (`RUN_FILES`) for `run` of `scenario` and returns its path.

    `entry_name` is the scenario name or file the run was asked for, `chapter` its `Chapter`
    record, `overrides` the dotted overrides applied on top (recorded, not applied again:
    `scenario` already holds them). The files are written into a temporary folder first, so
    an interrupted or failed write leaves the earlier folder as it was. A new folder, or one
    holding only an earlier run's files, is replaced whole (`outputs.atomic_directory`); a
    folder that also holds other files keeps them, and gets the new run's files moved in one
    by one, summary.json last and the old one removed first, so a summary.json present
    always describes the timeseries.csv beside it.
    """
    folder = Path(folder)
    text = scenario_text(scenario, chapter, source=entry_name)
    summary = run_summary(entry_name, scenario, run, chapter, overrides)

    def fill(where: Path) -> None:
        write_csv(where / "timeseries.csv", run.columns())
        (where / "scenario.yaml").write_text(text, encoding="utf-8")
        write_json(where / "summary.json", summary)

    if _replaceable(folder):
        with atomic_directory(folder.absolute()) as tmp:
            fill(tmp)
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    remove_stale(folder / "run")  # staging folders `.run.<pid>.*` of killed processes
    stage = Path(tempfile.mkdtemp(prefix=f".run.{os.getpid()}.", dir=folder))
    try:
        fill(stage)
        (folder / "summary.json").unlink(missing_ok=True)
        for name in RUN_FILES:
            os.replace(stage / name, folder / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return folder


def _replaceable(folder: Path) -> bool:
    """Whether `folder` may be replaced whole: it does not exist, or holds nothing but a run's
    files (never a user's folder such as `--out .`, nor one a replay was recorded into), and
    its parent takes the temporary sibling."""
    folder = folder.absolute()
    cwd = Path.cwd()
    if not folder.name or folder.is_symlink() or folder == cwd or folder in cwd.parents:
        return False  # replacing the working folder would leave the process in a deleted one
    if not folder.exists():
        return True
    return (
        folder.is_dir()
        and all(p.name in RUN_FILES and p.is_file() for p in folder.iterdir())
        and os.access(folder.parent, os.W_OK | os.X_OK)
    )


__all__ = ["RUN_FILES", "run_summary", "scenario_data", "scenario_text", "write_run_folder"]
