"""Studies' own work on a pool of processes: how `reproduce` writes tables and plots on every
core once their cases are in the case cache.

After `reproduce`'s one pool of cases (`workbench.sweeps.prefetch`), what is left of each
study is its own work: reading its cases from the cache, tables, figures, summary.json. That
is serial Python (matplotlib, numpy), from 1 s to over a minute a study, and run one study
after another it keeps one core busy. `write_studies` runs the studies in worker processes
instead, the costliest first, each as it would run in this process: under the user's case
cache (with --fresh as the command says), into its own folder, its sweep in the worker
itself (a case missing from the cache is run there, serially).

A study is run in a worker only if its `run` function can be imported there by name
(`importable_name`); any other is the caller's to run in its own process.
"""

from __future__ import annotations

import base64
import importlib
import pickle
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from workbench.errors import WorkbenchInputError


@dataclass(frozen=True)
class StudyJob:
    """One study to write: `run(out, quick=quick, executor="serial")` under the case cache
    (`fresh`: its cases recomputed)."""

    name: str
    run: Callable
    out: Path
    quick: bool = False
    fresh: bool = False


@dataclass(frozen=True)
class StudyOutcome:
    """What a study's run gave: its summary, or the one line of its failure."""

    name: str
    summary: dict | None
    error: str
    seconds: float
    note: str = ""
    """E.g. " (12 of 12 cases from the cache)"."""
    traceback: str = ""

    @property
    def ok(self) -> bool:
        return not self.error


def importable_name(fn: Callable) -> str | None:
    """ "module:qualname" of `fn` if importing it by that name gives `fn` itself, else None
    (a closure, a lambda, a function of a script)."""
    module, qualname = getattr(fn, "__module__", None), getattr(fn, "__qualname__", "")
    if not module or module == "__main__" or "<" in qualname:
        return None
    try:
        found = _resolve(f"{module}:{qualname}")
    except (ImportError, AttributeError):
        return None
    return f"{module}:{qualname}" if found is fn else None


def _resolve(name: str) -> Callable:
    module, _, qualname = name.partition(":")
    fn = importlib.import_module(module)
    for part in qualname.split("."):
        fn = getattr(fn, part)
    return fn


def run_study(params: dict) -> dict:
    """Worker side: one study's run, its summary pickled (as text: a case's metrics are
    scalars), so that its claims see what they would in this process, numpy arrays and
    all. Module-level, so that the pool's workers can import it."""
    from workbench.sweeps import cache as cache_module

    run = _resolve(params["run"])
    try:
        with cache_module.use(cache_module.CaseCache.default(), fresh=params["fresh"]) as cache:
            summary = run(Path(params["out"]), quick=params["quick"], executor="serial")
    except WorkbenchInputError as e:  # the command's exit 2, not a failed study
        return {"input_error": str(e)}
    except Exception as e:  # noqa: BLE001 — the whole message, as the command prints it
        message = f"{type(e).__name__}: {e}"
        return {"study_error": message, "study_traceback": traceback.format_exc()}
    looked_up = cache.hits + cache.misses
    note = f" ({cache.hits} of {looked_up} cases from the cache)" if cache.hits else ""
    return {"summary": base64.b64encode(pickle.dumps(summary)).decode("ascii"), "note": note}


def write_studies(
    jobs: Sequence[StudyJob], *, workers: int | None = None
) -> Iterator[StudyOutcome]:
    """Runs `jobs` (each `run` importable by name) on a process pool of `workers` (default
    one per core), in the order given; yields each outcome as it finishes.

    Raises:
        WorkbenchInputError: a study refused its input (after the others have finished).
    """
    from workbench.sweeps import make_executor
    from workbench.sweeps.space import Case

    if not jobs:
        return
    tasks = []
    for i, job in enumerate(jobs):
        name = importable_name(job.run)
        if name is None:
            raise ValueError(f"study {job.name}: its run function cannot be imported by name")
        params = {"run": name, "out": str(job.out), "quick": job.quick, "fresh": job.fresh}
        tasks.append(Case(i, job.name, params))
    count = min(len(jobs), workers or _cores())
    refused = None
    for raw in make_executor("process", workers=count).run(run_study, tasks):
        job, metrics = jobs[raw["index"]], raw["metrics"]
        if "input_error" in metrics:
            refused = refused or metrics["input_error"]
            continue
        ok = raw["status"] == "ok" and "study_error" not in metrics
        error = metrics.get("study_error") or raw["error"] or "the study failed"
        yield StudyOutcome(
            name=job.name,
            summary=pickle.loads(base64.b64decode(metrics["summary"])) if ok else None,
            error="" if ok else error,
            seconds=raw["wall_time_s"],
            note=metrics.get("note", "") if ok else "",
            traceback=metrics.get("study_traceback", "") or raw.get("traceback", ""),
        )
    if refused is not None:
        raise WorkbenchInputError(refused)


def _cores() -> int:
    import os

    return os.cpu_count() or 1


__all__ = ["StudyJob", "StudyOutcome", "importable_name", "run_study", "write_studies"]
