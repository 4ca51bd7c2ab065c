"""Figures of study `puma-force-gains` (`workbench.studies.puma_force_gains`):
force_responses.png, settling_vs_kpf.png and zeta_sweep.png."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from workbench.force_metrics import critical_settling_time
from workbench.studies.puma_force_gains import (
    OVERSHOOT_LIMIT,
    RECORD_MAX,
    loop_constants,
    predictions,
)


def plots(folder: Path, records: dict, rows: dict, groups: dict, scenario) -> None:
    """Every figure of the study, in `folder`."""
    import matplotlib

    matplotlib.use("Agg")

    plot_force_responses(folder, records, rows, groups, scenario)
    plot_settling_vs_kpf(folder, rows, groups, scenario)
    plot_zeta_sweep(folder, rows, groups, scenario)


def _kpf_sweep(rows: dict, groups: dict) -> list[str]:
    return sorted(groups["kpf_sweep"], key=lambda i: rows[i]["k_pf"])


def plot_force_responses(folder: Path, records: dict, rows: dict, groups: dict, scenario) -> None:
    """force_responses.png: F_n after the switch, and normalised against (13) at ζ = 1."""
    import matplotlib.pyplot as plt

    from workbench.plotting import figure_legend, save_figure, series_styles

    f_d = scenario.force_control.desired_force
    sweep = _kpf_sweep(rows, groups)
    # Up to nine gains: ordered colours, and line styles to tell neighbouring hues apart.
    styles = series_styles(len(sweep), cmap="viridis", markers=False)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), layout="constrained")
    for style, i in zip(styles, sweep):
        s, r = records[i].series, rows[i]
        label = f"k_pf = {r['k_pf']:g} 1/s²"
        after = s["t"] >= 0
        axes[0].plot(s["t"][after][1:], s["f_normal"][after][1:], label=label, **style)
        w = math.sqrt(r["k_pf"])
        y = (s["f_normal"][after] - r["f_start_N"]) / (f_d - r["f_start_N"])
        axes[1].plot(w * s["t"][after], y, label=label, **style)
    x = np.linspace(0, 15, 600)
    axes[1].plot(x, 1 - (1 + x) * np.exp(-x), "k--", lw=2, label="(13), ζ = 1")
    axes[0].axhline(f_d, color="k", ls=":", label=f"f_d = {f_d:g} N")
    axes[0].set_xscale("log")
    axes[0].set_xlabel("t − t_switch [s] (log)")
    axes[0].set_ylabel("F_n [N]")
    axes[1].set_xlabel("√k_pf · (t − t_switch) [-]")
    axes[1].set_ylabel("(F_n − F_0)/(f_d − F_0) [-]")
    axes[1].set_xlim(0, 15)
    axes[0].set_title("a) normal force after the switch", fontsize=10)
    axes[1].set_title("b) normalised against (13)", fontsize=10)
    k_v, k_p = scenario.contact.damping, scenario.contact.stiffness
    fig.suptitle(
        f"Force step {rows[sweep[0]]['f_start_N']:.2f} → {f_d:g} N, k_vf = 2√k_pf, "
        f"Kelvin–Voigt k_p = {k_p:g} N/m, k_v = {k_v:g} N·s/m, h = "
        f"{scenario.time_step * 1e3:g} ms (cf. Fig. 1.20)",
        fontsize=10,
    )
    for ax in axes:
        ax.grid(alpha=0.3)
    figure_legend(fig, axes, ncols=min(len(sweep) + 2, 6))
    save_figure(fig, folder / "force_responses.png")


def plot_settling_vs_kpf(folder: Path, rows: dict, groups: dict, scenario) -> None:
    """settling_vs_kpf.png: 2 % settling time against k_pf, the PUMA and the models."""
    import matplotlib.pyplot as plt

    from workbench.plotting import plain_log_ticks, save_figure

    sweep = _kpf_sweep(rows, groups)
    fig, ax = plt.subplots(figsize=(8, 5))
    k = np.array([rows[i]["k_pf"] for i in sweep])
    kk = np.geomspace(k.min(), k.max(), 100)
    ax.loglog(kk, [critical_settling_time(v) for v in kk], "k-", label="(13), ζ = 1: 5.83/√k_pf")
    ax.loglog(k, [rows[i]["t_s_zeff"] for i in sweep], "C1--", label="2nd order at ζ_eff")
    ax.loglog(k, [rows[i]["t_s_discrete"] for i in sweep], "C2:", label="1-DOF discrete model")
    ax.loglog(
        k,
        [rows[i]["t_s"] for i in sweep],
        "C0o",
        label=f"PUMA, k_v = {scenario.contact.damping:g} N·s/m",
    )
    bare = sorted(groups["undamped_tissue"], key=lambda i: rows[i]["k_pf"])
    if bare:
        ax.loglog(
            [rows[i]["k_pf"] for i in bare],
            [rows[i]["t_s"] for i in bare],
            "C3s",
            mfc="none",
            label=f"PUMA, k_v = {rows[bare[0]]['tissue_damping']:g}",
        )
        ax.loglog(
            [rows[i]["k_pf"] for i in bare],
            [rows[i]["t_s_zeff"] for i in bare],
            "C3--",
            lw=0.8,
            label=f"2nd order at ζ_eff, k_v = {rows[bare[0]]['tissue_damping']:g}",
        )
    ax.set_xlabel("k_pf [1/s²]")
    ax.set_ylabel("2 % settling time [s]")
    ax.set_title("Settling time of the force step, k_vf = 2√k_pf", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    plain_log_ticks(ax)
    ax.legend(fontsize=8)
    save_figure(fig, folder / "settling_vs_kpf.png")


def plot_zeta_sweep(folder: Path, rows: dict, groups: dict, scenario) -> None:
    """zeta_sweep.png: overshoot and settling time against the nominal ζ, PUMA and models."""
    import matplotlib.pyplot as plt

    from workbench.plotting import MARKERS, figure_legend, plain_log_ticks, save_figure

    f_d = scenario.force_control.desired_force
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), layout="constrained")
    constants = loop_constants(scenario)
    fine = np.linspace(0.05, 3.0, 60)
    for n, (key, ids) in enumerate(groups["zeta_sweeps"].items()):
        ids = sorted(ids, key=lambda i: rows[i]["zeta"])
        c, k_pf, f_start = f"C{n}", float(key), rows[ids[0]]["f_start_N"]
        curves = [
            predictions(k_pf, z * 2 * math.sqrt(k_pf), constants, f_start, f_d, RECORD_MAX)
            for z in fine
        ]
        for ax, metric, scale in ((axes[0], "overshoot", 100.0), (axes[1], "t_s", 1.0)):
            # The gains' points coincide where neither overshoots: a shape each, every
            # other one open and the later ones smaller, so both show.
            ax.plot(
                [rows[i]["zeta"] for i in ids],
                [rows[i][metric] * scale for i in ids],
                MARKERS[n % len(MARKERS)],
                color=c,
                mfc="none" if n % 2 else c,
                ms=max(7 - 2 * n, 3),
                zorder=3,
                label=f"PUMA, k_pf = {key}",
            )
            for form, style, what in (
                ("discrete", "-", "1-DOF discrete model"),
                ("zeff", "--", "2nd order at ζ_eff"),
                ("nominal", ":", "(13) at nominal ζ"),
            ):
                ax.plot(
                    fine,
                    [p[f"{metric}_{form}"] * scale for p in curves],
                    c + style,
                    lw=1,
                    label=f"{what}, k_pf = {key}",
                )
    axes[0].axhline(OVERSHOOT_LIMIT * 100, color="k", lw=0.8, label="2 %")
    axes[0].set_ylabel("overshoot [% of step]")
    axes[0].set_ylim(-1, 40)
    axes[1].set_ylabel("2 % settling time [s]")
    axes[1].set_yscale("log")
    plain_log_ticks(axes[1], x=False)
    axes[0].set_title("a) overshoot", fontsize=10)
    axes[1].set_title("b) settling time", fontsize=10)
    for ax in axes:
        ax.set_xlabel("nominal ζ = k_vf / (2√k_pf) [-]")
        ax.axvline(1.0, color="grey", lw=0.6)
        ax.grid(alpha=0.3)
    figure_legend(fig, axes)  # both panels draw the same series
    fig.suptitle("Damping ratio sweep of the force step", fontsize=10)
    save_figure(fig, folder / "zeta_sweep.png")
