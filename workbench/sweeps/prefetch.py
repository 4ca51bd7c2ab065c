"""Several sweeps' cases on one pool, into the case cache: how `reproduce` keeps both cores busy.

Run one after another, each study's sweep starts its own workers (each imports pydrake) and
ends on its longest case with the other cores idle; a study of three runs used one core
throughout. `prefetch` takes the cases of every sweep at once, runs those the cache does not
hold as one queue on one pool, the costliest first (so the last cases to finish are short
ones), and stores each finished case in the cache. Each sweep's own `run_sweep` then finds
its cases there and only writes its tables and plots; nothing about a case's result depends
on where or when it ran, so its numbers are the same either way.

A case that fails here is not stored: its sweep runs it again and records the failure as
its own.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from workbench.progress import Progress
from workbench.sweeps.cache import CaseCache
from workbench.sweeps.engine import _store, declared_cases, make_executor
from workbench.sweeps.results import make_record
from workbench.sweeps.space import Case, ParameterSpace


@dataclass(frozen=True)
class Job:
    """One sweep to prefetch: `run_sweep(fn, space, fixed=fixed)`'s cases, with the
    estimated seconds of one of them (`cost`) to order the queue."""

    fn: Callable
    space: ParameterSpace | Sequence[Mapping]
    fixed: Mapping | None = None
    cost: float = 0.0


@dataclass(frozen=True)
class PrefetchReport:
    cases: int
    """Cases declared by all the jobs."""
    cached: int
    """Of those, already in the cache."""
    ran: int
    failed: int
    """Cases run here that did not finish "ok" (their sweeps run them again)."""
    failed_jobs: frozenset[int] = frozenset()
    """Indices (in `jobs`) of the jobs with such a case."""


def run_named(params: dict):
    """The case function named `params["fn"]` ("module:qualname") on `params["params"]`: the
    one function a pool of mixed jobs is given."""
    module, _, qualname = params["fn"].partition(":")
    fn = importlib.import_module(module)
    for part in qualname.split("."):
        fn = getattr(fn, part)
    return fn(params["params"])


def prefetch(
    jobs: Sequence[Job],
    cache: CaseCache,
    *,
    fresh: bool = False,
    executor: str | None = None,
    workers: int | None = None,
    dask: str | None = None,
    progress: bool | None = None,
    label: str = "cases",
) -> PrefetchReport:
    """Runs every case of `jobs` that `cache` does not hold (all of them when `fresh`) on
    one executor, costliest first, and stores each "ok" one in `cache`."""
    lookup = CaseCache(cache.folder)  # its own counters: the sweeps count their own hits
    queue: list[tuple[float, Case, Callable, str, str, int]] = []
    total = 0
    for number, job in enumerate(jobs):
        name = f"{job.fn.__module__}:{job.fn.__qualname__}"
        for case in declared_cases(job.fn, job.space, job.fixed):
            total += 1
            key = lookup.key(job.fn, case.params)
            if not fresh and lookup.load(key) is not None:
                continue
            queue.append((job.cost, case, job.fn, key, name, number))
    queue.sort(key=lambda item: -item[0])  # stable: a job's cases keep their order
    tasks = [
        Case(i, case.id, {"fn": name, "params": case.params})
        for i, (_, case, _, _, name, _) in enumerate(queue)
    ]
    failed, failed_jobs = 0, set()
    if tasks:
        runner = make_executor(executor, workers=workers, dask=dask)
        bar = Progress(label, len(tasks), "cases", enabled=progress)
        try:
            for done, raw in enumerate(runner.run(run_named, tasks), start=1):
                _, case, _, key, _, number = queue[raw["index"]]
                record = make_record(case, raw)
                if not record.ok:
                    failed += 1
                    failed_jobs.add(number)
                elif cache is not None:  # None once a store failed (one warning, as sweeps do)
                    cache = _store(cache, key, record)
                bar.update(done)
        finally:
            bar.close()
    return PrefetchReport(
        cases=total,
        cached=total - len(tasks),
        ran=len(tasks),
        failed=failed,
        failed_jobs=frozenset(failed_jobs),
    )


__all__ = ["Job", "PrefetchReport", "prefetch", "run_named"]
