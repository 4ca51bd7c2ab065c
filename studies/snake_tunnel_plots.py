"""Figures of study `snake-tunnel` (`workbench.studies.snake_tunnel`).

Per run (`plot_run`, `<id>_*.png`): the keyframes of the arm in the tunnel (cf. Fig. 3.6), the
joint angles, velocities, accelerations and drive torques over time, clearance and contact.
Over every run (`plot_peak_torques`): the peak drive torque per joint against claim C9's bound.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from workbench.snake_metrics import KGF, link_centerline_clearance
from workbench.studies.snake_tunnel import KEYFRAMES, _joint_points


def _label(record, scenario) -> str:
    arm = scenario.arm
    return (
        f"{arm.links} × {arm.link_length:g} m × {arm.link_mass:g} kg, {record.params['start']} "
        f"start, gravity {record.params['gravity']}, r = {scenario.path.radius:g} m"
    )


def _grid(n: int):
    import matplotlib.pyplot as plt

    cols = 2 if n <= 8 else 3
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(4.2 * cols, 1.9 * rows + 1.4),
        sharex=True,
        squeeze=False,
        layout="constrained",
    )
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    # The lowest shown panel of each column carries the time axis (sharex hid its labels
    # where a hidden panel sits below it).
    bottoms = [axes[(n - 1 - c) // cols, c] for c in range(min(cols, n))]
    for ax in bottoms:
        ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_xlabel("t [s]", fontsize=8)
    return fig, axes


def _panels(path: Path, title: str, panels: list[tuple[str, list[tuple]]], ylabel) -> None:
    """panels: (name, [(t, y, role, label), …]) each, role "under" for the simulated curve
    (wide, translucent) and "over" for the reference drawn dashed on top of it; ylabel: one
    label, or a function of the panel's name."""
    from workbench.plotting import OVER, UNDER, figure_legend, save_figure

    # Small panels: the simulated band a little narrower than on a full-size plot.
    roles = {"under": {"color": "C0", **UNDER, "lw": 1.8}, "over": {"color": "k", **OVER}}
    fig, axes = _grid(len(panels))
    for ax, (name, lines) in zip(axes.flat, panels):
        for t, y, role, label in lines:
            ax.plot(t, y, label=label, **roles[role])
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.set_ylabel(ylabel(name) if callable(ylabel) else ylabel, fontsize=7)
    figure_legend(fig, axes.flat[: len(panels)])
    fig.suptitle(title, fontsize=9)
    save_figure(fig, path, dpi=100)


def plot_run(folder: Path, record, scenario, plan, events) -> None:
    """Every figure of one run, `<id>_*.png` in `folder`."""
    import matplotlib

    matplotlib.use("Agg")

    s = record.series
    n = scenario.arm.links
    phis = [f"phi{k}" for k in range(1, n + 1)]
    label = _label(record, scenario)
    prefix = folder / record.id
    q = np.column_stack([s[f"q_{k}"] for k in ["carriage_x", "carriage_y", "psi1", *phis]])
    joints = _joint_points(q, plan.link_lengths)
    plot_keyframes(prefix, s, scenario, plan, joints, label)
    plot_joint_angles(prefix, s, phis, label)
    plot_joint_velocities(prefix, s, phis, label)
    plot_joint_accelerations(prefix, s, plan, events, phis, label)
    plot_joint_torques(prefix, s, phis, label)
    plot_clearance(prefix, s, scenario, plan, joints, label)


