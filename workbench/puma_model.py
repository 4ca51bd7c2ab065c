"""The PUMA 560 (PM-01) with the massage tool as a Drake model (dissertation chapter 1).

`AddPuma` parses ``sdf/puma560/puma560.sdf`` (see its generator, make_puma560_sdf.py, for the
sources of every number) into a `MultibodyPlant` and welds its base to the world. Link i's
frame is DH frame i of Table 1, so ``X_0F`` of `workbench.kinematics.puma.forward_kinematics`
is the pose of `PumaModel.flange_frame` in `PumaModel.base_frame`. The tool's prismatic
``tool_joint`` is the "fictitious 7th joint" of 1.2.7: it moves the tool by d7 along the flange
z axis, so X_0,tool_tip = X_0F · Tz(TOOL_TIP_OFFSET + d7).

Actuators: ``actuator1`` … ``actuator6`` on ``joint1`` … ``joint6`` and ``tool_actuator`` on
``tool_joint``, in that order in the model instance's actuation vector. Their effort limits are
far above anything the unsaturated drive of eq. (8) produces (1e6 N·m, 1e5 N), so Drake's
PD-controlled actuators (`JointActuator.set_controller_gains`), which clamp at the limit, do not
clip it. The SDF has no collision geometry: the contact module registers the tool ball.
"""

from __future__ import annotations

import dataclasses

from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    Frame,
    JointActuator,
    ModelInstanceIndex,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
)

from workbench import models
from workbench.errors import bad_value

PUMA_SDF_URL = "package://workbench_models/puma560/puma560.sdf"

TOOL_SPHERE_RADIUS = 0.03
"""[m] Radius of the tool's ball (chapter 1, "Tool and work surfaces")."""
TOOL_CYLINDER_LENGTH = 0.09
"""[m] Length of the tool's cylinder; the ball is centred on its far end face."""
TOOL_TIP_OFFSET = TOOL_CYLINDER_LENGTH + TOOL_SPHERE_RADIUS
"""[m] Tool tip (far pole of the ball) along the flange z axis at tool_joint = 0: 0.12."""


@dataclasses.dataclass(frozen=True)
class PumaNames:
    """Names of the elements of puma560.sdf."""

    model: str = "puma560"
    links: tuple[str, ...] = tuple(f"link{i}" for i in range(7))
    arm_joints: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 7))
    arm_actuators: tuple[str, ...] = tuple(f"actuator{i}" for i in range(1, 7))
    tool_link: str = "tool"
    tool_joint: str = "tool_joint"
    tool_actuator: str = "tool_actuator"
    tool_sphere_center_frame: str = "tool_sphere_center"
    tool_tip_frame: str = "tool_tip"


PUMA_NAMES = PumaNames()


@dataclasses.dataclass(frozen=True)
class PumaModel:
    """Handles to one PUMA added by `AddPuma`; frames follow Table 1 (DH frames 0 and 6)."""

    model_instance: ModelInstanceIndex
    base_frame: Frame  # link0 = DH frame 0 (shoulder, z0 up), welded to the world at X_WB
    flange_frame: Frame  # link6 = DH frame 6 (flange F)
    tool_body: RigidBody
    tool_joint: PrismaticJoint  # d7 [m] along the flange z axis
    tool_sphere_center_frame: Frame  # z = TOOL_CYLINDER_LENGTH in the tool
    tool_tip_frame: Frame  # z = TOOL_TIP_OFFSET in the tool
    arm_joints: list[RevoluteJoint]  # joint1 … joint6, variables θ1 … θ6 [rad]
    arm_actuators: list[JointActuator]  # actuator1 … actuator6
    tool_actuator: JointActuator
    names: PumaNames = PUMA_NAMES


def _rename_actuator(
    plant: MultibodyPlant, instance: ModelInstanceIndex, joint_name: str, new_name: str
) -> JointActuator:
    # Drake's SDFormat parser names each joint's actuator after the joint; re-add it under the
    # name the Diagrams use, with the effort limit the SDF gave.
    parsed = plant.GetJointActuatorByName(joint_name, instance)
    joint, effort_limit = parsed.joint(), parsed.effort_limit()
    plant.RemoveJointActuator(parsed)
    return plant.AddJointActuator(new_name, joint, effort_limit)


def AddPuma(plant: MultibodyPlant, *, X_WB: RigidTransform = RigidTransform()) -> PumaModel:
    """Adds the PUMA 560 with the massage tool to `plant`, base link0 welded at X_WB.

    Args:
        plant: a MultibodyPlant not yet finalised (discrete or continuous).
        X_WB: pose of the base frame B (DH frame 0, at the shoulder) in the world. The pedestal
            visual reaches 0.66 m below B, so X_WB = Tz(0.66) stands the robot on z = 0.

    Returns:
        The model's handles (`PumaModel`).
    """
    if not isinstance(plant, MultibodyPlant):
        raise bad_value("plant", type(plant).__name__, "need a pydrake MultibodyPlant")
    if plant.is_finalized():
        raise bad_value("plant", "finalized", "need a MultibodyPlant that is not finalized yet")
    if not isinstance(X_WB, RigidTransform):
        raise bad_value("X_WB", X_WB, "need a pydrake.math.RigidTransform")
    names = PUMA_NAMES
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(models.package_xml()))
    (instance,) = parser.AddModels(url=PUMA_SDF_URL)
    base_frame = plant.GetFrameByName(names.links[0], instance)
    plant.WeldFrames(plant.world_frame(), base_frame, X_WB)
    arm_actuators = [
        _rename_actuator(plant, instance, joint, actuator)
        for joint, actuator in zip(names.arm_joints, names.arm_actuators)
    ]
    tool_actuator = _rename_actuator(plant, instance, names.tool_joint, names.tool_actuator)
    return PumaModel(
        model_instance=instance,
        base_frame=base_frame,
        flange_frame=plant.GetFrameByName(names.links[6], instance),
        tool_body=plant.GetBodyByName(names.tool_link, instance),
        tool_joint=plant.GetJointByName(names.tool_joint, instance),
        tool_sphere_center_frame=plant.GetFrameByName(names.tool_sphere_center_frame, instance),
        tool_tip_frame=plant.GetFrameByName(names.tool_tip_frame, instance),
        arm_joints=[plant.GetJointByName(name, instance) for name in names.arm_joints],
        arm_actuators=arm_actuators,
        tool_actuator=tool_actuator,
    )
