"""`run_sweep`: run a case function over a parameter space and write one table of results.

    from workbench.sweeps import Grid, run_sweep
    result = run_sweep(mymodule.simulate_case, Grid(k_pf=[0.5, 1, 2]), out_dir=folder)
    result.metric("max_force_error")[result.ok]

The case function builds its own Drake Diagram inside the worker from plain parameters
(Diagrams and Contexts do not pickle) and must be a module-level function, importable by
name, so process and Dask workers can find it.

Outputs in `out_dir` (the caller's folder, typically a `workbench.outputs.atomic_directory`):
    cases.csv             a row per case in declared order: index, id, parameters, metrics,
                          status (ok | error | diverged), error (one line), wall_time_s,
                          cached (true when taken from the case cache)
    series/<case_id>.csv  the case's time series, if it returned any
    errors.txt            tracebacks of failed cases (only when some case failed)
"""

from __future__ import annotations

import contextlib
import importlib
import os
import re
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from workbench.errors import bad_value
from workbench.progress import Progress
from workbench.sweeps import cache as case_cache
from workbench.sweeps.executors import (
    START_METHODS,
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
)
from workbench.sweeps.results import (
    CaseRecord,
    SweepResult,
    make_record,
    metric_names,
    write_cases_csv,
    write_series_csv,
)
from workbench.sweeps.space import (
    Case,
    CaseList,
    ParameterSpace,
    check_name,
    check_value,
)

DEFAULT_MAX_TASKS_PER_CHILD = 20
_EXECUTORS = "'serial', 'process' or 'process:N' (N ≥ 1 workers)"
_DASK = "'local:N' (N ≥ 1 workers) or a scheduler address 'tcp://HOST:PORT'"


def run_sweep(
    fn: Callable,
    space: ParameterSpace | Sequence[Mapping],
    out_dir: Path | None = None,
    *,
    executor: str | None = None,
    workers: int | None = None,
    dask: str | None = None,
    max_tasks_per_child: int | None = DEFAULT_MAX_TASKS_PER_CHILD,
    start_method: str = "spawn",
    fixed: Mapping | None = None,
    progress: bool | None = None,
    label: str = "sweep",
    keep_series: bool = True,
    cache: case_cache.CaseCache | None = case_cache.DEFAULT,
    fresh: bool | None = None,
) -> SweepResult:
    """Runs `fn(params)` for every case of `space`; returns the records in declared order.

    Args:
        fn: module-level `fn(params: dict) -> CaseResult | dict`.
        space: a ParameterSpace, or a list of dicts (taken as a CaseList).
        out_dir: folder for cases.csv and series/ (created if missing); None writes nothing.
        executor: "serial", "process" (default) or "process:N".
        workers: process-pool size (default os.cpu_count()); "process:N" sets it too.
        dask: "local:N" or "tcp://HOST:PORT" runs on Dask distributed instead.
        max_tasks_per_child: cases a worker runs before it is replaced (Drake leaks a
            Diagram's Python systems, drake issue 22515); None never recycles.
        start_method: "spawn" or "forkserver" for the process pool (never "fork").
        fixed: parameters passed unchanged to every case (a name may not also be swept).
        progress: progress line on stderr; None = only when stderr is a terminal.
        label: progress-line label.
        keep_series: False drops each case's series from memory once written to out_dir.
        cache: a `CaseCache` to take finished cases from and store every "ok" case in as it
            finishes (an interrupted sweep then resumes), None for none; by default the one
            `workbench.sweeps.cache.use` set for this process, which is none unless a
            command (`workbench study`, `reproduce`) set one.
        fresh: recompute every case and overwrite its entry; None (default): as `use` set it
            when `cache` is the default, else False.
    """
    space = _as_space(space)
    cases = declared_cases(fn, space, fixed)
    param_names = tuple(space.names) + tuple(fixed or ())
    cache, fresh = case_cache.resolve(cache, fresh)
    runner = make_executor(
        executor,
        workers=workers,
        dask=dask,
        max_tasks_per_child=max_tasks_per_child,
        start_method=start_method,
    )

    series_dir = None
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)

    records: list[CaseRecord | None] = [None] * len(cases)
    keys, hits = _look_up(cache, fresh, fn, cases)
    todo = [c for c in cases if c.index not in hits]
    if hits:
        label = f"{label} ({len(hits)} of {len(cases)} cases from the cache)"
    bar = Progress(label, len(cases), "cases", enabled=progress, start=len(hits))

    def take(record: CaseRecord) -> None:
        nonlocal series_dir
        if record.series is not None and out_dir is not None:
            if series_dir is None:
                series_dir = out_dir / "series"
                series_dir.mkdir(exist_ok=True)
            write_series_csv(series_dir / f"{record.id}.csv", record.series)
            if not keep_series:
                record.series = None
        records[record.index] = record

    try:
        for index, raw in hits.items():
            take(_checked(make_record(cases[index], raw), param_names))
        bar.update(len(hits))
        if todo:  # an executor is started only for cases left to run
            with contextlib.closing(runner.run(fn, todo)) as stream:
                for done, raw in enumerate(stream, start=len(hits) + 1):
                    record = _checked(make_record(cases[raw["index"]], raw), param_names)
                    if cache is not None and record.ok and keys.get(record.index):
                        cache = _store(cache, keys[record.index], record)
                    take(record)
                    bar.update(done)
    finally:
        bar.close()

    missing = [c.id for c, r in zip(cases, records) if r is None]
    if missing:  # an executor bug, not a case failure
        raise RuntimeError(f"sweep finished without results for {missing[:5]}")
    result = SweepResult(records, param_names, metric_names(records, param_names), out_dir)
    if out_dir is not None:
        write_cases_csv(out_dir / "cases.csv", result)
        _write_errors(out_dir / "errors.txt", result)
    return result


