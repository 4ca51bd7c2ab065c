"""Chapter 2's pneumatic drive: a double-acting cylinder fed by a proportional 5/3 valve.

The dissertation leaves ManGo's drive unmodelled (2.1 says only that the cylinders are fast
and strong but hard to control: air compressibility, seal friction). This is the model of
Richer & Hurmuzlu, "A High Performance Pneumatic Force Actuator System: Part I", ASME J. Dyn.
Sys. Meas. Control 122 (2000), with the catalogue parts of `workbench.pneumatic_params`.

Conventions (one cylinder; the system holds N of them, every port entry i is cylinder i):

- stroke s ∈ [0, L] [m], L = 150 mm; s grows as the rod extends. Chamber 1 is the cap side
  (area A1 = π·D²/4, volume V1 = V01 + A1·s), chamber 2 the rod side (A2 = A1 − A_rod,
  V2 = V02 + A2·(L − s)); V0i are the dead volumes. Pressures are absolute [Pa].
- force F [N] > 0 pushes the rod OUT (towards larger s):
      F = p1·A1 − p2·A2 − p_atm·A_rod − F_friction(ṡ) + F_stop(s, ṡ),
  the atmosphere acting on the rod's end. At ṡ = 0 away from the stops the friction term is 0.
- valve command u ∈ [−1, 1] (clipped): u > 0 connects chamber 1 to supply and chamber 2 to
  exhaust through orifices of area A_e·|u| each (extends), u < 0 the reverse, u = 0 closes
  both (closed centre, no leakage): the MPYE's spool travel is taken as proportional to u and
  its 100 Hz-class spool dynamics are neglected (the stroke loop's poles lie at 2–10 Hz).

Pressure dynamics (R&H eq. for ṗ, one polytropic exponent n for filling and venting):

    ṗ_i = (n·R·T/V_i)·ṁ_i − (n·p_i/V_i)·V̇_i   ⇔   d(p_i·V_i^n)/dt = n·R·T·V_i^(n−1)·ṁ_i.

The right-hand form splits the two effects exactly: with no flow p_i·V_i^n is constant (the
polytropic air spring), and the flow changes it at a rate independent of V̇. The state is
therefore the pressures p_ref,i that hold at a reference stroke s_ref; at any stroke s the
pressure is p_i = p_ref,i·(V_i(s_ref)/V_i(s))^n, evaluated in the output, so the air spring
acts at once on the current stroke — exactly, however long the step — and ``force`` is
direct-feedthrough from ``stroke``.

Why discrete, and how. The flow part is stiff: near the supply or exhaust pressure the orifice
flow's slope ∂ṁ/∂p grows without bound (√(1 − r^((k−1)/k)) at r → 1), and even with the
laminar cap used here (`orifice_flow_function`) a full-open valve on a 10 cm³ chamber has
|∂ṗ/∂p| ≈ 2·10⁴ s⁻¹, so an explicit step needs h < 0.1 ms and an error-controlled integrator
would crawl at every valve reversal. Continuous states would also make the Simulator integrate
a Python derivative many times per step. Instead the pressures are a discrete state updated
every `time_step` (default 1 ms, the plant's step) by `substeps` linearly-implicit Euler steps
of the flow part at the sampled stroke,

    p ← p + h_s·f(p)/(1 − h_s·f′(p)),   f(p) = (n·R·T/V)·ṁ(p),  f′ ≤ 0,

clipped to lie between p and the pressure it flows from — L-stable, no overshoot past the
source pressure, exact when the flow is choked (f constant). The chambers decouple given u
(each meets only its source), so each is one scalar step. The volume change during a step is
not lost: the state is stored at the sampled stroke and mapped to the new one by the
air-spring law above. Mass is conserved exactly: with n = 1 the chamber mass p·V/(R·T)
changes by the mass the update books as supplied or exhausted (tested). Against the
pressure-form ODE under Radau (tests/test_pneumatic.py, valve and piston swept over 1–8 bar)
the error is first order in the step, from the inputs held over it: 15 kPa at 1 ms, 1.5 kPa at
0.1 ms; `substeps` > 1 barely helps (it refines only the flow at the held inputs).

Which integrator. With a discrete MultibodyPlant (SAP) of the same step the whole Diagram is
discrete: the default Simulator just steps the events, no integrator is involved (recommended).
With a continuous plant, the cylinder's force still follows the continuous stroke (air spring
and friction are outputs, not states), so an explicit error-controlled integrator
(runge_kutta3) with max step ≤ `time_step` serves; nothing in this system needs an implicit one.
Cost (2-core CI machine, N = 4): update ≈ 30 µs, ``force`` ≈ 9 µs, ``chamber_pressures``
≈ 9 µs per evaluation — scalar Python on the 2N chambers, which beats numpy at this size.

Seal friction F_friction = F_c·tanh(ṡ/v_s) + b·ṡ. A sign(ṡ) Coulomb term flips sign every step
when ṡ crosses 0 under a fixed-step solver (chatter) and has no value at rest; the tanh keeps
the force continuous, zero at rest, within 1 − tanh(3) = 0.5 % of F_c above 3·v_s (15 mm/s
with v_s = 5 mm/s; the piston moves at 0.1–1 m/s). It has no stiction: a held piston reads
zero friction. Its slope F_c/v_s + b (4 kN·s/m) is a damper the mechanism sees explicitly
(the force is computed from the sampled velocity): a discrete plant of step h stays stable
while h·(F_c/v_s + b)/m_eq < 2, m_eq being the mass reflected to the rod (ManGo: 20–80 kg,
h·(…)/m_eq ≤ 0.2 at 1 ms). Lighter loads need a larger v_s.

End stops: beyond 0 or L a penalty spring-damper pushes the piston back (never pulls); a
back-stop for free-moving loads. On a MultibodyPlant prefer joint limits at the angles of
s = 0 and s = L, which SAP treats implicitly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteStateIndex,
    DiscreteValues,
    LeafSystem,
    NumericParameterIndex,
)

from workbench.errors import bad_value
from workbench.pneumatic_params import (
    AirParams,
    PneumaticDriveParams,
    ProportionalValveParams,
)
from workbench.systems.contexts import own_context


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


class PneumaticCylinder(LeafSystem):
    """N double-acting cylinders, each with a proportional 5/3 valve (Richer & Hurmuzlu 2000).

    .. pydrake_system::

        name: PneumaticCylinder
        input_ports:
        - stroke
        - stroke_velocity
        - valve_command
        output_ports:
        - force
        - chamber_pressures
        - supply_mass_flow
        - cumulative_air_mass

    - ``stroke`` s [m], size N: piston position, 0 retracted … L extended (from the mechanism,
      e.g. `CylinderLinkage`).
    - ``stroke_velocity`` ṡ [m/s], size N, > 0 extending.
    - ``valve_command`` u [-], size N, clipped to [−1, 1]; > 0 extends.
    - ``force`` F [N], size N, > 0 pushing the rod out: p1·A1 − p2·A2 − p_atm·A_rod − friction
      + end stops (module docstring). Direct-feedthrough from stroke and stroke_velocity.
    - ``chamber_pressures`` [p1; p2] [Pa absolute], size 2N: the N cap-side pressures, then
      the N rod-side ones. Direct-feedthrough from stroke (the air spring).
    - ``supply_mass_flow`` [kg/s], size N: the orifice flow from the supply at the present
      state and inputs (< 0 if a chamber compressed above supply pressure blows back).
      Direct-feedthrough from stroke and valve_command. An instantaneous value: while a
      chamber sits near supply pressure the flow is stiff and its samples are not the step's
      average (their sum misses air use by ~10 % at 1 ms); integrate air use with
      ``cumulative_air_mass``.
    - ``cumulative_air_mass`` [kg], size 2N: [mass drawn from the supply; mass vented to the
      exhaust] since t = 0, as booked by the discrete update (air use).

    State: one discrete group of size 5N, [p_ref (2N, Pa); s_ref (N, m); supplied (N, kg);
    exhausted (N, kg)], updated every `time_step` (module docstring: why discrete, the step).
    The default state is both chambers at atmospheric pressure at mid-stroke (an unpressurised
    drive); use `SetChamberPressures` to pre-charge. The absolute supply pressure is a numeric
    parameter (index 0, size N): `SetSupplyPressure` per context. Fed from a discrete
    MultibodyPlant updated at the same instants, give the plant unsampled output ports
    (`mango_plant_config`): with Drake's default sampled ports this update reads the plant's
    state after its step while the outputs read it before (tests/test_pneumatic_drive.py).

    Args:
        params: one `PneumaticDriveParams` for all N cylinders, or a sequence of N.
        num_cylinders: N (ignored when `params` is a sequence).
        time_step: the discrete update period [s].
        substeps: linearly-implicit Euler steps of the flow per period (≥ 1).

    Raises:
        WorkbenchInputError: a parameter fails `PneumaticDriveParams.validate`, or num_cylinders,
            time_step or substeps is not a positive number.
    """

    def __init__(
        self,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams] | None = None,
        num_cylinders: int = 1,
        *,
        time_step: float = 1e-3,
        substeps: int = 1,
    ):
        super().__init__()
        params = PneumaticDriveParams() if params is None else params
        if isinstance(params, PneumaticDriveParams):
            if (
                isinstance(num_cylinders, bool)
                or not isinstance(num_cylinders, int)
                or (num_cylinders < 1)
            ):
                raise bad_value("num_cylinders", num_cylinders, "an integer ≥ 1")
            params = [params] * num_cylinders
        params = list(params)
        if not params:
            raise bad_value("params", params, "one PneumaticDriveParams per cylinder (≥ 1)")
        for i, p in enumerate(params):
            p.validate(prefix=f"pneumatic[{i}]" if len(params) > 1 else "pneumatic")
        if not (isinstance(time_step, (int, float)) and math.isfinite(time_step) and time_step > 0):
            raise bad_value("time_step", time_step, "finite and > 0 s")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise bad_value("substeps", substeps, "an integer ≥ 1")
        air0 = params[0].air
        for name in (
            "gas_constant",
            "heat_capacity_ratio",
            "temperature",
            "polytropic_exponent",
            "atmospheric_pressure",
        ):
            if any(getattr(p.air, name) != getattr(air0, name) for p in params):
                raise bad_value(
                    f"pneumatic[i].air.{name}",
                    [getattr(p.air, name) for p in params],
                    "one value for all cylinders (they share the air)",
                )
        if any(
            p.valve.laminar_pressure_ratio != params[0].valve.laminar_pressure_ratio for p in params
        ):
            raise bad_value(
                "pneumatic[i].valve.laminar_pressure_ratio",
                [p.valve.laminar_pressure_ratio for p in params],
                "one value for all cylinders",
            )
        n = len(params)
        self._n = n
        self._params = params
        self._air = air0
        self._h = float(time_step) / substeps
        self._substeps = substeps
        cyl = [p.cylinder for p in params]
        # Per cylinder, as plain floats: the update and outputs loop over 2N ≤ ~10 chambers
        # in scalar Python, several times cheaper than numpy on arrays this small.
        self._geometry = [
            (
                c.stroke,
                c.cap_area,
                c.annulus_area,
                c.rod_area,
                c.dead_volume_cap,
                c.dead_volume_rod,
                c.coulomb_friction,
                c.viscous_friction,
                c.friction_velocity_scale,
                c.end_stop_stiffness,
                c.end_stop_damping,
            )
            for c in cyl
        ]
        self._stroke_length = np.array([c.stroke for c in cyl])
        self._area_e = [valve_effective_area(p.valve, p.air) for p in params]
        self._p_atm = air0.atmospheric_pressure
        self._poly = air0.polytropic_exponent
        self._rt = air0.gas_constant * air0.temperature
        self._gain_per_volume = self._h * self._poly * self._rt
        # Ψ(r) constants, R folded in: ṁ = A·p_up·Ψ(r)/√T.
        k = air0.heat_capacity_ratio
        c1, c2, r_crit = _orifice_constants(k)
        self._c1 = c1 / math.sqrt(air0.gas_constant)
        self._c2 = c2 / math.sqrt(air0.gas_constant)
        self._r_crit, self._k = r_crit, k
        self._beta = (k - 1.0) / k
        r_lam = params[0].valve.laminar_pressure_ratio
        self._r_lam = r_lam
        psi_lam = self._c2 * r_lam ** (1.0 / k) * math.sqrt(1.0 - r_lam**self._beta)
        self._lam_slope = psi_lam / (1.0 - r_lam)  # −dΨ/dr on the laminar end
        self._inv_sqrt_t = 1.0 / math.sqrt(air0.temperature)

        self._supply_index = self.DeclareNumericParameter(
            BasicVector([p.air.supply_pressure for p in params])
        )
        default = np.concatenate(
            [np.full(2 * n, self._p_atm), 0.5 * self._stroke_length, np.zeros(2 * n)]
        )
        self._state_index = self.DeclareDiscreteState(default)
        self._stroke = self.DeclareVectorInputPort(name="stroke", size=n)
        self._stroke_velocity = self.DeclareVectorInputPort(name="stroke_velocity", size=n)
        self._valve_command = self.DeclareVectorInputPort(name="valve_command", size=n)
        state_ticket = self.discrete_state_ticket(DiscreteStateIndex(self._state_index))
        supply_ticket = self.numeric_parameter_ticket(NumericParameterIndex(self._supply_index))
        self._force = self.DeclareVectorOutputPort(
            name="force",
            size=n,
            calc=self._CalcForce,
            prerequisites_of_calc={
                self._stroke.ticket(),
                self._stroke_velocity.ticket(),
                state_ticket,
            },
        )
        self._pressures = self.DeclareVectorOutputPort(
            name="chamber_pressures",
            size=2 * n,
            calc=self._CalcPressures,
            prerequisites_of_calc={self._stroke.ticket(), state_ticket},
        )
        self._supply_flow = self.DeclareVectorOutputPort(
            name="supply_mass_flow",
            size=n,
            calc=self._CalcSupplyFlow,
            prerequisites_of_calc={
                self._stroke.ticket(),
                self._valve_command.ticket(),
                state_ticket,
                supply_ticket,
            },
        )
        self._air_mass = self.DeclareVectorOutputPort(
            name="cumulative_air_mass",
            size=2 * n,
            calc=self._CalcAirMass,
            prerequisites_of_calc={state_ticket},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=float(time_step), offset_sec=0.0, update=self._Update
        )

    # ------------------------------------------------------------------ public helpers

    @property
    def num_cylinders(self) -> int:
        return self._n

    @property
    def effective_area(self) -> np.ndarray:
        """The valve's full-open orifice area C_f·A per cylinder [m²]."""
        return np.array(self._area_e)

    def chamber_volumes(self, stroke) -> np.ndarray:
        """[V1; V2] [m³], size 2N, at `stroke` (clipped to [0, L])."""
        s = np.clip(np.asarray(stroke, dtype=float).reshape(-1), 0.0, self._stroke_length)
        g = np.array(self._geometry).T  # rows: L, A1, A2, A_rod, V01, V02, ...
        return np.concatenate([g[4] + g[1] * s, g[5] + g[2] * (g[0] - s)])

    def SetChamberPressures(self, context: Context, p_cap, p_rod, stroke) -> None:
        """Sets chamber pressures [Pa absolute] holding at `stroke` [m] (each size N or a
        scalar for all) in `context` (this system's or a root context containing it)."""
        n = self._n
        p = np.concatenate(
            [
                np.broadcast_to(np.asarray(p_cap, float), (n,)),
                np.broadcast_to(np.asarray(p_rod, float), (n,)),
            ]
        )
        s = np.broadcast_to(np.asarray(stroke, dtype=float), (n,))
        if not np.all(np.isfinite(p) & (p > 0)):
            raise bad_value("chamber pressures", p.tolist(), "finite and > 0 Pa absolute")
        if not np.all((s >= 0) & (s <= self._stroke_length)):
            raise bad_value("stroke", s.tolist(), f"within [0, {self._stroke_length.tolist()}] m")
        context = own_context(self, context)
        x = context.get_discrete_state(self._state_index).get_value().copy()
        x[: 2 * n], x[2 * n : 3 * n] = p, s
        context.SetDiscreteState(self._state_index, x)

    def SetSupplyPressure(self, context: Context, supply_pressure_gauge) -> None:
        """Sets the supply pressure [Pa gauge], size N or a scalar, in `context` (own or root)."""
        gauge = np.broadcast_to(np.asarray(supply_pressure_gauge, dtype=float), (self._n,))
        if not np.all(np.isfinite(gauge) & (gauge > 0)):
            raise bad_value("supply_pressure_gauge", gauge.tolist(), "finite and > 0 Pa gauge")
        context = own_context(self, context)
        context.get_mutable_numeric_parameter(self._supply_index).SetFromVector(gauge + self._p_atm)

    # ------------------------------------------------------------------ the model

    def _chamber_pressures(self, i: int, x: list, stroke: float) -> tuple[float, float]:
        """(p1, p2) [Pa] of cylinder i at `stroke` (clipped) from the state's p_ref at s_ref."""
        n, poly = self._n, self._poly
        length, a1, a2, _, v01, v02 = self._geometry[i][:6]
        s = min(max(stroke, 0.0), length)
        s_ref = x[2 * n + i]
        p1 = x[i] * ((v01 + a1 * s_ref) / (v01 + a1 * s)) ** poly
        p2 = x[n + i] * ((v02 + a2 * (length - s_ref)) / (v02 + a2 * (length - s))) ** poly
        return p1, p2

    def _pressures_of(self, i: int, x: list, stroke: float, pressures: list | None):
        """(p1, p2) of cylinder i: from `pressures` (a `pressure_list`) if given, else worked
        out from the state."""
        if pressures is None:
            return self._chamber_pressures(i, x, stroke)
        return pressures[i], pressures[self._n + i]

    def _psi(self, r: float) -> tuple[float, float]:
        """Ψ(r) and dΨ/dr, the scalar twin of `orifice_flow_function` (faster on 2N ≤ ~10
        chambers than numpy; the tests hold the two equal)."""
        if r <= self._r_crit:
            return self._c1, 0.0
        if r > self._r_lam:
            return self._lam_slope * (1.0 - r), -self._lam_slope
        k, beta = self._k, self._beta
        r_beta = r**beta
        root = math.sqrt(1.0 - r_beta)
        r_pow = r ** (1.0 / k)
        psi = self._c2 * r_pow * root
        return psi, self._c2 * r_pow / r * (root / k - beta * r_beta / (2.0 * root))

    def _flow(self, p: float, p_source: float, area: float) -> tuple[float, float]:
        """Mass flow into a chamber at p from p_source [kg/s] and its slope ∂ṁ/∂p ≤ 0."""
        scale = area * self._inv_sqrt_t
        if p_source >= p:  # Filling: ṁ = A·p_s·Ψ(p/p_s)/√T, ∂ṁ/∂p = A·Ψ′/√T.
            psi, d_psi = self._psi(p / p_source)
            return scale * p_source * psi, scale * d_psi
        # Venting: ṁ = −A·p·Ψ(p_s/p)/√T, ∂ṁ/∂p = −A·(Ψ − r·Ψ′)/√T.
        r = p_source / p
        psi, d_psi = self._psi(r)
        return -scale * p * psi, -scale * (psi - r * d_psi)

    def _step(self, p: float, p_source: float, area: float, volume: float) -> float:
        """The chamber pressure after one period of flow at constant volume: `substeps`
        linearly-implicit Euler steps, each kept between p and p_source."""
        if area == 0.0:
            return p
        gain = self._gain_per_volume / volume  # h_s·n·R·T/V
        for _ in range(self._substeps):
            m_dot, slope = self._flow(p, p_source, area)
            p_next = p + gain * m_dot / (1.0 - gain * slope)
            p = min(max(p_next, p), p_source) if p_source >= p else min(max(p_next, p_source), p)
        return p

    # ------------------------------------------------------------------ list kernels
    # The update and outputs on plain lists (x the state as a list), shared with
    # `workbench.systems.pneumatic_drive.PneumaticDrive` so both run the same arithmetic.

    def chamber_update(
        self, x: list, strokes: list, commands: list, supply: list, pressures: list | None = None
    ) -> list:
        """The state after one period (list of size 5N) from state `x`, the sampled strokes
        [m], valve commands (clipped to [−1, 1]) and absolute supply pressures [Pa];
        `pressures`, if given, is `pressure_list(x, strokes)` already worked out."""
        n = self._n
        x_next = list(x)
        mass_per_pv = 1.0 / (self._poly * self._rt)
        for i in range(n):
            length, a1, a2, _, v01, v02 = self._geometry[i][:6]
            s = min(max(strokes[i], 0.0), length)
            p1, p2 = self._pressures_of(i, x, s, pressures)
            u = min(max(commands[i], -1.0), 1.0)
            area = self._area_e[i] * abs(u)
            source1, source2 = (supply[i], self._p_atm) if u > 0.0 else (self._p_atm, supply[i])
            v1, v2 = v01 + a1 * s, v02 + a2 * (length - s)
            p1_next = self._step(p1, source1, area, v1)
            p2_next = self._step(p2, source2, area, v2)
            # Mass booked as it entered at constant volume, V·Δp/(n·R·T) (= Σ h_s·ṁ).
            dm1, dm2 = v1 * (p1_next - p1) * mass_per_pv, v2 * (p2_next - p2) * mass_per_pv
            supplied, exhausted = (dm1, -dm2) if u > 0.0 else (dm2, -dm1)
            x_next[i], x_next[n + i], x_next[2 * n + i] = p1_next, p2_next, s
            x_next[3 * n + i] += supplied
            x_next[4 * n + i] += exhausted
        return x_next

    def piston_forces(
        self, x: list, strokes: list, velocities: list, pressures: list | None = None
    ) -> list:
        """F [N] per cylinder (the ``force`` output) at state `x`, strokes and velocities
        (`pressures` as in `chamber_update`)."""
        force = [0.0] * self._n
        for i, (s, v) in enumerate(zip(strokes, velocities)):
            length, a1, a2, a_rod, _, _, f_c, b, v_s, k_stop, c_stop = self._geometry[i]
            p1, p2 = self._pressures_of(i, x, s, pressures)
            f = p1 * a1 - p2 * a2 - self._p_atm * a_rod - f_c * math.tanh(v / v_s) - b * v
            if s < 0.0:
                f += max(0.0, -k_stop * s - c_stop * v)  # pushes out, never pulls
            elif s > length:
                f += min(0.0, -k_stop * (s - length) - c_stop * v)
            force[i] = f
        return force

    def pressure_list(self, x: list, strokes: list) -> list:
        """[p1 (N); p2 (N)] [Pa] (the ``chamber_pressures`` output) at state `x`, strokes."""
        pressures = [self._chamber_pressures(i, x, s) for i, s in enumerate(strokes)]
        return [p[0] for p in pressures] + [p[1] for p in pressures]

    def supply_flows(
        self, x: list, strokes: list, commands: list, supply: list, pressures: list | None = None
    ) -> list:
        """Mass flow from the supply [kg/s] per cylinder (the ``supply_mass_flow`` output;
        `pressures` as in `chamber_update`)."""
        flow = [0.0] * self._n
        for i, (s, u) in enumerate(zip(strokes, commands)):
            u = min(max(u, -1.0), 1.0)
            if u != 0.0:
                p1, p2 = self._pressures_of(i, x, s, pressures)
                p = p1 if u > 0.0 else p2
                flow[i] = self._flow(p, supply[i], self._area_e[i] * abs(u))[0]
        return flow

    # ------------------------------------------------------------------ the system

    def _state_list(self, context: Context) -> list:
        return context.get_discrete_state(self._state_index).get_value().tolist()

    def _supply_list(self, context: Context) -> list:
        return context.get_numeric_parameter(self._supply_index).get_value().tolist()

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x_next = self.chamber_update(
            self._state_list(context),
            self._stroke.Eval(context).tolist(),
            self._valve_command.Eval(context).tolist(),
            self._supply_list(context),
        )
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x_next)

    def _CalcForce(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            self.piston_forces(
                self._state_list(context),
                self._stroke.Eval(context).tolist(),
                self._stroke_velocity.Eval(context).tolist(),
            )
        )

    def _CalcPressures(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            self.pressure_list(self._state_list(context), self._stroke.Eval(context).tolist())
        )

    def _CalcSupplyFlow(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            self.supply_flows(
                self._state_list(context),
                self._stroke.Eval(context).tolist(),
                self._valve_command.Eval(context).tolist(),
                self._supply_list(context),
            )
        )

    def _CalcAirMass(self, context: Context, output: BasicVector) -> None:
        n = self._n
        output.SetFromVector(context.get_discrete_state(self._state_index).get_value()[3 * n :])


__all__ = [
    "PneumaticCylinder",
    "balanced_pressures",
    "orifice_flow_function",
    "orifice_mass_flow",
    "valve_effective_area",
]
