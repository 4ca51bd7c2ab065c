"""The `workbench` command: list, run, study, sweep, reproduce, diagram, compare, cache.

Exit codes: 0 success, 2 bad input (one line on stderr naming the parameter, its value and
what is allowed) or a run that diverged, 1 a study or sweep whose cases partly failed (the
finished ones kept), 130 Ctrl+C, 143 SIGTERM. This module is the top of the import graph: it is the one
place in `workbench` that reaches up to `workbench.diagrams` and `workbench.studies`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

from workbench import __version__
from workbench.errors import (
    SimulationDiverged,
    StudyIncomplete,
    Terminated,
    WorkbenchInputError,
    bad_value,
)
from workbench.progress import clock as _clock

DEFAULT_REPORTS = Path("reports")


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    signal.signal(signal.SIGTERM, _terminate)
    try:
        code = args.func(args)
        sys.stdout.flush()  # a reader that left shows here, not at exit as a traceback
        return code
    except WorkbenchInputError as e:
        print(f"workbench: error: {e}", file=sys.stderr)
        return 2
    except SimulationDiverged as e:
        given = ", ".join(getattr(args, "set", None) or []) or "none"
        print(
            f"workbench: error: the simulation diverged ({str(e).splitlines()[0]}): the "
            f"scenario's values make it unstable (--set values given: {given})",
            file=sys.stderr,
        )
        return 2
    except BrokenPipeError:  # `workbench list | head`: the reader left, nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except StudyIncomplete as e:
        print(f"workbench: incomplete: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("workbench: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("workbench: terminated", file=sys.stderr)
        return 143


def _terminate(signum, frame):
    raise Terminated()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="workbench",
        description="Model-based design workbench for manipulators in constrained spaces (Drake).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser(
        "list", help="list scenarios and studies", description="List scenarios and studies."
    )
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("run", help="simulate one scenario", description="Simulate one scenario.")
    p.add_argument(
        "scenario",
        help="scenario name (see `workbench list`) or a scenario FILE.yaml (`chapter:` or `base:`)",
    )
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the path's)")
    _add_set(p)
    p.add_argument("--meshcat", action="store_true", help="serve the live scene on localhost")
    p.add_argument("--record", type=Path, metavar="FILE.html", help="write an offline replay")
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write a run folder: timeseries.csv, scenario.yaml (reruns it), summary.json",
    )
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("study", help="run a study", description="Run a study into a report folder.")
    p.add_argument("name", help="study name (see `workbench list`)")
    p.add_argument("--quick", action="store_true", help="a shortened version (smoke test)")
    p.add_argument(
        "--out", type=Path, default=DEFAULT_REPORTS, help="reports folder (default: reports)"
    )
    _add_set(p)
    _add_executor(p)
    _add_fresh(p)
    p.set_defaults(func=_cmd_study)

    p = sub.add_parser(
        "reproduce",
        help="run every study and write REPORT.md",
        description="Run every registered study and write REPORT.md with claims C1-C9.",
    )
    p.add_argument("--quick", action="store_true", help="shortened studies")
    p.add_argument(
        "--out", type=Path, default=DEFAULT_REPORTS, help="reports folder (default: reports)"
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite REPORT.md from the studies' summary.json files, running nothing",
    )
    p.add_argument(
        "--publish",
        type=Path,
        metavar="FILE.md",
        help="also write the report to FILE.md (e.g. docs/results.md), its links pointing "
        "into --out; a full run only",
    )
    _add_executor(p)
    _add_fresh(p)
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser(
        "cache",
        help="the case cache: where it is and its size, or clear it",
        description="The case cache ($WORKBENCH_CACHE/cases, else ~/.cache/workbench/cases): "
        "every finished case of a study or sweep, keyed by its inputs and the code that "
        "computed it. `info` (the default) prints its folder, entry count and size; `clear` "
        "removes its entries.",
    )
    p.add_argument("action", nargs="?", choices=("info", "clear"), default="info")
    p.set_defaults(func=_cmd_cache)

    p = sub.add_parser(
        "diagram",
        help="write a scenario's Diagram as Graphviz",
        description="Write a scenario's Diagram as Graphviz (.dot, or .svg via dot).",
    )
    p.add_argument("scenario", help="scenario name (see `workbench list`) or a scenario FILE.yaml")
    p.add_argument("--out", type=Path, required=True, help="FILE.dot or FILE.svg")
    p.add_argument(
        "--depth",
        type=int,
        default=1,
        help="levels of sub-Diagrams drawn (default 1: station | controllers | monitors)",
    )
    _add_set(p)
    p.set_defaults(func=_cmd_diagram)

    p = sub.add_parser(
        "compare",
        help="compare two runs: metrics side by side, overlaid time series",
        description="Compare two runs of one chapter: their metrics side by side with B - A "
        "and (B - A)/|A|, and with --out, metrics.csv and overlays of the time series they "
        "share. A run is a folder of `workbench run ... --out DIR`, or one case of a sweep "
        "folder as SWEEP_DIR:CASE_ID.",
    )
    p.add_argument("run_a", metavar="RUN_A", help="run folder, or SWEEP_DIR:CASE_ID")
    p.add_argument("run_b", metavar="RUN_B", help="run folder, or SWEEP_DIR:CASE_ID")
    p.add_argument(
        "--out", type=Path, metavar="DIR", help="write metrics.csv and the overlay PNGs here"
    )
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "sweep",
        help="sweep any scenario fields: a grid, paired lists, random samples",
        description="Sweep any fields of a scenario: the product of the --grid keys' values, "
        "the --zip lists (paired value by value, one axis) and --samples random cases of the "
        "--sample keys. Values are YAML typed by the field, split at the commas outside "
        "brackets and quotes (--grid path.start=[-0.5,0.1],[-0.4,0.2]). Every case is "
        "checked before any run. Writes cases.csv, series/, summary.json and plots.",
    )
    p.add_argument(
        "scenario",
        help="scenario name (see `workbench list`) or a scenario FILE.yaml (`chapter:` or `base:`)",
    )
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,…",
        help="sweep KEY over these values, in a product with the other axes (repeatable)",
    )
    p.add_argument(
        "--zip",
        action="append",
        default=[],
        metavar="KEY=V1,V2,…",
        help="lists of one length, paired value by value as one axis (repeatable)",
    )
    p.add_argument(
        "--sample",
        action="append",
        default=[],
        metavar="KEY=DIST",
        help="draw KEY at random: uniform:A:B, loguniform:A:B, randint:A:B or choice:a,b,… "
        "(repeatable; with --samples)",
    )
    p.add_argument("--samples", type=int, metavar="N", help="number of random cases")
    p.add_argument("--seed", type=int, metavar="S", help="seed of the random cases (default 0)")
    p.add_argument("--duration", type=float, help="simulated time [s] of every case")
    _add_set(p)
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="the sweep's folder, replaced whole (default: reports/sweeps/<scenario>)",
    )
    _add_executor(p)
    _add_fresh(p)
    p.set_defaults(func=_cmd_sweep)
    return parser


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field, e.g. --set path.depth=0.003 (repeatable)",
    )


def _add_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="sweep on a local process pool of N workers (default: one per core); "
        "reproduce also writes its studies on N",
    )
    p.add_argument(
        "--dask",
        metavar="local:N|tcp://HOST:PORT",
        help="sweep on Dask distributed: a LocalCluster of N workers, or a scheduler",
    )
    p.add_argument(
        "--dask-timeout",
        type=float,
        metavar="S",
        help="with --dask: fail the pending cases after S seconds with no worker (default 60)",
    )


def _add_fresh(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--fresh",
        action="store_true",
        help="recompute every case and overwrite its entry in the case cache (default: take "
        "the cases the cache holds for the same inputs and code)",
    )


def _case_cache(args):
    """The case cache a sweeping command runs under (`workbench.sweeps.cache.use`): the
    user's, read and written, or with --fresh written only."""
    from workbench.sweeps import cache

    return cache.use(cache.CaseCache.default(), fresh=getattr(args, "fresh", False))