def declared_cases(
    fn: Callable, space: ParameterSpace | Sequence[Mapping], fixed: Mapping | None = None
) -> list[Case]:
    """The cases `run_sweep(fn, space, fixed=fixed)` runs, each with the fixed parameters
    merged into its own (checked: raises naming a bad function, space or parameter)."""
    _check_importable(fn)
    space = _as_space(space)
    cases = space.cases()
    if not cases:
        raise bad_value("space", space, "at least one case")
    if fixed is not None and not isinstance(fixed, Mapping):
        raise bad_value("fixed", fixed, "a dict of parameter name → value, or None")
    if fixed:
        fixed = dict(fixed)
        for name, value in fixed.items():
            check_name(name)
            check_value(name, value)
            if name in space.names:
                raise bad_value(name, value, "a parameter that is either fixed or swept, not both")
        cases = [type(c)(c.index, c.id, {**c.params, **fixed}) for c in cases]
    return cases


def make_executor(
    executor: str | None = None,
    *,
    workers: int | None = None,
    dask: str | None = None,
    max_tasks_per_child: int | None = DEFAULT_MAX_TASKS_PER_CHILD,
    start_method: str = "spawn",
):
    """The executor object for the `run_sweep` arguments (validated)."""
    if max_tasks_per_child is not None and not _is_count(max_tasks_per_child):
        raise bad_value("max_tasks_per_child", max_tasks_per_child, "an integer ≥ 1, or None")
    if workers is not None and not _is_count(workers):
        raise bad_value("workers", workers, "an integer ≥ 1, or None for os.cpu_count()")
    if dask is not None:
        if executor is not None:
            raise bad_value("executor", executor, "None when dask is given (dask runs the cases)")
        return DaskExecutor(_check_dask(dask), max_tasks_per_child)
    executor = "process" if executor is None else executor
    if not isinstance(executor, str):
        raise bad_value("executor", executor, _EXECUTORS)
    if executor == "serial":
        return SerialExecutor()
    match = re.fullmatch(r"process(?::(\d+))?", executor)
    if match is None:
        raise bad_value("executor", executor, _EXECUTORS)
    if match.group(1) is not None:
        n = int(match.group(1))
        if n < 1:
            raise bad_value("executor", executor, _EXECUTORS)
        if workers is not None and workers != n:
            raise bad_value("workers", workers, f"unset or equal to the N of executor {executor!r}")
        workers = n
    if start_method not in START_METHODS:
        raise bad_value(
            "start_method", start_method, f"one of {START_METHODS} (fork is unsafe with pydrake)"
        )
    return ProcessExecutor(workers or os.cpu_count() or 1, max_tasks_per_child, start_method)


