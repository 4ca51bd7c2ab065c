"""The hyper-redundant planar arm SnakeMan (chapter 3) and its tunnel as a Drake model, built in
code.

    world ─[carriage_x: prismatic x]─ carriage_x ─[carriage_y: prismatic y]─ carriage
          ─[psi1: revolute about y]─ psi1_body ─[phi1: revolute about z]─ link1
          ─[phi2: z]─ link2 ─ … ─[phin: z]─ linkn

The tunnel plane is the world's x–y plane (z = 0) and the tunnel's (x, y) are world (x, y).
Link k's frame has its origin at joint J_{k−1} and its x axis along the link, so J_k sits at
(l_k, 0, 0); its centre of mass is at mid-link (uniform capsule of mass m_k).

**The base rides on a carriage.** Follow-the-leader puts every joint on the one path, the
first (base) joint included: the dissertation's UM model holds each joint on the curve by a
point–curve contact force, and the tunnel planner does not route the path through a fixed
base (see `workbench.kinematics.snake`). So the base joint J_0 moves along the path, and here
it is carried by an actuated planar carriage, two prismatic joints in the tunnel plane (x, y),
whose forces are reported beside the joint torques.

ψ1 and φ1 are the base's two revolute joints of (31)–(33): ψ1 tilts the arm's plane about
the in-plane axis y (v in `forward_kinematics`), φ1 … φn turn about the plane's normal z.
(31)–(33) put the plane at ψ1 = 0 in z–y; ours lies in x–y, i.e. (31)–(33)'s u axis is our x.
In the tunnel ψ1 is held at 0; it carries the weight's moment when gravity is normal to
the plane, φ1 when gravity lies in it.

Collision geometry: each link a capsule of radius ρ around its centre line J_{k−1}–J_k (so it
overlaps its neighbours at the joints: collisions among the links are filtered out — the
arm's self-contact is not the subject). Each wall is its centre-line polyline thickened by
w/2: a thin box (thickness w, height H) along every segment and a vertical cylinder of radius
w/2 at every vertex, welded to the world. That union is exactly the Minkowski sum of the wall
polyline and a disc of radius w/2 (extruded along z), so a link's signed distance to a wall is
exactly the planar centre-line distance − ρ − w/2 (tested), including at the free fin tips
where the links pass closest (3.2.3). (Drake computes capsule–cylinder distances from an
approximation that reads up to ~10⁻⁴ m long in the lab tunnel, always long; a sphere of radius
w/2 inside each vertex cylinder, at the plane, makes the least distance exact for links in the
plane.) Links are compliant hydroelastic, walls rigid hydroelastic, so a touch would give a
contact force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Capsule,
    CollisionFilterDeclaration,
    Cylinder,
    GeometryId,
    ProximityProperties,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    JointActuator,
    ModelInstanceIndex,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
    SpatialInertia,
)

from workbench.errors import bad_value

LINK_COLOR = np.array([0.85, 0.45, 0.1, 1.0])
WALL_COLOR = np.array([0.55, 0.6, 0.7, 0.6])


@dataclass(frozen=True)
class SnakeContactProperties:
    """Hydroelastic and friction constants of the links (compliant) and walls (rigid)."""

    hydroelastic_modulus: float = 5e6
    """Links' hydroelastic modulus [Pa] (a stiff rubber coating)."""
    dissipation: float = 1.0
    """Hunt–Crossley dissipation [s/m]."""
    friction: float = 0.3
    """Coulomb friction coefficient, static = dynamic."""
    resolution_hint: float | None = None
    """Mesh resolution of the links' and walls' hydroelastic geometry [m]; None = the link
    radius (links) and the wall half-thickness (walls)."""


@dataclass(frozen=True)
class SnakeModel:
    """Handles to the arm added by `AddSnake` (joints and actuators in state order)."""

    model_instance: ModelInstanceIndex
    link_lengths: np.ndarray
    link_masses: np.ndarray
    link_radius: float
    carriage_joints: list[PrismaticJoint]  # x, y [m]
    psi1: RevoluteJoint  # tilts the arm's plane [rad]
    phi_joints: list[RevoluteJoint]  # φ1 … φn [rad]
    links: list[RigidBody]
    actuators: list[JointActuator]  # carriage_x, carriage_y, ψ1, φ1 … φn
    link_geometries: list[GeometryId] = field(default_factory=list)  # one capsule per link

    @property
    def joints(self) -> list:
        return [*self.carriage_joints, self.psi1, *self.phi_joints]

    @property
    def num_links(self) -> int:
        return len(self.links)

    @property
    def joint_names(self) -> list[str]:
        return [j.name() for j in self.joints]


