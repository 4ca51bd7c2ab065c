"""Tests of ToolContactForce: the contact force on the tool and its normal/friction split.

The reference is independent of the ContactResults sign conventions the system relies on:
the tool hangs on three prismatic joints x → y → z (no rotation, so it cannot roll), and the
plant's generalized contact forces on those joints are exactly F_x, F_y, F_z on the tool.
At rest the contact carries the tool's weight: F = m·g·ẑ, so on a slope at polar angle α of
the tissue sphere F_n = m·g·cos α and |F_t| = m·g·sin α (held by stiction, f = 0.25 > tan α).
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from workbench.contact.config import ContactConfig
from workbench.contact.surfaces import SphereSurface
from workbench.contact.tissue import AddTissue, AddToolSphereContact
from workbench.planning.surface_paths import surface_normal_function
from workbench.systems.tool_contact_force import OUTPUT_NAMES, ToolContactForce

SPHERE = SphereSurface()
TOOL_RADIUS = 0.03
MASS = 2.0  # [kg]: its weight, 19.6 N, is about the calibrated 20 N at 2 mm
G = 9.81
TIME_STEP = 1e-3


def _settle(
    config: ContactConfig,
    *,
    tool_first: bool,
    alpha: float = 0.15,
    depth: float = 0.00195,
    duration: float = 0.3,
    gravity: float = G,
):
    """The tool sphere started `depth` deep in the tissue sphere at polar angle α (in the xz
    plane), left to settle for `duration`. Returns a dict of what the test needs."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation="sap"), builder
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -gravity])
    tool = plant.AddRigidBody("tool", SpatialInertia.SolidSphereWithMass(MASS, TOOL_RADIUS))
    parent, joints = plant.world_frame(), []
    for i, axis in enumerate(np.eye(3)):
        body = (
            tool
            if i == 2
            else plant.AddRigidBody(f"slider{i}", SpatialInertia.SolidSphereWithMass(0.1, 0.01))
        )
        joint = PrismaticJoint(f"slide_{'xyz'[i]}", parent, body.body_frame(), axis)
        joints.append(plant.AddJoint(joint))
        parent = body.body_frame()
    # Geometry ids grow with registration: the order decides whether the tool is body A or B
    # (point contact) and geometry M or N (hydroelastic).
    if tool_first:
        AddToolSphereContact(plant, tool, RigidTransform(), TOOL_RADIUS, config)
        AddTissue(plant, SPHERE, config)
    else:
        AddTissue(plant, SPHERE, config)
        AddToolSphereContact(plant, tool, RigidTransform(), TOOL_RADIUS, config)
    plant.Finalize()
    called_at = []
    normal = surface_normal_function(SPHERE)

    def normal_at(p):
        called_at.append(np.array(p))
        return normal(p)

    sensor = builder.AddSystem(ToolContactForce(plant, tool, normal_at))
    builder.Connect(plant.get_contact_results_output_port(), sensor.GetInputPort("contact_results"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    context = plant.GetMyMutableContextFromRoot(root)
    n0 = np.array([math.sin(alpha), 0.0, math.cos(alpha)])
    p_WT = SPHERE.p_WC + (SPHERE.radius + TOOL_RADIUS - depth) * n0
    for joint, value in zip(joints, p_WT):
        joint.set_translation(context, value)
    simulator.AdvanceTo(duration)
    called_at.clear()
    output = sensor.get_output_port().Eval(sensor.GetMyContextFromRoot(root))
    results = plant.get_contact_results_output_port().Eval(context)
    generalized = plant.get_generalized_contact_forces_output_port(tool.model_instance()).Eval(
        context
    )
    return dict(
        output=np.array(output),
        generalized=np.array(generalized),
        results=results,
        plant=plant,
        inspector=scene_graph.model_inspector(),
        tool=tool,
        velocity=plant.GetVelocities(context),
        called_at=list(called_at),
        sensor=sensor,
    )


def _force_on_world(run) -> np.ndarray:
    """The contact force the plant reports on the tissue's body (the world), by body lookup."""
    plant, results, world = run["plant"], run["results"], run["plant"].world_body().index()
    force = np.zeros(3)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        if info.bodyB_index() == world:
            force += info.contact_force()
        elif info.bodyA_index() == world:
            force -= info.contact_force()
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        frame_M = run["inspector"].GetFrameId(info.contact_surface().id_M())
        body_M = plant.GetBodyFromFrameId(frame_M)
        sign = 1.0 if body_M.index() == world else -1.0
        force += sign * info.F_Ac_W().translational()
    return force


def _tool_roles(run) -> set[str]:
    """Which side of each reported contact the tool is on: "A"/"B" or "M"/"N"."""
    results, tool = run["results"], run["tool"]
    geometries = set(run["plant"].GetCollisionGeometriesForBody(tool))
    roles = set()
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        roles.add("A" if info.bodyA_index() == tool.index() else "B")
    for i in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(i).contact_surface()
        roles.add("M" if surface.id_M() in geometries else "N")
    return roles


_RUNS: dict = {}


def _resting(model: str, tool_first: bool):
    key = (model, tool_first)
    if key not in _RUNS:
        _RUNS[key] = _settle(ContactConfig(model=model), tool_first=tool_first)
    return _RUNS[key]


CASES = [
    ("kelvin_voigt", True, "A"),
    ("kelvin_voigt", False, "B"),
    ("hydroelastic", True, "M"),
    ("hydroelastic", False, "N"),
]
IDS = ["point-toolA", "point-toolB", "hydro-toolM", "hydro-toolN"]


def test_ports():
    run = _resting("kelvin_voigt", True)
    sensor = run["sensor"]
    assert sensor.num_input_ports() == 1 and sensor.num_output_ports() == 1
    assert sensor.get_input_port(0).get_name() == "contact_results"
    assert sensor.get_output_port(0).get_name() == "tool_contact_force"
    assert sensor.get_output_port(0).size() == len(OUTPUT_NAMES) == 6
    assert sensor.num_continuous_states() == 0 and sensor.num_discrete_state_groups() == 0


@pytest.mark.slow
@pytest.mark.parametrize("model, tool_first, role", CASES, ids=IDS)
def test_the_tool_is_on_the_intended_side_of_the_contact(model, tool_first, role):
    # Makes sure the cases below really cover both sign conventions.
    run = _resting(model, tool_first)
    assert _tool_roles(run) == {role}


@pytest.mark.parametrize("model, tool_first, role", CASES, ids=IDS)
def test_total_force_is_the_generalized_contact_force_and_balances_gravity(model, tool_first, role):
    run = _resting(model, tool_first)
    F = run["output"][:3]
    assert np.max(np.abs(run["velocity"])) < 1e-4  # it has settled
    # The prismatic joints' generalized contact forces are F_x, F_y, F_z on the tool.
    assert_allclose(F, run["generalized"], rtol=0, atol=1e-9 * MASS * G)
    assert_allclose(F, [0.0, 0.0, MASS * G], rtol=0, atol=1e-4 * MASS * G)
    # Newton's third law against what the plant reports on the tissue (the world body).
    assert_allclose(F, -_force_on_world(run), rtol=0, atol=1e-9 * MASS * G)
    assert_allclose(run["output"][3], np.linalg.norm(F), rtol=1e-12)


@pytest.mark.parametrize("model, tool_first, role", CASES, ids=IDS)
def test_normal_and_friction_split_along_the_surface_normal(model, tool_first, role):
    alpha = 0.15
    run = _resting(model, tool_first)
    F, (total, normal, friction) = run["output"][:3], run["output"][3:]
    # The sensor evaluated the normal at the contact point: on the tissue's surface, within
    # the 2 mm indentation, on the line towards the tool (the patch is symmetric about it).
    (p,) = run["called_at"]
    r = p - SPHERE.p_WC
    assert SPHERE.radius - 0.003 < np.linalg.norm(r) < SPHERE.radius + 1e-4
    n = r / np.linalg.norm(r)
    assert_allclose(n, [math.sin(alpha), 0.0, math.cos(alpha)], atol=2e-3)
    assert_allclose(normal, F @ n, rtol=1e-12)
    assert_allclose(friction, np.linalg.norm(F - (F @ n) * n), rtol=1e-9)
    assert_allclose(normal**2 + friction**2, total**2, rtol=1e-12)
    # Positive: the tissue pushes the tool out; the weight's components along the slope.
    assert_allclose(normal, MASS * G * math.cos(alpha), rtol=1e-4)
    assert_allclose(friction, MASS * G * math.sin(alpha), rtol=2e-3)


def test_tissue_over_bone_adds_both_contacts():
    # 1 mm of tissue carries 10 N; the rest of the 19.6 N weight rests on the bone.
    config = ContactConfig(model="kelvin_voigt", tissue_thickness=0.001)
    run = _settle(config, tool_first=False, alpha=0.0, depth=0.00101, duration=0.2)
    assert run["results"].num_point_pair_contacts() == 2
    F = run["output"][:3]
    assert_allclose(F, run["generalized"], rtol=0, atol=1e-9 * MASS * G)
    assert_allclose(F, [0.0, 0.0, MASS * G], rtol=0, atol=1e-4 * MASS * G)
    assert_allclose(run["output"][4], MASS * G, rtol=1e-4)
    assert run["output"][5] < 1e-4 * MASS * G
    single = [run["results"].point_pair_contact_info(i).contact_force()[2] for i in range(2)]
    assert min(abs(f) for f in single) > 0.1 * MASS * G  # both really carry load


@pytest.mark.parametrize("model", ["kelvin_voigt", "hydroelastic"])
def test_output_is_zero_without_contact(model):
    # 1 cm above the top, no gravity: the tool never touches the tissue.
    run = _settle(
        ContactConfig(model=model),
        tool_first=True,
        alpha=0.0,
        depth=-0.01,
        duration=0.01,
        gravity=0.0,
    )
    results = run["results"]
    assert results.num_point_pair_contacts() + results.num_hydroelastic_contacts() == 0
    assert np.all(run["output"] == 0.0)
    assert run["called_at"] == []
