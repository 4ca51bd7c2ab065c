"""Two runs side by side: `workbench compare RUN_A RUN_B [--out DIR]`.

A side is a run folder (what `workbench run SCENARIO --out DIR` writes: `summary.json` with
`"kind": "run"`, `timeseries.csv`, `scenario.yaml`) or one case of a sweep folder, named
`SWEEP_DIR:CASE_ID` (its metrics from its row of `SWEEP_DIR/cases.csv`, its time series from
`SWEEP_DIR/series/CASE_ID.csv`). Case ids never hold a colon, so the last one splits the two.

The metrics (a run's nested `metrics` flattened to dotted names, list items as `name[i]`,
counted from 0) of either side make one table: metric, A, B, B − A and (B − A)/|A|, blank
where a side lacks the metric, a value is not a number, or A is 0. Every column the two time
series share (but t) is drawn A against B over t, each side on its own time grid, grouped
into figures of at most `PANELS` panels by what the column holds (joint angles, strokes of
robot 2, ...), with its unit where the chapter's column names imply one and "[?]" where not.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.errors import bad_value

#: Panels per figure: more would squeeze each below a readable height.
PANELS = 6
#: cases.csv columns that describe the case, not its result.
CASE_COLUMNS = ("index", "id", "status", "error", "wall_time_s", "cached")
CHAPTERS = ("puma", "mango", "snake")


@dataclass
class Side:
    """One side of a comparison."""

    name: str  # what the user typed, shortened: the folder's name, or SWEEP:CASE_ID
    path: Path  # the run folder or the sweep folder
    chapter: str
    metrics: dict  # flat: dotted name → number, bool, string or None
    series: dict[str, np.ndarray] | None  # "t" first; None for a case that kept no series
    description: str  # scenario and overrides, or the case's parameters


@dataclass
class Row:
    metric: str
    a: object
    b: object
    difference: float | int | None
    relative: float | None


# --- reading ---------------------------------------------------------------------------------


def load_side(spec: str, parameter: str) -> Side:
    """The run folder or sweep case `spec` names; one-line errors name `parameter`."""
    path = Path(spec)
    if path.is_dir():
        if _is_sweep(path):
            ids = _case_ids(path)
            raise bad_value(
                parameter,
                spec,
                f"a sweep folder; name one of its cases as {spec.rstrip('/')}:CASE_ID "
                f"({_some(ids)})",
            )
        return _load_run(path, parameter, spec)
    if path.suffix == ".csv":
        raise bad_value(
            parameter, spec, "a run folder or a sweep case as SWEEP_DIR:CASE_ID (not a CSV file)"
        )
    folder, colon, case_id = spec.rpartition(":")
    if colon and folder and case_id and Path(folder).is_dir() and _is_sweep(Path(folder)):
        return _load_case(Path(folder), case_id, parameter, spec)
    raise bad_value(
        parameter, spec, "a run folder (workbench run ... --out DIR) or SWEEP_DIR:CASE_ID"
    )


def _is_sweep(folder: Path) -> bool:
    return (folder / "cases.csv").is_file() and not (folder / "timeseries.csv").is_file()


def _load_run(folder: Path, parameter: str, spec: str) -> Side:
    summary = _read_summary(folder, parameter, spec, "a run folder")
    if summary.get("kind", "run") != "run":
        raise bad_value(
            parameter, spec, f"a run folder (its summary.json is a {summary['kind']!r})"
        )
    if not (folder / "timeseries.csv").is_file():
        raise bad_value(parameter, spec, "a run folder with timeseries.csv (it has none)")
    metrics = summary.get("metrics")
    if not isinstance(metrics, dict):
        raise bad_value(parameter, spec, "a run folder whose summary.json holds its metrics")
    described = str(summary.get("scenario", "run"))
    if summary.get("overrides"):
        described += f" with {_overrides_text(summary['overrides'])}"
    return Side(
        name=folder.resolve().name or str(folder),
        path=folder,
        chapter=_chapter(folder, summary, parameter, spec),
        metrics=flatten(metrics),
        series=read_series(folder / "timeseries.csv", parameter),
        description=described,
    )


def _load_case(folder: Path, case_id: str, parameter: str, spec: str) -> Side:
    summary = _read_summary(folder, parameter, spec, "a sweep folder")
    with open(folder / "cases.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    row = next((r for r in rows if r.get("id") == case_id), None)
    if row is None:
        ids = [r.get("id", "") for r in rows]
        raise bad_value(parameter, spec, f"a case id of {folder} ({_some(ids)})")
    if row.get("status", "ok") != "ok":
        raise bad_value(
            parameter, spec, f"a finished case (this one is {row['status']}: {row.get('error')})"
        )
    parameters = [n for n in _parameter_names(summary) if n in row]
    metrics: dict = {}
    for name, cell in row.items():
        if name in CASE_COLUMNS or name in parameters or name is None:
            continue
        value = _cell(cell)
        # The sweep engine's metrics are scalars; an object cell is a case's fixed input (as
        # the JSON of a study's overrides).
        if not isinstance(value, dict):
            metrics.update(flatten({name: value}))
    series_path = folder / "series" / f"{case_id}.csv"
    shown = [n for n in parameters if row[n] and not row[n].startswith("{")]
    return Side(
        name=f"{folder.resolve().name}:{case_id}",
        path=folder,
        chapter=_chapter(folder, summary, parameter, spec),
        metrics=metrics,
        series=read_series(series_path, parameter) if series_path.is_file() else None,
        description="case " + (", ".join(f"{n}={row[n]}" for n in shown) or case_id),
    )


def _read_summary(folder: Path, parameter: str, spec: str, what: str) -> dict:
    path = folder / "summary.json"
    if not path.is_file():
        raise bad_value(parameter, spec, f"{what} with summary.json (it has none)")
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise bad_value(parameter, spec, f"{what} with a readable summary.json ({e})") from None
    if not isinstance(summary, dict):
        raise bad_value(parameter, spec, f"{what} whose summary.json is an object")
    return summary


def _chapter(folder: Path, summary: dict, parameter: str, spec: str) -> str:
    """The summary's chapter; a study folder's summary has none but names its scenario, whose
    name starts with the chapter's."""
    chapter = summary.get("chapter")
    if chapter is None and (folder / "scenario.yaml").is_file():
        found = re.search(r"^chapter:\s*(\w+)", (folder / "scenario.yaml").read_text(), re.M)
        chapter = found and found.group(1)
    if chapter is None:
        chapter = str(summary.get("scenario", "")).split("-")[0]
    if chapter not in CHAPTERS:
        raise bad_value(parameter, spec, f"a run of one of the chapters {list(CHAPTERS)}")
    return chapter