def _check_dask(dask) -> str:
    if not isinstance(dask, str):
        raise bad_value("dask", dask, _DASK)
    local = re.fullmatch(r"local:(\d+)", dask)
    if local is not None:
        if int(local.group(1)) < 1:
            raise bad_value("dask", dask, _DASK)
    elif re.fullmatch(r"(tcp|tls)://[^:/\s]+:\d+", dask) is None:
        raise bad_value("dask", dask, _DASK)
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise bad_value(
            "dask", dask, "Dask distributed, which is not installed: pip install '.[dask]'"
        ) from exc
    return dask


def _is_count(n) -> bool:
    return isinstance(n, int) and not isinstance(n, bool) and n >= 1


def _as_space(space) -> ParameterSpace:
    if isinstance(space, ParameterSpace):
        return space
    if isinstance(space, Sequence) and not isinstance(space, (str, bytes)):
        if not space:
            raise bad_value("space", space, "at least one case")
        return CaseList(space)
    raise bad_value("space", space, "a Grid, CaseList, RandomSamples or a list of parameter dicts")


def _check_importable(fn) -> None:
    """Workers find `fn` by module and name, so it must be a module-level function."""
    allowed = "a module-level function, importable by name (not a lambda, closure or method)"
    if not callable(fn):
        raise bad_value("fn", fn, allowed)
    module, qualname = getattr(fn, "__module__", None), getattr(fn, "__qualname__", "")
    if module is None or "<" in qualname:
        raise bad_value("fn", fn, allowed)
    try:
        obj = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise bad_value("fn", fn, allowed) from exc
    if obj is not fn:
        raise bad_value("fn", fn, allowed)
    if module == "__main__" and not hasattr(sys.modules["__main__"], "__file__"):
        raise bad_value("fn", fn, allowed + "; an interactive session's functions are not")


def _look_up(cache, fresh: bool, fn, cases) -> tuple[dict[int, str | None], dict[int, dict]]:
    """Each case's cache key, and the stored records of those the cache holds (none when
    `fresh`)."""
    keys: dict[int, str | None] = {}
    hits: dict[int, dict] = {}
    if cache is None:
        return keys, hits
    for case in cases:
        try:
            keys[case.index] = key = cache.key(fn, case.params)
        except TypeError:  # a value with no canonical form: run it, never store it
            keys[case.index] = None
            cache.misses += 1
            continue
        raw = None if fresh else cache.load(key)
        if raw is None:
            cache.misses += 1
        else:
            hits[case.index] = raw
    return keys, hits


def _store(cache, key: str, record: CaseRecord):
    """Stores a finished case; a cache that cannot be written is given up for the rest of
    the sweep with one warning: the sweep's own results matter more than the cache."""
    try:
        cache.store(key, record)
    except (OSError, TypeError, ValueError) as exc:
        warnings.warn(
            f"case cache {cache.folder}: could not store a case ({exc}); "
            "the sweep goes on without storing",
            RuntimeWarning,
            stacklevel=3,
        )
        return None
    return cache


def _checked(record: CaseRecord, param_names: tuple[str, ...]) -> CaseRecord:
    """A metric named like a parameter would make two cases.csv columns: fail that case."""
    clash = [k for k in record.metrics if k in param_names]
    if clash:
        record.metrics, record.series = {}, None
        record.status = "error"
        record.error = f"metric name(s) {clash} collide with parameter names"
    return record


def _write_errors(path: Path, result: SweepResult) -> None:
    failed = result.failed()
    if not failed:
        return
    with open(path, "w") as f:
        for r in failed:
            f.write(f"=== {r.id} (index {r.index}) {r.status}: {r.error}\n")
            f.write(f"params: {r.params}\n")
            if r.traceback:
                f.write(r.traceback)
            f.write("\n")
