"""What one case returns, how a worker runs it, and the sweep's table of records.

A case function `fn(params) -> CaseResult | dict` runs inside a worker; `run_case` turns
whatever happens (a result, NaN metrics, an exception) into a plain-dict record that pickles
back to the main process, so one bad case never stops the others.
"""

from __future__ import annotations

import csv
import json
import math
import os
import socket
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.errors import StudyIncomplete
from workbench.sweeps.space import RESERVED_NAMES, Case

STATUSES = ("ok", "error", "diverged")

# Phrases in Drake's RuntimeError messages when an integrator or contact solver gives up
# (e.g. "The SAP solver failed to converge", "discrete update solver failed to converge").
_DIVERGENCE_PHRASES = (
    "failed to converge",
    "did not converge",
    "diverg",
    "step size",
    "minimum step",
)


class CaseDiverged(RuntimeError):
    """Raise from a case function to record the case as "diverged" with this message."""


@dataclass
class CaseResult:
    """What a case function returns.

    Args:
        metrics: flat dict of scalars (numbers, bools, strings or None), one cases.csv column
            each. A NaN marks the case "diverged"; ±inf is kept as a legitimate value.
        series: optional time series, name → equal-length 1-D array (an N×k array becomes
            columns `name_0` … `name_{k-1}`), written as `series/<case_id>.csv`.
    """

    metrics: dict
    series: dict | None = None


def run_case(fn: Callable, index: int, params: dict) -> dict:
    """Runs `fn(params)` and returns a plain record; never raises for a case's own failure."""
    start = time.perf_counter()
    record = {
        "index": index,
        "metrics": {},
        "series": None,
        "status": "ok",
        "error": "",
        "traceback": "",
    }
    try:
        out = fn(dict(params))
        metrics, series = _split_result(out)
        record["metrics"], record["series"] = metrics, series
        nan_names = [k for k, v in metrics.items() if isinstance(v, float) and math.isnan(v)]
        if nan_names:
            record["status"] = "diverged"
            record["error"] = f"NaN metric(s): {', '.join(nan_names)}"
    except Exception as exc:  # noqa: BLE001 — a case's failure is data, not a crash
        record["status"] = "diverged" if _is_divergence(exc) else "error"
        record["error"] = one_line(exc)
        record["traceback"] = traceback.format_exc()
    record["wall_time_s"] = time.perf_counter() - start
    record["pid"] = os.getpid()
    record["host"] = socket.gethostname()
    if record["status"] == "ok":  # what the case cache checks before it serves the result
        from workbench.sweeps.cache import loaded_code

        record["code"] = loaded_code()
    return record


def died_record(index: int, message: str) -> dict:
    """The record of a case whose process died before reporting (e.g. a segfault)."""
    return {
        "index": index,
        "metrics": {},
        "series": None,
        "status": "error",
        "error": message,
        "traceback": "",
        "wall_time_s": math.nan,
        "pid": None,
        "host": "",
    }


def one_line(exc: BaseException, limit: int = 300) -> str:
    """`Type: first line of the message`, cut to `limit` characters (a CSV cell)."""
    text = str(exc).strip().splitlines()
    msg = f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")
    return msg if len(msg) <= limit else msg[: limit - 1] + "…"


def _is_divergence(exc: Exception) -> bool:
    if isinstance(exc, CaseDiverged):
        return True
    if type(exc) is RuntimeError:  # what pydrake raises for a C++ std::exception
        msg = str(exc).lower()
        return any(p in msg for p in _DIVERGENCE_PHRASES)
    return False


def _split_result(out) -> tuple[dict, dict | None]:
    if isinstance(out, CaseResult):
        metrics, series = out.metrics, out.series
    elif isinstance(out, dict):
        metrics, series = out, None
    else:
        raise TypeError(f"case function returned {type(out).__name__}; expected CaseResult or dict")
    return _plain_metrics(metrics), _plain_series(series)


