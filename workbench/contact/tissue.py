"""The massage tissue and the tool's contact geometry (dissertation §1.2.4, law 9–10).

Two contact models (`ContactConfig.model`):

- "hydroelastic" (default): the tissue is a compliant hydroelastic body, the tool rigid. The
  modulus E is calibrated (see `calibration`) so that the static normal force at
  `operating_depth` δ₀ is c·δ₀; since the force of a sphere pressed into a sphere grows
  ≈ quadratically (≈ 0.60·E·δ² for r = 0.03 m in R = 0.12 m), it equals law (9) at δ₀ only:
  half of it at δ₀/√2, twice at √2·δ₀. The relaxation time τ = k/K(δ₀) (K the SAP tangent
  stiffness of the patch) makes the normal damping k at δ₀. Friction μ = f; on a curved patch
  the friction on the tilted faces also has a component along the normal (≈ ±4 % of N at
  f = 0.25, sign set by the history of slip), which point-contact law (10) does not have.
- "kelvin_voigt": Drake point contact under SAP is fn = k_p·(δ + τ·δ̇) (δ at the end of the
  step); with the per-geometry values of `materials` k_p = c and τ = k/c exactly: law (9).
  Friction: SAP regularises Coulomb friction itself, near stiction, with a slip-velocity
  scale from its own near-rigid regularisation rather than (10)'s fixed v_f; above that, both
  are −f·N·v/|v|. Not available on the zSurface (Drake point contact against a Mesh uses its
  convex hull).

Tissue over bone (`tissue_thickness` = t), as UM's hollow tissue body nested over a solid bone
body: a bone geometry inside the tissue whose surface lies t below the tissue's. On the
sphere, the bone is a sphere of radius R − t; on the zSurface, a slab whose top is the surface
lowered by t (the tissue slab is then 2t thick, so its pressure rises all the way to the bone).
The tissue keeps acting below t (as UM's shell did, the tool is in both bodies at once) and
the bone adds its own force, `bone_stiffness_factor` × stiffer: its point stiffness
(Kelvin–Voigt) or its pressure gradient (hydroelastic) is that factor times the tissue's.

The stand under the sphere is visual only, so it can never touch the tool.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Cylinder, GeometryId, Mesh, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
from pydrake.multibody.tree import RigidBody

from workbench.contact.calibration import TOOL_SPHERE_RADIUS, contact_parameters
from workbench.contact.config import ContactConfig
from workbench.contact.materials import RegisterSoftCollision, tool_properties
from workbench.contact.meshes import slab_region, snap_region, zsurface_visual_obj
from workbench.contact.surfaces import SphereSurface, Surface, ZSurface
from workbench.errors import WorkbenchInputError

_SKIN_RGBA = np.array([0.93, 0.72, 0.62, 1.0])
_STAND_RGBA = np.array([0.45, 0.45, 0.5, 1.0])
_STAND_RADIUS = 0.05  # [m]; the stand reaches from the floor z = 0 to the sphere's bottom


@dataclass(frozen=True)
class TissueHandles:
    """What AddTissue registered and the Drake parameters it chose.

    Attributes:
        tissue: collision geometry of the tissue.
        bone: collision geometry of the bone, or None for unbounded tissue.
        modulus: tissue hydroelastic modulus [Pa]; None for Kelvin–Voigt.
        relaxation_time: tissue (and bone) relaxation time [s].
    """

    tissue: GeometryId
    bone: GeometryId | None
    modulus: float | None
    relaxation_time: float


def _check_plant(plant: MultibodyPlant) -> None:
    if plant.is_finalized():
        raise RuntimeError("AddTissue/AddToolSphereContact must be called before Finalize()")
    if (
        plant.time_step() <= 0.0
        or plant.get_discrete_contact_approximation() != DiscreteContactApproximation.kSap
    ):
        raise WorkbenchInputError(
            "the contact law (9) is realised only by a discrete MultibodyPlant with "
            "discrete_contact_approximation = 'sap' (its relaxation-time dissipation); "
            f"got time_step = {plant.time_step()}, approximation = "
            f"{plant.get_discrete_contact_approximation()}"
        )


def AddTissue(
    plant: MultibodyPlant,
    surface: Surface,
    config: ContactConfig,
    *,
    tool_radius: float = TOOL_SPHERE_RADIUS,
    body=None,
    near=None,
) -> TissueHandles:
    """Registers the tissue (and bone) on the world body, with a visual and, for the sphere,
    its stand. Call before Finalize, on a discrete SAP plant.

    Args:
        surface: SphereSurface or ZSurface.
        config: contact settings (validated here).
        tool_radius: radius of the tool sphere the hydroelastic calibration assumes [m].
        body: a body to carry the tissue instead (e.g. one that breathes); its frame must
            coincide with the world's at the default state. The stand stays on the world.
        near: (K, 2+) points [m] whose x, y the tool visits (a planned path). The zSurface
            slab is then meshed only around them (`meshes.slab_region`), with the same
            pressure wherever the tool meets it: a 134,400-tetrahedron slab costs ~15 s to
            register and to put in a context, the piece under a section a tenth of that.
    """
    config.validate(surface)
    _check_plant(plant)
    region = _slab_region(surface, config, tool_radius, near)
    parameters = contact_parameters(surface, config, tool_radius, region)
    tissue_id, bone_id = RegisterSoftCollision(
        plant,
        surface,
        config,
        modulus=parameters.modulus,
        relaxation_time=parameters.relaxation_time,
        body=body,
        region=region,
    )
    world = plant.world_body()
    carrier = world if body is None else body
    if isinstance(surface, SphereSurface):
        plant.RegisterVisualGeometry(
            carrier,
            RigidTransform(surface.p_WC),
            Sphere(surface.radius),
            "tissue_visual",
            _SKIN_RGBA,
        )
        stand_height = surface.p_WC[2] - surface.radius
        if stand_height > 0.0:
            plant.RegisterVisualGeometry(
                world,
                RigidTransform(surface.p_WC - [0.0, 0.0, surface.radius + 0.5 * stand_height]),
                Cylinder(_STAND_RADIUS, stand_height),
                "stand_visual",
                _STAND_RGBA,
            )
    else:
        plant.RegisterVisualGeometry(
            carrier,
            RigidTransform(),
            Mesh(str(zsurface_visual_obj(surface, config.slab_spacing))),
            "tissue_visual",
            _SKIN_RGBA,
        )
    return TissueHandles(tissue_id, bone_id, parameters.modulus, parameters.relaxation_time)


def _slab_region(surface, config: ContactConfig, tool_radius: float, near):
    """The zSurface slab's region for a tool that visits `near`, or None (the whole slab).

    The margin is the tool's reach from its path (radius and one cell), one cell of snap,
    and the slab's thickness (its deepest vertex lies half of it from the top and bottom
    faces, so half of it spare; see `meshes.slab_region`). Tissue over bone keeps the
    whole slab: the bone's modulus follows the tissue's by the slabs' nominal gradients,
    and on a piece the two largest depths H differ from the whole slabs' by different
    factors (a force on the bone 0.08 % off at 5 mm, 4 mm of tissue).
    """
    if (
        near is None
        or not isinstance(surface, ZSurface)
        or config.model != "hydroelastic"
        or config.tissue_thickness is not None
    ):
        return None
    margin = tool_radius + 2.0 * config.slab_spacing + config.default_slab_thickness
    region = slab_region(surface, np.asarray(near, dtype=float)[:, :2], margin)
    return snap_region(surface, config.slab_spacing, region)


def AddToolSphereContact(
    plant: MultibodyPlant,
    body: RigidBody,
    X_BG: RigidTransform,
    radius: float,
    config: ContactConfig,
) -> GeometryId:
    """Registers the rigid tool sphere's collision geometry on `body` at pose X_BG.

    Rigid hydroelastic (hydroelastic model) with a stiff point stiffness and τ = 0, so that
    the pair's stiffness and dissipation are the tissue's (see `materials`). Before Finalize.
    """
    config.validate()
    _check_plant(plant)
    return plant.RegisterCollisionGeometry(
        body, X_BG, Sphere(radius), "tool_sphere", tool_properties(config)
    )
