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

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from workbench.errors import bad_value
from workbench.kinematics.mango import MOUNTS, RETRACTED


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

    def __init__(self, mounts=None):
        super().__init__()
        mounts = mango_mounts() if mounts is None else np.asarray(mounts, dtype=float)
        if mounts.ndim != 2 or mounts.shape[1] != 3 or mounts.shape[0] < 1:
            raise bad_value("mounts", mounts.shape, "an (N, 3) array of rows (k, p, D) [m]")
        if not np.all(np.isfinite(mounts) & (mounts > 0.0)):
            raise bad_value("mounts", mounts.tolist(), "finite and > 0 m (k, p, D)")
        n = mounts.shape[0]
        self._n = n
        self._mounts = [tuple(row) for row in mounts.tolist()]
        self._joint_state = self.DeclareVectorInputPort(name="joint_state", size=2 * n)
        self._cylinder_force = self.DeclareVectorInputPort(name="cylinder_force", size=n)
        self.DeclareVectorOutputPort(
            name="stroke",
            size=n,
            calc=self._CalcStroke,
            prerequisites_of_calc={self._joint_state.ticket()},
        )
        self.DeclareVectorOutputPort(
            name="stroke_velocity",
            size=n,
            calc=self._CalcStrokeVelocity,
            prerequisites_of_calc={self._joint_state.ticket()},
        )
        self.DeclareVectorOutputPort(
            name="joint_torque",
            size=n,
            calc=self._CalcJointTorque,
            prerequisites_of_calc={self._joint_state.ticket(), self._cylinder_force.ticket()},
        )

    @property
    def num_joints(self) -> int:
        return self._n

    def _lengths_and_arms(self, theta: list) -> list[tuple[float, float]]:
        """(h [m], dq/dθ [m/rad]) per joint."""
        out = []
        for angle, (k, p, _) in zip(theta, self._mounts):
            h = math.sqrt(k * k + p * p + 2.0 * k * p * math.cos(angle))
            out.append((h, -k * p * math.sin(angle) / h))
        return out

    def strokes_and_arms(self, theta: list) -> tuple[list, list]:
        """(q [m], dq/dθ [m/rad]) per joint at angles `theta` (a list; the outputs' kernel,
        shared with `workbench.systems.pneumatic_drive.PneumaticDrive`)."""
        lengths = self._lengths_and_arms(theta)
        return ([h - m[2] for (h, _), m in zip(lengths, self._mounts)], [arm for _, arm in lengths])

    def _CalcStroke(self, context: Context, output: BasicVector) -> None:
        theta = self._joint_state.Eval(context)[: self._n].tolist()
        lengths = self._lengths_and_arms(theta)
        output.SetFromVector([h - m[2] for (h, _), m in zip(lengths, self._mounts)])

    def _CalcStrokeVelocity(self, context: Context, output: BasicVector) -> None:
        x = self._joint_state.Eval(context).tolist()
        arms = self._lengths_and_arms(x[: self._n])
        output.SetFromVector([arm * v for (_, arm), v in zip(arms, x[self._n :])])

    def _CalcJointTorque(self, context: Context, output: BasicVector) -> None:
        theta = self._joint_state.Eval(context)[: self._n].tolist()
        force = self._cylinder_force.Eval(context).tolist()
        arms = self._lengths_and_arms(theta)
        output.SetFromVector([arm * f for (_, arm), f in zip(arms, force)])


__all__ = ["CylinderLinkage", "mango_mounts"]
