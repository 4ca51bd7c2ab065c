"""The joint position controller of chapter 1: a PD law that outputs motor voltage (eq. 8)."""

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem, NumericParameterIndex

from workbench.errors import bad_value
from workbench.systems.lifetime import weak_method


class PdRegulator(LeafSystem):
    """Joint PD regulator, u_i = −k_i1·Δφ_i − k_i2·Δφ̇_i with Δφ = φ − φ*  (dissertation (8)).

    .. pydrake_system::

        name: PdRegulator
        input_ports:
        - desired_state
        - estimated_state
        output_ports:
        - control

    - ``desired_state`` [φ*; φ̇*] [rad; rad/s], size 2n (the programmed trajectory).
    - ``estimated_state`` [φ; φ̇] [rad; rad/s], size 2n (the measured joint state).
    - ``control`` u [V], size n: the armature voltage for `DcMotor`.

    The signs are the text's: the error is measured as φ − φ*, so positive gains pull φ
    back onto φ*. The law is a pure P and D action with no integral term, so the regulator
    keeps no memory (no state); ``control`` is direct-feedthrough from both inputs.

    k1 and k2 are numeric parameters (index 0 and 1), settable per context.

    Args:
        k1: proportional gains k_i1 [V/rad], one per joint.
        k2: derivative gains k_i2 [V·s/rad], one per joint.
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(self, k1: Sequence[float], k2: Sequence[float]):
        super().__init__()
        k1 = np.asarray(k1, dtype=float).reshape(-1)
        k2 = np.asarray(k2, dtype=float).reshape(-1)
        if k2.size != k1.size:
            raise bad_value("PdRegulator k2", k2.tolist(), f"one value per joint ({k1.size})")
        n = k1.size
        self._n = n
        self._k1_index = self.DeclareNumericParameter(BasicVector(k1))
        self._k2_index = self.DeclareNumericParameter(BasicVector(k2))
        self._desired_state = self.DeclareVectorInputPort(name="desired_state", size=2 * n)
        self._estimated_state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
        self._control = self.DeclareVectorOutputPort(
            name="control",
            size=n,
            calc=weak_method(self._CalcControl),
            prerequisites_of_calc={
                self.input_port_ticket(self._desired_state.get_index()),
                self.input_port_ticket(self._estimated_state.get_index()),
                self.numeric_parameter_ticket(NumericParameterIndex(self._k1_index)),
                self.numeric_parameter_ticket(NumericParameterIndex(self._k2_index)),
            },
        )

    def _CalcControl(self, context: Context, output: BasicVector) -> None:
        k1 = context.get_numeric_parameter(self._k1_index).value()
        k2 = context.get_numeric_parameter(self._k2_index).value()
        n = self._n
        x_desired = self._desired_state.Eval(context)
        x_estimated = self._estimated_state.Eval(context)
        delta_phi = x_estimated[:n] - x_desired[:n]
        delta_phi_dot = x_estimated[n:] - x_desired[n:]
        output.SetFromVector(-k1 * delta_phi - k2 * delta_phi_dot)
