"""Closed-chain grasps (dissertation 2.3.1) and their reaction forces in {S}.

The text ties each gripper to the body by a "coincidence" mate of two points — three equations,
like a ball joint that leaves the orientation free. `AddGrasp` makes exactly that with
`MultibodyPlant.AddBallConstraint` (a SAP constraint, so the plant must be discrete with SAP).

Drake 1.51–1.58 report no constraint forces. A grasp therefore carries a massless *sensor
body*, welded to the gripper at the gripper point, and the ball constraint is put on the sensor
instead of the gripper. The weld's joint reaction (`get_reaction_forces_output_port()`: the
spatial force on the weld's child — the sensor — at its origin, expressed in its frame) then
balances the constraint force on the sensor; a massless sensor has no weight or inertia of its
own, so that reaction *is* the force the gripper applies to the box through the grasp point
(the constraint passes it on unchanged: Newton's third law on a massless body). `GraspForces`
turns the reactions into {S} (= world) vectors.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    JointIndex,
    MultibodyConstraintId,
    RigidBody,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.framework import LeafSystem

from workbench.errors import bad_value
from workbench.mango_model import (
    AddCarriedBox,
    AddMango,
    AddWorkTable,
    GetMangoModel,
    MangoModel,
)
from workbench.systems.lifetime import weak_method


@dataclasses.dataclass(frozen=True)
class Grasp:
    """Handles to one grasp made by `AddGrasp`."""

    name: str
    gripper_body: RigidBody
    box_body: RigidBody
    sensor_body: RigidBody  # massless, welded to the gripper with its origin at the grasp point
    weld_joint_index: JointIndex  # gripper (parent) → sensor (child)
    constraint_id: MultibodyConstraintId
    p_GQ: np.ndarray  # the grasp point ^G r_i in the box frame G [m]


def AddGrasp(
    plant: MultibodyPlant,
    gripper_body: RigidBody,
    box_body: RigidBody,
    p_GQ,
    *,
    name: str | None = None,
    p_EP=(0.0, 0.0, 0.0),
) -> Grasp:
    """Ties point P of the gripper (p_EP in the gripper frame E, default its origin, the FK point
    of Table 3) to point Q of the box (p_GQ = ^G r_i in the box frame G) by a ball constraint,
    through a massless sensor body welded to the gripper at P.

    The constraint holds from the first step: put the robots and the box in a configuration
    where P and Q coincide (e.g. from `workbench.planning.cooperative`) before simulating.
    """
    if not isinstance(plant, MultibodyPlant) or plant.is_finalized():
        raise bad_value("plant", plant, "need a MultibodyPlant that is not finalized yet")
    p_GQ = np.asarray(p_GQ, dtype=float)
    if p_GQ.shape != (3,) or not np.all(np.isfinite(p_GQ)):
        raise bad_value("p_GQ", p_GQ, "need a finite 3-vector, the grasp point in the box frame")
    if name is None:
        name = f"grasp_{plant.GetModelInstanceName(gripper_body.model_instance())}"
    sensor = plant.AddRigidBody(
        f"{name}_sensor",
        gripper_body.model_instance(),
        SpatialInertia(0.0, np.zeros(3), UnitInertia(0.0, 0.0, 0.0)),
    )
    weld = plant.WeldFrames(
        gripper_body.body_frame(), sensor.body_frame(), RigidTransform(np.asarray(p_EP, float))
    )
    constraint = plant.AddBallConstraint(sensor, np.zeros(3), box_body, p_GQ)
    return Grasp(
        name=name,
        gripper_body=gripper_body,
        box_body=box_body,
        sensor_body=sensor,
        weld_joint_index=weld.index(),
        constraint_id=constraint,
        p_GQ=p_GQ,
    )


def grasp_forces(plant: MultibodyPlant, plant_context, grasps) -> np.ndarray:
    """(N, 3) force each gripper applies to the box at its grasp point, in {S} = W [N].

    Read from the plant's reaction forces: of the last discrete step if its output ports are
    sampled (Drake's default), else of the step starting from this state (chapter 2's
    `mango_plant_config`).
    """
    reactions = plant.get_reaction_forces_output_port().Eval(plant_context)
    return _forces_in_world(plant, plant_context, grasps, reactions)


def _forces_in_world(plant, plant_context, grasps, reactions) -> np.ndarray:
    out = np.empty((len(grasps), 3))
    for i, grasp in enumerate(grasps):
        F_S_S = reactions[int(grasp.weld_joint_index)]  # on the sensor S, in S
        R_WS = plant.EvalBodyPoseInWorld(plant_context, grasp.sensor_body).rotation()
        out[i] = R_WS @ F_S_S.translational()
    return out


class GraspForces(LeafSystem):
    """The force each gripper applies to the carried box through its grasp, in {S} = world.

    .. pydrake_system::

        name: GraspForces
        input_ports:
        - reaction_forces
        - body_poses
        output_ports:
        - grasp_forces

    Connect ``reaction_forces`` to the plant's `get_reaction_forces_output_port()` and
    ``body_poses`` to `get_body_poses_output_port()`. ``grasp_forces`` is (f_1, …, f_N) [N],
    3 numbers per grasp in the order given: f_i is the force the gripper of grasp i applies to
    the box (so Σ f_i + m·g + contact = m·a of the box; holding the box still in the air, the
    z components are positive and sum to its weight).

    Args:
        grasps: the `Grasp` handles from `AddGrasp`, in output order.
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(self, grasps) -> None:
        super().__init__()
        grasps = tuple(grasps)
        if not grasps or not all(isinstance(g, Grasp) for g in grasps):
            raise bad_value("grasps", grasps, "need a non-empty list of Grasp from AddGrasp")
        # (sensor body, weld joint) indices into the two inputs, worked out once. Only the
        # plain indices are kept: a body handle keeps its plant alive through a reference the
        # collector cannot see, which would make the Diagram immortal.
        self._indices = [(int(g.sensor_body.index()), int(g.weld_joint_index)) for g in grasps]
        self._reaction_forces = self.DeclareAbstractInputPort(
            "reaction_forces", Value([SpatialForce()])
        )
        self._body_poses = self.DeclareAbstractInputPort("body_poses", Value([RigidTransform()]))
        self.DeclareVectorOutputPort(
            "grasp_forces",
            3 * len(self._indices),
            weak_method(self._CalcGraspForces),
            prerequisites_of_calc={
                self._reaction_forces.ticket(),
                self._body_poses.ticket(),
            },
        )

    def _CalcGraspForces(self, context, output) -> None:
        reactions = self._reaction_forces.Eval(context)
        poses = self._body_poses.Eval(context)
        output.SetFromVector(
            np.concatenate(
                [
                    poses[body].rotation().matrix() @ reactions[joint].translational()
                    for body, joint in self._indices
                ]
            )
        )


