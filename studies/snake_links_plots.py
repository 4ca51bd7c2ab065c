"""Figures of study `snake-links` (`workbench.studies.snake_links`): peak_torque_vs_links.png,
peak_torque_vs_radius.png, clearance_vs_radius.png and peak_torque_heatmap.png."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.studies.snake_links import GRAVITIES


def plots(folder: Path, ok: list[dict], base) -> None:
    """Every figure of the study from its planned cases `ok`, in `folder`."""
    import matplotlib

    matplotlib.use("Agg")

    plot_torque_vs_links(folder, ok, base)
    plot_torque_vs_radius(folder, ok, base)
    plot_clearance_vs_radius(folder, ok, base)
    plot_torque_heatmap(folder, ok)


def _cases(ok: list[dict]) -> tuple[list[float], list[int], dict]:
    """The radii, the link counts, and the cases by (n, r)."""
    radii = sorted({x["radius"] for x in ok})
    links = sorted({x["links"] for x in ok})
    table = {(x["links"], x["radius"]): x for x in ok}
    return radii, links, table


def _arm(base) -> str:
    return f"l = {base.arm.link_length:g} m, m = {base.arm.link_mass:g} kg per link"


def _few(links: list[int]) -> list[int]:
    """The link counts drawn against the radius."""
    return [n for n in (5, 7, 10, 15, 20, 25) if n in links] or links[:4]


def plot_torque_vs_links(folder: Path, ok: list[dict], base) -> None:
    """peak_torque_vs_links.png: one panel per gravity, one line per radius."""
    import matplotlib.pyplot as plt

    from workbench.plotting import figure_legend, plain_log_ticks, save_figure, series_styles

    radii, links, table = _cases(ok)
    # Up to nine radii: ordered colours, with markers and line styles, as the normal-gravity
    # torques hardly depend on r and their lines coincide. Where there are enough link counts
    # each radius marks every len(radii)-th one, staggered, so no marker sits on another;
    # else open markers shrinking with r nest.
    styles = series_styles(len(radii), cmap="viridis")
    stagger = len(links) >= 2 * len(radii)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.4), layout="constrained")
    for ax, gravity in zip(axes, GRAVITIES):
        for k, (style, r) in enumerate(zip(styles, radii)):
            ns = [n for n in links if (n, r) in table]
            ax.plot(
                ns,
                [table[(n, r)][f"peak_{gravity}_kgf_cm"] for n in ns],
                ms=6 if stagger else 7 - 4 * k / max(len(radii) - 1, 1),
                mfc="none",
                markevery=(k, len(radii)) if stagger else None,
                lw=1.2,
                alpha=0.8,
                label=f"r = {r:.3f} m",
                **style,
            )
        ax.axhline(45.0, color="k", ls="--", lw=1.0, label="45 kgf·cm (C9)")
        ax.set_xlabel("links n [-]")
        ax.set_ylabel("peak |τ| [kgf·cm]")
        ax.set_yscale("log")
        plain_log_ticks(ax, x=False)
        ax.set_title(f"gravity {gravity}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    figure_legend(fig, axes, ncols=min(len(radii) + 1, 5))
    fig.suptitle(
        f"Peak drive torque vs link count (inverse dynamics along the plan; {_arm(base)})",
        fontsize=10,
    )
    save_figure(fig, folder / "peak_torque_vs_links.png", dpi=100)


def plot_torque_vs_radius(folder: Path, ok: list[dict], base) -> None:
    """peak_torque_vs_radius.png: a few link counts, both gravities."""
    import matplotlib.pyplot as plt

    from workbench.plotting import factor_styles, plain_log_ticks, save_figure

    radii, links, table = _cases(ok)
    few = _few(links)
    styles = factor_styles(len(few), len(GRAVITIES))  # n by colour, gravity by marker, line
    fig, ax = plt.subplots(figsize=(9.5, 5.2), layout="constrained")
    for k, n in enumerate(few):
        rs = [r for r in radii if (n, r) in table]
        for j, gravity in enumerate(GRAVITIES):
            ax.plot(
                rs,
                [table[(n, r)][f"peak_{gravity}_kgf_cm"] for r in rs],
                label=f"n = {n}, gravity {gravity}",
                **styles[k][j],
            )
    ax.axhline(45.0, color="k", ls="--", lw=1.0, label="45 kgf·cm (C9)")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("peak |τ| [kgf·cm]")
    ax.set_yscale("log")
    plain_log_ticks(ax, x=False)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))  # off the lines
    ax.set_title(f"Peak drive torque vs radius ({_arm(base)})", fontsize=9)
    save_figure(fig, folder / "peak_torque_vs_radius.png", dpi=100)


def plot_clearance_vs_radius(folder: Path, ok: list[dict], base) -> None:
    """clearance_vs_radius.png: the plan's least centre-line (and surface) clearance."""
    import matplotlib.pyplot as plt

    from workbench.plotting import save_figure, series_styles

    radii, links, table = _cases(ok)
    few = _few(links)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    inflation = base.arm.link_radius + base.tunnel.wall_thickness / 2
    # The plan's clearance hardly depends on n: the lines coincide, so each is drawn
    # narrower, with a smaller open marker, than the one before, and all show.
    styles = series_styles(len(few))
    for k, (n, style) in enumerate(zip(few, styles)):
        rs = [r for r in radii if (n, r) in table]
        ax.plot(
            rs,
            [table[(n, r)]["planned_centerline_clearance_m"] * 1e3 for r in rs],
            ms=9 - 5 * k / max(len(few) - 1, 1),
            mfc="none",
            lw=3.0 - 2.0 * k / max(len(few) - 1, 1),
            alpha=0.8,
            label=f"n = {n}, centre line",
            **style,
        )
    rs = [r for r in radii if (few[0], r) in table]
    ax.plot(
        rs,
        [table[(few[0], r)]["planned_surface_clearance_m"] * 1e3 for r in rs],
        "k--",
        label=f"surface (centre line − {inflation * 1e3:g} mm), n = {few[0]}",
    )
    ax.set_xlabel("r [m]")
    ax.set_ylabel("least clearance of the plan [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Least link–wall clearance vs radius (Appendix 2 tunnel)", fontsize=9)
    save_figure(fig, folder / "clearance_vs_radius.png", dpi=100)


