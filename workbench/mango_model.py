"""ManGo robots, the carried box and the work table as a Drake model (dissertation chapter 2).

`AddMango` parses ``sdf/mango/mango.sdf`` (its generator, make_mango_sdf.py, records the source
or the estimate behind every number) into a `MultibodyPlant` under a name of the caller's, and
welds its base at X_WB, so any number of robots can share one plant. Link i's frame is DH
frame i of Table 3 (modified DH), so the pose of ``link4`` (the gripper) in ``base`` is FK
(16)–(18) of `workbench.kinematics.mango.forward_kinematics`.

Actuators: joints 1–3 (θ1, θ2, d3) only; joint 4 (θ4) is passive — "the rod turns freely in its
cylinder" — so the model instance's actuation vector is (u1, u2, u3).

The body of 2.2: "a 0.6 kg box lying on the Oxy work plane". The text gives only its mass; the
size, material and friction below are assumptions (`BOX_SIZE`, `BOX_HYDROELASTIC_MODULUS`,
`BOX_FRICTION`). Their contact is a hydroelastic patch as in chapter 1's tool–tissue contact
(`workbench.contact.materials`: SAP takes its dissipation from the relaxation time), with the
compliance on the table's side: the table is a compliant hydroelastic half-space (a slab of
`TABLE_SIZE[2]`, modulus `BOX_HYDROELASTIC_MODULUS`), the box rigid. Why that way round: the
patch of a rigid box on a half-space is the box's surface mesh cut by a plane — a few
triangles — where a compliant box against a rigid table needs the box's tetrahedral field
intersected with the table's mesh every step (~100 µs more per 1 ms step of the carry). The
box's weight sinks it by `BOX_REST_DEPTH` (~3 µm); the carry's box error and grasp forces
change by < 0.011 mm / 1.5 % against the compliant box.

The plant must be discrete with the SAP solver: the grasps are SAP constraints
(`workbench.grasp`). `mango_plant_config` gives such a configuration.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticPropertiesForHalfSpace,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    GeometryId,
    HalfSpace,
    ProximityProperties,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import (
    Frame,
    JointActuator,
    ModelInstanceIndex,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
    SpatialInertia,
)

from workbench import models
from workbench.errors import bad_value

MANGO_SDF_PATH = models.package_xml().with_name("mango") / "mango.sdf"

D3_LIMITS = (-0.01, 0.09)
"""[m] Range of the prismatic d3 in mango.sdf — assumed (the text gives none): a 100 mm vertical
cylinder whose full extension puts the gripper point (z = d3 + 0.01) on the work plane."""

BOX_MASS = 0.6
"""[kg] The carried body's mass (2.2: "a parallelepiped of mass 0.6 kg")."""
BOX_SIZE = (0.10, 0.10, 0.05)
"""[m] Box edges along x, y, z of its frame G — assumed (the text gives only the mass): a
0.1 m square, 0.05 m tall, i.e. 1200 kg/m³, a filled plastic case. Its height leaves the grasp
point (mid-height, 25 mm) under link 2, which runs 2d = 70 mm above the work plane."""
BOX_FRICTION = 0.3
"""[-] Coulomb friction, box on table — assumed (plastic on a laminated table top)."""
BOX_HYDROELASTIC_MODULUS = 1.0e7
"""[Pa] Hydroelastic modulus of the box–table contact — assumed, a stiff plastic; given to the
table's half-space (the compliant side, module docstring): the box sinks ~µm."""
BOX_RELAXATION_TIME = 0.01
"""[s] SAP's linear dissipation of the box–table contact (its relaxation time) — assumed."""
TABLE_SIZE = (1.2, 1.2, 0.05)
"""[m] The work table; its top face is the work plane z = 0 of {S} = W."""
STANDARD_GRAVITY = 9.81
"""[m/s²]"""
BOX_REST_DEPTH = (
    BOX_MASS
    * STANDARD_GRAVITY
    * TABLE_SIZE[2]
    / (BOX_HYDROELASTIC_MODULUS * BOX_SIZE[0] * BOX_SIZE[1])
)
"""[m] How far the resting box sinks into the table: the half-space's pressure E·d/t over the
box's face A carries m·g at d = m·g·t/(E·A) = 2.9 µm. The table's contact surface lies this
far above the work plane, so a box resting on the work plane (the plans' z = BOX_SIZE[2]/2)
is in equilibrium from the first step — and never starts with its face exactly on the
surface, where Drake (1.51) aborts the mesh–half-space intersection
("sgn(s_a) != sgn(s_b)", mesh_half_space_intersection.cc)."""


