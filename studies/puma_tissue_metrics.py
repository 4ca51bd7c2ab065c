"""The closed forms and metrics of study `puma-tissue` (`workbench.studies.puma_tissue`):
forces at δ₀, slope ratios past the bone, the quadratic fits against their closed forms
(`workbench.tissue_metrics`) and the calibrated modulus E(δ₀)."""

from __future__ import annotations

import numpy as np

from workbench.contact.calibration import TOOL_SPHERE_RADIUS
from workbench.contact.config import ContactConfig
from workbench.studies.puma_tissue import FINE_TOOL_HINT, SPHERE, Z_PATCH
from workbench.tissue_metrics import (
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
    c, d0 = config.stiffness, config.operating_depth
    out: dict = {"linear_law_force_at_operating_depth_N": c * d0, "cases": {}}
    for case, record in records.items():
        if case in curves:
            m = dict(record.metrics)
            m["relative_to_linear_law"] = m["force_at_operating_depth_N"] / (c * d0) - 1.0
            out["cases"][case] = m
    out.update(_kelvin_voigt_errors(depths, curves, closed))
    out["slope_ratio_past_thickness"] = _slope_ratios(depths, config, thickness, curves, closed)
    out["hydroelastic_quadratic_fit"] = _hydroelastic_fit(depths, config, out, curves, closed)
    if "sphere_hydroelastic_fine_tool" in curves:
        out["hydroelastic_fine_tool_fit"] = _fine_tool_fit(depths, config, out, curves)
    out["zsurface_quadratic_fit"] = _zsurface_fit(depths, config, out, curves)
    out["modulus_vs_operating_depth"] = _modulus_metrics(closed, d0)
    return out


def _kelvin_voigt_errors(depths, curves: dict, closed: dict) -> dict:
    """Largest relative errors of the Kelvin–Voigt curves against their closed forms."""
    past = depths > 0.0
    kv, kvb = curves["sphere_kelvin_voigt"], curves["sphere_kelvin_voigt_bone"]
    return {
        "kelvin_voigt_max_relative_error_vs_c_delta": float(
            np.max(np.abs(kv[past] / closed["linear_law"][past] - 1.0))
        ),
        "kelvin_voigt_bone_max_relative_error_vs_closed_form": float(
            np.max(np.abs(kvb[past] / closed["kelvin_voigt_bone_closed_form"][past] - 1.0))
        ),
    }


def _slope_ratios(depths, config, thickness, curves: dict, closed: dict) -> dict:
    """dF/dδ past the bone's depth, with bone over without, of each model and closed form."""
    beta, top = config.bone_stiffness_factor, depths[-1]
    kv, kvb = curves["sphere_kelvin_voigt"], curves["sphere_kelvin_voigt_bone"]

    def slope_ratio(bone, soft):
        return line_slope(depths, bone, thickness, top) / line_slope(depths, soft, thickness, top)

    return {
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


def _hydroelastic_fit(depths, config, out: dict, curves: dict, closed: dict) -> dict:
    """The quadratic fit of the unbounded hydroelastic curve against its closed forms."""
    r, R = TOOL_SPHERE_RADIUS, SPHERE.radius
    d0 = config.operating_depth
    E = out["cases"]["sphere_hydroelastic"]["modulus_Pa"]
    hydro = curves["sphere_hydroelastic"]
    fit = fit_quadratic(depths, hydro)
    a_cf = paraboloid_force_coefficient(r, R, E / R)
    deep = depths >= d0
    return {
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


def _fine_tool_fit(depths, config, out: dict, curves: dict) -> dict:
    """The quadratic fit of the fine-tool-mesh curve against the exact spheres."""
    r, R = TOOL_SPHERE_RADIUS, SPHERE.radius
    deep = depths >= config.operating_depth
    fine = curves["sphere_hydroelastic_fine_tool"]
    E_fine = out["cases"]["sphere_hydroelastic_fine_tool"]["modulus_Pa"]
    exact_fine = sphere_in_sphere_force(depths, r, R, E_fine / R)
    fit_fine = fit_quadratic(depths, fine)
    return {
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


def _zsurface_fit(depths, config, out: dict, curves: dict) -> dict:
    """The quadratic fit of the zSurface curve against the height field's closed form."""
    r = TOOL_SPHERE_RADIUS
    centre = Z_PATCH.reference_contact()[0]
    E_z = out["cases"]["zsurface_hydroelastic"]["modulus_Pa"]
    a_z = height_field_force_coefficient(
        r,
        zsurface_hessian(Z_PATCH, centre[0], centre[1]),
        2.0 * E_z / config.default_slab_thickness,
    )
    fit_z = fit_quadratic(depths, curves["zsurface_hydroelastic"])
    return {
        **fit_z,
        "contact_point_m": centre.tolist(),
        "closed_form_a_N_per_m2": a_z,
        "closed_form": "pi * g / sqrt(det(I/r - H)), g = 2E/slab thickness (small slope)",
        "a_over_closed_form": fit_z["a_N_per_m2"] / a_z,
    }


def _modulus_metrics(closed: dict, d0: float) -> dict:
    """E(δ₀) against its closed forms, E·δ₀'s spread and E at the operating depth."""
    e = closed["modulus"]
    product = e["operating_depth_m"] * e["modulus_Pa"]
    return {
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
