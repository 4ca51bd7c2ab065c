"""Metrics of a cooperative carry (dissertation 2.3, Fig. 2.12–2.14; claim C5).

Plain numpy on logged arrays, so the formulas can be held to closed forms without a Diagram:
pose tracking errors, signed force peaks (the value of largest magnitude, with its sign and
time), forces re-expressed in another frame (the body frame G, a robot's base frame B_i),
ranges against limits, and air use in normal litres.

The two loads the grasps can carry at the start of Appendix 1's move, for the C5 discussion:
the box's inertia m·a(0) (a(0) = 2·0.0444 = 0.0888 m/s² along Ox and Oy) and, with the box
lying on the table, its sliding friction μ·m·g.
"""

from __future__ import annotations

import numpy as np

from workbench.errors import bad_value

NORMAL_PRESSURE = 101_325.0
"""[Pa] "Normal" conditions of normal litres (DIN 1343): 1.01325 bar …"""
NORMAL_TEMPERATURE = 273.15
"""[K] … and 0 °C."""
AIR_GAS_CONSTANT = 287.05
"""[J/(kg·K)] Dry air (as workbench.pneumatic_params.AirParams)."""


def normal_density(gas_constant: float = AIR_GAS_CONSTANT) -> float:
    """ρ_N = p_N/(R·T_N) [kg/m³]: 1.2923 for dry air."""
    return NORMAL_PRESSURE / (gas_constant * NORMAL_TEMPERATURE)


def normal_litres(mass, gas_constant: float = AIR_GAS_CONSTANT):
    """Air mass [kg] as normal litres (Nl, 0 °C and 1.01325 bar): 1000·m/ρ_N."""
    return 1000.0 * np.asarray(mass, dtype=float) / normal_density(gas_constant)


def inertial_force(mass: float, acceleration) -> np.ndarray:
    """m·a [N]: what the grasps together must apply to accelerate a free body."""
    return mass * np.asarray(acceleration, dtype=float)


def sliding_friction(mass: float, friction: float, gravity: float = 9.81) -> float:
    """μ·m·g [N]: the table's friction on a box sliding under its own weight alone."""
    return friction * mass * gravity


def pose_tracking_error(pose, planned) -> dict[str, float]:
    """Errors of a planar pose (T, 4) = (x, y, z [m], yaw [rad]) against its plan.

    Returns the largest horizontal position error |(Δx, Δy)| and its RMS [m], the largest
    |Δz| [m], the largest |Δyaw| (wrapped into (−π, π]) [rad], and the final errors.
    """
    pose, planned = np.asarray(pose, dtype=float), np.asarray(planned, dtype=float)
    if pose.ndim != 2 or pose.shape[1] != 4 or pose.shape != planned.shape:
        raise bad_value("pose", pose.shape, "two (T, 4) arrays (x, y, z, yaw), equal shapes")
    e = pose - planned
    e[:, 3] = np.angle(np.exp(1j * e[:, 3]))
    horizontal = np.hypot(e[:, 0], e[:, 1])
    return {
        "max_position_error_m": float(horizontal.max()),
        "rms_position_error_m": float(np.sqrt(np.mean(horizontal**2))),
        "max_height_error_m": float(np.abs(e[:, 2]).max()),
        "max_yaw_error_rad": float(np.abs(e[:, 3]).max()),
        "final_position_error_m": float(horizontal[-1]),
        "final_yaw_error_rad": float(e[-1, 3]),
    }


def signed_peak(t, y, window: tuple[float, float] | None = None) -> dict[str, float]:
    """The sample of largest |y| within `window` (inclusive; None = all), with its sign and
    time: {"value": y_k, "time": t_k}."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size == 0:
        raise bad_value("y", y.shape, f"a non-empty series of the shape of t {t.shape}")
    mask = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
    if not mask.any():
        raise bad_value("window", window, f"must hold a sample of t ∈ [{t[0]:g}, {t[-1]:g}] s")
    k = np.flatnonzero(mask)[int(np.argmax(np.abs(y[mask])))]
    return {"value": float(y[k]), "time": float(t[k])}


def forces_in_frame(f_S, R_SF) -> np.ndarray:
    """Force vectors expressed in frame F: f_F = R_SFᵀ·f_S, for f_S (..., 3) and R_SF a
    3×3 rotation (F's axes in S) or one per sample (..., 3, 3)."""
    f_S, R_SF = np.asarray(f_S, dtype=float), np.asarray(R_SF, dtype=float)
    if f_S.shape[-1:] != (3,) or R_SF.shape[-2:] != (3, 3):
        raise bad_value(
            "f_S, R_SF", (f_S.shape, R_SF.shape), "(..., 3) forces, (..., 3, 3) rotations"
        )
    return np.einsum("...ji,...j->...i", R_SF, f_S)


def yaw_rotation(yaw) -> np.ndarray:
    """Rz(yaw) (..., 3, 3)."""
    yaw = np.asarray(yaw, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    z, o = np.zeros_like(yaw), np.ones_like(yaw)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


def range_against_limits(x, lo: float, hi: float) -> dict[str, float | bool]:
    """min, max of a signal and its margins to [lo, hi] (negative margin = beyond a limit)."""
    x = np.asarray(x, dtype=float)
    low, high = float(x.min()), float(x.max())
    return {
        "min": low,
        "max": high,
        "limit_low": float(lo),
        "limit_high": float(hi),
        "margin_low": low - lo,
        "margin_high": hi - high,
        "within": bool(low >= lo and high <= hi),
    }


def mirror_asymmetry(a, b) -> float:
    """How far two force curves are from mirror images of opposite sign: max|a + b| over
    max(|a|, |b|) (0 = exactly b = −a)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(np.abs(a).max(), np.abs(b).max())
    return float(np.abs(a + b).max() / scale) if scale > 0 else 0.0


__all__ = [
    "forces_in_frame",
    "inertial_force",
    "mirror_asymmetry",
    "normal_density",
    "normal_litres",
    "pose_tracking_error",
    "range_against_limits",
    "signed_peak",
    "sliding_friction",
    "yaw_rotation",
]