@dataclasses.dataclass(frozen=True)
class MangoNames:
    """Names of the elements of mango.sdf."""

    links: tuple[str, ...] = ("base", "link1", "link2", "link3", "link4")
    joints: tuple[str, ...] = ("joint1", "joint2", "joint3", "joint4")
    actuated_joints: tuple[str, ...] = ("joint1", "joint2", "joint3")
    gripper_link: str = "link4"


MANGO_NAMES = MangoNames()


@dataclasses.dataclass(frozen=True)
class MangoModel:
    """Handles to one ManGo added by `AddMango`; frames follow Table 3 (DH frames 0 and 4)."""

    model_instance: ModelInstanceIndex
    base_frame: Frame  # DH frame 0 = B, welded to the world at X_WB
    gripper_body: RigidBody  # link4, the gripper; its frame is DH frame 4 (the FK point)
    joints: tuple[RevoluteJoint | PrismaticJoint, ...]  # θ1, θ2 [rad], d3 [m], θ4 [rad]
    actuators: tuple[JointActuator, ...]  # on joints 1–3, in the instance's actuation order

    @property
    def gripper_frame(self) -> Frame:
        return self.gripper_body.body_frame()


def mango_plant_config(time_step: float = 1e-3) -> MultibodyPlantConfig:
    """A discrete MultibodyPlantConfig with SAP (needed for the grasp constraints), hydroelastic
    contact with point-contact fallback. Works on Drake 1.51 … 1.58.

    Output ports unsampled: with Drake's default sampled ports, a discrete system updated at
    the plant's instants (the pneumatic drive, the controller) reads the plant's state after
    the step from the state port while the plant's own update read it before — the drive then
    ran its law on x_{k+1} against the reference at t_k, a bias of h·q̇* that the closed
    chain's integral action wound into an internal force moving ~0.1 N per ms of step
    (tests/test_pneumatic_drive.py). Unsampled, both read x_k; the reaction forces are then
    worked out for the logged state on demand, and the next step reuses that solve."""
    if not isinstance(time_step, (int, float)) or not 0.0 < time_step < float("inf"):
        raise bad_value("time_step", time_step, "need a finite number > 0 [s] (SAP is discrete)")
    return MultibodyPlantConfig(
        time_step=float(time_step),
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
        use_sampled_output_ports=False,
    )


def _check_plant(plant) -> None:
    if not isinstance(plant, MultibodyPlant):
        raise bad_value("plant", type(plant).__name__, "need a pydrake MultibodyPlant")
    if plant.is_finalized():
        raise bad_value("plant", "finalized", "need a MultibodyPlant that is not finalized yet")


