"""Proximity properties and collision shapes of tool, tissue and bone, for both contact models.

The low layer of `workbench.contact`: `calibration` and `tissue` build on it. How Drake combines
the properties of two geometries in contact (drake `multibody/plant/contact_properties.cc`):

- point stiffness: in series, k = k₁k₂/(k₁ + k₂);
- relaxation time τ (the only dissipation SAP uses; it ignores hunt_crossley_dissipation):
  summed, τ = τ₁ + τ₂; the default when unset is 0.1 s per geometry;
- Coulomb friction: μ = 2μ₁μ₂/(μ₁ + μ₂), so equal values give that value.

The tool is rigid. For point contact it carries a large finite stiffness (Drake's contact
point weighting divides by k₁ + k₂, so an infinite one gives NaN) and the tissue's own
stiffness is raised so the series value is exactly c; its relaxation time is 0, so the pair's
τ is the tissue's.
"""

from dataclasses import dataclass

from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Mesh,
    ProximityProperties,
    Shape,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction

from workbench.contact.config import ContactConfig
from workbench.contact.meshes import Region, zsurface_slab_vtk
from workbench.contact.surfaces import SphereSurface, Surface
from workbench.errors import WorkbenchInputError, bad_value

# Tool point stiffness relative to the stiffest partner it meets (bone). Any finite value
# works: the partner's own stiffness is corrected so the series value is exact.
_TOOL_STIFFNESS_MARGIN = 1.0e4


def tool_point_stiffness(config: ContactConfig) -> float:
    """Point stiffness of the (rigid) tool [N/m]: far stiffer than tissue or bone."""
    return _TOOL_STIFFNESS_MARGIN * config.stiffness * config.bone_stiffness_factor


def partner_point_stiffness(pair_stiffness: float, config: ContactConfig) -> float:
    """Per-geometry stiffness that, in series with the tool's, gives exactly `pair_stiffness`."""
    k_tool = tool_point_stiffness(config)
    return pair_stiffness * k_tool / (k_tool - pair_stiffness)


def _friction(config: ContactConfig) -> CoulombFriction:
    # Drake's static coefficient only matters for TAMSI; law (10) has one f.
    return CoulombFriction(static_friction=config.friction, dynamic_friction=config.friction)