@dataclasses.dataclass(frozen=True)
class MangoCarryScene:
    """Handles to N robots, the table and the box tied together by `AddMangoCarryScene`."""

    robots: tuple[MangoModel, ...]
    box_body: RigidBody
    grasps: tuple[Grasp, ...]


def AddMangoCarryScene(
    plant: MultibodyPlant, bases, grasps, *, names=None, table: bool = True
) -> MangoCarryScene:
    """Adds N ManGo robots at `bases` (X_WBi), the box (`AddCarriedBox`), the table (unless
    `table` is False) and a grasp of robot i's gripper origin to the box point grasps[i].

    Args:
        plant: a discrete SAP MultibodyPlant, registered with a SceneGraph, not finalised
            (`workbench.mango_model.mango_plant_config`).
        bases: X_WBi per robot (e.g. `workbench.planning.cooperative.appendix1_bases()`).
        grasps: ^G r_i per robot, 3-vectors in the box frame G.
        names: model instance names, "mango1", … by default.
    """
    bases, grasps = list(bases), list(grasps)
    if not bases or len(grasps) != len(bases):
        raise bad_value("grasps", grasps, f"need one grasp point per base ({len(bases)})")
    names = [f"mango{i + 1}" for i in range(len(bases))] if names is None else list(names)
    if len(names) != len(bases):
        raise bad_value("names", names, f"need {len(bases)} names")
    robots = tuple(
        GetMangoModel(plant, AddMango(plant, name, X_WB)) for name, X_WB in zip(names, bases)
    )
    box = AddCarriedBox(plant)
    if table:
        AddWorkTable(plant)
    made = tuple(
        AddGrasp(plant, robot.gripper_body, box, p_GQ, name=f"grasp_{name}")
        for robot, p_GQ, name in zip(robots, grasps, names)
    )
    return MangoCarryScene(robots=robots, box_body=box, grasps=made)


def SetCarryState(
    plant: MultibodyPlant,
    plant_context,
    scene: MangoCarryScene,
    theta,
    X_WG: RigidTransform,
    theta_dot=None,
) -> None:
    """Sets every robot's (θ1, θ2, d3, θ4) = theta[i] (and rates theta_dot[i], default 0) and the
    box pose X_WG at rest, e.g. the first sample of a `CooperativePlan` (so the grasps hold)."""
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.zeros_like(theta) if theta_dot is None else np.asarray(theta_dot, float)
    if theta.shape != (len(scene.robots), 4) or theta_dot.shape != theta.shape:
        raise bad_value("theta", theta.shape, f"need shape ({len(scene.robots)}, 4)")
    for robot, q, v in zip(scene.robots, theta, theta_dot):
        plant.SetPositions(plant_context, robot.model_instance, q)
        plant.SetVelocities(plant_context, robot.model_instance, v)
    plant.SetFreeBodyPose(plant_context, scene.box_body, X_WG)