def plot_torque_heatmap(folder: Path, ok: list[dict]) -> None:
    """peak_torque_heatmap.png: log10 peak torque over (r, n), one panel per gravity."""
    import matplotlib.pyplot as plt

    from workbench.plotting import plain_log_ticks, save_figure, shared_log_norm

    radii, links, table = _cases(ok)
    grids = {}
    for gravity in GRAVITIES:
        grid = np.full((len(links), len(radii)), np.nan)
        for i, n in enumerate(links):
            for j, r in enumerate(radii):
                if (n, r) in table:
                    grid[i, j] = table[(n, r)][f"peak_{gravity}_kgf_cm"]
        grids[gravity] = grid
    # One log scale over both gravities: a colour is one torque on either panel.
    norm = shared_log_norm(*grids.values())
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), sharey=True, layout="constrained")
    for ax, gravity in zip(axes, GRAVITIES):
        grid = grids[gravity]
        image = ax.imshow(
            grid,
            origin="lower",
            aspect="auto",
            cmap="magma",
            norm=norm,
            extent=[-0.5, len(radii) - 0.5, -0.5, len(links) - 0.5],
        )
        if len(links) > 1 and len(radii) > 1:
            ax.contour(
                np.arange(len(radii)),
                np.arange(len(links)),
                grid,
                levels=[45.0],
                colors="cyan",
                linewidths=1.5,
            )
        ax.set_xticks(range(len(radii)))
        ax.set_xticklabels([f"{r:.3f}" for r in radii], rotation=45, fontsize=7)
        ax.set_yticks(range(len(links)))
        ax.set_yticklabels(links, fontsize=7)
        ax.set_xlabel("r [m]")
        ax.set_title(f"gravity {gravity}", fontsize=9)
    axes[0].set_ylabel("links n [-]")
    bar = fig.colorbar(image, ax=list(axes), label="peak |τ| [kgf·cm] (log scale)")
    plain_log_ticks(bar.ax, x=False)
    fig.suptitle("Peak drive torque over radius and link count (cyan: 45 kgf·cm, C9)", fontsize=10)
    save_figure(fig, folder / "peak_torque_heatmap.png", dpi=100)
