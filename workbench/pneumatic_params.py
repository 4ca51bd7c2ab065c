"""Parameters of chapter 2's pneumatic drive: cylinder, proportional valve, air, stroke gains.

The dissertation does not model ManGo's drive (it names only the 150 mm stroke, 2.1, and says
the cylinders are "fast and strong but hard to control precisely"); the workbench does, with a
real catalogue cylinder and valve. Every value says where it comes from:

- Cylinder: Festo DSBC-32-150-PPVA-N3, standard cylinder to ISO 15552 (Festo catalogue
  "Standard cylinders DSBC, to ISO 15552"): piston Ø 32 mm, piston rod Ø 12 mm (the
  ISO 15552 pairing for bore 32), stroke 150 mm (the text's stroke), ports G1/8.
  The smallest ISO 15552 bore; at 6 bar it pushes 483 N, i.e. 30–50 N·m on ManGo's joints
  through the 60–104 mm moment arms of (21)–(22).
- Valve: Festo MPYE-5-1/8-HF-010-B, proportional directional control valve 5/3, closed
  (critically lapped) centre, set-point 0–10 V (Festo catalogue "Proportional directional
  control valves MPYE"): standard nominal flow rate qnN = 700 l/min, measured at 6 bar gauge
  inlet and a 1 bar drop across the valve. The orifice model needs an effective area; it is
  the one that passes qnN at those pressures
  (`workbench.systems.pneumatic_cylinder.valve_effective_area`,
  11.6 mm², Ø 3.85 mm), i.e. a sonic conductance of 139 l/(min·bar).
- Dead volumes are not catalogued: each is an estimate, the cylinder's end space (3 mm of
  bore length) plus 0.5 m of PUN-6x1 tubing (Ø 4 mm inside, 6.3 cm³) from valve to port.
- Seal friction is not catalogued either: 20 N Coulomb (≈ 4 % of the 6 bar force, the usual
  3–10 % rule of thumb for elastomer seals) and 40 N·s/m viscous are estimates.

All fields are plain-typed, so `PneumaticDriveParams` can be a field of a YAML scenario loaded
with `pydrake.common.yaml.yaml_load_typed`. Pressures are in Pa: gauge where the field name
says so (catalogues quote gauge), absolute everywhere else.
"""

import math
from dataclasses import dataclass, field

from workbench.errors import bad_value
from workbench.fields import check_fields, quantity

STANDARD_ATMOSPHERE = 101_325.0  # [Pa]


@dataclass
class AirParams:
    """The working gas and its process (Richer & Hurmuzlu 2000, Part I, eq. for ṗ)."""

    # R of dry air [J/(kg·K)]
    gas_constant: float = quantity(
        287.05, "J/(kg·K)", at_least=50.0, at_most=5000.0, noun="gas constant"
    )
    # k = c_p/c_v of air [-]; sets the critical ratio 0.528
    heat_capacity_ratio: float = quantity(1.4, above=1.0, at_most=5.0 / 3.0, noun="ratio")
    # T of the supply and the chambers [K] (20 °C), held constant
    temperature: float = quantity(293.15, "K", at_least=150.0, at_most=600.0, noun="temperature")
    # n of ṗ = (n·R·T/V)·ṁ − (n·p/V)·V̇ [-]: 1 isothermal … k adiabatic. 1.2 is an assumed
    # middle value; Richer & Hurmuzlu bound it between the two (and `validate` by this k).
    polytropic_exponent: float = quantity(1.2, at_least=1.0, at_most=5.0 / 3.0, noun="exponent")
    # Exhaust and ambient [Pa abs]
    atmospheric_pressure: float = quantity(
        STANDARD_ATMOSPHERE, "Pa", at_least=1.0e4, at_most=2.0e5, noun="absolute pressure"
    )
    # Supply [Pa gauge]; 6 bar, the catalogue reference
    supply_pressure_gauge: float = quantity(
        6.0e5, "Pa", at_least=1.0e4, at_most=4.0e6, noun="gauge pressure"
    )

    @property
    def supply_pressure(self) -> float:
        """Absolute supply pressure [Pa]."""
        return self.supply_pressure_gauge + self.atmospheric_pressure

    @property
    def critical_pressure_ratio(self) -> float:
        """(2/(k+1))^(k/(k−1)): 0.5283 for air; the flow is choked at or below it."""
        k = self.heat_capacity_ratio
        return (2.0 / (k + 1.0)) ** (k / (k - 1.0))