def _from_cache(cache) -> str:
    """E.g. " (10 of 12 cases from the cache)"; empty when none came from it."""
    looked_up = cache.hits + cache.misses
    return f" ({cache.hits} of {looked_up} cases from the cache)" if cache.hits else ""


def _executor(args) -> dict:
    """The sweep-engine options of `study` and `reproduce` (validated by the engine)."""
    if args.workers is not None and args.dask is not None:
        raise bad_value("--workers", args.workers, "not together with --dask")
    if args.workers is not None and args.workers < 1:
        raise bad_value("--workers", args.workers, "a worker count ≥ 1")
    if args.dask_timeout is not None:
        if args.dask is None:
            raise bad_value("--dask-timeout", args.dask_timeout, "only with --dask")
        if not (math.isfinite(args.dask_timeout) and 0 < args.dask_timeout <= 86400):
            raise bad_value("--dask-timeout", args.dask_timeout, "a time in (0, 86400] s")
        from workbench.sweeps import executors

        executors.DASK_WORKER_TIMEOUT_S = args.dask_timeout
    if args.dask is not None:
        from workbench.sweeps import make_executor

        make_executor(dask=args.dask)  # a malformed address
        if args.dask.startswith(("tcp://", "tls://")):
            from workbench.sweeps.executors import check_scheduler

            check_scheduler(args.dask)  # no scheduler there: fail before any work
    return {"workers": args.workers, "dask": args.dask}