def tool_properties(config: ContactConfig) -> ProximityProperties:
    """Rigid tool: rigid hydroelastic (hydroelastic model) and stiff point contact, τ = 0."""
    props = ProximityProperties()
    AddContactMaterial(
        point_stiffness=float(tool_point_stiffness(config)),
        friction=_friction(config),
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", 0.0)
    if config.model == "hydroelastic":
        AddRigidHydroelasticProperties(float(config.tool_resolution_hint), props)
    return props


def soft_properties(
    config: ContactConfig,
    *,
    relaxation_time: float,
    modulus: float | None = None,
    point_stiffness: float | None = None,
    resolution_hint: float | None = None,
) -> ProximityProperties:
    """Tissue or bone: compliant hydroelastic with `modulus` [Pa], or point contact whose
    series stiffness with the tool is `point_stiffness` [N/m]; relaxation time [s]."""
    props = ProximityProperties()
    if config.model == "hydroelastic":
        hint = config.tissue_resolution_hint if resolution_hint is None else resolution_hint
        AddCompliantHydroelasticProperties(float(hint), float(modulus), props)
        AddContactMaterial(friction=_friction(config), properties=props)
    else:
        AddContactMaterial(
            point_stiffness=float(partner_point_stiffness(point_stiffness, config)),
            friction=_friction(config),
            properties=props,
        )
    props.AddProperty("material", "relaxation_time", float(relaxation_time))
    return props


@dataclass(frozen=True)
class SoftShape:
    """A tissue or bone collision shape, its pose in W and its pressure-gradient scale.

    `gradient_per_modulus` is the hydroelastic pressure gradient per unit modulus [1/m]
    (1/R for a compliant sphere, 2/thickness for the slab), used to make bone a fixed factor
    stiffer than tissue.
    """

    shape: Shape
    X_WG: RigidTransform
    gradient_per_modulus: float


def tissue_shape(
    surface: Surface, config: ContactConfig, region: Region | None = None
) -> SoftShape:
    """The tissue body: the full sphere, or the zSurface slab (see `meshes`), only over
    `region` if one is given (`meshes.slab_region`)."""
    if isinstance(surface, SphereSurface):
        return SoftShape(Sphere(surface.radius), RigidTransform(surface.p_WC), 1.0 / surface.radius)
    if config.model != "hydroelastic":
        raise _kelvin_voigt_zsurface_error()
    # With bone, the slab is twice the tissue thickness so that its pressure rises all the
    # way down to the bone (the pressure of a slab peaks at its middle layer).
    thickness = (
        config.default_slab_thickness
        if config.tissue_thickness is None
        else 2.0 * config.tissue_thickness
    )
    path = zsurface_slab_vtk(surface, thickness, config.slab_spacing, region=region)
    return SoftShape(Mesh(str(path)), RigidTransform(), 2.0 / thickness)


def bone_shape(
    surface: Surface, config: ContactConfig, region: Region | None = None
) -> SoftShape | None:
    """The bone body nested in the tissue, or None for tissue of unbounded thickness."""
    t = config.tissue_thickness
    if t is None:
        return None
    if isinstance(surface, SphereSurface):
        if t >= surface.radius:
            raise bad_value(
                "contact.tissue_thickness", t, f"must be < the sphere radius {surface.radius} m"
            )
        radius = surface.radius - t
        return SoftShape(Sphere(radius), RigidTransform(surface.p_WC), 1.0 / radius)
    if config.model != "hydroelastic":
        raise _kelvin_voigt_zsurface_error()
    thickness = config.default_slab_thickness
    path = zsurface_slab_vtk(surface, thickness, config.slab_spacing, top_offset=t, region=region)
    return SoftShape(Mesh(str(path)), RigidTransform(), 2.0 / thickness)


def _kelvin_voigt_zsurface_error() -> WorkbenchInputError:
    return WorkbenchInputError(
        "contact.model = 'kelvin_voigt' is not available for the zSurface: Drake point contact "
        "against a Mesh uses the mesh's convex hull, not the height field; "
        "use contact.model = 'hydroelastic'"
    )


def RegisterSoftCollision(
    plant,
    surface: Surface,
    config: ContactConfig,
    *,
    modulus: float | None,
    relaxation_time: float,
    body=None,
    region: Region | None = None,
) -> tuple:
    """Registers tissue (and bone) collision geometry on `body` (default: the world body,
    whose frame `body`'s must match at the default state); returns their ids. A zSurface
    slab is meshed over `region` only, if given (`meshes.slab_region`).

    Tissue: `modulus` [Pa] (hydroelastic) or series stiffness c (Kelvin–Voigt). Bone: a
    pressure gradient (hydroelastic) or point stiffness (Kelvin–Voigt) `bone_stiffness_factor`
    times the tissue's. Both share `relaxation_time` [s]. Returns (tissue_id, bone_id or None).
    """
    body = plant.world_body() if body is None else body
    tissue = tissue_shape(surface, config, region)
    tissue_id = plant.RegisterCollisionGeometry(
        body,
        tissue.X_WG,
        tissue.shape,
        "tissue",
        soft_properties(
            config,
            relaxation_time=relaxation_time,
            modulus=modulus,
            point_stiffness=config.stiffness,
        ),
    )
    bone = bone_shape(surface, config, region)
    if bone is None:
        return tissue_id, None
    bone_modulus = None
    if modulus is not None:
        # Same gradient ratio wherever the bone is: E_b·g_b = factor·E·g_t.
        bone_modulus = (
            config.bone_stiffness_factor
            * modulus
            * tissue.gradient_per_modulus
            / bone.gradient_per_modulus
        )
    bone_id = plant.RegisterCollisionGeometry(
        body,
        bone.X_WG,
        bone.shape,
        "bone",
        soft_properties(
            config,
            relaxation_time=relaxation_time,
            modulus=bone_modulus,
            point_stiffness=config.bone_stiffness_factor * config.stiffness,
        ),
    )
    return tissue_id, bone_id
