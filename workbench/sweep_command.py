"""`workbench sweep SCENARIO|FILE`: a sweep over any scenario fields, checked before any work.

    workbench sweep mango-carry --grid path.duration=3,4,5 --grid path.lift=0,0.02
    workbench sweep mango-carry --zip plant.time_step=0.002,0.004 --zip log_period=0.004,0.008
    workbench sweep puma-sphere-force --sample force_control.desired_force=uniform:10:30 \
        --samples 20 --seed 1 --set duration=2

The axes, combined as a product (grid keys outermost, in the order given, then the zipped
lists, then the samples):

* ``--grid KEY=V1,V2,…`` (repeatable): every value of every grid key, a Cartesian product;
* ``--zip KEY=V1,V2,…`` (repeatable): lists of one length paired value by value, one axis;
* ``--sample KEY=DIST`` (repeatable) with ``--samples N`` and ``--seed S`` (default 0): N
  random cases (the same seed gives the same cases), DIST one of ``uniform:A:B``
  (A ≤ B), ``loguniform:A:B`` (0 < A ≤ B), ``randint:A:B`` (integers A…B, both included) or
  ``choice:a,b,…``.

A value is YAML typed by the field it names (``3e1`` for a number field is 30.0, ``true``,
``kelvin_voigt``); values are split at the commas outside brackets and quotes, so a list value
is written in brackets (``--grid path.start=[-0.5,0.1],[-0.4,0.2]``) and a string holding a
comma is quoted. ``--set`` overrides and ``--duration`` hold for every case.

Before any simulation and before the output folder is made, every case's overrides are loaded
(`ScenarioEntry.load`): a key that names no field, a value out of its range, a bad
distribution or mismatched lists are one line (`WorkbenchInputError`, exit 2). A case whose
path the planner then refuses fails in its worker and is recorded like any failed case.

Outputs (`run`), in one folder replaced whole (`workbench.outputs.atomic_directory`):
    cases.csv            a row per case: the swept keys, `scenario`, `overrides` (the --set
                         values as JSON), `duration`, the chapter's standard metrics
                         flattened (dotted names, list items as name[i]), status
    series/<case>.csv    each case's time series (`run.columns()`)
    summary.json         {"kind": "sweep", "scenario", "chapter", "axes", "cases", "status",
                         "metrics": {name: {min, max, median}} over ok cases, "parameters",
                         "param_names", "plots", "complete", "provenance"}
    metrics_vs_<key>.png, heatmap_<metric>.png (`workbench.sweep_plots`)
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import operator
import re
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.errors import StudyIncomplete, WorkbenchInputError, bad_value
from workbench.scenario_io import parse_overrides, typed_overrides
from workbench.sweeps import CaseResult

MAX_CASES = 10_000
"""The most cases one sweep may declare: each is loaded before any work (about 4 ms each), and
10,000 one-second runs already take hours on a few cores; more is a typo."""

#: Parameters of every case beside the swept keys (cases.csv columns); no swept key but
#: `duration` (a scenario field) may take these names.
FIXED_PARAMS = ("scenario", "scenario_sha256", "overrides", "duration")

_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_DISTRIBUTIONS = "uniform:A:B, loguniform:A:B, randint:A:B or choice:a,b,…"


@dataclass
class SweepPlan:
    """A sweep's declaration, parsed and typed: what `run` runs and summary.json records.

    Attributes:
        scenario: the scenario as the workers resolve it (a name, or a file's absolute path).
        entry: its `ScenarioEntry`.
        grid, zip: key → typed values; sample: key → the distribution as given.
        samples, seed: with `sample`, the number of random cases and their seed.
        overrides: the typed --set values; duration: --duration or None.
        space: the cases (a `ParameterSpace`).
    """

    scenario: str
    entry: object
    grid: dict[str, list]
    zip: dict[str, list]
    sample: dict[str, str]
    samples: int | None
    seed: int | None
    overrides: dict
    duration: float | None
    space: object = field(repr=False)
    log_keys: frozenset = frozenset()
    scenario_sha256: str | None = None
    """A scenario file's digest: the case cache keys a case by its parameters and the
    package's own files, so a file outside the package must be in the parameters."""

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept keys in the order of the cases' columns."""
        return tuple(self.space.names)

    @property
    def name(self) -> str:
        """A short name: the registered scenario's, or the file's stem."""
        return Path(self.entry.file).stem

    def axes(self) -> dict:
        """The axes as summary.json records them."""
        axes: dict = {}
        if self.grid:
            axes["grid"] = self.grid
        if self.zip:
            axes["zip"] = self.zip
        if self.sample:
            axes.update(sample=self.sample, samples=self.samples, seed=self.seed)
        return axes

    def fixed(self) -> dict:
        """The parameters every case gets beside its swept keys (`case` reads them)."""
        fixed = {"scenario": self.scenario, "overrides": json.dumps(self.overrides)}
        if self.scenario_sha256 is not None:
            fixed["scenario_sha256"] = self.scenario_sha256
        if "duration" not in self.keys:  # a swept duration is the case's own
            fixed["duration"] = self.duration
        return fixed

    def describe(self) -> str:
        """E.g. "mango-carry, 6 cases: grid path.duration × path.lift, 2 samples"."""
        parts = []
        if self.grid:
            parts.append("grid " + " × ".join(self.grid))
        if self.zip:
            parts.append("zip " + " + ".join(self.zip))
        if self.sample:
            parts.append(f"{self.samples} samples of " + ", ".join(self.sample))
        return f"{self.name}, {len(self.space)} cases: " + "; ".join(parts)

    def check_cases(self) -> None:
        """Loads every case's overrides: the first that fails is one line naming the case."""
        base = dict(self.overrides)
        if self.duration is not None:
            base["duration"] = self.duration
        for c in self.space.cases():
            try:
                self.entry.load({**base, **c.params})
            except WorkbenchInputError as e:
                # The loader words an unknown key for --set; here it came from a sweep option.
                text = re.sub(r"^--set key = ", "key = ", str(e))
                raise WorkbenchInputError(f"{c.id} ({_describe(c.params)}): {text}") from None


def plan_sweep(
    scenario: str,
    *,
    grid: Sequence[str] = (),
    zip: Sequence[str] = (),  # the option's name; the builtin is not needed in here
    sample: Sequence[str] = (),
    samples: int | None = None,
    seed: int | None = None,
    overrides: Mapping | None = None,
    duration: float | None = None,
) -> SweepPlan:
    """The sweep the command-line options declare (`--grid` etc., as lists of their texts),
    parsed, typed by the scenario's schema and counted; raises one line for bad input. The
    cases are loaded only by `SweepPlan.check_cases`."""
    from workbench.diagrams import is_scenario_path, resolve_scenario

    entry = resolve_scenario(scenario)
    digest = None
    if is_scenario_path(scenario):  # workers may start elsewhere
        scenario = str(Path(scenario).resolve())
        digest = hashlib.sha256(Path(scenario).read_bytes()).hexdigest()
    schema = entry.schema
    if samples is not None and not sample:
        raise bad_value("--samples", samples, "only with --sample KEY=DIST")
    if seed is not None and not sample:
        raise bad_value("--seed", seed, "only with --sample KEY=DIST")
    if not (grid or zip or sample):
        raise bad_value(
            "sweep", entry.name, "at least one --grid, --zip or --sample KEY=... to sweep"
        )
    fixed = typed_overrides(schema, dict(overrides or {}))
    if duration is not None:
        if not (math.isfinite(duration) and duration > 0):
            raise bad_value("--duration", duration, "a finite time > 0 s")
        if "duration" in fixed:
            raise bad_value(
                "--duration", duration, "given with --set duration=...; give one of the two"
            )
    seen = {key: "--set" for key in fixed}
    if duration is not None:
        seen["duration"] = "--duration"

    def claim(option: str, item: str, key: str) -> None:
        if key in FIXED_PARAMS and key != "duration":
            raise bad_value(
                option, item, f"a key other than {FIXED_PARAMS[:3]} (cases.csv columns)"
            )
        if key in seen:
            raise bad_value(option, item, f"{key} is given by {seen[key]} already; give it once")
        seen[key] = option

    grid_values: dict[str, list] = {}
    for item in grid:
        key, texts = _split_item("--grid", item)
        claim("--grid", item, key)
        values = [_typed(schema, key, t) for t in texts]
        if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
            raise bad_value("--grid", item, "distinct values (a grid point once)")
        grid_values[key] = values

    zip_values: dict[str, list] = {}
    for item in zip:
        key, texts = _split_item("--zip", item)
        claim("--zip", item, key)
        zip_values[key] = [_typed(schema, key, t) for t in texts]
    lengths = {key: len(v) for key, v in zip_values.items()}
    if len(set(lengths.values())) > 1:
        given = ", ".join(f"{k} ({n} values)" for k, n in lengths.items())
        raise bad_value("--zip", given, "lists of one length (they pair value by value)")

    distributions, texts_of, log_keys = {}, {}, set()
    for item in sample:
        key, _, text = item.partition("=")
        key = key.strip()
        if not _KEY.match(key) or not text.strip():
            raise bad_value("--sample", item, f"KEY=DIST, DIST one of {_DISTRIBUTIONS}")
        claim("--sample", item, key)
        distributions[key] = _distribution(schema, key, text.strip(), item)
        texts_of[key] = text.strip()
        if text.strip().startswith("loguniform:"):
            log_keys.add(key)
    if sample and samples is None:
        raise bad_value("--sample", sample[0], "needs --samples N, the number of random cases")
    if samples is not None and not 1 <= samples <= MAX_CASES:
        raise bad_value("--samples", samples, f"a number of cases in [1, {MAX_CASES}]")
    if seed is not None and seed < 0:
        raise bad_value("--seed", seed, "a non-negative integer")

    space = _space(grid_values, zip_values, distributions, samples, 0 if seed is None else seed)
    return SweepPlan(
        scenario=scenario,
        entry=entry,
        grid=grid_values,
        zip=zip_values,
        sample=texts_of,
        samples=samples,
        seed=(0 if seed is None else seed) if sample else None,
        overrides=fixed,
        duration=duration,
        space=space,
        log_keys=frozenset(log_keys),
        scenario_sha256=digest,
    )


def _space(grid: dict, zipped: dict, distributions: dict, samples, seed):
    from workbench.sweeps import CaseList, Grid, RandomSamples

    spaces = []
    if grid:
        spaces.append(Grid(grid))
    if zipped:
        rows = [dict(zip(zipped, row)) for row in zip(*zipped.values())]
        spaces.append(CaseList(rows))
    if distributions:
        spaces.append(RandomSamples(samples, seed=seed, **distributions))
    count = math.prod(len(s) for s in spaces)  # before any case is made
    if count > MAX_CASES:
        raise bad_value("sweep", f"{count} cases", f"at most {MAX_CASES:,} cases")
    return functools.reduce(operator.mul, spaces)


def _split_item(option: str, item: str) -> tuple[str, list[str]]:
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not _KEY.match(key):
        raise bad_value(option, item, "KEY=V1,V2,… with KEY a dotted scenario field")
    return key, split_values(text, option, item)


def split_values(text: str, option: str, item: str) -> list[str]:
    """`text` split at the commas outside brackets, braces and quotes: "1,[2, 3],'a,b'"
    gives ["1", "[2, 3]", "'a,b'"]. An empty value or an unclosed bracket is one line."""
    pieces, depth, quote, start = [], 0, None, 0
    for i, ch in enumerate(text):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            pieces.append(text[start:i])
            start = i + 1
    pieces.append(text[start:])
    if depth != 0 or quote:
        raise bad_value(option, item, "values with their brackets and quotes closed")
    pieces = [p.strip() for p in pieces]
    if any(not p for p in pieces):
        raise bad_value(option, item, "V1,V2,… with no empty value (a list value in [ ])")
    return pieces


def _typed(schema, key: str, text: str):
    """One value as YAML, given the type of the field `key` names (ints of a float field
    become floats, so a case's values print alike)."""
    value = typed_overrides(schema, parse_overrides([f"{key}={text}"]))[key]
    found = field_of(schema, key)
    if found is not None and _is_float(found[0]):
        if isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        elif isinstance(value, list):
            value = [float(v) if type(v) is int else v for v in value]
    return value


def _distribution(schema, key: str, text: str, item: str):
    from workbench.sweeps import Choice, IntUniform, LogUniform, Uniform

    kind, _, rest = text.partition(":")
    if kind == "choice":
        values = [_typed(schema, key, t) for t in split_values(rest, "--sample", item)]
        return Choice(values)
    kinds = {"uniform": Uniform, "loguniform": LogUniform, "randint": IntUniform}
    if kind not in kinds:
        raise bad_value("--sample", item, f"DIST one of {_DISTRIBUTIONS}")
    bounds = rest.split(":")
    try:
        low, high = (float(b) for b in bounds) if len(bounds) == 2 else (math.nan, math.nan)
    except ValueError:
        low = high = math.nan
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise bad_value("--sample", item, f"{kind}:A:B with numbers A ≤ B")
    if kind == "loguniform" and not low > 0:
        raise bad_value("--sample", item, "loguniform:A:B with 0 < A ≤ B")
    if kind == "randint":
        if not (low.is_integer() and high.is_integer()):
            raise bad_value("--sample", item, "randint:A:B with integers A ≤ B")
        return IntUniform(int(low), int(high))
    return kinds[kind](low, high)


def _describe(params: Mapping) -> str:
    return ", ".join(f"{k}={_text(v)}" for k, v in params.items())


def _text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return str(v)


# --- fields of a schema --------------------------------------------------------------------

#: Units of the Drake config structs' number fields (`plant:`, `simulator:`), which carry no
#: `workbench.fields` metadata.
DRAKE_UNITS = {
    "time_step": "s",
    "penetration_allowance": "m",
    "stiction_tolerance": "m/s",
    "sap_near_rigid_threshold": "",
    "max_step_size": "s",
    "accuracy": "",
    "start_time": "s",
    "target_realtime_rate": "",
}


def field_of(schema: type, dotted: str):
    """(type, unit or None) of the field `dotted` names in `schema`, or None if it names none."""
    from workbench.fields import field_range

    node, found = schema, None
    for part in dotted.split("."):
        if node is None:
            return None
        if dataclasses.is_dataclass(node):
            hints = typing.get_type_hints(node)
            if part not in hints or part not in {f.name for f in dataclasses.fields(node)}:
                return None
            bounds = field_range(node, part)
            found = (hints[part], bounds.unit if bounds is not None else None)
        elif hasattr(node, "__fields__"):  # a Drake config struct
            types = {f.name: f.type for f in node.__fields__}
            if part not in types:
                return None
            found = (types[part], DRAKE_UNITS.get(part))
        else:
            return None
        node = _struct_of(found[0])
    return found


def _struct_of(t):
    args = [a for a in typing.get_args(t) if a is not type(None)]
    candidates = [t] + (args if len(args) == 1 else [])
    for c in candidates:
        if dataclasses.is_dataclass(c) or (isinstance(c, type) and hasattr(c, "__fields__")):
            return c
    return None


def _is_float(t) -> bool:
    args = [a for a in typing.get_args(t) if a is not type(None)]
    return (
        t is float
        or (len(args) == 1 and _is_float(args[0]))
        or (typing.get_origin(t) is list and args == [float])
    )


def key_units(plan: SweepPlan) -> dict[str, str | None]:
    """Each swept key's unit ("" for a pure number, None when the field declares none)."""
    units = {}
    for key in plan.keys:
        found = field_of(plan.entry.schema, key)
        units[key] = found[1] if found is not None else None
    return units


# --- one case ------------------------------------------------------------------------------


def case(params: dict) -> CaseResult:
    """One case of a sweep, in a worker: {"scenario": name or file, "overrides": {...} or its
    JSON, "duration": s or None, **swept keys} (and a file's "scenario_sha256") → the
    chapter's standard metrics flattened and the run's time series."""
    from workbench.diagrams import resolve_scenario

    params = dict(params)
    entry = resolve_scenario(params.pop("scenario"))
    params.pop("scenario_sha256", None)  # a cache key, nothing to set
    overrides = params.pop("overrides", None) or {}
    if isinstance(overrides, str):
        overrides = json.loads(overrides)
    duration = params.pop("duration", None)
    overrides = {**overrides, **params}
    if duration is not None:
        overrides["duration"] = duration
    scenario = entry.load(typed_overrides(entry.schema, overrides))
    run, _ = entry.simulate(scenario, progress=False)
    metrics = flatten_metrics(entry.chapter.metrics(run, scenario))
    return CaseResult(metrics=metrics, series=run.columns())


def flatten_metrics(value, prefix: str = "") -> dict:
    """Nested metrics as one flat dict: dotted names, list items as `name[i]` (from 0), numpy
    scalars as Python numbers: {"a": {"b": [1, 2]}} gives {"a.b[0]": 1, "a.b[1]": 2}."""
    if isinstance(value, Mapping):
        out: dict = {}
        for key, item in value.items():
            out.update(flatten_metrics(item, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(value, (list, tuple, np.ndarray)):
        out = {}
        for i, item in enumerate(value):
            out.update(flatten_metrics(item, f"{prefix}[{i}]"))
        return out
    if isinstance(value, np.generic):
        value = value.item()
    return {prefix or "value": value}


# --- the command ---------------------------------------------------------------------------


def default_out(reports: Path, plan: SweepPlan) -> Path:
    """Where a sweep writes without --out: reports/sweeps/<scenario name or file stem>."""
    return Path(reports) / "sweeps" / plan.name


def check_out(out: Path) -> None:
    """The folder is replaced whole, so it must be new, empty or a sweep's own folder: a typo
    such as `--out .` must never take a folder of other files with it."""
    out = Path(out)
    if not out.is_dir() or not any(out.iterdir()):
        return
    try:
        kind = json.loads((out / "summary.json").read_text()).get("kind")
    except (OSError, ValueError, AttributeError):
        kind = None
    if kind != "sweep":
        raise bad_value(
            "--out",
            str(out),
            "a new or empty folder, or one a sweep wrote (it is replaced whole); this one "
            "holds other files",
        )


def run(
    plan: SweepPlan,
    out: Path,
    *,
    workers: int | None = None,
    dask: str | None = None,
    progress: bool | None = None,
) -> dict:
    """Runs the checked plan into `out` (replaced whole); returns summary.json's content.

    Raises `StudyIncomplete` (exit 1) when some case failed: the folder then keeps the
    finished cases, the plots of the ok ones and a summary with `"complete": false`."""
    from workbench.outputs import atomic_directory, provenance, write_json
    from workbench.sweep_plots import plot_sweep
    from workbench.sweeps import run_sweep

    with atomic_directory(out) as tmp:
        result = run_sweep(
            case,
            plan.space,
            tmp,
            workers=workers,
            dask=dask,
            fixed=plan.fixed(),
            progress=progress,
            label="sweep",
            keep_series=False,
        )
        summary = {
            "kind": "sweep",
            "complete": not result.failed(),
            "scenario": plan.scenario,
            "chapter": plan.entry.chapter_name,
            "axes": plan.axes(),
            "cases": len(result),
            "status": {s: result.status.count(s) for s in ("ok", "error", "diverged")},
            "metrics": metric_ranges(result),
            "parameters": {"overrides": plan.overrides, "duration": plan.duration},
            "param_names": list(result.param_names),
        }
        summary["plots"] = plot_sweep(
            tmp,
            result,
            plan.keys,
            chapter=plan.entry.chapter_name,
            title=plan.name,
            units=key_units(plan),
            grid=list(plan.grid) if not (plan.zip or plan.sample) else [],
            axes=_axis_groups(plan),
            log_keys=plan.log_keys,
            sampled=frozenset(plan.sample),
        )
        summary["provenance"] = provenance()
        write_json(tmp / "summary.json", summary)
        try:
            result.raise_if_failed(f"sweep {plan.name}")
        except StudyIncomplete as e:
            raise StudyIncomplete(
                str(e), {**summary, "complete": False, "message": str(e)}
            ) from None
    return summary


def _axis_groups(plan: SweepPlan) -> list[tuple[str, ...]]:
    """The sweep's independent axes: each grid key, the zipped keys together, each sampled
    key (sampled keys are drawn together but vary independently)."""
    groups = [(k,) for k in plan.grid]
    if plan.zip:
        groups.append(tuple(plan.zip))
    groups += [(k,) for k in plan.sample]
    return groups


def metric_ranges(result) -> dict[str, dict[str, float]]:
    """min, max and median of every number metric over the ok cases."""
    ranges = {}
    ok = [r for r in result.records if r.ok]
    for name in result.metric_names:
        values = [
            float(r.metrics[name])
            for r in ok
            if isinstance(r.metrics.get(name), (int, float))
            and not isinstance(r.metrics.get(name), bool)
            and not math.isnan(r.metrics[name])
        ]
        if values:
            ranges[name] = {
                "min": min(values),
                "max": max(values),
                "median": float(np.median(values)),
            }
    return ranges


__all__ = [
    "MAX_CASES",
    "SweepPlan",
    "case",
    "check_out",
    "default_out",
    "field_of",
    "flatten_metrics",
    "metric_ranges",
    "plan_sweep",
    "run",
    "split_values",
]
