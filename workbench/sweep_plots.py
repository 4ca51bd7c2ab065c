"""The plots of `workbench sweep`: the chapter's headline metrics against each swept key, and
a heatmap per metric when the sweep is a grid of exactly two keys.

* ``metrics_vs_<key>.png``: small multiples, one panel per headline metric (`HEADLINES`, at
  most `PANELS`), the ok cases' values against the key. When the other axes of the sweep
  take at most `SERIES` combinations of values, one line per combination (a figure legend
  names them); otherwise, and always for a sampled key, the cases as points.
* ``heatmap_<metric>.png``: the metric over the two grid keys, a cell per case, its value
  written in the cell ("failed" for a case that did not finish).

A headline metric is one of a chapter's standard metrics (`Chapter.metrics`, flattened:
dotted names, list items as name[i]) or a peak over several of them (the largest joint
tracking error of the six joints), in a unit a reader takes in at a glance (mm rather than
m). A chapter without headlines gets its first `PANELS` number metrics, unit "[?]".
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Panels per figure: a 3 × 3 grid still reads on a screen.
PANELS = 9
#: Lines per panel before the cases are drawn as points instead: more would need a legend
#: longer than the panels (and `COLOURS_ALONE` distinct colours suffice for these).
SERIES = 8


@dataclass(frozen=True)
class Headline:
    """A metric a sweep plots: its file-name id, panel title, axis label with unit, and how
    it is read from a case's flat metrics (None where the case has none)."""

    id: str
    title: str
    label: str
    pick: Callable[[dict], float | None]


def _value(name: str, scale: float = 1.0) -> Callable[[dict], float | None]:
    def pick(metrics: dict) -> float | None:
        v = metrics.get(name)
        return None if not _number(v) else float(v) * scale

    return pick


def _peak(pattern: str, scale: float = 1.0) -> Callable[[dict], float | None]:
    """The largest |value| over the metrics whose names match `pattern` (the whole name)."""
    regex = re.compile(pattern)

    def pick(metrics: dict) -> float | None:
        values = [abs(float(v)) for k, v in metrics.items() if regex.fullmatch(k) and _number(v)]
        return max(values) * scale if values else None

    return pick


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


HEADLINES: dict[str, tuple[Headline, ...]] = {
    "puma": (
        Headline(
            "normal_force_mean", "mean normal force", "F_n mean [N]", _value("normal_force_N.mean")
        ),
        Headline(
            "normal_force_std", "normal force, std", "F_n std [N]", _value("normal_force_N.std")
        ),
        Headline(
            "normal_force_max", "peak normal force", "F_n max [N]", _value("normal_force_N.max")
        ),
        Headline(
            "normal_force_cv", "normal force, std / mean", "F_n CV [-]", _value("normal_force_N.cv")
        ),
        Headline(
            "max_force_error",
            "max force error against f_d",
            "|f − f_d| / f_d max [%]",
            _value("max_force_error_rel", 100.0),
        ),
        Headline(
            "rms_force_error",
            "RMS force error against f_d",
            "|f − f_d| / f_d RMS [%]",
            _value("rms_force_error_rel", 100.0),
        ),
        Headline(
            "max_tracking_error",
            "max joint tracking error",
            "max |φ − φ*| [mrad]",
            _peak(r"max_tracking_error_rad\[\d+\]", 1e3),
        ),
        Headline(
            "peak_torque", "peak drive torque", "max |τ| [N·m]", _peak(r"peak_torque_Nm\[\d+\]")
        ),
    ),
    "mango": (
        Headline(
            "max_position_error",
            "max box position error",
            "max |Δ(x, y)| [mm]",
            _value("box_tracking.max_position_error_m", 1e3),
        ),
        Headline(
            "rms_position_error",
            "RMS box position error",
            "RMS |Δ(x, y)| [mm]",
            _value("box_tracking.rms_position_error_m", 1e3),
        ),
        Headline(
            "max_yaw_error",
            "max box yaw error",
            "max |Δyaw| [deg]",
            _value("box_tracking.max_yaw_error_rad", 180.0 / math.pi),
        ),
        Headline(
            "max_height_error",
            "max box height error",
            "max |Δz| [mm]",
            _value("box_tracking.max_height_error_m", 1e3),
        ),
        Headline(
            "final_position_error",
            "final box position error",
            "|Δ(x, y)| at the end [mm]",
            _value("box_tracking.final_position_error_m", 1e3),
        ),
        Headline(
            "peak_grasp_force_x",
            "peak grasp force along Ox",
            "max |f_x| [N]",
            _peak(r"grasp_force_peaks_N\.[^.]+_x\.value"),
        ),
        Headline(
            "peak_grasp_force_y",
            "peak grasp force along Oy",
            "max |f_y| [N]",
            _peak(r"grasp_force_peaks_N\.[^.]+_y\.value"),
        ),
    ),
    "snake": (
        Headline(
            "min_clearance",
            "least link–wall clearance",
            "clearance min [mm]",
            _value("min_clearance_m", 1e3),
        ),
        Headline(
            "min_clearance_time",
            "time of the least clearance",
            "t at min clearance [s]",
            _value("min_clearance_time_s"),
        ),
        Headline(
            "max_contact_force",
            "largest contact force",
            "max |F_c| [N]",
            _value("max_contact_force_N"),
        ),
        Headline(
            "peak_joint_torque",
            "peak joint torque",
            "max |τ| [N·m]",
            _peak(r"peak_torques\.(?!carriage)[^.]+\.N_m"),
        ),
        Headline(
            "peak_carriage_force",
            "peak carriage force",
            "max |F| [N]",
            _peak(r"peak_torques\.carriage[^.]*\.N"),
        ),
        # The run's joints are the carriage's x, y (m) first, then the revolute ones (rad).
        Headline(
            "max_tracking_error",
            "max revolute joint tracking error",
            "max |φ − φ*| [mrad]",
            _peak(r"max_tracking_error\[([2-9]|\d\d+)\]", 1e3),
        ),
        Headline(
            "max_carriage_error",
            "max carriage tracking error",
            "max |Δx|, |Δy| [mm]",
            _peak(r"max_tracking_error\[[01]\]", 1e3),
        ),
    ),
}


