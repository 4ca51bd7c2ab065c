"""Calibrating Drake's contact to the dissertation's law (9): N = c·Δz + k·Δż.

Hydroelastic contact (rigid tool in a compliant tissue of modulus E) gives a normal force
F(δ) = E·φ(δ): linear in E, with a shape φ set by the geometry alone. For the rigid r = 0.03 m
tool in the compliant R = 0.12 m sphere, φ(δ) ≈ 0.60·δ² (drake 1.51, default hints; the
closed form of a paraboloid cap, π·r_eff·δ²/R with 1/r_eff = 1/r + 1/R, gives 0.63): the
force is quadratic in depth, so it equals c·δ at ONE depth only, `config.operating_depth`.
The calibration is friction-free (the pressure force); with friction, SAP's stiction on the
tilted faces of the patch takes −4.4 % of the normal load (f = 0.25, tool still from rest).
On the zSurface the contact is calibrated at the domain centre; the force at a given depth
follows the local curvature elsewhere (at 2 mm: 20.3 N in the valley (x0, y0), 16.7 N at
(0.3, 0.7)), as any area contact does.
`calibrate_hydroelastic_modulus` measures φ at that depth with Drake's own contact surface
(SceneGraph's ComputeContactSurfaces, integrated with SAP's one-point-per-face quadrature) at a
reference modulus and scales: E = c·δ₀ / φ(δ₀).

Damping. SAP ignores hunt_crossley_dissipation; each contact-surface face f becomes a
constraint of stiffness k_f = A_f·g_f (area × effective pressure gradient) and dissipation
time scale τ = τ_tissue + τ_tool, its force k_f·(δ_f + τ·δ̇_f). Moving the tool along the normal
ν adds a normal force τ·K·δ̇ with K = Σ_f k_f (n_f·ν)², the patch's tangent stiffness, ≈ 2·c at
δ₀ because F ∝ δ². `calibrate_hydroelastic_relaxation_time` returns τ = k / K(δ₀) (the tool's
τ is 0), so the damping is exactly k at the operating depth and grows like K ∝ δ elsewhere.

Kelvin–Voigt (Drake point contact under SAP) needs no calibration: fn = k_p·(δ + τ·δ̇) with
k_p = c and τ = k/c exactly (see `materials`).

`static_normal_force` is the independent check: the plant's own contact results (SAP) for a
tool held at a depth, with either model, with or without bone.
"""

import contextlib
import functools
import hashlib
import importlib.metadata
import json
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from pydrake.geometry import HydroelasticContactRepresentation, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from workbench.contact.config import TOOL_SPHERE_RADIUS, ContactConfig
from workbench.contact.forces import contact_forces_on_body
from workbench.contact.materials import (
    RegisterSoftCollision,
    soft_properties,
    tissue_shape,
    tool_properties,
)
from workbench.contact.meshes import Region
from workbench.contact.surfaces import Surface
from workbench.errors import bad_value

# Modulus at which the force shape φ is measured [Pa]; any value works (F is linear in E).
_REFERENCE_MODULUS = 1.0e6

# The probe tool is very heavy so that one SAP step barely moves it: its contact impulse is
# then the static force to ~1e-7 relative.
_PROBE_TOOL_MASS = 1.0e6


@dataclass(frozen=True)
class ContactParameters:
    """What AddTissue gives Drake: tissue modulus [Pa] (None for Kelvin–Voigt) and τ [s]."""

    modulus: float | None
    relaxation_time: float


@dataclass
class _Probe:
    diagram: object
    plant: object
    context: object
    tool_id: object
    p_WS: np.ndarray
    nu_W: np.ndarray
    joint: object

    def press(self, depth: float) -> None:
        """Holds the tool `depth` [m] deep (the prismatic joint's translation)."""
        if not depth >= 0.0:
            raise bad_value("depth", depth, "must be >= 0 m")
        self.joint.set_translation(self.context, depth)


