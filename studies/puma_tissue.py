"""Study `puma-tissue`: static normal force vs depth of the massage tool in the tissue.

Digest chapter 1, "Tool and work surfaces" (tissue of unbounded thickness, or over bone) and
"Contact law (9)–(10)" (N = c·Δz). For the r = 30 mm tool sphere pressed along the normal at
the top of the sphere (R = 0.12 m), friction off, with `static_normal_force` (the plant's own
SAP contact results):

* Kelvin–Voigt point contact, unbounded and over bone (thickness t): law (9) itself;
* hydroelastic, unbounded and over bone, modulus calibrated by
  `calibrate_hydroelastic_modulus` to c·δ₀ at the operating depth δ₀: ≈ quadratic;
* hydroelastic with a finer tool mesh (how much of the gap to the closed form is the mesh);
* hydroelastic on the zSurface at its domain centre (0, 0.5) m: a ±0.1 m patch of the same
  height field with the default 10 mm slab spacing. Its forces equal the full domain's (4 mm:
  78.5805 N both; E differs by 0.4 % because Drake scales a mesh's pressure by its largest
  interior distance) at a thirtieth of the cost;
* the calibrated modulus E vs the chosen operating depth δ₀ (E ∝ 1/δ₀ for a quadratic law).

Beside each curve its closed form (`workbench.tissue_metrics`): c·δ (+ β·c·(δ − t)), the exact
sphere-in-sphere integral, its paraboloid limit π·r_eff·E/R·δ². Writes force_depth.csv,
modulus_vs_operating_depth.csv, force_depth.png, modulus_calibration.png, sweep/ (one case
per curve) and summary.json. Backs no numbered claim.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from workbench.claims import ClaimResult  # noqa: E402
from workbench.contact.calibration import (  # noqa: E402
    TOOL_SPHERE_RADIUS,
    calibrate_hydroelastic_modulus,
    contact_parameters,
    static_normal_force,
)
from workbench.contact.config import ContactConfig  # noqa: E402
from workbench.contact.surfaces import SphereSurface, ZSurface  # noqa: E402
from workbench.errors import bad_value  # noqa: E402
from workbench.outputs import atomic_directory, provenance, write_csv, write_json  # noqa: E402
from workbench.studies.study import Study
from workbench.sweeps import CaseList, CaseResult, run_sweep  # noqa: E402
from workbench.tissue_metrics import (  # noqa: E402
    effective_radius,
    fit_quadratic,
    height_field_force_coefficient,
    kelvin_voigt_force,
    line_slope,
    paraboloid_force_coefficient,
    sphere_in_sphere_force,
    sphere_over_bone_force,
    value_at,
    zsurface_hessian,
)

NAME = "puma-tissue"
DESCRIPTION = "1.2.4: tool force vs depth, tissue and tissue over bone, both contact models"

SPHERE = SphereSurface()
_Z = ZSurface()
#: The zSurface around its domain centre (the calibration point), ±0.1 m: same height field.
Z_PATCH = dataclasses.replace(
    _Z,
    x_min=0.5 * (_Z.x_min + _Z.x_max) - 0.1,
    x_max=0.5 * (_Z.x_min + _Z.x_max) + 0.1,
    y_min=0.5 * (_Z.y_min + _Z.y_max) - 0.1,
    y_max=0.5 * (_Z.y_min + _Z.y_max) + 0.1,
)
SURFACES = {"sphere": SPHERE, "zsurface": Z_PATCH}

#: Tissue thickness over bone [m] of the bone cases (the sweep reaches 2.4× past it).
THICKNESS = 0.005
DEPTH_MAX = 0.012
#: Depths as fractions of depth_max: 0.5 mm steps, or (quick) 0, 2, 4, 8, 12 mm — both hold
#: δ₀ = 2 mm and at least two samples past t = 5 mm for the slope there.
DEPTH_FRACTIONS = {False: np.linspace(0.0, 1.0, 25), True: np.array([0.0, 1, 2, 4, 6]) / 6.0}
OPERATING_DEPTHS = {False: np.linspace(0.0005, 0.006, 12), True: np.array([0.001, 0.002, 0.004])}
#: Tool mesh of the mesh-effect reference curve [m] (default 5 mm).
FINE_TOOL_HINT = 0.002

# The contact fields a user may override (model and tissue_thickness are set per case).
_OVERRIDABLE = tuple(
    f.name for f in dataclasses.fields(ContactConfig) if f.name not in ("model", "friction")
)


def _cases(quick: bool, thickness: float) -> list[tuple[str, dict]]:
    """(case id, per-case params), slowest first so two workers finish together."""
    hydro, kv = "hydroelastic", "kelvin_voigt"
    cases = [
        ("sphere_hydroelastic_bone", "force", "sphere", hydro, thickness, None),
        ("sphere_hydroelastic", "force", "sphere", hydro, None, None),
        ("modulus_vs_operating_depth", "modulus", "sphere", hydro, None, None),
        ("sphere_hydroelastic_fine_tool", "force", "sphere", hydro, None, FINE_TOOL_HINT),
        ("zsurface_hydroelastic", "force", "zsurface", hydro, None, None),
        ("sphere_kelvin_voigt_bone", "force", "sphere", kv, thickness, None),
        ("sphere_kelvin_voigt", "force", "sphere", kv, None, None),
    ]
    if quick:  # the fine-tool curve only explains a gap; the full run shows it
        cases = [c for c in cases if c[0] != "sphere_hydroelastic_fine_tool"]
    return [
        (
            case,
            {
                "kind": kind,
                "surface": surface,
                "contact.model": model,
                "contact.tissue_thickness": t,
                "tool_hint": hint,
            },
        )
        for case, kind, surface, model, t, hint in cases
    ]


def curve_case(params: dict) -> CaseResult:
    """One curve (sweep case function): forces over `depths`, or E over operating depths."""
    fields = {k.removeprefix("contact."): v for k, v in params.items() if k.startswith("contact.")}
    config = ContactConfig(**fields)
    if params["tool_hint"] is not None:
        config = dataclasses.replace(config, tool_resolution_hint=params["tool_hint"])
    config.validate()
    surface = SURFACES[params["surface"]]
    depths = np.asarray(params["depths"], dtype=float)
    if params["kind"] == "modulus":
        operating = np.asarray(params["operating_depths"], dtype=float)
        moduli = [
            calibrate_hydroelastic_modulus(
                surface, TOOL_SPHERE_RADIUS, d0, config.stiffness, config
            )
            for d0 in operating
        ]
        return CaseResult(
            {"points": len(operating)}, {"operating_depth_m": operating, "modulus_Pa": moduli}
        )
    forces = np.array([static_normal_force(surface, config, d) for d in depths])
    d0 = config.operating_depth
    hit = np.flatnonzero(np.isclose(depths, d0, rtol=0.0, atol=1e-12))
    at_d0 = forces[hit[0]] if hit.size else static_normal_force(surface, config, d0)
    parameters = contact_parameters(surface, config)
    return CaseResult(
        {
            "modulus_Pa": parameters.modulus,
            "relaxation_time_s": float(parameters.relaxation_time),
            "force_at_operating_depth_N": float(at_d0),
        },
        {"depth_m": depths, "force_N": forces},
    )


def _base_config(overrides: dict | None) -> tuple[ContactConfig, float, float]:
    """The base ContactConfig, bone thickness and sweep depth from `contact.<field>` and
    `depth_max` overrides."""
    fields, thickness, depth_max = {}, THICKNESS, DEPTH_MAX
    for key, value in (overrides or {}).items():
        name = key.removeprefix("contact.")
        if key == "depth_max":
            depth_max = value
        elif key == "contact.tissue_thickness":
            thickness = value
        elif key.startswith("contact.") and name in _OVERRIDABLE:
            fields[name] = value
        else:
            allowed = ", ".join(
                ["depth_max", "contact.tissue_thickness"]
                + [f"contact.{n}" for n in _OVERRIDABLE if n != "tissue_thickness"]
            )
            raise bad_value("override", key, f"one of {allowed}")
    config = ContactConfig(**fields)
    config.validate()
    if not isinstance(depth_max, (int, float)) or not 0.0 < depth_max < TOOL_SPHERE_RADIUS:
        raise bad_value("depth_max", depth_max, f"a depth in (0, {TOOL_SPHERE_RADIUS}) m")
    if not isinstance(thickness, (int, float)) or not 0.0 < thickness < depth_max:
        raise bad_value(
            "contact.tissue_thickness",
            thickness,
            f"a thickness in (0, depth_max = {depth_max}) m, so bone is reached",
        )
    return config, float(thickness), float(depth_max)


def run(
    out_dir: Path,
    *,
    quick: bool = False,
    overrides: dict | None = None,
    progress=None,
    executor: str | None = None,
    workers: int | None = None,
    dask: str | None = None,
) -> dict:
    """Runs every curve and writes the study folder `out_dir` whole (or not at all)."""
    config, thickness, depth_max = _base_config(overrides)
    depths = depth_max * DEPTH_FRACTIONS[quick]
    operating = OPERATING_DEPTHS[quick]
    cases = _cases(quick, thickness)
    fixed = {
        f"contact.{f.name}": getattr(config, f.name)
        for f in dataclasses.fields(config)
        if f.name not in ("model", "tissue_thickness")
    }
    fixed.update(depths=depths.tolist(), operating_depths=operating.tolist())
    with atomic_directory(out_dir) as tmp:
        sweep = run_sweep(
            curve_case,
            CaseList([p for _, p in cases], ids=[c for c, _ in cases]),
            tmp / "sweep",
            executor=executor,
            workers=workers,
            dask=dask,
            fixed=fixed,
            progress=progress,
            label=NAME,
        )
        failed = [r for r in sweep if not r.ok]
        if failed:
            raise RuntimeError(f"{NAME}: case {failed[0].id} failed: {failed[0].error}")
        records = {r.id: r for r in sweep}
        curves = {
            c: records[c].series["force_N"]
            for c, _ in cases
            if c in records and "force_N" in records[c].series
        }
        modulus = records["modulus_vs_operating_depth"].series
        closed = closed_forms(depths, config, thickness, records, modulus)
        metrics = tissue_metrics(depths, config, thickness, records, curves, closed, modulus)
        write_csv(
            tmp / "force_depth.csv",
            {
                "depth_m": depths,
                **{f"F_{c}_N": f for c, f in curves.items()},
                **{f"{k}_N": v for k, v in closed.items() if k != "modulus"},
            },
        )
        write_csv(tmp / "modulus_vs_operating_depth.csv", closed["modulus"])
        _plot_forces(tmp / "force_depth.png", depths, config, thickness, curves, closed, metrics)
        _plot_modulus(tmp / "modulus_calibration.png", config, closed["modulus"])
        summary = {
            "study": NAME,
            "quick": quick,
            "parameters": {
                "contact": dataclasses.asdict(config),
                "tissue_thickness_of_bone_cases_m": thickness,
                "tool_radius_m": TOOL_SPHERE_RADIUS,
                "sphere": dataclasses.asdict(SPHERE),
                "zsurface_patch": dataclasses.asdict(Z_PATCH),
                "fine_tool_resolution_hint_m": FINE_TOOL_HINT,
                "depths_m": depths.tolist(),
                "operating_depths_m": operating.tolist(),
                "friction": "0 (static_normal_force default: the normal law alone)",
                "cases": {c: p for c, p in cases},
            },
            "metrics": metrics,
            "files": [
                "force_depth.csv",
                "modulus_vs_operating_depth.csv",
                "force_depth.png",
                "modulus_calibration.png",
                "sweep/cases.csv",
            ],
            "provenance": provenance(),
        }
        write_json(tmp / "summary.json", summary)
    return summary


def closed_forms(depths, config: ContactConfig, thickness: float, records, modulus) -> dict:
    """The closed-form curves beside the measured ones (see `workbench.tissue_metrics`)."""
    r, R = TOOL_SPHERE_RADIUS, SPHERE.radius
    c, beta = config.stiffness, config.bone_stiffness_factor
    E = records["sphere_hydroelastic"].metrics["modulus_Pa"]
    E_bone = records["sphere_hydroelastic_bone"].metrics["modulus_Pa"]
    d0 = np.asarray(modulus["operating_depth_m"])
    return {
        "linear_law": kelvin_voigt_force(depths, c),
        "kelvin_voigt_bone_closed_form": kelvin_voigt_force(depths, c, thickness, beta),
        "sphere_exact": sphere_in_sphere_force(depths, r, R, E / R),
        "sphere_bone_exact": sphere_over_bone_force(depths, r, R, E_bone, thickness, beta),
        "sphere_paraboloid": paraboloid_force_coefficient(r, R, E / R) * depths**2,
        "modulus": {
            "operating_depth_m": d0,
            "modulus_Pa": np.asarray(modulus["modulus_Pa"]),
            "modulus_paraboloid_Pa": c * d0 / (paraboloid_force_coefficient(r, R, 1.0 / R) * d0**2),
            "modulus_exact_sphere_Pa": c * d0 / sphere_in_sphere_force(d0, r, R, 1.0 / R),
        },
    }


def tissue_metrics(depths, config, thickness, records, curves, closed, modulus) -> dict:
    """Forces at δ₀, slope ratios past the bone, the quadratic fits and E(δ₀)."""
    r, R = TOOL_SPHERE_RADIUS, SPHERE.radius
    c, beta = config.stiffness, config.bone_stiffness_factor
    d0, top = config.operating_depth, depths[-1]
    past = depths > 0.0
    out: dict = {"linear_law_force_at_operating_depth_N": c * d0, "cases": {}}
    for case, record in records.items():
        if case in curves:
            m = dict(record.metrics)
            m["relative_to_linear_law"] = m["force_at_operating_depth_N"] / (c * d0) - 1.0
            out["cases"][case] = m
    kv, kvb = curves["sphere_kelvin_voigt"], curves["sphere_kelvin_voigt_bone"]
    out["kelvin_voigt_max_relative_error_vs_c_delta"] = float(
        np.max(np.abs(kv[past] / closed["linear_law"][past] - 1.0))
    )
    out["kelvin_voigt_bone_max_relative_error_vs_closed_form"] = float(
        np.max(np.abs(kvb[past] / closed["kelvin_voigt_bone_closed_form"][past] - 1.0))
    )

    def slope_ratio(bone, soft):
        return line_slope(depths, bone, thickness, top) / line_slope(depths, soft, thickness, top)

    out["slope_ratio_past_thickness"] = {
        "window_m": [thickness, float(top)],
        "definition": "least-squares dF/dδ over the window, with bone / without",
        "kelvin_voigt": slope_ratio(kvb, kv),
        "kelvin_voigt_expected": 1.0 + beta,
        "hydroelastic": slope_ratio(
            curves["sphere_hydroelastic_bone"], curves["sphere_hydroelastic"]
        ),
        "hydroelastic_expected_exact_spheres": slope_ratio(
            closed["sphere_bone_exact"], closed["sphere_exact"]
        ),
    }
    E = out["cases"]["sphere_hydroelastic"]["modulus_Pa"]
    hydro = curves["sphere_hydroelastic"]
    fit = fit_quadratic(depths, hydro)
    a_cf = paraboloid_force_coefficient(r, R, E / R)
    deep = depths >= d0
    out["hydroelastic_quadratic_fit"] = {
        **fit,
        "r_eff_m": effective_radius(r, R),
        "closed_form_a_N_per_m2": a_cf,
        "closed_form": "pi * r_eff * E / R",
        "a_over_closed_form": fit["a_N_per_m2"] / a_cf,
        "a_of_exact_spheres_N_per_m2": fit_quadratic(depths, closed["sphere_exact"])["a_N_per_m2"],
        "max_relative_deviation_from_exact_spheres_at_or_past_operating_depth": float(
            np.max(np.abs(hydro[deep] / closed["sphere_exact"][deep] - 1.0))
        ),
        "bone_max_relative_deviation_from_exact_spheres_at_or_past_operating_depth": float(
            np.max(
                np.abs(
                    curves["sphere_hydroelastic_bone"][deep] / closed["sphere_bone_exact"][deep]
                    - 1.0
                )
            )
        ),
    }
    if "sphere_hydroelastic_fine_tool" in curves:
        fine = curves["sphere_hydroelastic_fine_tool"]
        E_fine = out["cases"]["sphere_hydroelastic_fine_tool"]["modulus_Pa"]
        exact_fine = sphere_in_sphere_force(depths, r, R, E_fine / R)
        fit_fine = fit_quadratic(depths, fine)
        out["hydroelastic_fine_tool_fit"] = {
            **fit_fine,
            "tool_resolution_hint_m": FINE_TOOL_HINT,
            "modulus_Pa": E_fine,
            "a_over_closed_form": fit_fine["a_N_per_m2"]
            / paraboloid_force_coefficient(r, R, E_fine / R),
            "a_of_exact_spheres_N_per_m2": fit_quadratic(depths, exact_fine)["a_N_per_m2"],
            "max_relative_deviation_from_exact_spheres_at_or_past_operating_depth": float(
                np.max(np.abs(fine[deep] / exact_fine[deep] - 1.0))
            ),
        }
    centre = Z_PATCH.reference_contact()[0]
    E_z = out["cases"]["zsurface_hydroelastic"]["modulus_Pa"]
    a_z = height_field_force_coefficient(
        r,
        zsurface_hessian(Z_PATCH, centre[0], centre[1]),
        2.0 * E_z / config.default_slab_thickness,
    )
    fit_z = fit_quadratic(depths, curves["zsurface_hydroelastic"])
    out["zsurface_quadratic_fit"] = {
        **fit_z,
        "contact_point_m": centre.tolist(),
        "closed_form_a_N_per_m2": a_z,
        "closed_form": "pi * g / sqrt(det(I/r - H)), g = 2E/slab thickness (small slope)",
        "a_over_closed_form": fit_z["a_N_per_m2"] / a_z,
    }
    e = closed["modulus"]
    product = e["operating_depth_m"] * e["modulus_Pa"]
    out["modulus_vs_operating_depth"] = {
        "operating_depth_m": e["operating_depth_m"].tolist(),
        "modulus_Pa": e["modulus_Pa"].tolist(),
        "modulus_paraboloid_Pa": e["modulus_paraboloid_Pa"].tolist(),
        "modulus_exact_sphere_Pa": e["modulus_exact_sphere_Pa"].tolist(),
        "E_times_depth_N_per_m": product.tolist(),
        "E_times_depth_spread": float(product.max() / product.min() - 1.0),
        "modulus_at_operating_depth_Pa": value_at(e["operating_depth_m"], e["modulus_Pa"], d0)
        if e["operating_depth_m"].min() <= d0 <= e["operating_depth_m"].max()
        else None,
    }
    return out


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


def _plot_forces(path, depths, config, thickness, curves, closed, metrics) -> None:
    c, d0 = config.stiffness, config.operating_depth
    mm = depths * 1e3
    fit = metrics["hydroelastic_quadratic_fit"]
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    for k, ax in enumerate(axes):
        for case, force in curves.items():
            if k == 1 and case.endswith("_bone"):
                continue
            ax.plot(
                mm,
                force,
                "o-",
                ms=3,
                lw=1.2,
                color=f"C{list(_LABELS).index(case)}",
                label=_label(case, thickness, config),
            )
        ax.plot(mm, closed["linear_law"], "k--", lw=1.2, label=f"law (9): c·Δz, c = {c:g} N/m")
        ax.plot(
            d0 * 1e3, c * d0, "k*", ms=12, label=f"calibration: δ0 = {_mm(d0)}, c·δ0 = {c * d0:g} N"
        )
        ax.set_xlabel("depth Δz [mm]")
        ax.set_ylabel("normal force [N]")
        ax.grid(alpha=0.3)
    axes[0].plot(mm, closed["sphere_exact"], "k:", lw=1.0, label="exact spheres (closed form)")
    axes[0].plot(mm, closed["sphere_bone_exact"], "k:", lw=1.0)
    axes[0].axvline(
        thickness * 1e3, color="tab:brown", lw=0.8, label=f"bone at t = {_mm(thickness)}"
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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_modulus(path, config: ContactConfig, e: dict) -> None:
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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def claims(summary: dict) -> list[ClaimResult]:
    """None: this study illustrates law (9) and its hydroelastic calibration."""
    return []


STUDY = Study(
    name=NAME,
    description=DESCRIPTION,
    chapter=1,
    scenarios=(),
    run=run,
    claims=claims,
)