def headlines(chapter: str, records: Sequence) -> list[Headline]:
    """The chapter's headline metrics that some ok case has (at most `PANELS`)."""
    ok = [r for r in records if r.ok]
    candidates = HEADLINES.get(chapter)
    if candidates is None:
        names = []
        for r in ok:
            names += [k for k, v in r.metrics.items() if _number(v) and k not in names]
        candidates = [Headline(_slug(n), n, f"{n} [?]", _value(n)) for n in names]
    have = [h for h in candidates if any(_finite(h.pick(r.metrics)) for r in ok)]
    return have[:PANELS]


def plot_sweep(
    folder: Path,
    result,
    keys: Sequence[str],
    *,
    chapter: str,
    title: str,
    units: dict[str, str | None],
    grid: Sequence[str] = (),
    axes: Sequence[tuple[str, ...]] = (),
    log_keys: frozenset | set = frozenset(),
    sampled: frozenset | set = frozenset(),
) -> list[str]:
    """Writes the sweep's figures into `folder`; returns their file names.

    Args:
        result: the `SweepResult` (records with params, metrics, ok).
        keys: the swept keys.
        chapter: the scenario's chapter (which headline metrics).
        title: the scenario's short name, for the titles.
        units: key → unit ("" a pure number, None unknown).
        grid: the grid keys when the sweep is a grid alone (two of them: heatmaps too).
        axes: the sweep's independent axes as tuples of keys (zipped keys together); by
            default one per key.
        log_keys: keys drawn on a logarithmic axis.
        sampled: randomly sampled keys, drawn as points rather than lines.
    """
    records = list(result.records)
    metrics = headlines(chapter, records)
    if not metrics:
        return []
    axes = list(axes) or [(k,) for k in keys]
    written = []
    for key in keys:
        others = [k for group in axes if key not in group for k in group]
        path = folder / f"metrics_vs_{key}.png"
        _metrics_against(
            path, records, key, others, metrics, title, units, key in log_keys, key in sampled
        )
        written.append(path.name)
    if len(grid) == 2:
        for h in metrics:
            path = folder / f"heatmap_{h.id}.png"
            _heatmap(path, records, grid, h, title, units)
            written.append(path.name)
    return written


