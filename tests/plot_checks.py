"""What every figure a study saves must show, checked on the figure itself at save time.

The rules (`figure_problems` returns one line per breach):

1. Saved by `workbench.plotting.save_figure` (the one place layout and margins are set).
2. A title: the figure's suptitle, or a title on every visible panel.
3. Axis labels with units: every axis that shows tick labels (an axis sharing its ticks
   with the panel below shows none and needs none), and a colour bar's axis, has a label
   that names a quantity and gives its unit in square brackets, as "t [s]" or "F_n [N]";
   a quantity without unit says "[-]" (or "[%]" for a percentage). An axis whose ticks are
   names (joints, cases) needs a label but no unit.
4. A legend: every label of an axes with more than one labelled series is in a legend,
   the axes' own or the figure's (small multiples sharing their series).
5. Distinct series: with more than `COLOURS_ALONE` labelled lines on one axes, no two share
   colour, marker (open or filled) and line style.

Colour scales across panels and markers hidden under others are judged by eye (the PNGs),
not here.
"""

from __future__ import annotations

import re
import sys
from contextlib import contextmanager

import matplotlib.colors
import matplotlib.figure
import matplotlib.ticker
from matplotlib.lines import Line2D

from workbench import plotting

#: "quantity [unit]": a bracketed unit with some text beside it.
_UNIT = re.compile(r"\S.*\[[^\[\]]+\]|\[[^\[\]]+\].*\S")
_NUMBER = re.compile(r"^[−\-+]?[\d.,]+(e[−\-+]?\d+)?$|^$")


def figure_problems(fig: matplotlib.figure.Figure) -> list[str]:
    """Every breach of the module's rules 2–5 by `fig`, one line each (empty: none)."""
    problems = []
    axes = [ax for ax in fig.axes if ax.get_visible()]
    # Colour bars' axes are the ones matplotlib gives a `_colorbar`.
    plots = [ax for ax in axes if not hasattr(ax, "_colorbar")]
    bars = [ax for ax in axes if hasattr(ax, "_colorbar")]
    if not fig.get_suptitle().strip() and not all(ax.get_title().strip() for ax in plots):
        problems.append("no title: neither a suptitle nor a title on every panel")
    for k, ax in enumerate(plots):
        name = f"axes {k} ({ax.get_title() or 'untitled'!r})"
        for axis, label in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            if _shows_ticks(ax, axis):
                problems += _label_problems(f"{name}: {axis} label", label, _names(ax, axis))
        problems += _legend_problems(fig, ax, name)
        problems += _style_problems(ax, name)
    for ax in bars:
        horizontal = ax._colorbar.orientation == "horizontal"
        label = ax.get_xlabel() if horizontal else ax.get_ylabel()
        problems += _label_problems("colour bar label", label, names=False)
    return problems


def _shows_ticks(ax, axis: str) -> bool:
    if not ax.axison:
        return False
    params = (ax.xaxis if axis == "x" else ax.yaxis).get_tick_params()
    sides = ("labelbottom", "labeltop") if axis == "x" else ("labelleft", "labelright")
    return any(params.get(side, False) for side in sides)


def _names(ax, axis: str) -> bool:
    """Ticks labelled with names, not numbers."""
    target = ax.xaxis if axis == "x" else ax.yaxis
    formatter = target.get_major_formatter()
    # set_ticklabels installs one of these; the default numeric formatters never name.
    if not isinstance(
        formatter, matplotlib.ticker.FixedFormatter | matplotlib.ticker.FuncFormatter
    ):
        return False
    labels = formatter.format_ticks(target.get_majorticklocs())
    return any(not _NUMBER.match(str(s).strip()) for s in labels)


def _label_problems(what: str, label: str, names: bool) -> list[str]:
    label = label.strip()
    if not label:
        return [f"{what} missing"]
    if not names and not _UNIT.search(label):
        return [f"{what} {label!r} has no quantity with a unit in brackets, as 'F_n [N]'"]
    return []


def _legend_problems(fig, ax, name: str) -> list[str]:
    _, labels = ax.get_legend_handles_labels()
    if len(labels) < 2:
        return []
    shown = set()
    for legend in [ax.get_legend(), *fig.legends]:
        if legend is not None:
            shown |= {t.get_text() for t in legend.get_texts()}
    missing = [label for label in labels if label not in shown]
    if missing:
        return [f"{name}: {len(labels)} labelled series, not in a legend: {missing[:3]}"]
    return []


def _style_problems(ax, name: str) -> list[str]:
    lines = [
        line
        for line in ax.get_lines()
        if not line.get_label().startswith("_") and isinstance(line, Line2D)
    ]
    if len(lines) <= plotting.COLOURS_ALONE:
        return []
    seen: dict[tuple, str] = {}
    problems = []
    for line in lines:
        marker = str(line.get_marker()) if line.get_marker() not in (None, "", " ") else "none"
        face = line.get_markerfacecolor()
        key = (
            matplotlib.colors.to_hex(line.get_color()),
            marker,
            "open" if isinstance(face, str) and face.lower() == "none" else "filled",
            str(line.get_linestyle()),
        )
        if key in seen:
            problems.append(
                f"{name}: {len(lines)} series, {line.get_label()!r} drawn as {seen[key]!r}"
                f" (colour, marker, fill, line style {key})"
            )
        seen.setdefault(key, line.get_label())
    return problems


@contextmanager
def checked_figures(monkeypatch):
    """Checks every figure saved inside the block; yields the list of (path, problems),
    one per figure saved, problems including a save that bypassed `save_figure`."""
    saved: list[tuple[str, list[str]]] = []
    original = matplotlib.figure.Figure.savefig

    def savefig(fig, path, *args, **kwargs):
        problems = figure_problems(fig)
        if sys._getframe(1).f_code is not plotting.save_figure.__code__:
            problems.append("saved without workbench.plotting.save_figure")
        saved.append((str(path), problems))
        return original(fig, path, *args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(matplotlib.figure.Figure, "savefig", savefig)
        yield saved
