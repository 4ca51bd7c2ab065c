"""Figures of study `puma-tissue` (`workbench.studies.puma_tissue`): force_depth.png (force vs
depth, every curve and its closed form) and modulus_calibration.png (E vs operating depth)."""

from __future__ import annotations

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from workbench.contact.calibration import TOOL_SPHERE_RADIUS  # noqa: E402
from workbench.contact.config import ContactConfig  # noqa: E402
from workbench.plotting import MARKERS, save_figure  # noqa: E402
from workbench.studies.puma_tissue import FINE_TOOL_HINT, SPHERE, Z_PATCH  # noqa: E402


def _mm(x: float) -> str:
    return f"{x * 1e3:g} mm"


_LABELS = {
    "sphere_kelvin_voigt": "Kelvin–Voigt, unbounded",
    "sphere_kelvin_voigt_bone": "Kelvin–Voigt, over bone",
    "sphere_hydroelastic": "hydroelastic, unbounded",
    "sphere_hydroelastic_bone": "hydroelastic, over bone",
    "sphere_hydroelastic_fine_tool": "hydroelastic, unbounded, tool mesh {hint}",
    "zsurface_hydroelastic": "hydroelastic, zSurface at {centre}",
}


def _label(case: str, thickness: float, config: ContactConfig) -> str:
    centre = Z_PATCH.reference_contact()[0]
    text = _LABELS[case].format(
        hint=_mm(FINE_TOOL_HINT), centre=f"({centre[0]:g}, {centre[1]:g}) m"
    )
    if case.endswith("_bone"):
        text += f" (t = {_mm(thickness)}, β = {config.bone_stiffness_factor:g})"
    return text


def plot_forces(path, depths, config, thickness, curves, closed, metrics) -> None:
    """force_depth.png: a) every curve (log scale), b) unbounded tissue, law (9) vs hydroelastic."""
    c, d0 = config.stiffness, config.operating_depth
    mm = depths * 1e3
    fit = metrics["hydroelastic_quadratic_fit"]
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    for k, ax in enumerate(axes):
        for case, force in curves.items():
            if k == 1 and case.endswith("_bone"):
                continue
            i = list(_LABELS).index(case)
            # Closed forms are drawn over some curves: a marker shape per case keeps the
            # points of each visible under the black lines (and apart from one another).
            ax.plot(
                mm,
                force,
                "-",
                marker=MARKERS[i % len(MARKERS)],
                ms=4,
                mfc="none",
                lw=1.2,
                color=f"C{i}",
                label=_label(case, thickness, config),
            )
        ax.plot(mm, closed["linear_law"], "k--", lw=1.2, label=f"law (9): c·Δz, c = {c:g} N/m")
        ax.plot(
            d0 * 1e3, c * d0, "k*", ms=12, label=f"calibration: δ0 = {_mm(d0)}, c·δ0 = {c * d0:g} N"
        )
        ax.set_xlabel("depth Δz [mm]")
        ax.set_ylabel("normal force F_n [N]")
        ax.grid(alpha=0.3)
    axes[0].plot(mm, closed["sphere_exact"], "k:", lw=1.0, label="exact spheres (closed form)")
    axes[0].plot(mm, closed["sphere_bone_exact"], "k:", lw=1.0)
    axes[0].axvline(
        thickness * 1e3, color="0.45", ls="-.", lw=0.8, label=f"bone at t = {_mm(thickness)}"
    )
    axes[0].set_yscale("log")
    axes[0].set_ylim(bottom=0.3 * c * depths[depths > 0].min())  # δ = 0 gives 0 (or 1e-13)
    axes[0].set_title("a) every curve (log scale)", fontsize=10)
    axes[1].plot(
        mm,
        fit["a_N_per_m2"] * depths**2,
        "-",
        color="tab:gray",
        lw=2.5,
        alpha=0.5,
        label=f"fit a·δ², a = {fit['a_N_per_m2']:.3g} N/m²",
    )
    axes[1].plot(
        mm,
        closed["sphere_paraboloid"],
        "k-.",
        lw=1.0,
        label=f"paraboloid π·r_eff·E/R·δ², π·r_eff·E/R = {fit['closed_form_a_N_per_m2']:.3g} N/m²",
    )
    axes[1].set_title("b) unbounded tissue: law (9) vs hydroelastic", fontsize=10)
    for ax in axes:
        ax.legend(fontsize=7)
    E = metrics["cases"]["sphere_hydroelastic"]["modulus_Pa"]
    fig.suptitle(
        f"Tool sphere r = {_mm(TOOL_SPHERE_RADIUS)} into the tissue sphere "
        f"R = {_mm(SPHERE.radius)} (friction off); hydroelastic E = {E / 1e6:.3g} MPa"
    )
    save_figure(fig, path)


def plot_modulus(path, config: ContactConfig, e: dict) -> None:
    """modulus_calibration.png: the calibrated modulus E against the operating depth δ0."""
    d0 = e["operating_depth_m"] * 1e3
    fig, ax = plt.subplots(figsize=(7, 4.8))
    ax.plot(d0, e["modulus_Pa"] / 1e6, "o-", label="calibrate_hydroelastic_modulus (Drake)")
    ax.plot(d0, e["modulus_exact_sphere_Pa"] / 1e6, "k:", label="exact spheres: c·δ0/φ(δ0)")
    ax.plot(d0, e["modulus_paraboloid_Pa"] / 1e6, "k--", label="paraboloid: c·R/(π·r_eff·δ0)")
    ax.axvline(
        config.operating_depth * 1e3,
        color="tab:gray",
        lw=0.8,
        label=f"default δ0 = {_mm(config.operating_depth)}",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(plain)
    ax.set_xlabel("operating depth δ0 [mm]")
    ax.set_ylabel("calibrated modulus E [MPa]")
    ax.set_title(f"Modulus giving c·δ0 at δ0 (c = {config.stiffness:g} N/m); E ∝ 1/δ0", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save_figure(fig, path)