def _metrics_against(path, records, key, others, metrics, title, units, log, sampled) -> None:
    import matplotlib.pyplot as plt

    from workbench.plotting import figure_legend, plain_log_ticks, save_figure, series_styles

    ok = [r for r in records if r.ok]
    values = [r.params[key] for r in records]
    numeric = all(_number(v) for v in values)
    ticks = _categories(values) if not numeric else None
    groups: dict[tuple, list] = {}  # by the other axes' values, in declared order
    for r in ok:
        groups.setdefault(tuple(_identity(r.params[k]) for k in others), []).append(r)
    lines = (
        not sampled
        and len(groups) <= SERIES
        and all(len({_identity(r.params[key]) for r in g}) == len(g) for g in groups.values())
    )
    styles = series_styles(len(groups) if lines else 1)
    n = len(metrics)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig, axs = plt.subplots(
        nrows, ncols, figsize=(4.3 * ncols, 3.1 * nrows + 0.9), squeeze=False, layout="constrained"
    )
    for k, (ax, h) in enumerate(zip(axs.flat, metrics)):
        if lines:
            for style, group in zip(styles, groups.values()):
                pts = sorted(
                    (_x(r.params[key], ticks), y) for r in group if _finite(y := h.pick(r.metrics))
                )
                if pts:
                    ax.plot(*zip(*pts), label=_label(others, group[0].params), ms=5, **style)
        else:
            pts = [(_x(r.params[key], ticks), y) for r in ok if _finite(y := h.pick(r.metrics))]
            if pts:
                label = None if sampled else "cases"
                ax.plot(*zip(*pts), ls="none", marker="o", ms=4, alpha=0.6, label=label)
            if pts and not sampled:  # many cases at each value: their median shows the trend
                at = sorted({x for x, _ in pts})
                medians = [float(np.median([y for x, y in pts if x == a])) for a in at]
                ax.plot(at, medians, color="k", lw=1.2, marker="_", ms=10, label="median")
        ax.set_title(f"{'abcdefghi'[k]}) {h.title}", fontsize=10)
        ax.set_ylabel(h.label)
        ax.set_xlabel(_key_label(key, units.get(key), names=ticks is not None))
        ax.grid(alpha=0.3)
        if ticks is not None:
            ax.set_xticks(range(len(ticks)), [_text(json.loads(t)) for t in ticks])
            ax.set_xlim(-0.5, len(ticks) - 0.5)
        elif log and min(values) > 0 and max(values) >= 10 * min(values):  # a decade or more
            ax.set_xscale("log")
            plain_log_ticks(ax, y=False)
    for ax in list(axs.flat)[n:]:
        ax.set_visible(False)
    if (lines and len(groups) > 1) or not (lines or sampled):
        figure_legend(fig, axs.flat[:n])
    how = "random cases" if sampled else "cases"
    fig.suptitle(
        f"{title}: standard metrics against {key} ({len(ok)} of {len(records)} {how} ok)",
        fontsize=11,
    )
    save_figure(fig, path)


def _heatmap(path, records, grid, h, title, units) -> None:
    import matplotlib.pyplot as plt

    from workbench.plotting import contrast_text_colour, save_figure

    row_key, col_key = grid
    rows = _categories([r.params[row_key] for r in records])
    cols = _categories([r.params[col_key] for r in records])
    M = np.full((len(rows), len(cols)), np.nan)
    for r in records:
        y = h.pick(r.metrics) if r.ok else None
        if _finite(y):
            M[rows[_identity(r.params[row_key])], cols[_identity(r.params[col_key])]] = y
    rows, cols = [_text(json.loads(k)) for k in rows], [_text(json.loads(k)) for k in cols]
    fig, ax = plt.subplots(
        figsize=(max(5.0, 0.9 * len(cols) + 3.0), max(3.6, 0.55 * len(rows) + 2.2)),
        layout="constrained",
    )
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    image = ax.imshow(np.ma.masked_invalid(M), origin="lower", aspect="auto", cmap=cmap)
    ax.set_xticks(range(len(cols)), cols)
    ax.set_yticks(range(len(rows)), rows)
    ax.set_xlabel(_key_label(col_key, units.get(col_key), names=not _numbers(cols)))
    ax.set_ylabel(_key_label(row_key, units.get(row_key), names=not _numbers(rows)))
    if M.size <= 120:  # the cells' values stay legible
        for (i, j), v in np.ndenumerate(M):
            colour = "k" if not np.isfinite(v) else contrast_text_colour(image.to_rgba(v))
            text = "failed" if not np.isfinite(v) else f"{v:.3g}"
            ax.text(j, i, text, ha="center", va="center", fontsize=8, color=colour)
    fig.colorbar(image, ax=ax, label=h.label)
    ax.set_title(f"{title}: {h.title} over {row_key} × {col_key}", fontsize=10)
    save_figure(fig, path)


def _categories(values) -> dict[str, int]:
    """The distinct values (by `_identity`) → their position, in first-seen (declared) order."""
    out: dict[str, int] = {}
    for v in values:
        out.setdefault(_identity(v), len(out))
    return out


def _identity(v) -> str:
    """A value's full-precision text: two values that differ in the 10th digit stay two."""
    return json.dumps(v, sort_keys=True)


def _numbers(labels: Sequence[str]) -> bool:
    try:
        [float(s) for s in labels]
    except ValueError:
        return False
    return True


def _x(value, ticks):
    return ticks[_identity(value)] if ticks is not None else float(value)


def _label(others: Sequence[str], params: dict) -> str | None:
    return ", ".join(f"{k} = {_text(params[k])}" for k in others) or None


def _key_label(key: str, unit: str | None, *, names: bool) -> str:
    """ "path.duration [s]"; ticks that are names (a model, a list) need no unit."""
    if unit is None:
        return key if names else f"{key} [?]"
    return f"{key} [{unit or '-'}]"


def _text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return f"{v:g}"
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return str(v)


def _finite(v) -> bool:
    return v is not None and math.isfinite(v)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "metric"


__all__ = ["HEADLINES", "PANELS", "Headline", "headlines", "plot_sweep"]
