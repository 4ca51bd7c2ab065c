"""Plots of studies: the rules every figure follows, and the layout of the dissertation's
figures (a–f panels per joint).

The rules live here, and `tests/plot_checks.py` checks the first three on every figure a
study saves:

* every figure is written by `save_figure`, which fits the layout and trims white margins;
* a figure has a title (figure suptitle, or one per panel); every axis that shows tick labels
  has a label naming the quantity and its unit in brackets ("t [s]", "F_n [N]", "[-]" for a
  pure number, "[%]"); an axes with more than one labelled series has them in a legend (its
  own, or one figure legend for panels that share series, `figure_legend`);
* more than `COLOURS_ALONE` series on one axes differ in colour AND marker or line style
  (`series_styles`, `factor_styles`), since a reader cannot tell more hues apart;
* panels of one quantity share one colour scale, logarithmic where values span orders of
  magnitude (`shared_log_norm`), so one colour means one value on every panel;
* nothing hides under something else: a reference that a simulated curve tracks closely is
  drawn thin and dashed on top of a wide translucent curve (`UNDER`, `OVER`); coinciding
  markers are open, of different shapes, or nested in shrinking sizes (`factor_styles`);
* aspect and limits follow the data (`fit_equal_aspect`); a grid of equal-aspect panels uses
  `layout="compressed"`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

#: More series than this on one axes get a marker or line style besides their colour.
COLOURS_ALONE = 8
#: 7 markers and 4 line styles against tab10's 10 colours: co-prime cycle lengths, so the
#: (colour, marker, line style) of series k repeats only after 140 series.
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
LINESTYLES = ("-", "--", "-.", ":")
#: A simulated curve under the reference it tracks, and the reference over it: where the two
#: coincide the dashed reference still shows, and the wide band around it is the simulation.
UNDER = {"lw": 2.2, "alpha": 0.55, "zorder": 2}
OVER = {"ls": "--", "lw": 1.0, "zorder": 3}


def series_styles(
    n: int, *, cmap: str | None = None, markers: bool = True, lines: bool = True
) -> list[dict]:
    """Keyword arguments of `Axes.plot` for n series, no two alike.

    Colours are tab10's (viridis past ten series), or `cmap` sampled evenly for series
    ordered by a parameter; markers and line styles cycle besides them (markers off for
    dense time series, line styles off for points), so series beyond ten colours, or close
    hues of a colour map, stay distinct.
    """
    if cmap is None and n <= 10:
        colours = [f"C{k}" for k in range(n)]
    else:
        colours = list(plt.get_cmap(cmap or "viridis")(np.linspace(0.0, 0.9, max(n, 1))))
    styles = []
    for k in range(n):
        style = {"color": colours[k % len(colours)]}
        if markers:
            style["marker"] = MARKERS[k % len(MARKERS)]
        style["ls"] = LINESTYLES[k % len(LINESTYLES)] if lines else "none"
        styles.append(style)
    return styles


def factor_styles(
    n_colours: int, n_shapes: int, *, cmap: str | None = None, open_markers: bool = True
) -> list[list[dict]]:
    """Styles of series over two factors, `[i][j]`: factor i by colour, factor j by marker
    and line style together, so a legend reads as a table. Open markers let coinciding
    points of different j show through one another."""
    colours = [s["color"] for s in series_styles(n_colours, cmap=cmap)]
    table = []
    for colour in colours:
        row = []
        for j in range(n_shapes):
            style = {
                "color": colour,
                "marker": MARKERS[j % len(MARKERS)],
                "ls": LINESTYLES[j % len(LINESTYLES)],
                "ms": 7 - 4 * j / max(n_shapes - 1, 1),
            }
            if open_markers:
                style["mfc"] = "none"
            row.append(style)
        table.append(row)
    return table


def shared_log_norm(*arrays, floor: float = 1e-12) -> matplotlib.colors.LogNorm:
    """One logarithmic colour scale over every panel's values (NaN and ≤ 0 ignored)."""
    values = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays])
    values = values[np.isfinite(values) & (values > floor)]
    if values.size == 0:
        return matplotlib.colors.LogNorm(1.0, 10.0)
    low, high = float(values.min()), float(values.max())
    if high <= low * 1.0001:
        low, high = low / 2, high * 2
    return matplotlib.colors.LogNorm(low, high)


def contrast_text_colour(rgba) -> str:
    """Black or white, whichever reads on a cell of colour `rgba`."""
    r, g, b = rgba[:3]
    return "k" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "w"