@dataclass
class CylinderParams:
    """Double-acting single-rod cylinder, Festo DSBC-32-150-PPVA-N3 (ISO 15552)."""

    # Piston diameter [m] (catalogue)
    bore: float = quantity(0.032, "m", at_least=0.002, at_most=0.5, noun="diameter")
    # Piston rod diameter [m] (catalogue, ISO 15552 for bore 32); below the bore (`validate`)
    rod_diameter: float = quantity(0.012, "m", above=0.0, below=0.5, noun="diameter")
    # Stroke [m] (catalogue; the dissertation's 150 mm, 2.1).
    stroke: float = quantity(0.150, "m", above=0.0, at_most=3.0, noun="length")
    # Volume left in a chamber with the piston at its end [m³]: estimate, 3 mm of bore (or
    # annulus) length plus 0.5 m of Ø 4 mm tubing (6.28 cm³).
    # At least 0.1 cm³ (less than a G1/8 port holds): ṗ ∝ 1/V grows without bound at the stop.
    dead_volume_cap: float = quantity(8.7e-6, "m³", at_least=1e-7, at_most=0.01, noun="volume")
    dead_volume_rod: float = quantity(8.4e-6, "m³", at_least=1e-7, at_most=0.01, noun="volume")
    # Seal friction at sliding [N] (estimate, see module doc)
    coulomb_friction: float = quantity(20.0, "N", at_least=0.0, at_most=5000.0, noun="force")
    # Viscous friction [N·s/m] (estimate).
    viscous_friction: float = quantity(
        40.0, "N·s/m", at_least=0.0, at_most=1.0e5, noun="coefficient"
    )
    # Velocity scale of the Coulomb smoothing F_c·tanh(v/v_s) [m/s] (see PneumaticCylinder).
    friction_velocity_scale: float = quantity(
        0.005, "m/s", at_least=1e-5, at_most=1.0, noun="speed"
    )
    # Penalty spring beyond 0 and the stroke [N/m]
    end_stop_stiffness: float = quantity(
        1.0e6, "N/m", at_least=0.0, at_most=1.0e9, noun="stiffness"
    )
    # Penalty damping while beyond a stop [N·s/m]
    end_stop_damping: float = quantity(2.0e3, "N·s/m", at_least=0.0, at_most=1.0e6, noun="damping")

    @property
    def cap_area(self) -> float:
        """A1, the piston area on the cap (no-rod) side [m²]."""
        return math.pi * self.bore**2 / 4.0

    @property
    def rod_area(self) -> float:
        """A_rod, the rod's cross-section [m²]; atmosphere pushes on it."""
        return math.pi * self.rod_diameter**2 / 4.0

    @property
    def annulus_area(self) -> float:
        """A2 = A1 − A_rod, the piston area on the rod side [m²]."""
        return self.cap_area - self.rod_area


@dataclass
class ProportionalValveParams:
    """Proportional 5/3 valve, Festo MPYE-5-1/8-HF-010-B, modelled as two ideal orifices."""

    # Standard nominal flow rate qnN [l/min] (catalogue)
    nominal_flow_rate: float = quantity(
        700.0, "l/min", at_least=1.0, at_most=1.0e5, noun="flow rate"
    )
    # qnN's inlet pressure [Pa gauge]
    nominal_inlet_pressure_gauge: float = quantity(
        6.0e5, "Pa", at_least=1.0e4, at_most=4.0e6, noun="gauge pressure"
    )
    # qnN's pressure drop across the valve [Pa], below the absolute inlet (`validate`); a drop
    # of 1e-300 Pa would round the pressure ratio to 1 and the orifice's flow to 0.
    nominal_pressure_drop: float = quantity(
        1.0e5, "Pa", at_least=1.0e3, at_most=4.0e6, noun="pressure drop"
    )
    # Density of the "standard" litres of qnN [kg/m³]: ISO 8778 reference air (20 °C, 1 bar,
    # 65 % RH). Assumed; DIN 1343 (0 °C, 1.013 bar) would give 1.293 and a 9 % larger area.
    standard_density: float = quantity(1.185, "kg/m³", at_least=0.1, at_most=10.0, noun="density")
    # Above this downstream/upstream ratio the flow falls linearly to 0 at ratio 1 instead
    # of as √(1 − r^((k−1)/k)), whose slope is infinite at r = 1 (see orifice_mass_flow).
    # Above the critical ratio (`validate`), which is 0.487 or more for k ≤ 5/3.
    laminar_pressure_ratio: float = quantity(0.999, above=0.4, below=1.0, noun="ratio")