def _check_out_dir(path: Path) -> None:
    """--out must be a folder that exists or can be made; checked before any work, and made
    only by what writes into it (a command that fails its checks leaves no empty folder)."""
    if path.exists() and not path.is_dir():
        raise bad_value("--out", str(path), "a folder (this is a file)")
    ancestor = next(p for p in [path, *path.absolute().parents] if p.exists())
    if not ancestor.is_dir():
        raise bad_value("--out", str(path), f"a folder path ({ancestor} is a file)")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise bad_value("--out", str(path), f"a folder that can be written ({ancestor} is not)")


def _overrides(args) -> dict:
    from workbench.scenario_io import parse_overrides

    return parse_overrides(args.set)


def significant(x: float, digits: int = 2) -> str:
    """`x` to `digits` significant digits, without an exponent: 0.043, 3.0, 12, 150."""
    if not math.isfinite(x) or x == 0:
        return f"{x:g}"
    rounded = float(f"{x:.{digits}g}")
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(rounded))))
    return f"{rounded:.{decimals}f}"


def _cmd_list(args) -> int:
    from workbench.diagrams import scenarios
    from workbench.studies import studies

    print("scenarios:")
    for name, entry in sorted(scenarios().items()):
        print(f"  {name:28s} {entry.description}")
    print("studies:")
    for name, study in sorted(studies().items()):
        print(f"  {name:28s} {study.description}")
    return 0


