"""Tests of study `puma-tissue` and its closed forms (law 9, docs/dissertation.md, "Tool and work surfaces")."""

import csv
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import quad

from workbench.contact.surfaces import ZSurface
from workbench.errors import WorkbenchInputError
from workbench.studies import puma_tissue
from workbench.tissue_metrics import (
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

r, R = 0.03, 0.12  # tool and tissue sphere radii [m]
C = 10000.0  # c of law (9) [N/m]


# --- closed forms ------------------------------------------------------------------------


def _cap_integral(depth, tool_radius, tissue_radius, g):
    """The force as a direct quadrature over the tool's polar angle θ (independent form)."""
    h = tissue_radius + tool_radius - depth

    def integrand(theta):
        distance = np.hypot(h - tool_radius * np.cos(theta), tool_radius * np.sin(theta))
        return max(tissue_radius - distance, 0.0) * np.cos(theta) * np.sin(theta)

    u_m = (h * h + tool_radius**2 - tissue_radius**2) / (2.0 * h * tool_radius)
    value, _ = quad(integrand, 0.0, np.arccos(u_m), epsabs=0.0, epsrel=1e-12)
    return 2.0 * np.pi * tool_radius**2 * g * value


@pytest.mark.parametrize("depth", [1e-4, 0.002, 0.008, 0.02])
def test_sphere_in_sphere_force_matches_direct_quadrature(depth):
    assert_allclose(
        sphere_in_sphere_force(depth, r, R, 5e7), _cap_integral(depth, r, R, 5e7), rtol=1e-9
    )


def test_sphere_in_sphere_force_tends_to_the_paraboloid_and_falls_below_it():
    a = paraboloid_force_coefficient(r, R, 1.0 / R)
    assert_allclose(a, np.pi * 0.024 / R)
    ratio = sphere_in_sphere_force([1e-4, 0.002, 0.012], r, R, 1.0 / R) / (
        a * np.array([1e-4, 0.002, 0.012]) ** 2
    )
    assert_allclose(ratio[0], 1.0, rtol=1e-3)
    assert ratio[0] > ratio[1] > ratio[2] > 0.85  # the cap grows wide: 0.984 at 2 mm, 0.904 at 12
    assert sphere_in_sphere_force(0.0, r, R, 1.0) == 0.0
    assert sphere_in_sphere_force(-0.001, r, R, 1.0) == 0.0
    with pytest.raises(WorkbenchInputError, match="depth"):
        sphere_in_sphere_force(0.031, r, R, 1.0)


def test_bone_curves_add_the_bone_past_the_thickness():
    d = np.array([0.0, 0.003, 0.005, 0.009])
    assert_allclose(kelvin_voigt_force(d, C), C * d)
    assert_allclose(kelvin_voigt_force(d, C, 0.005, 100.0), C * d + [0, 0, 0, 100 * C * 0.004])
    E, t = 8e6, 0.005
    with_bone = sphere_over_bone_force(d, r, R, E, t, 100.0)
    assert_allclose(with_bone[:3], sphere_in_sphere_force(d[:3], r, R, E / R))
    assert_allclose(
        with_bone[3] - sphere_in_sphere_force(0.009, r, R, E / R),
        _cap_integral(0.004, r, R - t, 100.0 * E / R),
        rtol=1e-9,
    )


def test_height_field_coefficient_reduces_to_the_sphere_and_hessian_to_differences():
    # A convex sphere of radius R is the height field with H = −I/R at its top.
    assert_allclose(
        height_field_force_coefficient(r, -np.eye(2) / R, 3.0),
        paraboloid_force_coefficient(r, R, 3.0),
    )
    surface, (x, y), h = ZSurface(), (0.1, 0.45), 1e-6
    numeric = np.column_stack(
        [
            (surface.gradient(x + h, y) - surface.gradient(x - h, y)) / (2 * h),
            (surface.gradient(x, y + h) - surface.gradient(x, y - h)) / (2 * h),
        ]
    )
    assert_allclose(zsurface_hessian(surface, x, y), numeric, atol=1e-6)
    with pytest.raises(WorkbenchInputError, match="hessian"):
        height_field_force_coefficient(r, np.eye(2) * 40.0, 1.0)


def test_fits_and_slopes():
    d = np.linspace(0.0, 0.01, 11)
    fit = fit_quadratic(d, 3e6 * d**2)
    assert_allclose(fit["a_N_per_m2"], 3e6)
    assert fit["rms_residual_N"] < 1e-9 and fit["max_relative_deviation"] < 1e-12
    assert_allclose(line_slope(d, 5.0 + 7.0 * d, 0.004, 0.01), 7.0)
    assert_allclose(value_at(d, 2.0 * d, 0.0025), 0.005)
    with pytest.raises(WorkbenchInputError, match="depth window"):
        line_slope(d, d, 0.0041, 0.0049)
    with pytest.raises(WorkbenchInputError, match="at"):
        value_at(d, d, 0.02)


# --- the study ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("studies") / puma_tissue.NAME
    summary = puma_tissue.run(out, quick=True, executor="serial")
    return out, summary


@pytest.mark.slow
def test_quick_run_writes_its_files(quick):
    out, summary = quick
    for name in (
        "force_depth.csv",
        "modulus_vs_operating_depth.csv",
        "force_depth.png",
        "modulus_calibration.png",
        "summary.json",
        "sweep/cases.csv",
    ):
        assert (out / name).stat().st_size > 0, name
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["study"] == puma_tissue.NAME and on_disk["provenance"]["drake"]
    assert on_disk["parameters"]["contact"]["stiffness"] == C
    with open(out / "force_depth.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(on_disk["parameters"]["depths_m"])
    assert {
        "F_sphere_kelvin_voigt_N",
        "F_sphere_hydroelastic_bone_N",
        "F_zsurface_hydroelastic_N",
        "linear_law_N",
        "sphere_exact_N",
    } <= set(rows[0])
    assert puma_tissue.claims(summary) == []


@pytest.mark.slow
def test_every_curve_passes_through_c_delta0_at_the_operating_depth(quick):
    _, summary = quick
    cases = summary["metrics"]["cases"]
    assert len(cases) == 5
    for case, m in cases.items():
        assert_allclose(m["force_at_operating_depth_N"], C * 0.002, rtol=0.005, err_msg=case)


@pytest.mark.slow
def test_kelvin_voigt_is_law_9_and_bone_adds_in_parallel(quick):
    m = quick[1]["metrics"]
    assert m["kelvin_voigt_max_relative_error_vs_c_delta"] < 0.005
    assert m["kelvin_voigt_bone_max_relative_error_vs_closed_form"] < 0.005
    slopes = m["slope_ratio_past_thickness"]
    # Tissue keeps acting under the bone: c + β·c, not the series c·β·c/(c + β·c) ≈ c.
    assert_allclose(slopes["kelvin_voigt"], 1.0 + 100.0, rtol=0.005)


@pytest.mark.slow
def test_hydroelastic_bone_slope_follows_the_exact_spheres(quick):
    slopes = quick[1]["metrics"]["slope_ratio_past_thickness"]
    assert slopes["hydroelastic"] > 10.0
    assert_allclose(
        slopes["hydroelastic"], slopes["hydroelastic_expected_exact_spheres"], rtol=0.03
    )


@pytest.mark.slow
def test_hydroelastic_quadratic_fit_against_the_closed_forms(quick):
    fit = quick[1]["metrics"]["hydroelastic_quadratic_fit"]
    # Drake's curve against the exact sphere-in-sphere integral, fitted alike (1.4 % measured:
    # the inscribed 5 mm tool mesh).
    assert_allclose(fit["a_N_per_m2"], fit["a_of_exact_spheres_N_per_m2"], rtol=0.03)
    # The paraboloid π·r_eff·E/R holds for δ ≪ r only; to 12 mm the true cap falls 10 % below.
    assert 0.85 < fit["a_over_closed_form"] < 0.95
    assert fit["rms_residual_relative"] < 0.05


@pytest.mark.slow
def test_calibrated_modulus_scales_as_one_over_operating_depth(quick):
    e = quick[1]["metrics"]["modulus_vs_operating_depth"]
    d0, E = np.array(e["operating_depth_m"]), np.array(e["modulus_Pa"])
    assert_allclose(np.polyfit(np.log(d0), np.log(E), 1)[0], -1.0, atol=0.1)
    # The inscribed tool mesh only removes penetration, so E exceeds the exact spheres' and
    # the excess shrinks as the patch grows.
    excess = E / np.array(e["modulus_exact_sphere_Pa"]) - 1.0
    assert np.all(excess > 0.0) and np.all(np.diff(excess) < 0.0)
    assert_allclose(
        e["modulus_at_operating_depth_Pa"],
        quick[1]["metrics"]["cases"]["sphere_hydroelastic"]["modulus_Pa"],
        rtol=1e-9,
    )


def test_bad_overrides_name_the_key(tmp_path):
    with pytest.raises(WorkbenchInputError, match="contact.model"):
        puma_tissue.run(tmp_path / "x", quick=True, overrides={"contact.model": "kelvin_voigt"})
    with pytest.raises(WorkbenchInputError, match="contact.tissue_thickness"):
        puma_tissue.run(tmp_path / "x", quick=True, overrides={"contact.tissue_thickness": 0.02})
    assert not (tmp_path / "x").exists()