def _parameter_names(summary: dict) -> list[str]:
    """The swept parameters a sweep's summary.json names (they are cases.csv columns too, but
    inputs, not metrics)."""
    names: list[str] = []
    for key in ("grid", "param_names", "parameters"):
        value = summary.get(key)
        if isinstance(value, dict):
            names += list(value)
        elif isinstance(value, list):
            names += [v for v in value if isinstance(v, str)]
    return list(dict.fromkeys(names))


def _case_ids(folder: Path) -> list[str]:
    with open(folder / "cases.csv", newline="") as f:
        return [r.get("id", "") for r in csv.DictReader(f)]


def _some(ids: list[str], shown: int = 4) -> str:
    if not ids:
        return "it has no cases"
    more = f", … {len(ids)} in all" if len(ids) > shown else ""
    return "ids: " + ", ".join(ids[:shown]) + more


def _overrides_text(overrides) -> str:
    if isinstance(overrides, dict):
        return ", ".join(f"{k}={v}" for k, v in overrides.items())
    if isinstance(overrides, list):
        return ", ".join(map(str, overrides))
    return str(overrides)


def _cell(text: str | None):
    """A cases.csv cell as the value it was written from (floats in repr, lists as JSON)."""
    if text is None or text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    if text[0] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            return text
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_series(path: Path, parameter: str) -> dict[str, np.ndarray]:
    """A time-series CSV (a header row, `t` first, rows of numbers) as named columns."""
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, [])
            data = np.array([[float(v) for v in row] for row in reader if row], dtype=float)
    except (OSError, ValueError) as e:
        raise bad_value(parameter, str(path), f"a CSV of numbers under one header ({e})") from None
    if not header or header[0] != "t":
        raise bad_value(parameter, str(path), "a CSV whose header starts with the column t")
    data = data.reshape(-1, len(header))
    return {name: data[:, k] for k, name in enumerate(header)}