def plot_keyframes(prefix: Path, s: dict, scenario, plan, joints: np.ndarray, label: str) -> None:
    """Keyframes (cf. Fig. 3.6): walls, path, the arm at KEYFRAMES instants — all of them on
    one panel of the whole motion, and each on a panel of its own around the tunnel (where
    the overlaid arms would hide one another). Panel sizes follow the data's extent."""
    import matplotlib.pyplot as plt

    from workbench.plotting import figure_legend, fit_equal_aspect, save_figure, series_styles

    t = s["t"]
    arc = np.linspace(0, plan.path.length, 3000)
    points = plan.path.point(arc)
    moving = t <= scenario.motion.traverse_time
    frames = np.linspace(0, np.nonzero(moving)[0][-1], KEYFRAMES).round().astype(int)
    # Ordered in time by colour; markers and line styles tell neighbouring frames apart.
    styles = series_styles(KEYFRAMES, cmap="plasma")
    walls = np.concatenate([np.asarray(w)[:, :2] for w in plan.walls])
    whole = np.concatenate([walls, points[:, :2], joints[frames].reshape(-1, 2)])
    # The zoom: the walls and a quarter of their size around them (the arm at the mouth).
    low, high = walls.min(axis=0), walls.max(axis=0)
    tunnel = np.array([low - 0.25 * (high - low), high + 0.25 * (high - low)])
    (w0, h0), (w1, h1) = (np.ptp(whole, axis=0), np.ptp(tunnel, axis=0))
    cols = 4
    rows = math.ceil(KEYFRAMES / cols)
    width = 11.0
    # Figure and panels sized to the data: a wide overview (a folded start, the arm lying
    # along the entry) goes above the zooms, a tall one (a straight start) beside them.
    wide = w0 >= h0
    if wide:
        top = (width - 2.2) * h0 / w0
        panel = (width - 0.8) / cols * min(h1 / w1, 1.6)
        fig = plt.figure(figsize=(width, top + rows * panel + 1.6), layout="constrained")
        grid = fig.add_gridspec(1 + rows, cols, height_ratios=[top] + [panel] * rows)
        overview = fig.add_subplot(grid[0, :])
        cells = [grid[1 + k // cols, k % cols] for k in range(KEYFRAMES)]
    else:
        ratio = rows * min(h1 / w1, 1.6) / cols * w0 / h0  # overview width / zoom grid width
        zoom_width = (width - 2.4) / (1 + ratio)
        panel = zoom_width / cols * min(h1 / w1, 1.6)
        fig = plt.figure(figsize=(width, rows * panel + 1.4), layout="constrained")
        grid = fig.add_gridspec(rows, 1 + cols, width_ratios=[ratio * cols] + [1] * cols)
        overview = fig.add_subplot(grid[:, 0])
        cells = [grid[k // cols, 1 + k % cols] for k in range(KEYFRAMES)]
    zooms = []
    for cell in cells:
        share = zooms[0] if zooms else None
        zooms.append(fig.add_subplot(cell, sharex=share, sharey=share))

    for ax in [overview, *zooms]:
        for wall in plan.walls:
            ax.plot(wall[:, 0], wall[:, 1], color="0.35", lw=2.5 if ax is overview else 2.0)
        named = "planned path" if ax is overview else None
        ax.plot(points[:, 0], points[:, 1], color="tab:blue", lw=0.8, ls="--", label=named)
        ax.grid(alpha=0.3)
    for style, i in zip(styles, frames):
        overview.plot(
            joints[i, :, 0], joints[i, :, 1], ms=3, lw=1.4, label=f"t = {t[i]:.2f} s", **style
        )
    for ax, style, i in zip(zooms, styles, frames):
        ax.plot(joints[i, :, 0], joints[i, :, 1], ms=3.5, lw=1.6, **{**style, "ls": "-"})
        ax.set_title(f"t = {t[i]:.2f} s", fontsize=8)
        ax.tick_params(labelsize=7)
    fit_equal_aspect(overview, whole)
    fit_equal_aspect(zooms[0], tunnel, margin=0.0)
    overview.set_xlabel("x [m]")
    overview.set_ylabel("y [m]")
    if wide:
        overview.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    else:
        figure_legend(fig, overview, loc="outside right center", ncols=1, fontsize=7)
    overview.set_title("whole motion", fontsize=9)
    for k, ax in enumerate(zooms):
        ax.label_outer()
        if k % cols == 0:  # beside a tall overview label_outer takes these for inner panels
            ax.yaxis.set_tick_params(labelleft=True)
            ax.set_ylabel("y [m]", fontsize=8)
        if k // cols == rows - 1 or k + cols >= KEYFRAMES:
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("x [m]", fontsize=8)
    fig.suptitle(f"Arm in the tunnel (cf. Fig. 3.6) — {label}", fontsize=9)
    save_figure(fig, f"{prefix}_keyframes.png", dpi=100)


def plot_joint_angles(prefix: Path, s: dict, phis: list[str], label: str) -> None:
    t = s["t"]
    _panels(
        Path(f"{prefix}_joint_angles.png"),
        f"Joint angles (ψ1 ≡ 0)\n{label}",
        [
            (
                k,
                [
                    (t, np.degrees(s[f"q_{k}"]), "under", "simulated"),
                    (t, np.degrees(s[f"q_desired_{k}"]), "over", "reference"),
                ],
            )
            for k in phis
        ],
        "φ [deg]",
    )


def plot_joint_velocities(prefix: Path, s: dict, phis: list[str], label: str) -> None:
    t = s["t"]
    _panels(
        Path(f"{prefix}_joint_velocities.png"),
        f"Joint velocities\n{label}",
        [
            (
                k,
                [
                    (t, s[f"v_{k}"], "under", "simulated"),
                    (t, s[f"v_desired_{k}"], "over", "reference"),
                ],
            )
            for k in phis
        ],
        "φ̇ [rad/s]",
    )


def plot_joint_accelerations(
    prefix: Path, s: dict, plan, events: list[dict], phis: list[str], label: str
) -> None:
    t = s["t"]
    _panels(
        Path(f"{prefix}_joint_accelerations.png"),
        f"Joint accelerations (reference from the exact geometry; {len(events)} jumps)\n{label}",
        [
            (
                k,
                [
                    (t, s[f"a_sim_{k}"], "under", "simulated (Δq̇/Δt)"),
                    (plan.times, plan.a[:, 3 + j], "over", "reference q̈*"),
                ],
            )
            for j, k in enumerate(phis)
        ],
        "φ̈ [rad/s²]",
    )


def plot_joint_torques(prefix: Path, s: dict, phis: list[str], label: str) -> None:
    t = s["t"]
    efforts = ["psi1", *phis, "carriage_x", "carriage_y"]
    _panels(
        Path(f"{prefix}_joint_torques.png"),
        f"Drive torques and carriage forces\n{label}",
        [
            (
                k,
                [
                    (t[1:], s[f"torque_{k}"][1:], "under", "simulated"),
                    (t, s[f"torque_id_{k}"], "over", "inverse dynamics"),
                ],
            )
            for k in efforts
        ],
        lambda name: "F [N]" if name.startswith("carriage") else "τ [N·m]",
    )


def plot_clearance(prefix: Path, s: dict, scenario, plan, joints: np.ndarray, label: str) -> None:
    import matplotlib.pyplot as plt

    from workbench.plotting import save_figure

    t = s["t"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    inflation = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    axes[0].plot(t, s["clearance"] * 1e3, label="link surface ↔ wall (Drake)")
    centre = link_centerline_clearance(joints, plan.walls).min(axis=1)
    axes[0].plot(
        t, (centre - inflation) * 1e3, "--", label=f"centre line − ρ − w/2 ({inflation * 1e3:g} mm)"
    )
    axes[0].axhline(0, color="k", lw=0.8)
    axes[0].set_ylabel("clearance [mm]")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, s["contact_force"], color="tab:red")
    axes[1].set_ylabel("contact force [N]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Clearance and contact — {label}", fontsize=9)
    save_figure(fig, f"{prefix}_clearance.png", dpi=100)


def plot_peak_torques(folder: Path, summary: dict) -> None:
    """peak_torques.png: the peak drive torque per joint of every run, per arm scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.plotting import plain_log_ticks, save_figure

    scales = sorted({r["scale"] for r in summary["runs"].values()})
    fig, axes = plt.subplots(1, len(scales), figsize=(7 * len(scales), 4.5), squeeze=False)
    for ax, scale in zip(axes[0], scales):
        runs = {i: r for i, r in summary["runs"].items() if r["scale"] == scale}
        unit, factor = ("kgf·cm", 100 / KGF) if scale == "lab" else ("kgf·m", 1 / KGF)
        width = 0.8 / len(runs)
        for k, r in enumerate(runs.values()):
            joints = list(r["peak_torque"]["N_m"])
            values = [r["peak_torque"]["N_m"][j] * factor for j in joints]
            ax.bar(
                np.arange(len(joints)) + k * width,
                values,
                width,
                label=f"{r['start']}, gravity {r['parameters']['gravity_direction']}",
            )
        ax.axhline(
            summary["bounds"][scale]["N_m"] * factor,
            color="k",
            ls="--",
            label=f"claim C9: {summary['bounds'][scale]['text']}",
        )
        ax.set_xticks(np.arange(len(joints)) + 0.4 - width / 2)
        ax.set_xticklabels(joints, rotation=90, fontsize=7)
        ax.set_xlabel("joint")
        ax.set_ylabel(f"peak |τ| [{unit}]")
        ax.set_yscale("log")
        plain_log_ticks(ax, x=False)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7)
        first = next(iter(runs.values()))["parameters"]["arm"]
        ax.set_title(
            f"{first['links']} × {first['link_length']:g} m × {first['link_mass']:g} kg", fontsize=9
        )
    fig.suptitle("Peak drive torque per joint, every run (computed-torque drive)", fontsize=10)
    save_figure(fig, folder / "peak_torques.png", dpi=100)