@dataclass
class StrokeControllerGains:
    """Gains of `StrokeController`,
    u = clip(k_p·e + k_d·ė + k_ff·q̇* − k_f·(F_p − F_ff) + k_i·∫e, −1, 1),   e = q* − q,
    F_p = p1·A1 − p2·A2 − p_atm·A_rod,  F_ff = φ·(F_c·tanh(q̇*/v_s) + b·q̇*).

    Chosen on the drive linearised at mid-stroke (DSBC-32 + MPYE-5-1/8-HF, 6 bar, n = 1.2) and
    checked by simulation on ManGo joints of 0.1–0.3 kg·m² (derivation and poles in
    `workbench.systems.stroke_controller`).
    """

    # Valve command per stroke error [1/m]: full opening at 33 mm
    k_p: float = quantity(30.0, "1/m", at_least=0.1, at_most=1.0e4, noun="gain")
    # Valve command per stroke-velocity error [s/m]
    k_d: float = quantity(2.0, "s/m", at_least=0.0, at_most=1.0e3, noun="gain")
    # Valve command per reference stroke velocity [s/m] (≈ 1/K_v)
    k_ff: float = quantity(0.2, "s/m", at_least=0.0, at_most=100.0, noun="gain")
    # Valve command per newton of measured pneumatic force [1/N]: the acceleration-like
    # feedback that damps the air spring (0 gives the plain PD, which limit-cycles).
    k_f: float = quantity(2.5e-3, "1/N", at_least=0.0, at_most=1.0, noun="gain")
    # Valve command per m·s of integrated stroke error [1/(m·s)]: removes the static error
    # k_f·F_L/k_p an unmodelled load F_L leaves. Off by default: held at rest against a load
    # on a light (20 kg) rod it hunts by ~1–2 mm against the steep smoothed friction; the
    # chapter-2 scenarios, which keep moving, use 100 (box error 3.1 → 1.7 mm).
    k_i: float = quantity(0.0, "1/(m·s)", at_least=0.0, at_most=1.0e5, noun="gain")
    # |k_i·∫e| ≤ this [-] (anti-windup, with conditional integration at saturation):
    # k_f·40 N, twice the seal friction.
    integral_limit: float = quantity(0.1, at_least=0.0, at_most=1.0, noun="share")
    # φ: the fraction of the cylinder's own seal friction at q̇* the force loop asks for [-]
    # (0 = none, 1 = the modelled F_c·tanh(q̇*/v_s) + b·q̇*).
    friction_feedforward: float = quantity(1.0, at_least=0.0, at_most=1.5, noun="fraction")


@dataclass
class PneumaticDriveParams:
    """One pneumatic drive: air and supply, cylinder, valve."""

    air: AirParams = field(default_factory=AirParams)
    cylinder: CylinderParams = field(default_factory=CylinderParams)
    valve: ProportionalValveParams = field(default_factory=ProportionalValveParams)

    def validate(self, prefix: str = "pneumatic") -> None:
        """Raises WorkbenchInputError naming the first bad field, e.g. pneumatic.cylinder.bore."""
        air, cylinder, valve = self.air, self.cylinder, self.valve
        check_fields(air, f"{prefix}.air.")
        check_fields(cylinder, f"{prefix}.cylinder.")
        check_fields(valve, f"{prefix}.valve.")
        _check(
            f"{prefix}.air.polytropic_exponent",
            air.polytropic_exponent,
            lambda x: 1.0 <= x <= air.heat_capacity_ratio,
            f"finite and between 1 (isothermal) and k = {air.heat_capacity_ratio} (adiabatic)",
        )
        _check(
            f"{prefix}.cylinder.rod_diameter",
            cylinder.rod_diameter,
            lambda x: 0.0 < x < cylinder.bore,
            f"finite, > 0 and < the bore {cylinder.bore} m",
        )
        _check(
            f"{prefix}.valve.nominal_pressure_drop",
            valve.nominal_pressure_drop,
            lambda x: 0.0 < x < valve.nominal_inlet_pressure_gauge + air.atmospheric_pressure,
            "finite, > 0 and below the absolute inlet pressure",
        )
        _check(
            f"{prefix}.valve.laminar_pressure_ratio",
            valve.laminar_pressure_ratio,
            lambda x: air.critical_pressure_ratio < x < 1.0,
            f"finite and between the critical ratio {air.critical_pressure_ratio:.4f} and 1",
        )


def validate_gains(gains: StrokeControllerGains, prefix: str = "stroke_controller") -> None:
    """Raises WorkbenchInputError unless every gain lies in its declared range (k_p ≥ 0.1,
    the others ≥ 0, each below its upper bound), all finite."""
    check_fields(gains, f"{prefix}.")


def _check(name: str, value, ok, allowed: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad_value(name, value, f"must be a number: {allowed}")
    if not (math.isfinite(value) and ok(float(value))):
        raise bad_value(name, value, f"must be {allowed}")


__all__ = [
    "AirParams",
    "CylinderParams",
    "PneumaticDriveParams",
    "ProportionalValveParams",
    "STANDARD_ATMOSPHERE",
    "StrokeControllerGains",
    "validate_gains",
]