def flatten(value, prefix: str = "") -> dict:
    """Nested dicts to dotted names, list items to `name[i]`: {"a": {"b": [1, 2]}} gives
    {"a.b[0]": 1, "a.b[1]": 2}."""
    if isinstance(value, dict):
        out: dict = {}
        for key, item in value.items():
            out.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(value, (list, tuple)):
        out = {}
        for k, item in enumerate(value):
            out.update(flatten(item, f"{prefix}[{k}]"))
        return out
    return {prefix: value}


# --- the table ---------------------------------------------------------------------------------


def check_same_chapter(a: Side, b: Side) -> None:
    if a.chapter != b.chapter:
        raise bad_value(
            "RUN_B",
            b.name,
            f"a run of RUN_A's chapter {a.chapter!r} (this one is {b.chapter!r}); compare runs "
            "of one chapter",
        )


def metric_rows(a: Side, b: Side) -> list[Row]:
    """A row per metric of either side, A's order first, then those only B has."""
    names = list(a.metrics) + [n for n in b.metrics if n not in a.metrics]
    rows = []
    for name in names:
        va, vb = a.metrics.get(name), b.metrics.get(name)
        difference = relative = None
        if _number(va) and _number(vb):
            difference = vb - va
            if va != 0 and math.isfinite(va):
                relative = difference / abs(va)
        rows.append(Row(name, va, vb, difference, relative))
    return rows


def _number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _text(v, *, exact: bool) -> str:
    """A table cell: round-trip floats in CSV (`exact`), six significant digits on screen."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if exact else f"{v:.6g}"
    return str(v)


def format_table(rows: list[Row]) -> str:
    """The rows as aligned text: names left, values right-aligned under their headings."""
    header = ("metric", "A", "B", "B − A", "relative")
    cells = [
        (
            r.metric,
            _text(r.a, exact=False),
            _text(r.b, exact=False),
            _text(r.difference, exact=False),
            "" if r.relative is None else f"{r.relative:+.3g}",
        )
        for r in rows
    ]
    widths = [max(len(c[k]) for c in [header, *cells]) for k in range(len(header))]
    lines = []
    for line in [header, *cells]:
        first = line[0].ljust(widths[0])
        rest = [cell.rjust(w) for cell, w in zip(line[1:], widths[1:])]
        lines.append("  ".join([first, *rest]))
    return "\n".join(lines)


def write_metrics_csv(path: Path, rows: list[Row]) -> None:
    """metric, A, B, B-A, relative; numbers in round-trip precision, blanks where undefined."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["metric", "A", "B", "B-A", "relative"])
        for r in rows:
            writer.writerow(
                [r.metric, *(_text(v, exact=True) for v in (r.a, r.b, r.difference, r.relative))]
            )
    os.replace(tmp, path)  # a reader never sees half a table


# --- the plots ---------------------------------------------------------------------------------

_SNAKE_PREFIXES = {  # prefix: (title, unit of a carriage joint, unit of a revolute joint)
    "q": ("joint positions", "m", "rad"),
    "v": ("joint velocities", "m/s", "rad/s"),
    "q_desired": ("planned joint positions", "m", "rad"),
    "v_desired": ("planned joint velocities", "m/s", "rad/s"),
    "a_desired": ("planned joint accelerations", "m/s²", "rad/s²"),
    "torque": ("joint efforts", "N", "N·m"),
    "error": ("tracking errors", "m", "rad"),
}

