"""Closed forms and curve metrics of the tissue force–depth study (law 9–10, §1.2.4).

The dissertation's law (9) is linear, N = c·Δz. Drake's hydroelastic contact of a rigid tool
sphere (radius r) in a compliant tissue sphere (radius R, pressure p = g·(R − |x|) with
g = E/R, linear from 0 at the surface) gives instead

    F(δ) = 2π r² g ∫_{u_m}^{1} (R − √(h² + r² − 2hru)) u du,  h = R + r − δ,   (exact)

over the tool's cap inside the tissue (u = cos of the polar angle on the tool, u_m where the
cap leaves the tissue). For δ ≪ r it tends to the paraboloid form F = π·r_eff·g·δ²,
1/r_eff = 1/r + 1/R. The same form with a height field's Hessian gives the zSurface's
F = π·g·δ²/√det(I/r − H) (small slope). Tissue over bone (thickness t) adds the bone's own
curve: Kelvin–Voigt c·δ + β·c·(δ − t)⁺, hydroelastic the bone sphere (R − t, gradient β·g)
at depth δ − t (`workbench.contact.tissue`: the tissue keeps acting below t).
"""

from __future__ import annotations

import numpy as np

from workbench.errors import bad_value


def effective_radius(tool_radius: float, tissue_radius: float) -> float:
    """r_eff = r·R/(r + R) [m] of two convex spheres in contact."""
    return tool_radius * tissue_radius / (tool_radius + tissue_radius)


def paraboloid_force_coefficient(
    tool_radius: float, tissue_radius: float, pressure_gradient: float
) -> float:
    """a [N/m²] of F = a·δ² for a rigid sphere in a linear-pressure sphere: π·r_eff·g."""
    return float(np.pi * effective_radius(tool_radius, tissue_radius) * pressure_gradient)


def sphere_in_sphere_force(
    depth, tool_radius: float, tissue_radius: float, pressure_gradient: float
) -> np.ndarray:
    """Exact normal force [N] of a rigid sphere (r) `depth` [m] into a compliant sphere (R)
    whose pressure is g·(R − |x|), along the line of centres (module docstring); 0 for
    depth ≤ 0. Valid while the tool's centre stays outside the tissue (depth < r)."""
    r, R, g = float(tool_radius), float(tissue_radius), float(pressure_gradient)
    delta = np.asarray(depth, dtype=float)
    if np.any(delta >= r):
        raise bad_value("depth", float(np.max(delta)), f"must be < the tool radius {r} m")
    d = np.clip(delta, 0.0, None)
    h = R + r - d
    a, b = h * h + r * r, 2.0 * h * r
    u_m = (a - R * R) / b

    def primitive(w):  # ∫ u·√(a − b·u) du with w = a − b·u
        return -(2.0 * a / 3.0 * w**1.5 - 0.4 * w**2.5) / b**2

    integral = 0.5 * R * (1.0 - u_m**2) - (primitive((h - r) ** 2) - primitive(R * R))
    return np.where(delta > 0.0, 2.0 * np.pi * r * r * g * integral, 0.0)


def sphere_over_bone_force(
    depth,
    tool_radius: float,
    tissue_radius: float,
    modulus: float,
    thickness: float,
    bone_factor: float,
) -> np.ndarray:
    """Exact hydroelastic force [N] on the sphere with bone: tissue (R, g = E/R) plus bone
    (R − t, gradient β·E/R) at depth δ − t, as `RegisterSoftCollision` builds them."""
    g = modulus / tissue_radius
    delta = np.asarray(depth, dtype=float)
    tissue = sphere_in_sphere_force(delta, tool_radius, tissue_radius, g)
    bone = sphere_in_sphere_force(
        delta - thickness, tool_radius, tissue_radius - thickness, bone_factor * g
    )
    return tissue + bone


def kelvin_voigt_force(depth, stiffness: float, thickness=None, bone_factor: float = 0.0):
    """Static law (9) [N]: c·δ, plus β·c·(δ − t) past the tissue thickness t (bone in
    parallel with the tissue, not in series: both keep acting)."""
    delta = np.clip(np.asarray(depth, dtype=float), 0.0, None)
    force = stiffness * delta
    if thickness is not None:
        force = force + bone_factor * stiffness * np.clip(delta - thickness, 0.0, None)
    return force


def zsurface_hessian(surface, x: float, y: float) -> np.ndarray:
    """2×2 Hessian of the zSurface height [1/m], from d²/du² sin²(a·u) = 2a²·cos(2a·u)."""
    u, v = x - surface.x0, y - surface.y0
    z_xx = 2.0 * 2.0 * 9.0 * np.cos(6.0 * u) / 30.0
    z_yy = 2.0 * 49.0 * np.cos(14.0 * v) / 30.0
    return np.array([[z_xx, 0.0], [0.0, z_yy]])


def height_field_force_coefficient(
    tool_radius: float, hessian: np.ndarray, pressure_gradient: float
) -> float:
    """a [N/m²] of F = a·δ² for a rigid sphere pressed into a height field of Hessian H with
    pressure g·(depth below the surface): π·g/√det(I/r − H) (paraboloid, small slope)."""
    m = np.eye(2) / tool_radius - np.asarray(hessian, dtype=float)
    if np.min(np.linalg.eigvalsh(0.5 * (m + m.T))) <= 0.0:
        raise bad_value(
            "hessian",
            np.asarray(hessian).tolist(),
            f"must curve less than the tool (eigenvalues < 1/r = {1 / tool_radius})",
        )
    return float(np.pi * pressure_gradient / np.sqrt(np.linalg.det(m)))


def fit_quadratic(depth, force) -> dict[str, float]:
    """Least-squares F ≈ a·δ² through the origin over all samples.

    Returns a [N/m²], the RMS residual [N], the residual relative to the RMS force, and the
    largest relative deviation |F − aδ²|/F over samples with F > 0.
    """
    d = np.asarray(depth, dtype=float)
    f = np.asarray(force, dtype=float)
    if d.shape != f.shape or d.size < 1 or not np.any(d != 0.0):
        raise bad_value("depth", d.tolist(), "equal-length samples with some depth ≠ 0")
    a = float(np.sum(f * d**2) / np.sum(d**4))
    residual = f - a * d**2
    rms = float(np.sqrt(np.mean(residual**2)))
    positive = f > 0.0
    return {
        "a_N_per_m2": a,
        "rms_residual_N": rms,
        "rms_residual_relative": rms / float(np.sqrt(np.mean(f**2))),
        "max_relative_deviation": float(np.max(np.abs(residual[positive]) / f[positive]))
        if positive.any()
        else 0.0,
    }


def line_slope(depth, force, low: float, high: float) -> float:
    """Least-squares slope dF/dδ [N/m] over the samples with low ≤ δ ≤ high (≥ 2 needed)."""
    d = np.asarray(depth, dtype=float)
    f = np.asarray(force, dtype=float)
    mask = (d >= low - 1e-12) & (d <= high + 1e-12)
    if mask.sum() < 2:
        raise bad_value("depth window", (low, high), "must hold at least two samples")
    return float(np.polyfit(d[mask], f[mask], 1)[0])


def value_at(depth, force, at: float) -> float:
    """The curve's value at depth `at` [m] (linear interpolation; `at` within the samples)."""
    d = np.asarray(depth, dtype=float)
    if not d.min() - 1e-12 <= at <= d.max() + 1e-12:
        raise bad_value("at", at, f"must lie in the sampled depths [{d.min()}, {d.max()}] m")
    return float(np.interp(at, d, np.asarray(force, dtype=float)))