def _build_probe(
    surface: Surface,
    config: ContactConfig,
    tool_radius: float,
    depth: float,
    register,
    at: tuple | None = None,
) -> _Probe:
    """A plant with the tissue (via `register(plant)`) and a heavy tool sphere on a prismatic
    joint along the surface normal ν, its centre at p_S + ν·(r − depth)."""
    if not depth >= 0.0:
        raise bad_value("depth", depth, "must be >= 0 m")
    p_WS, nu_W = surface.reference_contact() if at is None else surface.point_and_normal(*at)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=1e-3,
            discrete_contact_approximation="sap",
            contact_model="hydroelastic_with_fallback",
            use_sampled_output_ports=False,
        ),
        builder,
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    register(plant)
    tool = plant.AddRigidBody(
        "probe_tool", SpatialInertia.SolidSphereWithMass(_PROBE_TOOL_MASS, tool_radius)
    )
    tool_id = plant.RegisterCollisionGeometry(
        tool, RigidTransform(), Sphere(tool_radius), "probe_tool", tool_properties(config)
    )
    touching = plant.AddFrame(
        FixedOffsetFrame("touching", plant.world_frame(), RigidTransform(p_WS + nu_W * tool_radius))
    )
    joint = plant.AddJoint(PrismaticJoint("press", touching, tool.body_frame(), -nu_W))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    probe = _Probe(
        diagram, plant, plant.GetMyMutableContextFromRoot(context), tool_id, p_WS, nu_W, joint
    )
    probe.press(depth)
    return probe


def _hydroelastic_shape(
    surface: Surface,
    tool_radius: float,
    depth: float,
    config: ContactConfig,
    region: Region | None = None,
) -> tuple[float, float]:
    """(F/E [m²], K/E [m]) of the tissue alone at `depth`, from Drake's contact surfaces;
    a zSurface slab meshed over `region` only, if given (the tissue's own)."""
    mesh_fields = tuple(getattr(config, name) for name in _MESH_FIELDS)
    if region is not None:
        mesh_fields += (tuple(float(v) for v in region),)
    return _cached_hydroelastic_shape(surface, float(tool_radius), float(depth), mesh_fields)


# Only these fields shape the tissue mesh; keying the cache on them lets calls that differ in
# c, k, f share one Drake computation.
_MESH_FIELDS = (
    "tissue_thickness",
    "tissue_resolution_hint",
    "tool_resolution_hint",
    "slab_spacing",
    "default_slab_thickness",
)


@functools.lru_cache(maxsize=64)
def _cached_hydroelastic_shape(
    surface: Surface, tool_radius: float, depth: float, mesh_fields: tuple
) -> tuple[float, float]:
    """The shape from the calibration cache on disk, else measured and stored there: a
    sweep's every hydroelastic case needs it, and measuring it builds the tissue mesh a second
    time (the zSurface slab: ~15 s)."""
    return _stored_shapes(surface, tool_radius, [depth], mesh_fields)[0]


def _stored_shapes(
    surface: Surface, tool_radius: float, depths: list[float], mesh_fields: tuple
) -> list[tuple[float, float]]:
    """The shapes at `depths` from the calibration cache on disk; those it lacks measured on
    one probe (one tissue mesh built) and stored."""
    paths = [_shape_cache_path(surface, tool_radius, d, mesh_fields) for d in depths]
    shapes = [_read_shape(path) for path in paths]
    missing = [k for k, shape in enumerate(shapes) if shape is None]
    if missing:
        measured = _measure_hydroelastic_shapes(
            surface, tool_radius, [depths[k] for k in missing], mesh_fields
        )
        for k, shape in zip(missing, measured):
            _write_shape(paths[k], shape)
            shapes[k] = shape
    return shapes


def _shape_cache_path(surface, tool_radius: float, depth: float, mesh_fields: tuple) -> Path:
    """The file of one shape, named by everything that could change it: the inputs, Drake's
    version and the workbench's source (any edit recalibrates)."""
    from workbench.contact.meshes import cache_directory
    from workbench.sweeps.cache import code_digest

    material = repr((surface, tool_radius, depth, mesh_fields, _drake_version(), code_digest()))
    key = hashlib.sha256(material.encode("utf-8")).hexdigest()
    return cache_directory("calibration") / f"{key}.json"


def _drake_version() -> str:
    return importlib.metadata.version("drake")