#: Per chapter: (column pattern, group title, unit), the first full match wins; `{robot}`
#: in a title is the pattern's robot number. What `Run.columns()` of each chapter writes.
_RULES: dict[str, list[tuple[str, str, str]]] = {
    "puma": [
        (r"q\d", "joint angles", "rad"),
        (r"v\d", "joint velocities", "rad/s"),
        (r"torque\d", "drive torques", "N·m"),
        (r"error\d", "tracking errors", "rad"),
        (r"tool_d", "tool joint", "m"),
        (r"tool_d_dot", "tool joint", "m/s"),
        (r"tool_force", "tool joint", "N"),
        (r"mode", "tool joint", "-"),
        (r"f(x|y|z|_total|_normal|_friction)", "contact forces", "N"),
    ],
    "mango": [
        (r"box_(error_)?[xyz](_planned)?", "box pose", "m"),
        (r"box_(error_)?yaw(_planned)?", "box pose", "rad"),
        (r"theta\d_(?P<robot>\d+)", "robot {robot} joints", "rad"),
        (r"d3_(?P<robot>\d+)", "robot {robot} joints", "m"),
        (r"q\d(_planned)?_(?P<robot>\d+)", "robot {robot} strokes", "m"),
        (r"q\d_dot_(?P<robot>\d+)", "robot {robot} strokes", "m/s"),
        (r"f[xyz]_(?P<robot>\d+)", "robot {robot} grasp forces", "N"),
        (r"p_(cap|rod)\d_(?P<robot>\d+)", "robot {robot} chamber pressures", "Pa"),
        (r"u\d_(?P<robot>\d+)", "robot {robot} valves and air", "-"),
        (r"supply_flow\d_(?P<robot>\d+)", "robot {robot} valves and air", "kg/s"),
        (r"air_supplied\d_(?P<robot>\d+)", "robot {robot} valves and air", "kg"),
    ],
    "snake": [
        *(
            rule
            for prefix, (title, linear, angular) in _SNAKE_PREFIXES.items()
            for rule in (
                (rf"{prefix}_carriage_[xy]", title, linear),
                (rf"{prefix}_(psi|phi)\d+", title, angular),
            )
        ),
        (r"clearance", "clearance and contact", "m"),
        (r"contact_force", "clearance and contact", "N"),
        (r"tip(_desired)?_[xyz]|tip_error", "tip", "m"),
    ],
}
#: A unit a column name ends in, as `normal_force_N` (for columns no rule knows).
_SUFFIX_UNITS = {"N": "N", "Nm": "N·m", "m": "m", "mm": "mm", "rad": "rad", "deg": "°"}
_SUFFIX_UNITS |= {"s": "s", "Pa": "Pa", "kg": "kg", "rel": "-"}


def column_group(chapter: str, column: str) -> tuple[str, str]:
    """(group title, unit) of a time-series column; an unknown column is grouped by the letters
    it starts with and gets the unit its name ends in, or "?"."""
    for pattern, title, unit in _RULES.get(chapter, []):
        found = re.fullmatch(pattern, column)
        if found:
            return title.format(**found.groupdict()), unit
    suffix = column.rsplit("_", 1)[-1] if "_" in column else ""
    start = re.match(r"[A-Za-z]+", column)
    return (start.group(0) if start else "other"), _SUFFIX_UNITS.get(suffix, "?")


def figure_groups(chapter: str, columns: list[str]) -> list[tuple[str, str, list[tuple]]]:
    """(file stem, title, [(column, unit), ...]) per figure: the columns' groups in order of
    appearance, a group of more than `PANELS` split into near-equal figures."""
    groups: dict[str, list[tuple[str, str]]] = {}
    for column in columns:
        title, unit = column_group(chapter, column)
        groups.setdefault(title, []).append((column, unit))
    figures = []
    for title, members in groups.items():
        count = math.ceil(len(members) / PANELS)
        size = math.ceil(len(members) / count)
        stem = re.sub(r"[^A-Za-z0-9]+", "_", title).strip("_") or "series"
        for k in range(count):
            part = members[k * size : (k + 1) * size]
            if count == 1:
                figures.append((stem, title, part))
            else:
                figures.append((f"{stem}_{k + 1}", f"{title} ({k + 1}/{count})", part))
    return figures


