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
The arithmetic is plain Python in `workbench.pneumatics` (`CylinderBank`, the orifice
functions, re-exported here); this system declares the ports, the state and the supply
parameter and calls it.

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
from workbench.fields import field_range
from workbench.pneumatic_params import AirParams, PneumaticDriveParams
from workbench.pneumatics import (
    CylinderBank,
    balanced_pressures,
    orifice_flow_function,
    orifice_mass_flow,
    valve_effective_area,
)
from workbench.systems.contexts import own_context
from workbench.systems.lifetime import weak_method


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

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams] | None = None,
        num_cylinders: int = 1,
        *,
        time_step: float = 1e-3,
        substeps: int = 1,
    ):
        super().__init__()
        # The model: constants and arithmetic, plain Python (workbench.pneumatics).
        bank = CylinderBank(params, num_cylinders, time_step=time_step, substeps=substeps)
        n = bank.num_cylinders
        self._bank = bank
        self._n = n
        self._supply_index = self.DeclareNumericParameter(BasicVector(bank.supply_pressures()))
        self._state_index = self.DeclareDiscreteState(bank.initial_state())
        self._stroke = self.DeclareVectorInputPort(name="stroke", size=n)
        self._stroke_velocity = self.DeclareVectorInputPort(name="stroke_velocity", size=n)
        self._valve_command = self.DeclareVectorInputPort(name="valve_command", size=n)
        state_ticket = self.discrete_state_ticket(DiscreteStateIndex(self._state_index))
        supply_ticket = self.numeric_parameter_ticket(NumericParameterIndex(self._supply_index))
        self._force = self.DeclareVectorOutputPort(
            name="force",
            size=n,
            calc=weak_method(self._CalcForce),
            prerequisites_of_calc={
                self._stroke.ticket(),
                self._stroke_velocity.ticket(),
                state_ticket,
            },
        )
        self._pressures = self.DeclareVectorOutputPort(
            name="chamber_pressures",
            size=2 * n,
            calc=weak_method(self._CalcPressures),
            prerequisites_of_calc={self._stroke.ticket(), state_ticket},
        )
        self._supply_flow = self.DeclareVectorOutputPort(
            name="supply_mass_flow",
            size=n,
            calc=weak_method(self._CalcSupplyFlow),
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
            calc=weak_method(self._CalcAirMass),
            prerequisites_of_calc={state_ticket},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=float(time_step), offset_sec=0.0, update=self._Update
        )

    # ------------------------------------------------------------------ public helpers

    @property
    def cylinders(self) -> CylinderBank:
        """The plain model whose arithmetic this system runs (`workbench.pneumatics`)."""
        return self._bank

    @property
    def num_cylinders(self) -> int:
        return self._n

    @property
    def effective_area(self) -> np.ndarray:
        """The valve's full-open orifice area C_f·A per cylinder [m²]."""
        return np.array(self._bank.effective_areas)

    def chamber_volumes(self, stroke) -> np.ndarray:
        """[V1; V2] [m³], size 2N, at `stroke` (clipped to [0, L])."""
        return self._bank.chamber_volumes(stroke)

    def SetChamberPressures(self, context: Context, p_cap, p_rod, stroke) -> None:
        """Sets chamber pressures [Pa absolute] holding at `stroke` [m] (each size N or a
        scalar for all) in `context` (this system's or a root context containing it)."""
        context = own_context(self, context)
        x = context.get_discrete_state(self._state_index).get_value()
        context.SetDiscreteState(
            self._state_index, self._bank.with_chamber_pressures(x, p_cap, p_rod, stroke)
        )

    def SetSupplyPressure(self, context: Context, supply_pressure_gauge) -> None:
        """Sets the supply pressure [Pa gauge], size N or a scalar, in `context` (own or root)."""
        gauge = np.broadcast_to(np.asarray(supply_pressure_gauge, dtype=float), (self._n,))
        bounds = field_range(AirParams, "supply_pressure_gauge")
        if not all(bounds.admits(float(x)) for x in gauge):
            raise bad_value("supply_pressure_gauge", gauge.tolist(), bounds.describe())
        context = own_context(self, context)
        context.get_mutable_numeric_parameter(self._supply_index).SetFromVector(
            gauge + self._bank.atmospheric_pressure
        )

    # ------------------------------------------------------------------ the system

    def _state_list(self, context: Context) -> list:
        return context.get_discrete_state(self._state_index).get_value().tolist()

    def _supply_list(self, context: Context) -> list:
        return context.get_numeric_parameter(self._supply_index).get_value().tolist()

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x_next = self._bank.chamber_update(
            self._state_list(context),
            self._stroke.Eval(context).tolist(),
            self._valve_command.Eval(context).tolist(),
            self._supply_list(context),
        )
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x_next)

    def _CalcForce(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            self._bank.piston_forces(
                self._state_list(context),
                self._stroke.Eval(context).tolist(),
                self._stroke_velocity.Eval(context).tolist(),
            )
        )

    def _CalcPressures(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            self._bank.pressure_list(self._state_list(context), self._stroke.Eval(context).tolist())
        )

    def _CalcSupplyFlow(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            self._bank.supply_flows(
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
