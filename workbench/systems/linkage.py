"""ManGo's cylinder linkages as a LeafSystem: joint angles → strokes, cylinder force → torque.

Each active joint of ManGo is turned by a cylinder hinged at distances (k, p) from the joint
axis (dissertation (19)–(22)): the pin-to-pin length is h(θ) = √(k² + p² + 2kp·cos θ) and the
stroke q = h − D, D the retracted length; (k, p, D) = (a, b, D1) = (313.71, 110, 250) mm for
joint 1 and (m, n, D2) = (83.11, 340, 250) mm for joint 2 (`workbench.kinematics.mango`).
Differentiating,

    dq/dθ = −k·p·sin θ / h,   q̇ = (dq/dθ)·θ̇,   τ = F·dq/dθ,

the last by virtual work (F·δq = τ·δθ, F > 0 extending, as `PneumaticCylinder` outputs it).
On the as-built arm (θ ∈ (0, π]) dq/dθ < 0: extending a cylinder turns its joint towards
smaller θ, and a pushing cylinder gives a negative torque.

`workbench.kinematics.mango.cylinder_strokes` and `moment_arms` are the same formulas over
numpy arrays (the tests hold this system to them); here they are written out on scalars
because the system is evaluated every plant step, where those vectorised calls cost ~25 µs
against ~1 µs for the four scalar cylinders of two robots.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from workbench.errors import bad_value
from workbench.kinematics.mango import MOUNTS, RETRACTED
from workbench.pneumatics.linkage import LinkageGeometry
from workbench.systems.lifetime import weak_method


def mango_mounts(num_robots: int = 1) -> np.ndarray:
    """(2R, 3) rows (k, p, D) [m]: joint 1 then joint 2 of each of R ManGo robots."""
    if isinstance(num_robots, bool) or not isinstance(num_robots, int) or num_robots < 1:
        raise bad_value("num_robots", num_robots, "an integer ≥ 1")
    one = np.column_stack([MOUNTS, RETRACTED])
    return np.tile(one, (num_robots, 1))


class CylinderLinkage(LeafSystem):
    """Hinged-triangle linkages between N joints and their cylinders (dissertation (19)–(22)).

    .. pydrake_system::

        name: CylinderLinkage
        input_ports:
        - joint_state
        - cylinder_force
        output_ports:
        - stroke
        - stroke_velocity
        - joint_torque

    - ``joint_state`` [θ; θ̇] [rad; rad/s], size 2N: the N driven joints' angles, then their
      velocities (for R ManGo robots: θ1, θ2 of robot 0, θ1, θ2 of robot 1, …).
    - ``cylinder_force`` F [N], size N, > 0 extending (`PneumaticCylinder` ``force``).
    - ``stroke`` q = √(k² + p² + 2kp·cos θ) − D [m], size N (21)–(22).
    - ``stroke_velocity`` q̇ = (dq/dθ)·θ̇ [m/s], size N.
    - ``joint_torque`` τ = F·dq/dθ [N·m], size N; direct-feedthrough from both inputs.

    The strokes are not clipped: outside [0, L] the cylinder's end stops act.

    Args:
        mounts: (N, 3) rows (k, p, D) [m], one per joint; default: one ManGo (`mango_mounts`).
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(self, mounts=None):
        super().__init__()
        self._geometry = LinkageGeometry(mango_mounts() if mounts is None else mounts)
        n = self._n = self._geometry.num_joints
        self._joint_state = self.DeclareVectorInputPort(name="joint_state", size=2 * n)
        self._cylinder_force = self.DeclareVectorInputPort(name="cylinder_force", size=n)
        self.DeclareVectorOutputPort(
            name="stroke",
            size=n,
            calc=weak_method(self._CalcStroke),
            prerequisites_of_calc={self._joint_state.ticket()},
        )
        self.DeclareVectorOutputPort(
            name="stroke_velocity",
            size=n,
            calc=weak_method(self._CalcStrokeVelocity),
            prerequisites_of_calc={self._joint_state.ticket()},
        )
        self.DeclareVectorOutputPort(
            name="joint_torque",
            size=n,
            calc=weak_method(self._CalcJointTorque),
            prerequisites_of_calc={self._joint_state.ticket(), self._cylinder_force.ticket()},
        )

    @property
    def num_joints(self) -> int:
        return self._n

    @property
    def geometry(self) -> LinkageGeometry:
        """The plain maths this system outputs."""
        return self._geometry

    def strokes_and_arms(self, theta: list) -> tuple[list, list]:
        """(q [m], dq/dθ [m/rad]) per joint at angles `theta` (a list)."""
        return self._geometry.strokes_and_arms(theta)

    def _CalcStroke(self, context: Context, output: BasicVector) -> None:
        theta = self._joint_state.Eval(context)[: self._n].tolist()
        output.SetFromVector(self._geometry.strokes(theta))

    def _CalcStrokeVelocity(self, context: Context, output: BasicVector) -> None:
        x = self._joint_state.Eval(context).tolist()
        arms = self._geometry.lengths_and_arms(x[: self._n])
        output.SetFromVector([arm * v for (_, arm), v in zip(arms, x[self._n :])])

    def _CalcJointTorque(self, context: Context, output: BasicVector) -> None:
        theta = self._joint_state.Eval(context)[: self._n].tolist()
        force = self._cylinder_force.Eval(context).tolist()
        arms = self._geometry.lengths_and_arms(theta)
        output.SetFromVector([arm * f for (_, arm), f in zip(arms, force)])


__all__ = ["CylinderLinkage", "mango_mounts"]