def shared_columns(a: Side, b: Side) -> list[str]:
    """The columns both series have but t, in A's order (none when a side has no series)."""
    if a.series is None or b.series is None:
        return []
    return [c for c in a.series if c != "t" and c in b.series]


def plot_overlays(a: Side, b: Side, out: Path) -> list[Path]:
    """A figure per group of shared columns: A wide and translucent, B thin and dashed on top
    of it (where the runs agree B's dashes still show), each on its own time grid."""
    import matplotlib.pyplot as plt

    from workbench.plotting import OVER, UNDER, figure_legend, save_figure

    labels = (f"A: {a.name}", f"B: {b.name}")
    written = []
    for stem, title, panels in figure_groups(a.chapter, shared_columns(a, b)):
        n = len(panels)
        fig, axes = plt.subplots(
            n, 1, figsize=(9, 1.8 * n + 1.3), sharex=True, squeeze=False, layout="constrained"
        )
        for ax, (column, unit) in zip(axes[:, 0], panels):
            ax.plot(a.series["t"], a.series[column], color="C0", label=labels[0], **UNDER)
            ax.plot(b.series["t"], b.series[column], color="C3", label=labels[1], **OVER)
            ax.set_ylabel(f"{column} [{unit}]", fontsize=9)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("t [s]")
        figure_legend(fig, axes)
        fig.suptitle(f"{a.chapter}: {title}, {labels[0]} vs {labels[1]}", fontsize=11)
        written.append(save_figure(fig, out / f"{stem}.png"))
    return written


# --- the command -------------------------------------------------------------------------------


def compare(spec_a: str, spec_b: str, out: Path | None = None) -> str:
    """What `workbench compare` prints; with `out`, also writes metrics.csv and the overlay
    figures there. Both sides are read and checked before anything is written."""
    a, b = load_side(spec_a, "RUN_A"), load_side(spec_b, "RUN_B")
    check_same_chapter(a, b)
    rows = metric_rows(a, b)
    lines = [
        f"A: {a.name} ({a.chapter}, {a.description})",
        f"B: {b.name} ({b.chapter}, {b.description})",
        format_table(rows) if rows else "no metrics on either side",
        _series_note(a, b),
    ]
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_metrics_csv(out / "metrics.csv", rows)
        figures = plot_overlays(a, b, out)
        names = ", ".join(p.name for p in figures[:4]) + (", …" if len(figures) > 4 else "")
        lines.append(
            f"compare: wrote {out / 'metrics.csv'} and {len(figures)} figure(s) in {out}"
            + (f" ({names})" if figures else "")
        )
    return "\n".join(lines)


def _series_note(a: Side, b: Side) -> str:
    missing = [s.name for s in (a, b) if s.series is None]
    if missing:
        return f"series: none kept for {', '.join(missing)}; nothing to overlay"
    shared = shared_columns(a, b)
    only_a = [c for c in a.series if c not in b.series]
    only_b = [c for c in b.series if c not in a.series]
    note = f"series: {len(shared)} shared column(s)"
    for side, only in (("A", only_a), ("B", only_b)):
        if only:
            note += f"; only in {side}: {', '.join(only[:4])}{', …' if len(only) > 4 else ''}"
            note += f" ({len(only)})"
    ta, tb = a.series["t"], b.series["t"]
    # The tolerance absorbs a run folder's 9 significant digits against a sweep's repr.
    if len(ta) != len(tb) or not np.allclose(ta, tb, rtol=1e-8, atol=1e-12):
        note += (
            f"; time grids differ (A: {len(ta)} samples to {_end(ta)} s, B: {len(tb)} to "
            f"{_end(tb)} s), each side drawn on its own"
        )
    return note


def _end(t: np.ndarray) -> str:
    return f"{t[-1]:g}" if len(t) else "-"