def _read_shape(path: Path) -> tuple[float, float] | None:
    """The stored (F/E, K/E), or None when there is none or it is not a well-formed entry of
    this key (it is then recomputed, never trusted)."""
    try:
        entry = json.loads(path.read_text(encoding="utf-8"))
        shape = (entry["force_per_modulus"], entry["stiffness_per_modulus"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    ok = entry.get("key") == path.stem and all(
        type(v) is float and math.isfinite(v) and v > 0.0 for v in shape
    )
    return shape if ok else None


def _write_shape(path: Path, shape: tuple[float, float]) -> None:
    """Stores the shape atomically; a cache that cannot be written only costs time."""
    entry = {"key": path.stem, "force_per_modulus": shape[0], "stiffness_per_modulus": shape[1]}
    temp = path.with_name(f".{path.stem}.{os.getpid()}.tmp")
    try:
        temp.write_text(json.dumps(entry), encoding="utf-8")
        os.replace(temp, path)
    except OSError:
        with contextlib.suppress(OSError):
            temp.unlink()


def _measure_hydroelastic_shapes(
    surface: Surface, tool_radius: float, depths, mesh_fields: tuple
) -> list[tuple[float, float]]:
    """(F/E, K/E) at each of `depths`, one probe pressed to each in turn."""
    config = ContactConfig(model="hydroelastic", **dict(zip(_MESH_FIELDS, mesh_fields)))
    region = mesh_fields[len(_MESH_FIELDS)] if len(mesh_fields) > len(_MESH_FIELDS) else None
    tissue = tissue_shape(surface, config, region)

    def register(plant):
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            tissue.X_WG,
            tissue.shape,
            "tissue",
            soft_properties(config, relaxation_time=0.0, modulus=_REFERENCE_MODULUS),
        )

    probe = _build_probe(surface, config, tool_radius, depths[0], register)
    shapes = []
    for depth in depths:
        probe.press(depth)
        shapes.append(_shape_of(probe, depth))
    return shapes


def _shape_of(probe: _Probe, depth: float) -> tuple[float, float]:
    query = probe.plant.get_geometry_query_input_port().Eval(probe.context)
    force, stiffness = 0.0, 0.0
    for s in query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon):
        tool_is_M = s.id_M() == probe.tool_id
        if not tool_is_M and s.id_N() != probe.tool_id:
            continue
        field = s.poly_e_MN()
        for f in range(s.num_faces()):
            n_W = s.face_normal(f)  # out of N, into M: the pressure pushes M along +n
            area = s.area(f)
            pressure = field.EvaluateCartesian(f, s.centroid(f))
            g = s.EvaluateGradE_N_W(f).dot(-n_W) if tool_is_M else s.EvaluateGradE_M_W(f).dot(n_W)
            cos = float(n_W.dot(probe.nu_W)) * (1.0 if tool_is_M else -1.0)
            force += area * pressure * cos
            stiffness += area * g * cos**2
    if force <= 0.0:
        raise bad_value("depth", depth, "gives no contact between tool and tissue")
    return force / _REFERENCE_MODULUS, stiffness / _REFERENCE_MODULUS


def calibrate_hydroelastic_moduli(
    surface: Surface,
    tool_radius: float,
    depths,
    stiffness: float,
    config: ContactConfig | None = None,
) -> np.ndarray:
    """`calibrate_hydroelastic_modulus` at each operating depth of `depths` [m], the missing
    shapes measured with one probe (a tissue mesh built once), the rest from the cache."""
    config = ContactConfig() if config is None else config
    mesh_fields = tuple(getattr(config, name) for name in _MESH_FIELDS)
    depths = [float(d) for d in depths]
    shapes = _stored_shapes(surface, float(tool_radius), depths, mesh_fields)
    return np.array([stiffness * d / shape[0] for d, shape in zip(depths, shapes)])


def calibrate_hydroelastic_modulus(
    surface: Surface,
    tool_radius: float,
    depth: float,
    stiffness: float,
    config: ContactConfig | None = None,
    region: Region | None = None,
) -> float:
    """Hydroelastic modulus E [Pa] whose static normal force at `depth` [m] is stiffness·depth.

    Args:
        surface: the work surface; contact is at its `reference_contact()` point (sphere top,
            zSurface domain centre), tool axis along the surface normal.
        tool_radius: radius of the rigid tool sphere [m].
        depth: penetration Δz of the tool along the normal [m] (config.operating_depth).
        stiffness: c of law (9) [N/m].
        config: mesh resolution hints and tissue thickness (default ContactConfig()).
        region: the zSurface slab's region, as the tissue is registered (`AddTissue`).
    """
    config = ContactConfig() if config is None else config
    force_per_modulus, _ = _hydroelastic_shape(surface, tool_radius, depth, config, region)
    return stiffness * depth / force_per_modulus


