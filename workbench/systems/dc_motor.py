"""The joint drive of chapter 1: an armature-voltage-controlled DC motor (dissertation eq. 8)."""

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem, NumericParameterIndex

from workbench.errors import bad_value
from workbench.systems.lifetime import weak_method


class DcMotor(LeafSystem):
    """Armature-voltage DC motor, M = b1·u − b2·θ̇  (dissertation eq. 8), one per joint.

    .. pydrake_system::

        name: DcMotor
        input_ports:
        - voltage
        - joint_velocity
        output_ports:
        - torque

    - ``voltage`` u [V], size n.
    - ``joint_velocity`` θ̇ [rad/s], size n.
    - ``torque`` M [N·m], size n, elementwise M_i = b1_i·u_i − b2_i·θ̇_i.

    The text derives (8) from u = i·R + Cω·θ̇ and M = Cm·i, so b1 = Cm/R and b2 = Cm·Cω/R.
    Its motor has no armature inductance (the current follows the voltage at once), so the
    drive has no state of its own: the torque is an algebraic function of the two inputs,
    and the output is direct-feedthrough from both. The drive is gearless: θ̇ is the joint
    velocity itself.

    b1 and b2 are numeric parameters (index 0 and 1), so one built Diagram can be re-used
    with other drive constants by setting them per context.

    Args:
        b1: torque per volt b_i1 = Cm/R [N·m/V], one per joint.
        b2: back-EMF damping b_i2 = Cm·Cω/R [N·m·s/rad], one per joint.
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(self, b1: Sequence[float], b2: Sequence[float]):
        super().__init__()
        b1 = np.asarray(b1, dtype=float).reshape(-1)
        b2 = np.asarray(b2, dtype=float).reshape(-1)
        if b2.size != b1.size:
            raise bad_value("DcMotor b2", b2.tolist(), f"one value per joint ({b1.size})")
        n = b1.size
        self._b1_index = self.DeclareNumericParameter(BasicVector(b1))
        self._b2_index = self.DeclareNumericParameter(BasicVector(b2))
        self._voltage = self.DeclareVectorInputPort(name="voltage", size=n)
        self._joint_velocity = self.DeclareVectorInputPort(name="joint_velocity", size=n)
        self._torque = self.DeclareVectorOutputPort(
            name="torque",
            size=n,
            calc=weak_method(self._CalcTorque),
            prerequisites_of_calc={
                self.input_port_ticket(self._voltage.get_index()),
                self.input_port_ticket(self._joint_velocity.get_index()),
                self.numeric_parameter_ticket(NumericParameterIndex(self._b1_index)),
                self.numeric_parameter_ticket(NumericParameterIndex(self._b2_index)),
            },
        )

    def _CalcTorque(self, context: Context, output: BasicVector) -> None:
        b1 = context.get_numeric_parameter(self._b1_index).value()
        b2 = context.get_numeric_parameter(self._b2_index).value()
        u = self._voltage.Eval(context)
        theta_dot = self._joint_velocity.Eval(context)
        output.SetFromVector(b1 * u - b2 * theta_dot)
