"""The tool's velocity along the surface normal: the "velocity sensor" of law (14)."""

from collections.abc import Callable

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from workbench.systems.lifetime import weak_method


class ToolNormalVelocity(LeafSystem):
    """ẋ = −n·(v_WC − v_WS): how fast the tool sphere's centre C moves into the surface.

    .. pydrake_system::

        name: ToolNormalVelocity
        input_ports:
        - body_poses
        - body_spatial_velocities
        output_ports:
        - normal_velocity

    n is the surface's outward normal at C's foot point and v_WS the velocity of the body
    carrying the surface (`surface_body`; None = a surface at rest, v_WS = 0). The text
    replaces ḟ_e by k_p·ẋ ("a velocity sensor instead of differentiating force", 1.2.8): for a
    rigid sphere in resting tissue −n·v_WC is the penetration rate exactly, whether the tool
    joint moves or the arm carries the tool along a chord. When the tissue moves (breathing),
    a sensor on the tool sees only v_WC; giving `surface_body` makes it an ideal sensor of the
    relative rate. The body's translational velocity is used (it translates, it does not
    turn). Stateless; reads the plant's sampled kinematics.

    Args:
        plant: the finalised plant.
        tool_body: the tool's body.
        p_BC: C in the tool body's frame [m].
        normal_at: world point (3,) → outward unit normal (3,).
        surface_body: the body the surface moves with, or None.
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self, plant: MultibodyPlant, tool_body, p_BC, normal_at: Callable, surface_body=None
    ):
        super().__init__()
        self._index = int(tool_body.index())
        self._surface = None if surface_body is None else int(surface_body.index())
        self._p_BC = np.asarray(p_BC, dtype=float)
        self._normal_at = normal_at
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", plant.get_body_poses_output_port().Allocate()
        )
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", plant.get_body_spatial_velocities_output_port().Allocate()
        )
        self.DeclareVectorOutputPort(
            "normal_velocity",
            BasicVector(1),
            weak_method(self._calc),
            prerequisites_of_calc={self._poses.ticket(), self._velocities.ticket()},
        )

    def _calc(self, context, output):
        X_WB = self._poses.Eval(context)[self._index]
        velocities = self._velocities.Eval(context)
        V_WB = velocities[self._index]
        p_BC_W = X_WB.rotation().multiply(self._p_BC)
        # v_WC = v_WB + ω × p_BC_W; np.cross costs tens of µs on 3-vectors, and the force
        # law reads this every plant step.
        w, r = V_WB.rotational(), p_BC_W
        v_WC = V_WB.translational() + np.array(
            [w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]]
        )
        if self._surface is not None:
            v_WC = v_WC - velocities[self._surface].translational()
        n = self._normal_at(X_WB.translation() + p_BC_W)
        output.SetAtIndex(0, -float(n @ v_WC))