def _check_arm(link_lengths, link_masses, link_radius, carriage_mass):
    lengths = np.asarray(link_lengths, dtype=float)
    masses = np.asarray(link_masses, dtype=float)
    if lengths.ndim != 1 or lengths.size == 0 or not np.all(np.isfinite(lengths) & (lengths > 0)):
        raise bad_value("link_lengths", list(link_lengths), "a nonempty list of lengths > 0 m")
    if masses.shape != lengths.shape or not np.all(np.isfinite(masses) & (masses > 0)):
        raise bad_value(
            "link_masses", list(link_masses), f"{lengths.size} masses > 0 kg (one per link)"
        )
    if not (math.isfinite(link_radius) and 0 < link_radius < lengths.min() / 2):
        raise bad_value(
            "link_radius",
            link_radius,
            f"a radius in (0, shortest link / 2 = {lengths.min() / 2:.4g}) m",
        )
    if not (math.isfinite(carriage_mass) and carriage_mass > 0):
        raise bad_value("carriage_mass", carriage_mass, "a mass > 0 kg")
    return lengths, masses


def _proximity(
    contact: SnakeContactProperties, compliant: bool, hint: float
) -> ProximityProperties:
    props = ProximityProperties()
    friction = CoulombFriction(contact.friction, contact.friction)
    AddContactMaterial(contact.dissipation, None, friction, props)
    if compliant:
        AddCompliantHydroelasticProperties(hint, contact.hydroelastic_modulus, props)
    else:
        AddRigidHydroelasticProperties(hint, props)
    return props


def AddSnake(
    plant: MultibodyPlant,
    *,
    link_lengths,
    link_masses,
    link_radius: float,
    carriage_mass: float,
    contact: SnakeContactProperties | None = SnakeContactProperties(),
    effort_limits=None,
    name: str = "snake",
) -> SnakeModel:
    """Adds the n-link arm on its planar carriage to `plant` (not yet finalised).

    Args:
        link_lengths, link_masses: l_1 … l_n [m], m_1 … m_n [kg].
        link_radius: ρ, the capsules' radius [m] (< half the shortest link).
        carriage_mass: the carriage's mass [kg] (it carries the base's two revolute joints).
        contact: collision properties; None = no collision geometry (a control model).
        effort_limits: |force| or |torque| limit per actuator (n + 3 values, in the order
            below; inf = none). Drake clamps PD-controlled actuators at them.

    Every joint gets an actuator, in the state order carriage_x, carriage_y, ψ1, φ1 … φn, so
    the model is fully actuated (the actuation vector is the generalized force).
    """
    lengths, masses = _check_arm(link_lengths, link_masses, link_radius, carriage_mass)
    instance = plant.AddModelInstance(name)
    zero = SpatialInertia.Zero()
    carriage_x = plant.AddRigidBody("carriage_x", instance, zero)
    carriage = plant.AddRigidBody(
        "carriage",
        instance,
        SpatialInertia.SolidBoxWithMass(carriage_mass, *(3 * [2 * link_radius])),
    )
    psi_body = plant.AddRigidBody("psi1_body", instance, zero)
    joint_x = plant.AddJoint(
        PrismaticJoint("carriage_x", plant.world_frame(), carriage_x.body_frame(), [1.0, 0.0, 0.0])
    )
    joint_y = plant.AddJoint(
        PrismaticJoint(
            "carriage_y", carriage_x.body_frame(), carriage.body_frame(), [0.0, 1.0, 0.0]
        )
    )
    psi1 = plant.AddJoint(
        RevoluteJoint("psi1", carriage.body_frame(), psi_body.body_frame(), [0.0, 1.0, 0.0])
    )
    links, phi_joints = [], []
    parent, offset = psi_body, 0.0
    X_capsule = RotationMatrix.MakeYRotation(math.pi / 2)  # Drake's capsule axis z → link x
    for k, (l, m) in enumerate(zip(lengths, masses), start=1):
        M_BBcm = SpatialInertia.SolidCapsuleWithMass(m, link_radius, l, [1.0, 0.0, 0.0])
        M_BBo = M_BBcm.Shift([-l / 2, 0.0, 0.0])  # about the joint J_{k−1}, the link's origin
        link = plant.AddRigidBody(f"link{k}", instance, M_BBo)
        frame = (
            parent.body_frame()
            if offset == 0.0
            else plant.AddFrame(
                FixedOffsetFrame(
                    f"J{k - 1}", parent.body_frame(), RigidTransform([offset, 0.0, 0.0])
                )
            )
        )
        joint = plant.AddJoint(RevoluteJoint(f"phi{k}", frame, link.body_frame(), [0.0, 0.0, 1.0]))
        links.append(link)
        phi_joints.append(joint)
        parent, offset = link, l
    joints = [joint_x, joint_y, psi1, *phi_joints]
    limits = (
        np.full(len(joints), np.inf) if effort_limits is None else np.asarray(effort_limits, float)
    )
    if limits.shape != (len(joints),) or not np.all(limits > 0):
        raise bad_value("effort_limits", effort_limits, f"{len(joints)} limits > 0 (inf = none)")
    actuators = [
        plant.AddJointActuator(f"{j.name()}_drive", j, float(limit))
        for j, limit in zip(joints, limits)
    ]
    geometries = []
    if plant.geometry_source_is_registered():
        for link, l in zip(links, lengths):
            X_BG = RigidTransform(X_capsule, [l / 2, 0.0, 0.0])
            plant.RegisterVisualGeometry(link, X_BG, Capsule(link_radius, l), "visual", LINK_COLOR)
            if contact is not None:
                hint = contact.resolution_hint or link_radius
                geometries.append(
                    plant.RegisterCollisionGeometry(
                        link,
                        X_BG,
                        Capsule(link_radius, l),
                        "collision",
                        _proximity(contact, True, hint),
                    )
                )
    return SnakeModel(
        model_instance=instance,
        link_lengths=lengths,
        link_masses=masses,
        link_radius=float(link_radius),
        carriage_joints=[joint_x, joint_y],
        psi1=psi1,
        phi_joints=phi_joints,
        links=links,
        actuators=actuators,
        link_geometries=geometries,
    )