def _plain_metrics(metrics) -> dict:
    if not isinstance(metrics, dict):
        raise TypeError(f"metrics is {type(metrics).__name__}; expected a flat dict of scalars")
    plain = {}
    for name, v in metrics.items():
        if not isinstance(name, str) or not name:
            raise TypeError(f"metric name {name!r} is not a non-empty string")
        if name in RESERVED_NAMES:
            raise TypeError(f"metric name {name!r} is a cases.csv column {RESERVED_NAMES}")
        if isinstance(v, np.ndarray) and v.shape == ():
            v = v.item()
        if isinstance(v, (bool, np.bool_)):
            plain[name] = bool(v)
        elif isinstance(v, (int, np.integer)):
            plain[name] = int(v)
        elif isinstance(v, (float, np.floating)):
            plain[name] = float(v)
        elif v is None or isinstance(v, str):
            plain[name] = v
        else:
            raise TypeError(f"metric {name!r} is {type(v).__name__}; metrics are scalars")
    return plain


def _plain_series(series) -> dict | None:
    if series is None:
        return None
    if not isinstance(series, dict) or not series:
        raise TypeError("series must be a non-empty dict of equal-length arrays")
    columns: dict[str, np.ndarray] = {}
    for name, arr in series.items():
        a = np.asarray(arr, dtype=float)
        if a.ndim == 1:
            columns[str(name)] = a
        elif a.ndim == 2:
            for j in range(a.shape[1]):
                columns[f"{name}_{j}"] = a[:, j].copy()
        else:
            raise TypeError(f"series {name!r} has shape {a.shape}; expected (N,) or (N, k)")
    lengths = {n: len(a) for n, a in columns.items()}
    if len(set(lengths.values())) != 1:
        raise TypeError(f"series lengths differ: {lengths}")
    return columns


def series_array(series: dict, name: str) -> np.ndarray:
    """The array `name` of a case's series as the case returned it: a 1-D column as is, the
    columns `name_0` … `name_{k-1}` that an (N, k) array became stacked back into (N, k)."""
    if name in series:
        return np.asarray(series[name])
    columns = []
    while f"{name}_{len(columns)}" in series:
        columns.append(series[f"{name}_{len(columns)}"])
    if not columns:
        raise KeyError(f"series has no column {name!r} nor {name}_0, …")
    return np.column_stack(columns)


@dataclass
class CaseRecord:
    """One case's outcome, as the main process keeps it."""

    index: int
    id: str
    params: dict
    metrics: dict
    status: str
    error: str
    wall_time_s: float
    series: dict | None = None
    traceback: str = ""
    pid: int | None = None
    host: str = ""
    cached: bool = False
    """Taken from the case cache (`workbench.sweeps.cache`): wall_time_s, pid and host are
    then those of the run that computed it."""
    code: dict | None = None
    """The workbench source files loaded where the case ran, name → SHA-256: the cache
    serves the case again only while every one of them is unchanged."""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass
