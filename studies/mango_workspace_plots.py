"""Figures of study `mango-workspace` (`workbench.studies.mango_workspace`):
workspace_square.png (the headline square per elbow) and workspace_base_frame.png (where the
arm reaches in its base frame, with the candidate squares)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from workbench import mango_workspace as ws  # noqa: E402
from workbench.kinematics import mango  # noqa: E402
from workbench.plotting import save_figure  # noqa: E402
from workbench.studies.mango_workspace import ELBOWS  # noqa: E402


def plot_square(path: Path, square, settings, x, y, headline) -> None:
    """workspace_square.png: the headline square per elbow, its least joint margin."""
    # "compressed": constrained layout for equal-aspect panels (plain "constrained" lets the
    # panel titles run into the suptitle when the panels' height is what binds).
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.6), sharey=True, layout="compressed")
    t = np.linspace(0.0, 5.0, 101)
    route = ws.appendix1_path(t)
    thetas, margins = {}, {}
    for e in ELBOWS:
        limits = mango.joint_limits(e)
        theta = ws.joint_requirements(x, y, e)["theta"]
        margin = np.minimum(theta - limits[:, 0], limits[:, 1] - theta).min(axis=-1)
        thetas[e], margins[e] = theta, np.degrees(margin)
    # One colour scale over both elbows: a colour is one margin on either panel.
    span = max(max(np.nanmax(np.abs(m)) for m in margins.values()), 1e-9)
    for ax, e in zip(axes, ELBOWS):
        limits = mango.joint_limits(e)
        theta, margin = thetas[e], margins[e]
        mesh = ax.pcolormesh(x, y, margin, cmap="RdBu", vmin=-span, vmax=span, shading="auto")
        for j, style in ((0, "-"), (1, "--")):
            for end in range(2):
                level = np.degrees(limits[j, end])
                values = np.degrees(theta[..., j])
                if np.nanmin(values) < level < np.nanmax(values):
                    cs = ax.contour(
                        x, y, values, levels=[level], colors="k", linestyles=style, zorder=2
                    )
                    ax.clabel(cs, fmt=f"θ{j + 1} = {level:.2f}°", fontsize=7)
        # Under the joint-limit lines it follows: a wide gold band with the black line on it.
        ax.contour(
            x,
            y,
            headline[e]["covered"].astype(float),
            levels=[0.5],
            colors="gold",
            linewidths=3.0,
            zorder=1.5,
        )
        ax.plot(route[:, 0], route[:, 1], "m-", lw=1.5, label="Appendix 1 path")
        ax.plot(*square.corners().T, "k-", lw=0.8)
        c = headline[e]
        ax.set_title(
            f"elbow {e:+d}, θ ranges {np.round(c['limits_deg'], 2).tolist()}°\n"
            f"covered {c['covered_fraction']:.2%} of {c['points']} points",
            fontsize=9,
        )
        ax.set_xlabel("x0 [m]")
        ax.set_aspect("equal")
        ax.legend(fontsize=8, loc="upper right")  # the limit lines run near the lower edge
    axes[0].set_ylabel("y0 [m]")
    fig.colorbar(mesh, ax=list(axes), label="least joint margin [deg] (< 0: out of range)")
    fig.suptitle(
        f"ManGo over the square {settings['placement']} "
        f"({settings['grid_points']}² grid); gold: covered region boundary"
    )
    save_figure(fig, path)


def plot_base_frame(path: Path, placements, summary) -> None:
    """workspace_base_frame.png: where either elbow reaches, and the candidate squares."""
    fig, ax = plt.subplots(figsize=(7.5, 7.5))
    g = np.linspace(-mango.REACH_MAX, mango.REACH_MAX, 401)
    x, y = np.meshgrid(g, g)
    colours = {+1: "tab:blue", -1: "tab:orange"}
    for e in ELBOWS:
        ok = ws.coverage(x, y, e)["covered"].astype(float)
        ax.contourf(x, y, ok, levels=[0.5, 1.5], colors=[colours[e]], alpha=0.25)
        ax.contour(x, y, ok, levels=[0.5], colors=[colours[e]], linewidths=1.0)
        ax.plot(
            [],
            [],
            color=colours[e],
            lw=6,
            alpha=0.4,
            label=f"elbow {e:+d}: θ in {np.round(np.degrees(mango.joint_limits(e)), 1).tolist()}°",
        )
    ax.add_patch(plt.Circle((0, 0), mango.REACH_MAX, fill=False, ls=":", color="k"))
    for name, square in placements.items():
        if name.startswith("outside"):
            ax.plot(*square.corners().T, "k-", lw=1.0)
            ax.text(np.mean(square.x), np.mean(square.y), name, ha="center", fontsize=8)
    turned = summary["headline"].get("turned_to_fit")
    if turned is not None:
        psi = np.radians(turned["psi_deg"])
        corners = placements[summary["headline"]["placement"]].corners()
        rot = np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
        ax.plot(
            *(corners @ rot.T).T,
            "g--",
            lw=1.2,
            label=f"{summary['headline']['placement']} turned ψ = {turned['psi_deg']:.2f}°",
        )
    ax.plot(0, 0, "k+", ms=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x0 [m]")
    ax.set_ylabel("y0 [m]")
    ax.set_title(
        "Points the as-built arm (+1) and its mirror image (−1) reach\n"
        "within the strokes' joint ranges, and the candidate squares",
        fontsize=10,
    )
    ax.legend(fontsize=8, loc="lower left")
    save_figure(fig, path)