def plain_log_ticks(ax, *, x: bool = True, y: bool = True) -> None:
    """Ticks at 1, 2, 5 × 10^k on log axes, labelled '0.5', '2' rather than '5×10⁻¹', '2×10⁰'
    (an axis spanning less than a decade keeps labelled ticks)."""
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    for on, axis in ((x, ax.xaxis), (y, ax.yaxis)):
        if on:
            axis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(plain)
            axis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def fixed_log_ticks(ax, values, *, axis: str = "x") -> None:
    """Ticks at exactly `values` on a log axis, no minor labels between them."""
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(matplotlib.ticker.FixedLocator(list(values)))
    target.set_major_formatter(matplotlib.ticker.FixedFormatter([f"{v:g}" for v in values]))
    target.set_minor_formatter(matplotlib.ticker.NullFormatter())


def figure_legend(fig, axes, *, loc: str = "outside lower center", **kwargs):
    """One legend for panels that share their series: every distinct label of `axes`, once.

    The figure must use constrained layout (`plt.subplots(..., layout="constrained")`), which
    makes room for a legend placed 'outside …'.
    """
    handles, labels = {}, []
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label not in handles:
                handles[label] = handle
                labels.append(label)
    kwargs.setdefault("ncols", min(len(labels), 4))
    kwargs.setdefault("fontsize", 8)
    return fig.legend([handles[k] for k in labels], labels, loc=loc, **kwargs)


def fit_equal_aspect(ax, points, *, margin: float = 0.04) -> None:
    """Limits of `ax` fitted to the (…, 2) `points`, plus `margin` of their larger extent,
    with an equal aspect."""
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    xy = xy[np.isfinite(xy).all(axis=1)]
    low, high = xy.min(axis=0), xy.max(axis=0)
    pad = margin * float(max(high - low))
    low, high = low - pad, high + pad
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal")


def save_figure(fig, path, *, dpi: int = 110) -> Path:
    """Writes `fig` as a PNG at `path` and closes it: the one way a study saves a figure.

    Lays the figure out (tight, unless it has a layout engine of its own) and trims the
    white margins around what is drawn.
    """
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.08)
    plt.close(fig)
    return Path(path)


def plot_joint_panels(
    t: np.ndarray,
    data: np.ndarray,
    *,
    ylabel: str,
    title: str,
    path: Path,
    reference: np.ndarray | None = None,
    reference_label: str = "programme",
    windows: dict[str, tuple[float, float]] | None = None,
) -> Path:
    """Six panels a–f, one per joint (as Fig. 1.12–1.14); optional programme overlay."""
    fig, axes = plt.subplots(3, 2, figsize=(10, 8.4), sharex=True, layout="constrained")
    for i, ax in enumerate(axes.flat):
        if reference is None:
            ax.plot(t, data[:, i], lw=1.2, label="simulated")
        else:
            ax.plot(t, data[:, i], color="C0", label="simulated", **UNDER)
            ax.plot(t, reference[:, i], color="k", label=reference_label, **OVER)
        _shade(ax, windows)
        ax.set_title(f"{'abcdef'[i]}) joint {i + 1}", fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    figure_legend(fig, axes)
    fig.suptitle(title)
    return save_figure(fig, path)


def plot_series(
    t: np.ndarray,
    series: dict[str, np.ndarray],
    *,
    ylabel: str,
    title: str,
    path: Path,
    windows: dict[str, tuple[float, float]] | None = None,
    hlines: dict[str, float] | None = None,
    panels: bool = False,
) -> Path:
    """Named series on one axis (or one panel each, as Fig. 1.15 a–c)."""
    n = len(series) if panels else 1
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.6 * n + 0.8), sharex=True, squeeze=False)
    styles = series_styles(1 if panels else len(series), markers=False)
    for k, (label, y) in enumerate(series.items()):
        ax = axes[k if panels else 0, 0]
        style = styles[0 if panels else k]
        ax.plot(t, y, lw=1.2, color=style["color"], ls=style["ls"], label=label)
        if panels:
            ax.set_title(f"{'abcdefgh'[k]}) {label}", fontsize=10)
    for ax in axes[:, 0]:
        _shade(ax, windows)
        for label, value in (hlines or {}).items():
            ax.axhline(value, color="k", ls=":", lw=1.0, label=label)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title)
    return save_figure(fig, path)


def _shade(ax, windows):
    for label, (t0, t1) in (windows or {}).items():
        ax.axvspan(t0, t1, color="tab:green", alpha=0.08, label=label)