class SweepResult:
    """All records in declared order, with column accessors for plots and claims."""

    records: list[CaseRecord]
    param_names: tuple[str, ...]
    metric_names: tuple[str, ...] = field(default=())
    folder: Path | None = None

    def __len__(self) -> int:
        return len(self.records)

    def __iter__(self):
        return iter(self.records)

    def __getitem__(self, i: int) -> CaseRecord:
        return self.records[i]

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask, True where the case finished with status "ok"."""
        return np.array([r.ok for r in self.records], dtype=bool)

    @property
    def cached(self) -> np.ndarray:
        """Boolean mask, True where the case was taken from the case cache."""
        return np.array([r.cached for r in self.records], dtype=bool)

    @property
    def status(self) -> list[str]:
        return [r.status for r in self.records]

    @property
    def ids(self) -> list[str]:
        return [r.id for r in self.records]

    def metric(self, name: str) -> np.ndarray:
        """The metric for every case as floats; NaN where a case has none (failed)."""
        if name not in self.metric_names:
            from workbench.errors import bad_value

            raise bad_value("metric", name, f"one of {list(self.metric_names)}")
        return np.array([_as_float(r.metrics.get(name)) for r in self.records])

    def param(self, name: str) -> np.ndarray:
        """The parameter for every case (a float array when all values are numbers)."""
        if name not in self.param_names:
            from workbench.errors import bad_value

            raise bad_value("parameter", name, f"one of {list(self.param_names)}")
        values = [r.params[name] for r in self.records]
        try:
            return np.array(values, dtype=float)
        except (TypeError, ValueError):
            out = np.empty(len(values), dtype=object)
            out[:] = values
            return out

    def failed(self) -> list[CaseRecord]:
        return [r for r in self.records if not r.ok]

    def raise_if_failed(self, label: str) -> None:
        """If any case failed, raises `StudyIncomplete`: one line naming the counts and the
        failed cases, and the summary the study's folder keeps instead of its full one (every
        case with its status and metrics; the tracebacks are in errors.txt)."""
        failed = self.failed()
        if not failed:
            return
        names = ", ".join(f"{r.id} ({r.status})" for r in failed[:5])
        more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
        message = (
            f"{label}: {self.summary()}; failed: {names}{more}; first error: {failed[0].error}"
            " (the finished cases are kept; tracebacks in errors.txt)"
        )
        summary = {
            "study": label,
            "complete": False,
            "message": message,
            "cases": {
                r.id: {
                    "params": r.params,
                    "status": r.status,
                    "error": r.error,
                    "metrics": r.metrics,
                }
                for r in self.records
            },
        }
        raise StudyIncomplete(message, summary)

    def summary(self) -> str:
        """E.g. "12 cases: 10 ok, 1 error, 1 diverged"."""
        counts = {s: sum(r.status == s for r in self.records) for s in STATUSES}
        parts = [f"{counts[s]} {s}" for s in STATUSES if counts[s] or s == "ok"]
        return f"{len(self.records)} cases: " + ", ".join(parts)


def _as_float(v) -> float:
    if v is None or isinstance(v, str):
        return math.nan
    return float(v)


def make_record(case: Case, raw: dict) -> CaseRecord:
    return CaseRecord(
        index=case.index,
        id=case.id,
        params=case.params,
        metrics=raw["metrics"],
        status=raw["status"],
        error=raw["error"],
        wall_time_s=raw["wall_time_s"],
        series=raw["series"],
        traceback=raw.get("traceback", ""),
        pid=raw.get("pid"),
        host=raw.get("host", ""),
        cached=raw.get("cached", False),
        code=raw.get("code"),
    )


def metric_names(records: list[CaseRecord], param_names: tuple[str, ...]) -> tuple[str, ...]:
    """Metric columns in first-seen order over the declared case order (executor-independent)."""
    names: dict[str, None] = {}
    for r in records:
        for k in r.metrics:
            names.setdefault(k, None)
    return tuple(n for n in names if n not in param_names)


def format_cell(v) -> str:
    """Deterministic text: floats round-trip (repr), arrays/lists as JSON, None as empty."""
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, np.ndarray):
        return json.dumps(v.tolist())
    if isinstance(v, (list, tuple)):
        return json.dumps(
            [x.tolist() if isinstance(x, np.ndarray) else x for x in v], default=lambda x: x.item()
        )
    return str(v)


def write_cases_csv(path: Path, result: SweepResult) -> None:
    """One row per case in declared order: index, id, parameters, metrics, status, error, time
    and whether it came from the case cache."""
    header = [
        "index",
        "id",
        *result.param_names,
        *result.metric_names,
        "status",
        "error",
        "wall_time_s",
        "cached",
    ]
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for r in result.records:
            writer.writerow(
                [
                    r.index,
                    r.id,
                    *(format_cell(r.params[n]) for n in result.param_names),
                    *(format_cell(r.metrics.get(n)) for n in result.metric_names),
                    r.status,
                    r.error,
                    f"{r.wall_time_s:.6f}",
                    format_cell(r.cached),
                ]
            )


def write_series_csv(path: Path, series: dict[str, np.ndarray]) -> None:
    """Columns of one case's time series, floats in round-trip precision."""
    names = list(series)
    data = np.column_stack([series[n] for n in names])
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        for row in data:
            writer.writerow([repr(float(v)) for v in row])
