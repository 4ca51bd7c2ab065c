"""Figures of study `puma-knots` (`workbench.studies.puma_knots`): error_vs_segments.png,
ratio_vs_m.png and normal_force.png."""

from __future__ import annotations

import math
from pathlib import Path

from workbench.studies.puma_knots import ARC_ANGLE, DEPTH


def _group_label(group: str, groups) -> str:
    model, friction = next((m, f) for g, m, f in groups if g == group)
    return f"{model.replace('_', '–')}, f = {friction:g}"


def plots(folder: Path, result, table: dict, groups) -> None:
    """Every figure of the study, in `folder`."""
    import matplotlib

    matplotlib.use("Agg")

    plot_error_vs_segments(folder, table, groups)
    plot_ratio_vs_m(folder, table, groups)
    plot_normal_force(folder, result, table, groups)


def _simulated(ax, groups, table, series) -> None:
    """The simulated points of every group: the group by colour and marker shape, the first
    series open and the second filled; sizes shrink from group to group, so where groups
    agree the markers nest rather than cover one another. No offsets in n: a shift would
    move a point off the line of (7) it is compared with."""
    from workbench.plotting import MARKERS

    for k, (group, _, _) in enumerate(groups):
        rows = list(table[group].values())
        n = [r["segments"] for r in rows]
        for (key, text), style in zip(
            series,
            (
                {"mfc": "none", "ms": 10 - 2 * k, "mew": 1.3, "zorder": 3},
                {"ms": 5.5 - 1.5 * k, "alpha": 0.85, "zorder": 4},
            ),
        ):
            ax.plot(
                n,
                [r[key] for r in rows],
                MARKERS[k % len(MARKERS)],
                color=f"C{k}",
                label=f"{text} ({_group_label(group, groups)})",
                **style,
            )


def _segment_axis(ax, n: list[int], label: str) -> None:
    from workbench.plotting import fixed_log_ticks, plain_log_ticks

    ax.set_xscale("log")
    ax.set_yscale("log")
    plain_log_ticks(ax, x=False)
    fixed_log_ticks(ax, n)
    ax.set_xlabel(label)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)


def plot_error_vs_segments(folder: Path, table: dict, groups) -> None:
    """error_vs_segments.png: the simulated force errors against (7), per group."""
    import matplotlib.pyplot as plt

    from workbench.plotting import save_figure

    fig, ax = plt.subplots(figsize=(8.5, 5.8))
    _simulated(
        ax,
        groups,
        table,
        (
            ("peak_error_N", "simulated peak F_n − c·h"),
            ("peak_error_over_knots_N", "simulated peak − knot force"),
        ),
    )
    for k, (group, _, _) in enumerate(groups):
        if group == "hydro":
            rows = list(table[group].values())
            ax.plot(
                [r["segments"] for r in rows],
                [r["predicted_error_N"] for r in rows],
                "-",
                color=f"C{k}",
                lw=1.0,
                label="(7) with the hydroelastic F(δ): F(h + x1) − F(h)",
            )
    first = list(table[groups[0][0]].values())
    n = [r["segments"] for r in first]
    ax.plot(
        n,
        [r["predicted_error_linear_N"] for r in first],
        "k-",
        lw=1.0,
        label="(7): c·x1, x1 = (R − h)(1 − cos(φ/2n))",
    )
    ax.plot(
        n,
        [r["predicted_error_text_N"] for r in first],
        "k:",
        lw=1.2,
        label="(7) as printed: c·2R·sin²(φ/4n)",
    )
    ax.set_ylabel("normal-force error [N]")
    ax.set_title(
        f"Force error vs knot count, arc {math.degrees(ARC_ANGLE):g}°, "
        f"h = {DEPTH * 1e3:g} mm, straight segments",
        fontsize=10,
    )
    _segment_axis(ax, n, "segments n (knots = n + 1) [-]")
    save_figure(fig, folder / "error_vs_segments.png")


def plot_ratio_vs_m(folder: Path, table: dict, groups) -> None:
    """ratio_vs_m.png: the errors' ratio to n₀ against m(n)/m(n₀), per group."""
    import matplotlib.pyplot as plt

    from workbench.plotting import save_figure

    first = list(table[groups[0][0]].values())
    n = [r["segments"] for r in first]
    n0 = first[0]["segments"]
    fig, ax = plt.subplots(figsize=(8.5, 5.8))
    _simulated(
        ax,
        groups,
        table,
        (
            ("peak_error_ratio", "simulated, peak − c·h"),
            ("peak_error_over_knots_ratio", "simulated, peak − knot force"),
        ),
    )
    ax.plot(
        n,
        [r["m_ratio"] for r in first],
        "k-",
        lw=1.0,
        label=f"m(n)/m({n0}) = sin²(φ/4n)/sin²(φ/{4 * n0})",
    )
    ax.plot(n, [r["m_small_angle"] for r in first], "k:", lw=1.2, label=f"({n0}/n)²")
    ax.set_ylabel(f"error(n) / error({n0}) [-]")
    ax.set_title("Error ratio vs (7)", fontsize=10)
    _segment_axis(ax, n, "segments n [-]")
    save_figure(fig, folder / "ratio_vs_m.png")


def plot_normal_force(folder: Path, result, table: dict, groups) -> None:
    """normal_force.png: F_n over time of every case, one panel per group."""
    import matplotlib.pyplot as plt

    from workbench.plotting import save_figure, series_styles

    first = list(table[groups[0][0]].values())
    fig, axes = plt.subplots(
        len(groups), 1, figsize=(9, 2.8 * len(groups) + 0.8), sharex=True, squeeze=False
    )
    for ax, (group, _, _) in zip(axes[:, 0], groups):
        records = [
            record
            for record in result
            if record.params["group"] == group and record.series is not None
        ]
        # Up to ten segment counts: ordered colours, and line styles to tell neighbours apart.
        styles = series_styles(len(records), cmap="viridis", markers=False)
        for record, style in zip(records, styles):
            s = record.series
            ax.plot(s["t"], s["f_normal"], lw=1.0, label=f"n = {record.params['n']}", **style)
        ax.axhline(
            first[0]["nominal_force_N"],
            color="k",
            ls=":",
            lw=1.0,
            label=f"c·h = {first[0]['nominal_force_N']:g} N",
        )
        ax.set_title(_group_label(group, groups), fontsize=10)
        ax.set_ylabel("F_n [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle("Normal force along the polyline, per segment count")
    save_figure(fig, folder / "normal_force.png")
