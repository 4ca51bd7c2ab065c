"""Stroke position controller for chapter 2's pneumatic cylinders: PD + velocity feedforward,
pressure-force feedback for damping, seal-friction feedforward and integral action.

    u = clip(k_p·e + k_d·ė + k_ff·q̇* − k_f·(F_p − F_ff) + k_i·z, −1, 1),   e = q* − q,
    F_p = p1·A1 − p2·A2 − p_atm·A_rod   (the pneumatic force, from measured chamber pressures),
    F_ff = φ·(F_c·tanh(q̇*/v_s) + b·q̇*),  ż = e  (with anti-windup).

Why the force term. Linearised about a held stroke (chamber pressures p_i, volumes V_i), the
valve's flow gains K_qi = ∂ṁ_i/∂u and the air spring k_a = n·Σ p_i·A_i²/V_i give

    Ḟ_p = K_F·u − k_a·q̇,   K_F = n·R·T·(A1·K_q1/V1 + A2·K_q2/V2),   m·q̈ = F_p − c·q̇,

m the reflected mass, c the friction's slope. With the plain PD the closed loop is
m·s³ + c·s² + (k_a + K_F·k_d)·s + K_F·k_p: its s² coefficient is only the friction, so by Routh
it is unstable for c·(k_a + K_F·k_d) < m·K_F·k_p; near rest the smoothed Coulomb slope
(4 kN·s/m) keeps it bounded, and the loop settles into a limit cycle (12 mm peak to peak on
an 80 kg load in tests/test_pneumatic.py). The term −k_f·F_p is the usual remedy (acceleration, or
"pressure", feedback of PVA pneumatic servos); it adds m·K_F·k_f to the s² coefficient:

    m·s³ + (c + m·K_F·k_f)·s² + (k_a + K_F·k_d + c·K_F·k_f)·s + K_F·k_p = 0.

At mid-stroke with the default parts, n = 1.2, 6 bar and balanced pressures (3.59/4.01 bar):
K_F = 3.54·10⁴ N/s, k_a = 7.86 kN/m, K_v = K_F/k_a = 4.5 m/s per unit command. With
c = 40 N·s/m the plain PD (k_f = 0) has a right-half-plane pair for every mass of 10–80 kg
(k_p = 30, k_d = 2: +5.5 ± 63.6j rad/s at 20 kg). The defaults of `StrokeControllerGains`,
k_p = 30 1/m, k_d = 2 s/m, k_f = 2.5·10⁻³ 1/N, put the poles at −19.5 and −35.5 ± 38.3j rad/s
for m = 20 kg (a 0.2 kg·m² ManGo joint at a 0.1 m arm; ζ = 0.68), −12.8 ± 15.8j and −64 at
40 kg, −5.5 ± 11.8j and −78 at 80 kg: stable across the 0.1–0.3 kg·m² joints over the
60–104 mm arms of (21), because the force term scales the s² coefficient with m.
k_ff = 0.2 s/m ≈ 1/K_v supplies the opening a moving reference needs.

Near rest the smoothed Coulomb friction (slope F_c/v_s) and the force term make a slow creep
mode, τ ≈ k_f·(F_c/v_s + b)/k_p ≈ 0.33 s: the stroke converges on q* without oscillating; a
real seal's stiction would stop it short, within k_f·F_c/k_p ≈ 1.7 mm.

Static error, and what removes it. The valve–chamber pair integrates (u ≠ 0 keeps the
pressures changing), so with the PD + force feedback alone the loop settles where
k_p·e = k_f·F_p: any force F the motion needs — seal friction (F_c = 20 N), the load through
the moment arm — leaves e = k_f·F/k_p (1.7 mm per 20 N), ×11 at ManGo's box. Two practitioner's
terms remove it (Richer & Hurmuzlu's Part II and most PVA servos use the same pair):

- friction feedforward: the force loop is fed F_p − F_ff with F_ff = φ·(F_c·tanh(q̇*/v_s) +
  b·q̇*), the cylinder's own modelled seal friction at the reference velocity, so the seal
  friction no longer needs an error to be overcome;
- integral action u_I = k_i·∫e dt for what no model gives (the box's friction reflected to the
  rod, inertia): linearised as above it adds a pole, m·s⁴ + (c + m·K_F·k_f)·s³ +
  (k_a + K_F·k_d + c·K_F·k_f)·s² + K_F·k_p·s + K_F·k_i = 0; k_i = 100 1/(m·s) puts the slowest
  pole at −5.7, −5.2, −4.7, −3.4 rad/s for 10, 20, 40, 80 kg (k_i = 300 destabilises 80 kg).
  Anti-windup: the integrator stops while the command is saturated in the direction the error
  pushes (conditional integration) and |u_I| ≤ `integral_limit`.

The integral is a discrete state z (size N), z ← z + h·e every `time_step` h (forward Euler:
the command at step k uses z_k, the error of step k enters z_{k+1}).

The law itself is plain Python, `workbench.pneumatics.StrokeLaw`; this system declares the
ports, the integral's state and the gains as numeric parameters and calls it.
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

from workbench.pneumatic_params import PneumaticDriveParams, StrokeControllerGains
from workbench.pneumatics import GAIN_NAMES, StrokeLaw, check_stroke_reference
from workbench.systems.contexts import own_context
from workbench.systems.lifetime import weak_method


class StrokeController(LeafSystem):
    """PD + velocity feedforward + force feedback (less the seal-friction feedforward) + integral
    stroke controller of N cylinders, u ∈ [−1, 1] (module docstring).

    .. pydrake_system::

        name: StrokeController
        input_ports:
        - desired_state
        - estimated_state
        - chamber_pressures
        output_ports:
        - valve_command

    - ``desired_state`` [q*; q̇*] [m; m/s], size 2N (reference strokes, then their rates).
      A q* outside the cylinder's stroke range raises WorkbenchInputError when the output is
      evaluated (check a whole programme up front with `check_stroke_reference`).
    - ``estimated_state`` [q; q̇] [m; m/s], size 2N (e.g. `CylinderLinkage` stroke and
      stroke_velocity, multiplexed).
    - ``chamber_pressures`` [p1; p2] [Pa absolute], size 2N (`PneumaticCylinder`'s output of
      the same name: pressure sensors at the ports).
    - ``valve_command`` u ∈ [−1, 1], size N (`PneumaticCylinder` ``valve_command``).

    State: the integrated stroke error z [m·s] (discrete, size N, default 0), updated every
    `time_step`. The output is direct-feedthrough from all inputs. k_p, k_d, k_ff, k_f, k_i,
    integral_limit, friction_feedforward are numeric parameters (indices 0–6, size N each),
    settable per context with `set_gains`. Fed from a discrete MultibodyPlant updated at the
    same instants, give the plant unsampled output ports (`mango_plant_config`): with Drake's
    default sampled ports this update reads the plant's state after its step while the outputs
    read it before (tests/test_pneumatic_drive.py).

    Args:
        gains: one `StrokeControllerGains` for all cylinders, or a sequence of N.
        params: the drives (their piston areas and atmosphere give F_p): one
            `PneumaticDriveParams` for all, or a sequence of N; default the catalogue drive.
        num_cylinders: N when both `gains` and `params` are single.
        stroke_range: (lo, hi) [m] for all, or N pairs; default each cylinder's (0, stroke).
        time_step: the integrator's update period [s] (the plant's step).
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        gains: StrokeControllerGains | Sequence[StrokeControllerGains] | None = None,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams] | None = None,
        num_cylinders: int | None = 1,
        *,
        stroke_range=None,
        time_step: float = 1e-3,
    ):
        super().__init__()
        # The law: constants and arithmetic, plain Python (workbench.pneumatics).
        law = StrokeLaw(
            gains, params, num_cylinders, stroke_range=stroke_range, time_step=time_step
        )
        n = law.num_cylinders
        self._law = law
        self._n = n
        self._z_index = self.DeclareDiscreteState(n)
        self._gain_index = {
            name: self.DeclareNumericParameter(BasicVector(values))
            for name, values in zip(GAIN_NAMES, law.gains)
        }
        self._desired_state = self.DeclareVectorInputPort(name="desired_state", size=2 * n)
        self._estimated_state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
        self._chamber_pressures = self.DeclareVectorInputPort(name="chamber_pressures", size=2 * n)
        self.DeclareVectorOutputPort(
            name="valve_command",
            size=n,
            calc=weak_method(self._CalcValveCommand),
            prerequisites_of_calc={
                self._desired_state.ticket(),
                self._estimated_state.ticket(),
                self._chamber_pressures.ticket(),
            }
            | {
                self.numeric_parameter_ticket(NumericParameterIndex(i))
                for i in self._gain_index.values()
            }
            | {self.discrete_state_ticket(DiscreteStateIndex(self._z_index))},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=law.time_step, offset_sec=0.0, update=self._Update
        )

    @property
    def stroke_law(self) -> StrokeLaw:
        """The plain law this system runs (`workbench.pneumatics`), with the gains it was
        built with (a context's own gains are its numeric parameters)."""
        return self._law

    @property
    def stroke_range(self) -> np.ndarray:
        """(N, 2) [lo, hi] [m]."""
        return self._law.stroke_range

    def set_gains(self, context: Context, gains: StrokeControllerGains | Sequence) -> None:
        """Sets the seven gains of `StrokeControllerGains` in `context` (this system's or a root
        context with it)."""
        values = self._law.gain_lists(gains)
        context = own_context(self, context)
        for index, value in zip(self._gain_index.values(), values):
            context.get_mutable_numeric_parameter(index).SetFromVector(value)

    def _gains(self, context: Context) -> list[list[float]]:
        return [
            context.get_numeric_parameter(i).get_value().tolist() for i in self._gain_index.values()
        ]

    def _evaluate(self, context: Context):
        return self._law.law(
            self._desired_state.Eval(context).tolist(),
            self._estimated_state.Eval(context).tolist(),
            self._chamber_pressures.Eval(context).tolist(),
            context.get_discrete_state(self._z_index).get_value().tolist(),
            self._gains(context),
        )

    def _CalcValveCommand(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._evaluate(context)[0])

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        discrete_state.get_mutable_vector(self._z_index).SetFromVector(self._evaluate(context)[1])


__all__ = ["StrokeController", "check_stroke_reference"]
