"""Tests of the work surfaces and the two contact models (dissertation §1.2.3–1.2.4, law 9–10)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.geometry import Role, VolumeMesh
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from workbench.contact.calibration import (
    calibrate_hydroelastic_modulus,
    contact_parameters,
    static_normal_force,
    static_normal_forces,
)
from workbench.contact.config import ContactConfig
from workbench.contact.meshes import (
    boundary_vertex_mask,
    slab_region,
    slab_vertices_and_tetrahedra,
    zsurface_slab_vtk,
)
from workbench.contact.surfaces import SphereSurface, ZSurface
from workbench.contact.tissue import AddTissue, AddToolSphereContact
from workbench.errors import WorkbenchInputError

C, K, F = 10000.0, 100.0, 0.25  # law (9)–(10)
TOOL_RADIUS = 0.03
TIME_STEP = 1e-3
SPHERE = SphereSurface()
# A patch of the zSurface around its domain centre: the same height field, a small mesh.
Z_PATCH = ZSurface(x_min=-0.1, x_max=0.1, y_min=0.4, y_max=0.6)


# --- configuration -------------------------------------------------------------------------


def test_default_config_is_the_dissertations_law():
    config = ContactConfig()
    config.validate()
    assert (config.model, config.stiffness, config.damping, config.friction) == (
        "hydroelastic",
        C,
        K,
        F,
    )
    assert config.operating_depth == 0.002 and config.tissue_thickness is None


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("model", "hertz", r"contact.model = 'hertz': must be one of hydroelastic, kelvin_voigt"),
        (
            "operating_depth",
            -0.001,
            r"contact.operating_depth = -0.001: a depth in \[0.0001, 0.03\] m",
        ),
        ("stiffness", 0.0, r"contact.stiffness = 0.0: a stiffness in \[1, 1e\+08\] N/m"),
        ("damping", -1.0, r"contact.damping = -1.0: a damping in \[0, 100000\] N·s/m"),
        ("friction", -0.1, r"contact.friction = -0.1: a coefficient in \[0, 10\]"),
        (
            "tissue_thickness",
            -0.005,
            r"contact.tissue_thickness = -0.005: a thickness in \[0.0001, 0.1\] m",
        ),
        (
            "bone_stiffness_factor",
            0.5,
            r"contact.bone_stiffness_factor = 0.5: a factor in \(1, 10000\]",
        ),
        (
            "tissue_resolution_hint",
            float("nan"),
            r"contact.tissue_resolution_hint = nan: .*\[0.0001, 0.25\] m",
        ),
    ],
)
def test_config_validate_names_field_value_and_allowed(field, value, message):
    config = ContactConfig(**{field: value})
    with pytest.raises(WorkbenchInputError, match=message):
        config.validate()


# --- surfaces ------------------------------------------------------------------------------


def test_sphere_parametrisation_normals_and_distance():
    alpha, beta = np.meshgrid(np.linspace(-1.5, 1.5, 7), np.linspace(0.0, 6.0, 5))
    p = SPHERE.point(alpha, beta)
    assert p.shape == alpha.shape + (3,)
    assert_allclose(SPHERE.signed_distance(p), 0.0, atol=1e-15)
    assert_allclose(SPHERE.point(0.0, 0.0), [0.4, 0.0, 0.42])  # α = 0 is the top
    n = SPHERE.normal(p)
    assert_allclose(np.linalg.norm(n, axis=-1), 1.0)
    h = 1e-6
    for tangent in (
        (SPHERE.point(alpha + h, beta) - SPHERE.point(alpha - h, beta)) / (2 * h),
        (SPHERE.point(alpha, beta + h) - SPHERE.point(alpha, beta - h)) / (2 * h),
    ):
        assert_allclose(np.einsum("...i,...i", n, tangent), 0.0, atol=1e-8)
    assert_allclose(SPHERE.signed_distance([0.4, 0.0, 0.3]), -0.12)
    with pytest.raises(WorkbenchInputError, match=r"alpha = 2.0: must lie in \[-pi/2, pi/2\]"):
        SPHERE.point(2.0, 0.0)


def test_zsurface_height_gradient_and_normal_against_finite_differences():
    surface = ZSurface()
    x, y = np.meshgrid(np.linspace(-0.69, 0.69, 9), np.linspace(0.11, 0.89, 8))
    assert_allclose(surface.height(-0.15, 0.5), 0.36)  # its minimum, z0
    assert_allclose(
        surface.height(0.2, 0.3),
        0.36 + (2 * np.sin(3 * 0.35) ** 2 + np.sin(7 * -0.2) ** 2) / 30,
    )
    h = 1e-6
    dz_dx = (surface.height(x + h, y) - surface.height(x - h, y)) / (2 * h)
    dz_dy = (surface.height(x, y + h) - surface.height(x, y - h)) / (2 * h)
    assert_allclose(surface.gradient(x, y), np.stack([dz_dx, dz_dy], -1), atol=1e-8)
    n = surface.normal(x, y)
    assert_allclose(np.linalg.norm(n, axis=-1), 1.0)
    assert np.all(n[..., 2] > 0)  # upward
    for tangent in (
        (surface.point(x + h, y) - surface.point(x - h, y)) / (2 * h),
        (surface.point(x, y + h) - surface.point(x, y - h)) / (2 * h),
    ):
        assert_allclose(np.einsum("...i,...i", n, tangent), 0.0, atol=1e-8)


@pytest.mark.parametrize(
    "x, y, message",
    [
        (0.8, 0.5, r"x = 0.8: the zSurface is defined for -0.7 <= x <= 0.7 m"),
        (0.0, 0.05, r"y = 0.05: the zSurface is defined for 0.1 <= y <= 0.9 m"),
        ([0.0, -0.75], 0.5, r"x = -0.75"),
    ],
)
def test_zsurface_outside_domain_raises(x, y, message):
    with pytest.raises(WorkbenchInputError, match=message):
        ZSurface().normal(x, y)


# --- the zSurface slab mesh ----------------------------------------------------------------


def test_zsurface_slab_loads_as_compliant_volume_mesh_with_interior_vertices():
    config = ContactConfig()
    vertices, tets = slab_vertices_and_tetrahedra(Z_PATCH, 0.04, config.slab_spacing)
    interior = ~boundary_vertex_mask(len(vertices), tets)
    # The middle layer, less its rim: (21 − 2) × (21 − 2) vertices.
    assert interior.sum() == 19 * 19
    top = np.arange(len(vertices)) % 3 == 0
    assert_allclose(vertices[top, 2], Z_PATCH.height(vertices[top, 0], vertices[top, 1]))
    path = zsurface_slab_vtk(Z_PATCH, 0.04, config.slab_spacing)
    assert path == zsurface_slab_vtk(Z_PATCH, 0.04, config.slab_spacing)  # cached, keyed

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(_plant_config(), builder)
    handles = AddTissue(plant, Z_PATCH, config)
    plant.Finalize()
    mesh = scene_graph.model_inspector().maybe_get_hydroelastic_mesh(handles.tissue)
    assert isinstance(mesh, VolumeMesh)  # compliant: Drake keeps a tetrahedral mesh
    assert (mesh.num_vertices(), mesh.num_elements()) == (len(vertices), len(tets))
    assert min(mesh.CalcTetrahedronVolume(e) for e in range(mesh.num_elements())) > 0.0


# A larger piece of the zSurface, coarsely meshed, and a section across it: the slab under
# the section is a small part of the whole.
Z_WIDE = ZSurface(x_min=-0.3, x_max=0.3, y_min=0.2, y_max=0.8)
SECTION = np.column_stack([np.zeros(5), np.linspace(0.45, 0.56, 5)])


def test_a_slab_piece_is_the_whole_slabs_cells_around_the_path():
    spacing = 0.02
    region = slab_region(Z_WIDE, SECTION, margin=0.05)
    assert region == pytest.approx((-0.05, 0.05, 0.4, 0.61))
    whole, whole_tets = slab_vertices_and_tetrahedra(Z_WIDE, 0.04, spacing)
    piece, piece_tets = slab_vertices_and_tetrahedra(Z_WIDE, 0.04, spacing, region=region)
    assert len(piece_tets) == 12 * 6 * 11 < len(whole_tets) / 5  # cells meeting the region
    # The same vertices, bit for bit: the piece's pressure is the whole slab's inside it.
    assert {tuple(v) for v in piece} <= {tuple(v) for v in whole}
    low, high = piece.min(axis=0), piece.max(axis=0)
    assert low[0] <= region[0] and high[0] >= region[1]
    assert low[1] <= region[2] and high[1] >= region[3]
    centre = Z_WIDE.reference_contact()[0]  # the calibration's point is on the piece
    assert low[0] <= centre[0] <= high[0] and low[1] <= centre[1] <= high[1]
    assert zsurface_slab_vtk(Z_WIDE, 0.04, spacing, region=region) != zsurface_slab_vtk(
        Z_WIDE, 0.04, spacing
    )
    # A region at the domain's corner, thinner than a cell: two cells each way, an interior.
    corner, corner_tets = slab_vertices_and_tetrahedra(
        Z_WIDE, 0.04, spacing, region=(0.3, 0.3, 0.795, 0.8)
    )
    assert len(corner_tets) == 12 * 2 * 2
    assert (~boundary_vertex_mask(len(corner), corner_tets)).sum() == 1


@pytest.mark.parametrize("at", [(0.0, 0.45), (0.0, 0.56), (0.01, 0.5)])
def test_a_slab_piece_gives_the_whole_slabs_force_where_the_tool_goes(at):
    """Calibrated on the piece (E scales with its largest depth H), the force anywhere on the
    path is the whole slab's to round-off, at the operating depth and past it; a piece cut
    too close to the path (a margin of one cell) is not."""
    config = ContactConfig(slab_spacing=0.02)
    margin = TOOL_RADIUS + 2 * config.slab_spacing + config.default_slab_thickness
    region = slab_region(Z_WIDE, SECTION, margin)
    for depth in (0.002, 0.005):
        whole = static_normal_force(Z_WIDE, config, depth, at=at)
        piece = static_normal_force(Z_WIDE, config, depth, at=at, region=region)
        assert piece == pytest.approx(whole, rel=1e-10)
    tight = slab_region(Z_WIDE, SECTION, config.slab_spacing)
    cut = static_normal_force(Z_WIDE, config, 0.005, at=at, region=tight)
    assert cut != pytest.approx(whole, rel=1e-3)


def test_tissue_is_meshed_around_the_path_except_over_bone():
    def tissue_elements(config, near):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(_plant_config(), builder)
        handles = AddTissue(plant, Z_WIDE, config, near=near)
        plant.Finalize()
        return scene_graph.model_inspector().maybe_get_hydroelastic_mesh(handles.tissue)

    config = ContactConfig(slab_spacing=0.02)
    whole = tissue_elements(config, None).num_elements()
    assert tissue_elements(config, SECTION).num_elements() < whole / 2
    bone = ContactConfig(slab_spacing=0.02, tissue_thickness=0.004)
    assert tissue_elements(bone, SECTION).num_elements() == whole


@pytest.mark.parametrize("thickness", [None, 0.004], ids=["tissue", "over bone"])
def test_one_probe_moved_through_the_depths_gives_each_depths_own_force(thickness):
    config = ContactConfig(tissue_resolution_hint=0.01, tissue_thickness=thickness)
    depths = [0.0, 0.002, 0.005, 0.003]
    forces = static_normal_forces(SPHERE, config, depths)
    assert forces.tolist() == [static_normal_force(SPHERE, config, d) for d in depths]
    assert forces[0] == 0.0 and forces[2] > forces[3] > forces[1] > 0.0
    with pytest.raises(WorkbenchInputError, match="depth"):
        static_normal_forces(SPHERE, config, [0.002, -0.001])


@pytest.mark.parametrize("depths", [[], [[0.001, 0.002]]], ids=["empty", "2-D"])
def test_static_normal_forces_refuses_a_depth_list_that_is_not_one(depths):
    with pytest.raises(WorkbenchInputError, match=r"^depths = .*a non-empty list of depths"):
        static_normal_forces(SPHERE, ContactConfig(), depths)


def test_kelvin_voigt_on_zsurface_is_refused():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(_plant_config(), builder)
    with pytest.raises(WorkbenchInputError, match="'kelvin_voigt' is not available for the zSur"):
        AddTissue(plant, Z_PATCH, ContactConfig(model="kelvin_voigt"))


def test_tissue_needs_a_sap_plant():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation="lagged"),
        builder,
    )
    with pytest.raises(WorkbenchInputError, match="discrete_contact_approximation = 'sap'"):
        AddTissue(plant, SPHERE, ContactConfig(model="kelvin_voigt"))


# --- the tool pressed into the tissue: the plant's own contact results ---------------------


def _plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=TIME_STEP, discrete_contact_approximation="sap", use_sampled_output_ports=False
    )


def _press(surface, config, depth, velocity=0.0, steps=5):
    """A heavy tool sphere on a prismatic joint along −ν, simulated `steps` steps; it ends at
    `depth`, moving in at `velocity`. Returns (normal force on the tool [N], depth, speed)."""
    p_WS, nu = surface.reference_contact()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(_plant_config(), builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    AddTissue(plant, surface, config)
    # So heavy that the contact force cannot change its speed: it moves as prescribed.
    tool = plant.AddRigidBody("tool", SpatialInertia.SolidSphereWithMass(1e7, TOOL_RADIUS))
    AddToolSphereContact(plant, tool, RigidTransform(), TOOL_RADIUS, config)
    touching = plant.AddFrame(
        FixedOffsetFrame("touching", plant.world_frame(), RigidTransform(p_WS + TOOL_RADIUS * nu))
    )
    joint = plant.AddJoint(PrismaticJoint("press", touching, tool.body_frame(), -nu))
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    joint.set_translation(context, depth - steps * TIME_STEP * velocity)
    joint.set_translation_rate(context, velocity)
    simulator.AdvanceTo(steps * TIME_STEP)
    results = plant.get_contact_results_output_port().Eval(context)
    force = np.zeros(3)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        force += info.contact_force() * (1 if info.bodyB_index() == tool.index() else -1)
    inspector = scene_graph.model_inspector()
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        on_tool = (
            plant.GetBodyFromFrameId(inspector.GetFrameId(info.contact_surface().id_M())).index()
            == tool.index()
        )
        force += info.F_Ac_W().translational() * (1 if on_tool else -1)
    return force.dot(nu), joint.get_translation(context), joint.get_translation_rate(context)


@pytest.mark.parametrize("surface", [SPHERE, Z_PATCH], ids=["sphere", "zSurface"])
def test_hydroelastic_static_force_at_operating_depth_is_c_delta(surface):
    # Friction off: on a curved patch SAP's stiction would carry part of the normal load.
    config = ContactConfig(friction=0.0)
    force, depth, _ = _press(surface, config, config.operating_depth)
    assert_allclose(depth, 0.002, rtol=1e-6)
    assert_allclose(force, C * depth, rtol=0.02)


@pytest.mark.slow
def test_hydroelastic_force_is_quadratic_in_depth():
    config = ContactConfig(friction=0.0)
    half, double = (static_normal_force(SPHERE, config, d) for d in (0.001, 0.004))
    # Not law (9): a quarter and four times the force at δ₀ (mesh effects ±10 %).
    assert 0.2 < half / 20.0 < 0.3 and 3.6 < double / 20.0 < 4.4


@pytest.mark.slow
def test_hydroelastic_damping_is_k_at_operating_depth():
    # SAP's per-face force k_f·(δ + (h + τ)·δ̇) gives F(v) − F(0) = (h + τ)·K·v and τ·K = k.
    config = ContactConfig(friction=0.0)
    static, _, _ = _press(SPHERE, config, 0.002)
    velocity = 0.02
    moving, depth, speed = _press(SPHERE, config, 0.002, velocity)
    assert_allclose(speed, velocity, rtol=1e-6)
    tau = contact_parameters(SPHERE, config).relaxation_time
    # K ≈ dF/dδ = 2c for F ∝ δ², so τ ≈ k/(2c); the exact K comes from the contact surface.
    assert 0.8 * K / (2 * C) < tau < 1.2 * K / (2 * C)
    assert_allclose(moving - static, (1.0 + TIME_STEP / tau) * K * velocity, rtol=0.01)


def test_kelvin_voigt_static_force_is_c_delta():
    config = ContactConfig(model="kelvin_voigt")
    force, depth, _ = _press(SPHERE, config, 0.002)
    assert_allclose(force, C * depth, rtol=0.005)


@pytest.mark.parametrize("velocity", [0.01, 0.05, -0.03])
def test_kelvin_voigt_force_is_c_delta_plus_k_delta_dot(velocity):
    config = ContactConfig(model="kelvin_voigt")
    force, depth, speed = _press(SPHERE, config, 0.003, velocity)
    # SAP is implicit: the depth is the one at the end of the coming step.
    expected = C * (depth + TIME_STEP * speed) + K * speed
    assert_allclose(force, expected, rtol=0.005)
    assert abs(K * speed) > 0.01 * expected  # the damping term is really being tested


def test_kelvin_voigt_tissue_over_bone_adds_bone_stiffness_past_thickness():
    t = 0.004
    config = ContactConfig(model="kelvin_voigt", tissue_thickness=t, bone_stiffness_factor=50.0)
    above = static_normal_force(SPHERE, config, 0.003)
    below = static_normal_force(SPHERE, config, 0.005)
    assert_allclose(above, C * 0.003, rtol=0.005)
    assert_allclose(below, C * 0.005 + 50.0 * C * (0.005 - t), rtol=0.005)


@pytest.mark.slow
@pytest.mark.parametrize("surface", [SPHERE, Z_PATCH], ids=["sphere", "zSurface"])
def test_hydroelastic_tissue_over_bone_is_much_stiffer_past_thickness(surface):
    t = 0.004
    bone = ContactConfig(tissue_thickness=t)
    soft = ContactConfig()
    forces = {d: static_normal_force(surface, bone, d) for d in (0.003, 0.0039, 0.0045)}
    # Above the bone the tissue alone acts, as without bone.
    assert_allclose(forces[0.0039], static_normal_force(surface, soft, 0.0039), rtol=0.02)
    slope_before = (forces[0.0039] - forces[0.003]) / 0.0009
    slope_after = (forces[0.0045] - forces[0.0039]) / 0.0006
    assert slope_after > 5.0 * slope_before


def test_calibrated_modulus_scales_with_stiffness():
    e1 = calibrate_hydroelastic_modulus(SPHERE, TOOL_RADIUS, 0.002, C)
    e2 = calibrate_hydroelastic_modulus(SPHERE, TOOL_RADIUS, 0.002, 2 * C)
    assert_allclose(e2, 2 * e1, rtol=1e-12)
    # Closed form for a rigid sphere r in a compliant sphere R with p = E·(depth)/R (a
    # paraboloid cap, 1/r_eff = 1/r + 1/R): F = π·r_eff·E·δ²/R = 0.628·E·δ². The closed form
    # is for true spheres, so compare on a fine tool mesh (≈ 0.60; the default 5 mm tool mesh,
    # inscribed in the sphere, gives ≈ 0.58).
    fine = ContactConfig(tool_resolution_hint=0.002)
    e_fine = calibrate_hydroelastic_modulus(SPHERE, TOOL_RADIUS, 0.002, C, fine)
    r_eff = 1.0 / (1.0 / TOOL_RADIUS + 1.0 / SPHERE.radius)
    assert_allclose(C * 0.002 / (e_fine * 0.002**2), np.pi * r_eff / SPHERE.radius, rtol=0.05)


def test_stand_is_visual_only():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(_plant_config(), builder)
    handles = AddTissue(plant, SPHERE, ContactConfig(model="kelvin_voigt", tissue_thickness=0.01))
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    world = inspector.world_frame_id()
    collision = set(inspector.GetGeometries(world, Role.kProximity))
    assert collision == {handles.tissue, handles.bone}
    names = {inspector.GetName(g) for g in inspector.GetGeometries(world, Role.kIllustration)}
    assert {"tissue_visual", "stand_visual"} <= names