def FilterLinkCollisions(plant: MultibodyPlant, scene_graph: SceneGraph, snake: SnakeModel) -> None:
    """Excludes contact among the arm's links (they overlap at the joints by construction)."""
    geometries = plant.CollectRegisteredGeometries(snake.links)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(geometries)
    )


def AddTunnelWalls(
    plant: MultibodyPlant,
    walls: list[np.ndarray],
    *,
    thickness: float,
    height: float,
    contact: SnakeContactProperties = SnakeContactProperties(),
) -> list[GeometryId]:
    """Welds each wall polyline, thickened by `thickness`/2, to the world as collision geometry:
    a box along every segment and a vertical cylinder at every vertex (see the module note).

    Returns the collision geometry ids of the walls.
    """
    if not (math.isfinite(thickness) and thickness > 0):
        raise bad_value("wall thickness", thickness, "a thickness > 0 m")
    if not (math.isfinite(height) and height > 0):
        raise bad_value("wall height", height, "a height > 0 m")
    world = plant.world_body()
    half = thickness / 2
    hint = contact.resolution_hint or half
    props = _proximity(contact, False, hint)
    ids = []

    def register(name: str, X_WG: RigidTransform, shape) -> None:
        plant.RegisterVisualGeometry(world, X_WG, shape, name, WALL_COLOR)
        ids.append(plant.RegisterCollisionGeometry(world, X_WG, shape, name, props))

    for w, wall in enumerate(walls):
        wall = np.asarray(wall, dtype=float)
        for i, vertex in enumerate(wall):
            X_WG = RigidTransform([*vertex, 0.0])
            register(f"wall{w}_vertex{i}", X_WG, Cylinder(half, height))
            # Drake's capsule–cylinder distance overestimates by up to ~1e-4 m here (measured);
            # the sphere inside the cylinder, at the plane, gives the in-plane links' exact one.
            ids.append(
                plant.RegisterCollisionGeometry(world, X_WG, Sphere(half), f"wall{w}_tip{i}", props)
            )
        for i, (a, b) in enumerate(zip(wall[:-1], wall[1:])):
            along = b - a
            angle = math.atan2(along[1], along[0])
            X_WG = RigidTransform(RotationMatrix.MakeZRotation(angle), [*(a + b) / 2, 0.0])
            register(f"wall{w}_segment{i}", X_WG, Box(float(np.hypot(*along)), thickness, height))
    return ids


def snake_positions(x0: np.ndarray, phi: np.ndarray, psi1=None) -> np.ndarray:
    """The plant's positions [x0, y0, ψ1, φ1 … φn] from the base point(s) x0 (…, 2) and the
    joint angles φ (…, n) of `workbench.kinematics.snake` (ψ1 = 0 unless given)."""
    x0 = np.asarray(x0, dtype=float)
    phi = np.asarray(phi, dtype=float)
    psi = np.zeros(phi.shape[:-1] + (1,)) if psi1 is None else np.asarray(psi1, float)[..., None]
    return np.concatenate([x0, psi, phi], axis=-1)
