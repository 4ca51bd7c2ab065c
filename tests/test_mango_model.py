"""ManGo Drake model (sdf/mango/mango.sdf via workbench.mango_model.AddMango), box and table."""

import importlib.util

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from workbench.errors import WorkbenchInputError
from workbench.kinematics import mango
from workbench.mango_model import (
    BOX_FRICTION,
    BOX_HYDROELASTIC_MODULUS,
    BOX_MASS,
    BOX_REST_DEPTH,
    BOX_SIZE,
    D3_LIMITS,
    MANGO_SDF_PATH,
    TABLE_SIZE,
    AddCarriedBox,
    AddMango,
    AddWorkTable,
    GetMangoModel,
    mango_plant_config,
)


def _load_generator():
    spec = importlib.util.spec_from_file_location(
        "make_mango_sdf", MANGO_SDF_PATH.with_name("make_mango_sdf.py")
    )
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    return generator


def _mdh(alpha, a, theta, d):
    """Rx(α)·Tx(a)·Rz(θ)·Tz(d), written out independently of workbench.kinematics."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ]
    )


def _table3_product(theta1, theta2, d3, theta4):
    """Table 3 typed in mm: rows (α_{i−1}, a_{i−1}, d_i, θ_i)."""
    rows = [(0, 0, 35, theta1), (0, 450, 35, theta2), (0, 450, d3 * 1e3, 0), (0, 0, -60, theta4)]
    X = np.eye(4)
    for alpha, a, d, theta in rows:
        X = X @ _mdh(alpha, a / 1e3, theta, d / 1e3)
    return X


def _make(names=("mango1",), bases=None):
    plant = MultibodyPlant(1e-3)
    bases = bases or [RigidTransform()] * len(names)
    models = [GetMangoModel(plant, AddMango(plant, n, X)) for n, X in zip(names, bases)]
    plant.Finalize()
    return plant, models, plant.CreateDefaultContext()


def _random_joints(rng, n):
    lo = [mango.JOINT_LIMITS[0, 0], mango.JOINT_LIMITS[1, 0], D3_LIMITS[0], -np.pi]
    hi = [mango.JOINT_LIMITS[0, 1], mango.JOINT_LIMITS[1, 1], D3_LIMITS[1], np.pi]
    return rng.uniform(lo, hi, size=(n, 4))


def test_gripper_pose_is_the_texts_forward_kinematics():
    plant, (model,), context = _make()
    rng = np.random.default_rng(0)
    for q in _random_joints(rng, 50):
        plant.SetPositions(context, model.model_instance, q)
        X_BE = plant.CalcRelativeTransform(context, model.base_frame, model.gripper_frame)
        p, yaw = mango.forward_kinematics(*q)
        assert_allclose(X_BE.translation(), p, atol=1e-12, rtol=0)
        assert_allclose(
            X_BE.rotation().matrix(), RotationMatrix.MakeZRotation(yaw).matrix(), atol=1e-12
        )
        assert_allclose(X_BE.GetAsMatrix4(), _table3_product(*q), atol=1e-12, rtol=0)


def test_link_frames_are_the_modified_dh_frames():
    plant, (model,), context = _make()
    q = np.array([0.9, 1.6, 0.04, -0.7])
    plant.SetPositions(context, model.model_instance, q)
    X = np.eye(4)
    rows = [
        (0, 0, mango.D, q[0]),
        (0, mango.L, mango.D, q[1]),
        (0, mango.L, q[2], 0),
        (0, 0, mango.D_MIN, q[3]),
    ]
    for i, (alpha, a, d, theta) in enumerate(rows, start=1):
        X = X @ _mdh(alpha, a, theta, d)
        frame = plant.GetFrameByName(f"link{i}", model.model_instance)
        X_Bi = plant.CalcRelativeTransform(context, model.base_frame, frame).GetAsMatrix4()
        assert_allclose(X_Bi, X, atol=1e-12, rtol=0)


def test_n_robots_each_welded_at_its_base():
    bases = [
        RigidTransform(RollPitchYaw(0, 0, yaw), [x, y, 0.0])
        for yaw, x, y in [(0.0, 0.0, 0.0), (np.pi, -0.72, 0.72), (-1.0, -0.4, -0.05)]
    ]
    plant, models, context = _make(("a", "b", "c"), bases)
    assert plant.num_positions() == 12 and plant.num_velocities() == 12  # no floating bases
    rng = np.random.default_rng(1)
    for model, X_WB, q in zip(models, bases, _random_joints(rng, 3)):
        plant.SetPositions(context, model.model_instance, q)
        X_WE = plant.CalcRelativeTransform(context, plant.world_frame(), model.gripper_frame)
        p, _ = mango.forward_kinematics(*q)
        assert_allclose(X_WE.translation(), X_WB @ p, atol=1e-12)


def test_dofs_actuators_and_joint_ranges():
    plant, (model,), _ = _make()
    assert plant.num_positions(model.model_instance) == 4
    assert [j.name() for j in model.joints] == ["joint1", "joint2", "joint3", "joint4"]
    assert [type(j).__name__ for j in model.joints] == [
        "RevoluteJoint",
        "RevoluteJoint",
        "PrismaticJoint",
        "RevoluteJoint",
    ]
    # Joint 4 is passive: three actuators, on joints 1–3, in the instance's actuation order.
    assert plant.num_actuators(model.model_instance) == 3
    assert [a.joint().name() for a in model.actuators] == ["joint1", "joint2", "joint3"]
    assert_allclose(plant.MakeActuationMatrix(), np.eye(4)[:, :3], atol=0)  # u → θ1, θ2, d3
    # θ1, θ2 ranges: what the 0–150 mm strokes allow (kinematics.mango), here from the SDF.
    for joint, (lo, hi) in zip(model.joints[:2], mango.JOINT_LIMITS):
        assert_allclose(
            [joint.position_lower_limit(), joint.position_upper_limit()], [lo, hi], atol=1e-11
        )
    assert (model.joints[2].position_lower_limit(), model.joints[2].position_upper_limit()) == (
        D3_LIMITS
    )
    assert np.isinf(model.joints[3].position_upper_limit())  # the rod turns freely


def test_masses_are_the_generators_parts_and_physically_valid():
    generator = _load_generator()
    plant, (model,), context = _make()
    parts = generator._parts()
    total = 0.0
    for link, link_parts in parts.items():
        body = plant.GetBodyByName(link, model.model_instance)
        mass = sum(m for _, m, _, _ in link_parts)
        com = sum(m * c for _, m, c, _ in link_parts) / mass
        assert_allclose(body.default_mass(), mass, rtol=1e-11)
        assert_allclose(body.default_com(), com, atol=1e-11)
        assert body.default_spatial_inertia().IsPhysicallyValid()
        total += mass
    # The stated estimate: 2 × 0.296 kg aluminium tubes (2700 kg/m³ · 0.49 m · 224 mm²) …
    assert_allclose(generator._tube_mass(*generator.ARM_TUBE), 2700 * 0.49 * 224e-6, rtol=1e-12)
    assert_allclose(total, 1.09635 + 0.59635 + 0.11248 + 0.15, atol=1e-4)
    assert_allclose(plant.CalcTotalMass(context, [model.model_instance]), total, rtol=1e-12)
    # Link 1's moment about joint 1 from its parts, by hand: tube ml²/12 + m(l/2)² …
    tube = generator._tube_mass(*generator.ARM_TUBE)
    Izz_joint1 = (
        tube * (0.49**2 + 0.04**2) / 12
        + tube * 0.225**2
        + 0.15 * 0.025**2 / 2
        + 0.15 * (0.025**2 / 2 + 0.45**2)
        + 0.1 * 0.11**2
        + 0.4 * ((3 * 0.017**2 + 0.25**2) / 12 + 0.235**2)
    )
    link1 = plant.GetBodyByName("link1", model.model_instance)
    I_B = link1.default_spatial_inertia().CalcRotationalInertia().CopyToFullMatrix3()
    assert_allclose(I_B[2, 2], Izz_joint1, rtol=2e-3)  # tube-wall approximation only


def test_committed_sdf_is_what_the_generator_writes_and_parses_strictly():
    generator = _load_generator()
    text = MANGO_SDF_PATH.read_text()
    assert generator.make_sdf() == text
    assert generator.D3_LIMITS == D3_LIMITS
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.SetStrictParsing()
    parser.AddModelsFromString(text, "sdf")


def _box_on_table(X_WG, gravity=(0.0, 0.0, -9.81)):
    builder = DiagramBuilder()
    config = mango_plant_config(1e-3)
    config.discrete_contact_approximation = "lagged"  # as chapter 2's scenarios
    plant, _ = AddMultibodyPlant(config, builder)
    box = AddCarriedBox(plant)
    table_id = AddWorkTable(plant)
    plant.mutable_gravity_field().set_gravity_vector(gravity)
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, box, X_WG)
    return plant, box, table_id, simulator, context


def _table_force_on_box(plant, context, table_id):
    results = plant.get_contact_results_output_port().Eval(context)
    assert results.num_hydroelastic_contacts() == 1 and results.num_point_pair_contacts() == 0
    info = results.hydroelastic_contact_info(0)
    force = info.F_Ac_W().translational()
    return -force if info.contact_surface().id_M() == table_id else force  # F_Ac_W: on M


def test_box_rests_on_the_table_with_its_weight_on_the_hydroelastic_patch():
    plant, box, table_id, simulator, context = _box_on_table(
        RigidTransform([-0.3, 0.3, BOX_SIZE[2] / 2 + 1e-4])
    )
    simulator.AdvanceTo(0.5)
    assert box.default_mass() == BOX_MASS
    force = _table_force_on_box(plant, context, table_id)
    # Dropped from 0.1 mm it keeps a ~1 nm/s residual motion; the contact's dissipation
    # τ·k·ż on it is the measured 4 µN (started at rest: 3e-12 N, the next test).
    assert_allclose(force[2], BOX_MASS * 9.81, rtol=1e-6)
    # SAP regularises friction: a resting box keeps a µN-level tangential residual.
    assert np.linalg.norm(force[:2]) < 1e-5 * BOX_MASS * 9.81
    # The half-space's pressure E·d/t over the face A carries m·g at d = m·g·t/(E·A); its
    # surface lies that far above the work plane, so the box rests on the plane itself.
    assert BOX_REST_DEPTH == pytest.approx(
        BOX_MASS * 9.81 * TABLE_SIZE[2] / (BOX_HYDROELASTIC_MODULUS * BOX_SIZE[0] * BOX_SIZE[1])
    )
    z = plant.EvalBodyPoseInWorld(context, box).translation()[2]
    assert abs(z - BOX_SIZE[2] / 2) < 0.01 * BOX_REST_DEPTH


def test_box_starting_on_the_work_plane_is_at_rest_from_the_first_step():
    # Started face-on at z = 0 (as every plan starts it), the box is already sunk by
    # BOX_REST_DEPTH: no exactly-touching face (which aborts Drake's mesh–half-space
    # intersection) and no transient.
    plant, box, table_id, simulator, context = _box_on_table(
        RigidTransform([0.1, -0.2, BOX_SIZE[2] / 2])
    )
    simulator.AdvanceTo(0.05)
    assert_allclose(
        _table_force_on_box(plant, context, table_id)[2], BOX_MASS * 9.81, rtol=0, atol=1e-9
    )
    z = plant.EvalBodyPoseInWorld(context, box).translation()[2]
    assert abs(z - BOX_SIZE[2] / 2) < 1e-9 * BOX_REST_DEPTH


def test_sliding_friction_is_mu_m_g():
    # Gravity tilted by g_x = g/2 > μ·g: the box slides off from rest, Coulomb friction
    # μ·m·g against it, accelerating at g_x − μ·g; the table still carries m·g.
    g_x, g = 0.5 * 9.81, 9.81
    plant, box, table_id, simulator, context = _box_on_table(
        RigidTransform([0.0, 0.0, BOX_SIZE[2] / 2]), gravity=(g_x, 0.0, -g)
    )
    speeds = []
    for t in (0.1, 0.2):
        simulator.AdvanceTo(t)
        force = _table_force_on_box(plant, context, table_id)
        assert_allclose(force[2], BOX_MASS * g, rtol=1e-6)
        # SAP's friction on the patch: measured 0.2–0.8 % above μ at 0.2–0.4 m/s.
        assert_allclose(-force[0], BOX_FRICTION * BOX_MASS * g, rtol=1e-2)
        speeds.append(plant.EvalBodySpatialVelocityInWorld(context, box).translational()[0])
    assert_allclose((speeds[1] - speeds[0]) / 0.1, g_x - BOX_FRICTION * g, rtol=1e-2)
    assert speeds[1] > 0.3  # it does slide


def test_bad_input_is_rejected():
    plant = MultibodyPlant(1e-3)
    AddMango(plant, "m")
    with pytest.raises(WorkbenchInputError, match="name"):
        AddMango(plant, "m")
    with pytest.raises(WorkbenchInputError, match="X_WB"):
        AddMango(plant, "n", np.eye(4))
    with pytest.raises(WorkbenchInputError, match="time_step"):
        mango_plant_config(0.0)
    plant.Finalize()
    with pytest.raises(WorkbenchInputError, match="plant"):
        AddMango(plant, "k")
