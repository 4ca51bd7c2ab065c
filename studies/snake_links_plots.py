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

    radii, links, table = _cases(ok)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(radii)))
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    for ax, gravity in zip(axes, GRAVITIES):
        for c, r in zip(colors, radii):
            ns = [n for n in links if (n, r) in table]
            ax.plot(
                ns,
                [table[(n, r)][f"peak_{gravity}_kgf_cm"] for n in ns],
                "-o",
                ms=3,
                color=c,
                label=f"r = {r:.3f} m",
            )
        ax.axhline(45.0, color="k", ls="--", label="45 kgf·cm (C9)")
        ax.set_xlabel("links n")
        ax.set_ylabel("peak |τ| [kgf·cm]")
        ax.set_yscale("log")
        ax.set_title(f"gravity {gravity}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    fig.suptitle(
        f"Peak drive torque vs link count (inverse dynamics along the plan; {_arm(base)})",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(folder / "peak_torque_vs_links.png", dpi=100)
    plt.close(fig)


def plot_torque_vs_radius(folder: Path, ok: list[dict], base) -> None:
    """peak_torque_vs_radius.png: a few link counts, both gravities."""
    import matplotlib.pyplot as plt

    radii, links, table = _cases(ok)
    few = _few(links)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for k, n in enumerate(few):
        rs = [r for r in radii if (n, r) in table]
        for gravity, style in zip(GRAVITIES, ("-o", ":s")):
            ax.plot(
                rs,
                [table[(n, r)][f"peak_{gravity}_kgf_cm"] for r in rs],
                style,
                ms=3,
                color=f"C{k}",
                label=f"n = {n}, gravity {gravity}",
            )
    ax.axhline(45.0, color="k", ls="--", label="45 kgf·cm (C9)")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("peak |τ| [kgf·cm]")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, ncol=2)
    ax.set_title(f"Peak drive torque vs radius ({_arm(base)})", fontsize=9)
    fig.tight_layout()
    fig.savefig(folder / "peak_torque_vs_radius.png", dpi=100)
    plt.close(fig)


def plot_clearance_vs_radius(folder: Path, ok: list[dict], base) -> None:
    """clearance_vs_radius.png: the plan's least centre-line (and surface) clearance."""
    import matplotlib.pyplot as plt

    radii, links, table = _cases(ok)
    few = _few(links)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    inflation = base.arm.link_radius + base.tunnel.wall_thickness / 2
    for k, n in enumerate(few):
        rs = [r for r in radii if (n, r) in table]
        ax.plot(
            rs,
            [table[(n, r)]["planned_centerline_clearance_m"] * 1e3 for r in rs],
            "-o",
            ms=3,
            color=f"C{k}",
            label=f"n = {n}, centre line",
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
    fig.tight_layout()
    fig.savefig(folder / "clearance_vs_radius.png", dpi=100)
    plt.close(fig)


def plot_torque_heatmap(folder: Path, ok: list[dict]) -> None:
    """peak_torque_heatmap.png: log10 peak torque over (r, n), one panel per gravity."""
    import matplotlib.pyplot as plt

    radii, links, table = _cases(ok)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    for ax, gravity in zip(axes, GRAVITIES):
        grid = np.full((len(links), len(radii)), np.nan)
        for i, n in enumerate(links):
            for j, r in enumerate(radii):
                if (n, r) in table:
                    grid[i, j] = table[(n, r)][f"peak_{gravity}_kgf_cm"]
        image = ax.imshow(
            np.log10(grid),
            origin="lower",
            aspect="auto",
            cmap="magma",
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
        ax.set_ylabel("links n")
        ax.set_title(f"log10 peak |τ| [kgf·cm], gravity {gravity} (cyan: 45 kgf·cm)", fontsize=9)
        fig.colorbar(image, ax=ax)
    fig.tight_layout()
    fig.savefig(folder / "peak_torque_heatmap.png", dpi=100)
    plt.close(fig)