def _cmd_run(args) -> int:
    from workbench.diagrams import resolve_scenario

    entry = resolve_scenario(args.scenario)
    overrides = _overrides(args)
    if args.duration is not None:
        if not (math.isfinite(args.duration) and args.duration > 0):
            raise bad_value("--duration", args.duration, "a finite time > 0 s")
        if "duration" in overrides:
            raise bad_value(
                "--duration", args.duration, "given with --set duration=...; give one of the two"
            )
        overrides["duration"] = args.duration
    if args.record is not None:
        if args.record.suffix != ".html":
            raise bad_value("--record", str(args.record), "a file name ending in .html")
        if not args.record.parent.is_dir() or args.record.is_dir():
            raise bad_value("--record", str(args.record), "a file in an existing folder")
    if args.out is not None:
        _check_out_dir(args.out)
    scenario = entry.load(overrides)
    meshcat = None
    if args.meshcat or args.record is not None:
        from workbench.viz.meshcat_tools import StartMeshcat

        meshcat = StartMeshcat()
        if args.meshcat:
            print(f"meshcat: {meshcat.web_url()}", flush=True)
    run, built = entry.simulate(scenario, meshcat=meshcat, record=args.record is not None)
    print(
        f"{args.scenario}: simulated {run.t[-1]:.3f} s in {run.wall_time:.2f} s "
        f"({significant(run.t[-1] / max(run.wall_time, 1e-9))}x real time)"
    )
    if args.record is not None:
        from workbench.viz.meshcat_tools import write_replay

        size = write_replay(built.meshcat, args.record)
        print(f"replay: {args.record} ({size / 1e6:.1f} MB)")
    if args.out is not None:
        from workbench.runs import write_run_folder

        write_run_folder(args.out, args.scenario, scenario, run, entry.chapter, overrides)
        print(f"run folder: {args.out} (timeseries.csv, scenario.yaml, summary.json)")
    if args.meshcat:
        print("meshcat: press Ctrl+C to stop serving", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


def _cmd_study(args) -> int:
    from workbench.studies import get_study

    study = get_study(args.name)
    _check_out_dir(args.out)
    out = args.out / study.name
    overrides = _overrides(args)
    if study.scenarios:
        from workbench.diagrams import get_scenario
        from workbench.scenario_io import typed_overrides

        overrides = typed_overrides(get_scenario(study.scenarios[0]).schema, overrides)
    executor = _executor(args)
    with _case_cache(args) as cache:
        study.run(out, quick=args.quick, overrides=overrides, **executor)
    print(f"{study.name}: wrote {out}{_from_cache(cache)}")
    return 0


def _cmd_sweep(args) -> int:
    from workbench import sweep_command

    plan = sweep_command.plan_sweep(
        args.scenario,
        grid=args.grid,
        zip=args.zip,
        sample=args.sample,
        samples=args.samples,
        seed=args.seed,
        overrides=_overrides(args),
        duration=args.duration,
    )
    executor = _executor(args)
    out = args.out if args.out is not None else sweep_command.default_out(DEFAULT_REPORTS, plan)
    _check_out_dir(out)
    sweep_command.check_out(out)
    plan.check_cases()
    print(f"sweep: {plan.describe()}", flush=True)
    with _case_cache(args) as cache:
        summary = sweep_command.run(plan, out, **executor)
    status = ", ".join(f"{n} {s}" for s, n in summary["status"].items() if n or s == "ok")
    print(f"sweep: wrote {out} ({summary['cases']} cases: {status}){_from_cache(cache)}")
    return 0


def _cmd_reproduce(args) -> int:
    from workbench.outputs import provenance
    from workbench.report import claims_data, publish, render_report, write_text_atomic
    from workbench.studies import studies
    from workbench.sweeps import cache as cache_module

    results, failures, done = [], {}, {}
    _check_out_dir(args.out)
    if args.publish is not None:
        _check_publish(args)
    if args.fresh and args.report_only:
        raise bad_value("--fresh", "given", "not with --report-only, which runs no case")
    executor = _executor(args)
    registry = studies()
    expected = {n: s.typical_seconds[1 if args.quick else 0] for n, s in registry.items()}
    if not args.report_only:
        print(
            f"reproduce: {len(registry)} studies{' (quick)' if args.quick else ''}, about "
            f"{_clock(sum(expected.values()))} on a 2-core machine",
            flush=True,
        )
    begin = time.perf_counter()
    prefetched, incomplete = (
        (set(), set()) if args.report_only else _prefetch_cases(registry, args, executor)
    )
    pooled = [] if args.report_only else _poolable(registry, prefetched - incomplete, expected)
    own = [name for name in registry if name not in pooled]
    summaries = {}
    for k, name in enumerate(own):
        study = registry[name]
        left = sum(expected[n] for n in own[k:])
        print(f"reproduce: {name} ({k + 1}/{len(own)}; about {_clock(left)} to go) ...", flush=True)
        start, note = time.perf_counter(), ""
        try:
            if args.report_only:
                summary = _read_summary(args.out / name)
            else:  # prefetched cases are in the cache now, fresh ones too: read them
                fresh = args.fresh and name not in prefetched
                with cache_module.use(cache_module.CaseCache.default(), fresh=fresh) as cache:
                    summary = study.run(args.out / name, quick=args.quick, **executor)
                note = _from_cache(cache)
        except WorkbenchInputError:
            raise
        except Exception as e:  # a failed study is reported, the others still run
            failures[name] = f"{type(e).__name__}: {e}"
            print(f"reproduce: {name} FAILED: {e}", file=sys.stderr)
            continue
        summaries[name] = summary
        print(f"reproduce: {name} done in {time.perf_counter() - start:.0f} s{note}", flush=True)
    if pooled:
        summaries |= _write_pooled(registry, pooled, args, prefetched, failures)
    for name, study in registry.items():
        if name in summaries:
            results += [(name, result) for result in study.claims(summaries[name])]
            done[name] = study.description
    failures = {name: failures[name] for name in registry if name in failures}
    text = render_report(
        results, quick=args.quick, provenance=provenance(), failures=failures, studies=done
    )
    write_text_atomic(args.out / "REPORT.md", text)
    write_text_atomic(args.out / "claims.json", json.dumps(claims_data(results), indent=2) + "\n")
    if args.publish:
        write_text_atomic(args.publish, publish(text, args.out, args.publish))
        print(f"reproduce: published {args.publish}")
    print(f"reproduce: wrote {args.out / 'REPORT.md'} after {_clock(time.perf_counter() - begin)}")
    return 1 if failures else 0


def _poolable(registry: dict, cached: set[str], expected: dict[str, float]) -> list[str]:
    """The studies `reproduce` writes on a pool (`workbench.study_pool`), costliest first
    by their `expected` seconds:
    those whose cases are all in the cache now (or that declare none) and whose `run` a
    worker can import. A study with a failed case runs in this process, its sweep on the
    user's executor, each case isolated in its worker."""
    from workbench.study_pool import importable_name

    names = [
        name
        for name, study in registry.items()
        if (name in cached or study.cases is None) and importable_name(study.run)
    ]
    return sorted(names, key=lambda n: -expected[n])


def _write_pooled(registry: dict, names: list[str], args, prefetched: set, failures: dict) -> dict:
    """Runs the studies `names` on a pool of processes; their summaries by name (failures
    into `failures`)."""
    from workbench import study_pool

    workers = min(len(names), args.workers or os.cpu_count() or 1)
    print(
        f"reproduce: tables and plots of {len(names)} studies on {workers} "
        f"worker{'s' if workers > 1 else ''} ...",
        flush=True,
    )
    jobs = [
        study_pool.StudyJob(
            name,
            registry[name].run,
            args.out / name,
            quick=args.quick,
            fresh=args.fresh and name not in prefetched,
        )
        for name in names
    ]
    summaries = {}
    try:
        for outcome in study_pool.write_studies(jobs, workers=workers):
            if not outcome.ok:
                failures[outcome.name] = outcome.error
                print(f"reproduce: {outcome.name} FAILED: {outcome.error}", file=sys.stderr)
                continue
            summaries[outcome.name] = outcome.summary
            print(
                f"reproduce: {outcome.name} done in {outcome.seconds:.0f} s{outcome.note}",
                flush=True,
            )
    except BaseException:  # an interrupt: the workers are gone, their temporary folders too
        from workbench.outputs import remove_stale

        for job in jobs:
            remove_stale(job.out)
        raise
    return summaries


def _prefetch_cases(registry: dict, args, executor: dict) -> tuple[set[str], set[str]]:
    """Every study's cases on one pool, costliest first, into the case cache (see
    `workbench.sweeps.prefetch`); the names of the studies prefetched, and of those among
    them with a case that failed. A study whose cases cannot be declared is left to fail in
    its own turn."""
    from workbench.sweeps import cache as cache_module
    from workbench.sweeps import prefetch
    from workbench.sweeps.engine import declared_cases

    start, jobs = time.perf_counter(), {}
    for name, study in registry.items():
        if study.cases is None:
            continue
        try:
            spec = study.cases(args.quick, None)
        except WorkbenchInputError:
            raise
        except Exception:  # noqa: BLE001 — reported when the study runs
            continue
        count = len(declared_cases(spec.fn, spec.space, spec.fixed))
        cost = study.typical_seconds[1 if args.quick else 0] / count
        jobs[name] = prefetch.Job(spec.fn, spec.space, spec.fixed, cost)
    if not jobs:
        return set(), set()
    cache = cache_module.CaseCache.default()
    report = prefetch.prefetch(
        list(jobs.values()),
        cache,
        fresh=args.fresh,
        label="reproduce: cases",
        progress=None,
        **executor,
    )
    print(
        f"reproduce: {report.cases} cases of {len(jobs)} "
        f"{'study' if len(jobs) == 1 else 'studies'}, {report.cached} from the "
        f"cache, {report.ran} run on one pool ({report.failed} failed) in "
        f"{_clock(time.perf_counter() - start)}",
        flush=True,
    )
    names = list(jobs)
    return set(jobs), {names[k] for k in report.failed_jobs}


def _check_publish(args) -> None:
    """The published copy is the repository's record of a full run: never a quick one."""
    target = args.publish
    if args.quick:
        raise bad_value("--publish", str(target), "a full run's report (not with --quick)")
    if target.suffix != ".md" or target.is_dir():
        raise bad_value("--publish", str(target), "a Markdown file path ending in .md")
    if target.parent.exists() and not target.parent.is_dir():
        raise bad_value("--publish", str(target), "a file path (not under a file)")


def _read_summary(folder: Path) -> dict:
    path = folder / "summary.json"
    if not path.is_file():
        raise bad_value(
            "--report-only", str(path), "needs every study's summary.json; run the studies first"
        )
    summary = json.loads(path.read_text())
    if summary.get("complete") is False:  # kept from a study whose cases partly failed
        raise StudyIncomplete(summary.get("message", f"{folder.name}: incomplete"), summary)
    return summary


def _cmd_cache(args) -> int:
    from workbench.sweeps.cache import CaseCache

    cache = CaseCache.default()
    if args.action == "clear":
        removed = cache.clear()
        print(f"cache: removed {removed.entries} entries ({_size(removed.bytes)}), {cache.folder}")
        return 0
    info = cache.info()
    print(f"cache: {info.folder}")
    print(f"cache: {info.entries} entries, {_size(info.bytes)}")
    return 0


def _size(n: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} B"


def _cmd_diagram(args) -> int:
    import shutil
    import subprocess

    from workbench.diagrams import resolve_scenario

    entry = resolve_scenario(args.scenario)
    if not 1 <= args.depth <= 5:
        raise bad_value("--depth", args.depth, "a level from 1 to 5")
    if args.out.suffix not in (".dot", ".svg"):
        raise bad_value("--out", str(args.out), "a file name ending in .dot or .svg")
    if args.out.suffix == ".svg" and shutil.which("dot") is None:
        raise bad_value(
            "--out", str(args.out), "an .svg needs Graphviz's `dot`; write .dot instead"
        )
    if args.out.is_dir() or not (args.out.parent.is_dir() or not args.out.parent.exists()):
        raise bad_value("--out", str(args.out), "a file path (not a folder, not under a file)")
    built = entry.build(entry.load(_overrides(args)))
    dot = built.diagram.GetGraphvizString(max_depth=args.depth)
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        if args.out.suffix == ".dot":
            args.out.write_text(dot)
        else:
            subprocess.run(["dot", "-Tsvg", "-o", str(args.out)], input=dot, text=True, check=True)
    except (OSError, subprocess.CalledProcessError) as e:
        raise bad_value("--out", str(args.out), f"could not be written ({e})") from None
    print(f"diagram: wrote {args.out}")
    return 0


def _cmd_compare(args) -> int:
    from workbench.compare import compare

    if args.out is not None:
        _check_out_dir(args.out)
    print(compare(args.run_a, args.run_b, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
