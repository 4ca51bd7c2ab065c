"""The valve's orifice: the standard (ISO 6358-type) orifice equation, the valve's effective
area from its catalogue flow rate, and the pre-charge of zero piston force."""

from __future__ import annotations

import math

import numpy as np

from workbench.pneumatic_params import AirParams, PneumaticDriveParams, ProportionalValveParams


def _orifice_constants(k: float) -> tuple[float, float, float]:
    """(C1, C2, r_crit) of the standard orifice equation for heat capacity ratio k.

    C1 = √(k/R·(2/(k+1))^((k+1)/(k−1))) and C2 = √(2k/(R(k−1))) with R taken out (it is
    folded into 1/√(R·T) by the callers); r_crit = (2/(k+1))^(k/(k−1)).
    """
    r_crit = (2.0 / (k + 1.0)) ** (k / (k - 1.0))
    c1 = math.sqrt(k * (2.0 / (k + 1.0)) ** ((k + 1.0) / (k - 1.0)))
    c2 = math.sqrt(2.0 * k / (k - 1.0))
    return c1, c2, r_crit


def orifice_flow_function(ratio, air: AirParams, laminar_ratio: float = 0.999):
    """Ψ(r) of the standard orifice equation ṁ = A·p_up·Ψ(r)/√T, r = p_down/p_up ∈ [0, 1].

    Ψ = C1 for r ≤ r_crit (choked: sonic at the throat, independent of p_down),
    Ψ = C2·r^(1/k)·√(1 − r^((k−1)/k)) for r_crit < r ≤ r_lam (subsonic, isentropic),
    Ψ = Ψ(r_lam)·(1 − r)/(1 − r_lam) for r > r_lam (a linear, "laminar" end),
    with C1 = √(k/R·(2/(k+1))^((k+1)/(k−1))) [√(K)·s/m] and C2 = √(2k/(R(k−1))). The two
    first branches meet continuously at r_crit = (2/(k+1))^(k/(k−1)) = 0.5283 for air
    (that is what r_crit is); the last keeps ∂ṁ/∂p finite at r → 1. Vectorised over `ratio`.
    """
    k, gas_constant = air.heat_capacity_ratio, air.gas_constant
    c1, c2, r_crit = _orifice_constants(k)
    c1, c2 = c1 / math.sqrt(gas_constant), c2 / math.sqrt(gas_constant)
    r = np.clip(np.asarray(ratio, dtype=float), 0.0, 1.0)
    beta = (k - 1.0) / k
    psi_lam = c2 * laminar_ratio ** (1.0 / k) * math.sqrt(1.0 - laminar_ratio**beta)
    r_sub = np.clip(r, r_crit, laminar_ratio)
    subsonic = c2 * r_sub ** (1.0 / k) * np.sqrt(1.0 - r_sub**beta)
    psi = np.where(
        r <= r_crit,
        c1,
        np.where(r <= laminar_ratio, subsonic, psi_lam * (1.0 - r) / (1.0 - laminar_ratio)),
    )
    return psi if psi.ndim else float(psi)


def orifice_mass_flow(p_up, p_down, area, air: AirParams, laminar_ratio: float = 0.999):
    """Mass flow [kg/s] through an orifice of effective area C_f·A [m²], from p_up to p_down.

    The standard (ISO 6358-type, isentropic-nozzle) orifice equation with
    `orifice_flow_function`; pressures absolute [Pa]. If p_down > p_up the air flows back and
    the result is negative (the formula with the roles swapped). Vectorised.
    """
    p_up, p_down = np.asarray(p_up, dtype=float), np.asarray(p_down, dtype=float)
    high, low = np.maximum(p_up, p_down), np.minimum(p_up, p_down)
    psi = orifice_flow_function(low / high, air, laminar_ratio)
    flow = (
        np.sign(p_up - p_down)
        * np.asarray(area, dtype=float)
        * high
        * psi
        / math.sqrt(air.temperature)
    )
    return flow if flow.ndim else float(flow)


def valve_effective_area(valve: ProportionalValveParams, air: AirParams) -> float:
    """The orifice area C_f·A [m²] that passes the valve's standard nominal flow rate qnN at
    the catalogue's test pressures (6 bar gauge in, 1 bar drop): 11.6 mm² for the MPYE-5-1/8-HF.
    """
    p_up = valve.nominal_inlet_pressure_gauge + air.atmospheric_pressure
    mass_flow = valve.nominal_flow_rate * 1e-3 / 60.0 * valve.standard_density
    per_area = orifice_mass_flow(
        p_up, p_up - valve.nominal_pressure_drop, 1.0, air, valve.laminar_pressure_ratio
    )
    return float(mass_flow / per_area)


def balanced_pressures(params: PneumaticDriveParams, rod_side_pressure: float | None = None):
    """(p1, p2) [Pa absolute] at which the piston force is zero at rest:
    p1·A1 = p2·A2 + p_atm·A_rod. p2 defaults to the mean of supply and atmosphere, a usual
    pre-charge (each chamber then has pressure margin to push and to pull)."""
    params.validate()
    air, cylinder = params.air, params.cylinder
    p2 = (
        0.5 * (air.supply_pressure + air.atmospheric_pressure)
        if rod_side_pressure is None
        else float(rod_side_pressure)
    )
    p1 = (
        p2 * cylinder.annulus_area + air.atmospheric_pressure * cylinder.rod_area
    ) / cylinder.cap_area
    return p1, p2


__all__ = [
    "balanced_pressures",
    "orifice_flow_function",
    "orifice_mass_flow",
    "valve_effective_area",
]