def AddMango(
    plant: MultibodyPlant, name: str = "mango", X_WB: RigidTransform = RigidTransform()
) -> ModelInstanceIndex:
    """Adds one ManGo robot named `name`, its base frame B (DH frame 0) welded at X_WB.

    Args:
        plant: a MultibodyPlant not yet finalised.
        name: the model instance's name, unique in the plant (e.g. "mango1", "mango2").
        X_WB: pose of the base frame in the world = {S}; B's origin is on the work plane under
            joint 1's axis, z up.

    Returns:
        The new model instance; `GetMangoModel` gives its handles.
    """
    _check_plant(plant)
    if not isinstance(name, str) or not name or "::" in name or '"' in name:
        raise bad_value("name", name, "need a non-empty model name without '::' or quotes")
    if plant.HasModelInstanceNamed(name):
        raise bad_value("name", name, "a model instance of that name is already in the plant")
    if not isinstance(X_WB, RigidTransform):
        raise bad_value("X_WB", X_WB, "need a pydrake.math.RigidTransform")
    text = MANGO_SDF_PATH.read_text().replace('<model name="mango">', f'<model name="{name}">')
    (instance,) = Parser(plant).AddModelsFromString(text, "sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance), X_WB)
    return instance


def GetMangoModel(plant: MultibodyPlant, instance: ModelInstanceIndex) -> MangoModel:
    """The handles of the ManGo robot `instance` of `plant` (before or after Finalize)."""
    names = MANGO_NAMES
    joints = tuple(plant.GetJointByName(joint, instance) for joint in names.joints)
    # Drake's SDFormat parser names each joint's actuator after the joint. Mutable handles,
    # so that callers can set PD gains (`set_controller_gains`) before Finalize.
    actuators = tuple(
        plant.get_mutable_joint_actuator(plant.GetJointActuatorByName(joint, instance).index())
        for joint in names.actuated_joints
    )
    return MangoModel(
        model_instance=instance,
        base_frame=plant.GetFrameByName(names.links[0], instance),
        gripper_body=plant.GetBodyByName(names.gripper_link, instance),
        joints=joints,
        actuators=actuators,
    )


def _friction() -> CoulombFriction:
    return CoulombFriction(static_friction=BOX_FRICTION, dynamic_friction=BOX_FRICTION)


def AddWorkTable(plant: MultibodyPlant) -> GeometryId:
    """Registers the table on the world body: a compliant hydroelastic half-space whose
    surface lies `BOX_REST_DEPTH` above the work plane z = 0 (where the box rests), drawn as
    a `TABLE_SIZE` slab with its top at z = 0. Returns the collision geometry's id.

    The plant must be registered with a SceneGraph (e.g. `AddMultibodyPlant`).
    """
    _check_plant(plant)
    if not plant.geometry_source_is_registered():
        raise bad_value("plant", "no SceneGraph", "need a plant registered with a SceneGraph")
    props = ProximityProperties()
    AddContactMaterial(friction=_friction(), properties=props)
    AddCompliantHydroelasticPropertiesForHalfSpace(TABLE_SIZE[2], BOX_HYDROELASTIC_MODULUS, props)
    props.AddProperty("material", "relaxation_time", BOX_RELAXATION_TIME)
    X_WT = RigidTransform([0.0, 0.0, -TABLE_SIZE[2] / 2])
    plant.RegisterVisualGeometry(
        plant.world_body(), X_WT, Box(*TABLE_SIZE), "work_table", np.array([0.55, 0.45, 0.35, 1.0])
    )
    X_WH = RigidTransform([0.0, 0.0, BOX_REST_DEPTH])  # HalfSpace: surface z_H = 0, normal +z_H
    _quiet_half_space_warning()
    return plant.RegisterCollisionGeometry(
        plant.world_body(), X_WH, HalfSpace(), "work_table", props
    )


class _DropMessage(logging.Filter):
    def __init__(self, fragment: str):
        super().__init__()
        self.fragment = fragment

    def filter(self, record: logging.LogRecord) -> bool:
        return self.fragment not in record.getMessage()


_HALF_SPACE_WARNING = "half spaces are not currently supported for deformable contact"


def _quiet_half_space_warning() -> None:
    """Drops the one warning Drake logs at every context creation of a scene with a half-space:
    deformable bodies cannot touch it. This workbench has no deformable bodies; every other
    Drake message still passes."""
    drake_logger = logging.getLogger("drake")
    if not any(
        isinstance(f, _DropMessage) and f.fragment == _HALF_SPACE_WARNING
        for f in drake_logger.filters
    ):
        drake_logger.addFilter(_DropMessage(_HALF_SPACE_WARNING))


def AddCarriedBox(plant: MultibodyPlant, name: str = "box") -> RigidBody:
    """Adds the 0.6 kg box (frame G at its centre, edges `BOX_SIZE` along G's axes) as a free
    body in its own model instance `name`, rigid-hydroelastic against the compliant table.

    Without a SceneGraph registered with the plant the box gets no geometry. Its default pose
    is the origin; set its pose in a context with `SetFreeBodyPose` before
    simulating (it rests on the table at z = BOX_SIZE[2] / 2).
    """
    _check_plant(plant)
    instance = plant.AddModelInstance(name)
    body = plant.AddRigidBody(name, instance, SpatialInertia.SolidBoxWithMass(BOX_MASS, *BOX_SIZE))
    if not plant.geometry_source_is_registered():
        return body  # no SceneGraph: a bare dynamic body (no contact, no visual)
    shape = Box(*BOX_SIZE)
    props = ProximityProperties()
    AddContactMaterial(friction=_friction(), properties=props)
    AddRigidHydroelasticProperties(0.01, props)  # a box needs no resolution: any hint serves
    props.AddProperty("material", "relaxation_time", 0.0)  # the pair's τ is the table's
    plant.RegisterVisualGeometry(
        body, RigidTransform(), shape, name, np.array([0.85, 0.3, 0.2, 1.0])
    )
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, name, props)
    return body