def calibrate_hydroelastic_relaxation_time(
    surface: Surface,
    tool_radius: float,
    depth: float,
    stiffness: float,
    damping: float,
    config: ContactConfig | None = None,
    region: Region | None = None,
) -> float:
    """Tissue relaxation time τ [s] giving normal damping `damping` [N·s/m] at `depth` [m].

    τ = k / K(δ₀), K the SAP tangent stiffness of the calibrated patch along the normal (see
    the module docstring). Arguments as for `calibrate_hydroelastic_modulus`.
    """
    config = ContactConfig() if config is None else config
    force_per_modulus, stiffness_per_modulus = _hydroelastic_shape(
        surface, tool_radius, depth, config, region
    )
    modulus = stiffness * depth / force_per_modulus
    return damping / (stiffness_per_modulus * modulus)


def contact_parameters(
    surface: Surface,
    config: ContactConfig,
    tool_radius: float = TOOL_SPHERE_RADIUS,
    region: Region | None = None,
) -> ContactParameters:
    """Tissue modulus and relaxation time that realise `config` in Drake (see module doc),
    for a zSurface slab meshed over `region` only, if given."""
    config.validate(surface)
    if config.model == "kelvin_voigt":
        return ContactParameters(None, config.damping / config.stiffness)
    args = (surface, tool_radius, config.operating_depth, config.stiffness)
    return ContactParameters(
        calibrate_hydroelastic_modulus(*args, config, region),
        calibrate_hydroelastic_relaxation_time(*args, config.damping, config, region),
    )


def static_normal_force(surface: Surface, config: ContactConfig, depth: float, **kwargs) -> float:
    """Normal force [N] on a still tool sphere held `depth` [m] deep, from the plant's contact
    results under SAP: tissue and bone (if any) as AddTissue registers them. Keyword
    arguments as for `static_normal_forces`."""
    return float(static_normal_forces(surface, config, [depth], **kwargs)[0])


def static_normal_forces(
    surface: Surface,
    config: ContactConfig,
    depths,
    *,
    tool_radius: float = TOOL_SPHERE_RADIUS,
    at: tuple | None = None,
    include_friction: bool = False,
    region: Region | None = None,
) -> np.ndarray:
    """`static_normal_force` at each of `depths` [m], one probe built for all of them (a
    tissue mesh costs seconds to build; moving the tool costs nothing).

    Args:
        at: where to press, (α, β) on the sphere or (x, y) on the zSurface; default the
            surface's `reference_contact()`.
        include_friction: keep config.friction. By default friction is set to 0, so the
            result is the normal law itself. With friction, SAP's stiction on the tilted
            faces of a hydroelastic patch takes part of the load along the normal
            (−4.4 % at f = 0.25 on the sphere from rest); point contact is unaffected.
        region: the zSurface slab meshed over this region only, as `AddTissue(near=…)`
            registers it (calibrated on it).
    """
    depths = np.atleast_1d(np.asarray(depths, dtype=float))
    if depths.ndim != 1 or depths.size == 0:  # checked before the tissue is calibrated
        raise bad_value("depths", depths.tolist(), "a non-empty list of depths [m]")
    for depth in depths:
        if not depth >= 0.0:
            raise bad_value("depth", float(depth), "must be >= 0 m")
    if not include_friction:
        config = replace(config, friction=0.0)
    parameters = contact_parameters(surface, config, tool_radius, region)

    def register(plant):
        RegisterSoftCollision(
            plant,
            surface,
            config,
            modulus=parameters.modulus,
            relaxation_time=parameters.relaxation_time,
            region=region,
        )

    probe = _build_probe(surface, config, tool_radius, depths[0], register, at)
    forces = []
    for depth in depths:
        probe.press(depth)
        forces.append(tool_normal_force(probe.plant, probe.context, probe.tool_id, probe.nu_W))
    return np.array(forces)


def tool_normal_force(plant, plant_context, tool_id, nu_W: np.ndarray) -> float:
    """Σ of contact forces on the tool geometry along ν [N], from the plant's contact results."""
    results = plant.get_contact_results_output_port().Eval(plant_context)
    inspector = plant.get_geometry_query_input_port().Eval(plant_context).inspector()
    tool_body = plant.GetBodyFromFrameId(inspector.GetFrameId(tool_id)).index()
    forces = contact_forces_on_body(results, tool_body, {tool_id})
    force_W = np.sum([f for f, _ in forces], axis=0) if forces else np.zeros(3)
    return float(force_W.dot(nu_W))
