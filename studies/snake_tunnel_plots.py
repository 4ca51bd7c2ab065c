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
        rows, cols, figsize=(4.2 * cols, 1.9 * rows + 0.8), sharex=True, squeeze=False
    )
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes


def _panels(path: Path, title: str, panels: list[tuple[str, list[tuple]]], ylabel: str) -> None:
    """panels: (name, [(t, y, style, label), …]) each."""
    import matplotlib.pyplot as plt

    fig, axes = _grid(len(panels))
    for ax, (name, lines) in zip(axes.flat, panels):
        for t, y, style, label in lines:
            ax.plot(t, y, style, lw=0.9, label=label)
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.set_ylabel(ylabel, fontsize=7)
    axes.flat[0].legend(fontsize=6)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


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
    """Keyframes (cf. Fig. 3.6): walls, path, the arm at KEYFRAMES instants."""
    import matplotlib.pyplot as plt

    t = s["t"]
    fig, ax = plt.subplots(figsize=(9, 6))
    for wall in plan.walls:
        ax.plot(wall[:, 0], wall[:, 1], color="0.35", lw=2.5)
    arc = np.linspace(0, plan.path.length, 3000)
    points = plan.path.point(arc)
    ax.plot(points[:, 0], points[:, 1], color="tab:blue", lw=0.8, ls="--", label="planned path")
    moving = t <= scenario.motion.traverse_time
    frames = np.linspace(0, np.nonzero(moving)[0][-1], KEYFRAMES).round().astype(int)
    colors = plt.cm.plasma(np.linspace(0, 0.85, KEYFRAMES))
    for c, i in zip(colors, frames):
        ax.plot(
            joints[i, :, 0], joints[i, :, 1], "-o", color=c, ms=3, lw=1.6, label=f"t = {t[i]:.2f} s"
        )
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(f"Arm in the tunnel (cf. Fig. 3.6) — {label}", fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{prefix}_keyframes.png", dpi=100)
    plt.close(fig)


def plot_joint_angles(prefix: Path, s: dict, phis: list[str], label: str) -> None:
    t = s["t"]
    _panels(
        Path(f"{prefix}_joint_angles.png"),
        f"Joint angles (ψ1 ≡ 0) — {label}",
        [
            (
                k,
                [
                    (t, np.degrees(s[f"q_{k}"]), "-", "simulated"),
                    (t, np.degrees(s[f"q_desired_{k}"]), "--", "reference"),
                ],
            )
            for k in phis
        ],
        "deg",
    )


def plot_joint_velocities(prefix: Path, s: dict, phis: list[str], label: str) -> None:
    t = s["t"]
    _panels(
        Path(f"{prefix}_joint_velocities.png"),
        f"Joint velocities — {label}",
        [
            (k, [(t, s[f"v_{k}"], "-", "simulated"), (t, s[f"v_desired_{k}"], "--", "reference")])
            for k in phis
        ],
        "rad/s",
    )


def plot_joint_accelerations(
    prefix: Path, s: dict, plan, events: list[dict], phis: list[str], label: str
) -> None:
    t = s["t"]
    _panels(
        Path(f"{prefix}_joint_accelerations.png"),
        f"Joint accelerations (reference from the exact geometry; {len(events)} jumps) — {label}",
        [
            (
                k,
                [
                    (plan.times, plan.a[:, 3 + j], "-", "reference q̈*"),
                    (t, s[f"a_sim_{k}"], ":", "simulated (Δq̇/Δt)"),
                ],
            )
            for j, k in enumerate(phis)
        ],
        "rad/s²",
    )


def plot_joint_torques(prefix: Path, s: dict, phis: list[str], label: str) -> None:
    t = s["t"]
    efforts = ["psi1", *phis, "carriage_x", "carriage_y"]
    _panels(
        Path(f"{prefix}_joint_torques.png"),
        f"Drive torques [N·m] and carriage forces [N] — {label}",
        [
            (
                k,
                [
                    (t[1:], s[f"torque_{k}"][1:], "-", "simulated"),
                    (t, s[f"torque_id_{k}"], "--", "inverse dynamics"),
                ],
            )
            for k in efforts
        ],
        "N·m | N",
    )


def plot_clearance(prefix: Path, s: dict, scenario, plan, joints: np.ndarray, label: str) -> None:
    import matplotlib.pyplot as plt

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
    fig.tight_layout()
    fig.savefig(f"{prefix}_clearance.png", dpi=100)
    plt.close(fig)


def plot_peak_torques(folder: Path, summary: dict) -> None:
    """peak_torques.png: the peak drive torque per joint of every run, per arm scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
        ax.set_ylabel(f"peak |τ| [{unit}]")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7)
        first = next(iter(runs.values()))["parameters"]["arm"]
        ax.set_title(
            f"{first['links']} × {first['link_length']:g} m × {first['link_mass']:g} kg", fontsize=9
        )
    fig.suptitle("Peak drive torque per joint, every run (computed-torque drive)", fontsize=10)
    fig.tight_layout()
    fig.savefig(folder / "peak_torques.png", dpi=100)
    plt.close(fig)
