"""PUMA 560 Drake model (sdf/puma560/puma560.sdf via workbench.puma_model.AddPuma)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import RotationalInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from workbench import models
from workbench.errors import WorkbenchInputError
from workbench.kinematics import puma
from workbench.puma_model import (
    PUMA_NAMES,
    TOOL_CYLINDER_LENGTH,
    TOOL_SPHERE_RADIUS,
    TOOL_TIP_OFFSET,
    AddPuma,
)

SDF_PATH = Path(models.__file__).with_name("puma560") / "puma560.sdf"
TABLE2_MASS = {"link2": 17.4, "link3": 4.8, "link4": 0.82, "link5": 0.34, "link6": 0.09}
TABLE2_MOMENTS = {
    "link2": (0.130, 0.524, 0.539),
    "link4": (1.8e-3, 1.8e-3, 1.3e-3),
    "link5": (0.3e-3, 0.3e-3, 0.4e-3),
    "link6": (0.15e-3, 0.15e-3, 0.04e-3),
}
LINK1_MASS = 13.0  # the free choice stated in the SDF


def _dh(theta, d, a, alpha):
    """Rz(θ)·Tz(d)·Tx(a)·Rx(α), written out independently of workbench.kinematics."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )


def _table1_product(q):
    """A1·…·A6 from Table 1 typed in mm and degrees."""
    rows = [
        (-90, 0, 0),
        (0, 431.8, 149.09),
        (90, -20.32, 0),
        (-90, 0, 433.07),
        (90, 0, 0),
        (0, 0, 56.25),
    ]  # (alpha deg, a mm, d mm)
    X = np.eye(4)
    for (alpha, a, d), theta in zip(rows, q):
        X = X @ _dh(theta, d / 1000, a / 1000, np.radians(alpha))
    return X


def _make(time_step=0.0, X_WB=RigidTransform()):
    plant = MultibodyPlant(time_step)
    model = AddPuma(plant, X_WB=X_WB)
    plant.Finalize()
    return plant, model, plant.CreateDefaultContext()


def _random_q(rng, n):
    lower, upper = puma.JOINT_LIMITS[:, 0], puma.JOINT_LIMITS[:, 1]
    return rng.uniform(lower, upper, size=(n, 6))


def test_flange_pose_equals_forward_kinematics_at_random_q():
    plant, model, context = _make()
    rng = np.random.default_rng(0)
    for q in _random_q(rng, 50):
        plant.SetPositions(context, model.model_instance, np.r_[q, 0.0])
        X_BF = plant.CalcRelativeTransform(context, model.base_frame, model.flange_frame)
        assert_allclose(X_BF.GetAsMatrix4(), puma.forward_kinematics(q), atol=1e-12, rtol=0)
        assert_allclose(X_BF.GetAsMatrix4(), _table1_product(q), atol=1e-12, rtol=0)


def test_link_frames_are_the_dh_frames():
    plant, model, context = _make()
    q = np.radians([30, -60, 120, 45, -30, 10])
    plant.SetPositions(context, model.model_instance, np.r_[q, 0.0])
    X = np.eye(4)
    for i, row in enumerate(puma.DH_TABLE, start=1):
        X = X @ _dh(q[i - 1], row.d, row.a, row.alpha)
        frame = plant.GetFrameByName(f"link{i}", model.model_instance)
        X_Bi = plant.CalcRelativeTransform(context, model.base_frame, frame)
        assert_allclose(X_Bi.GetAsMatrix4(), X, atol=1e-12, rtol=0)


def test_base_is_welded_at_X_WB():
    X_WB = RigidTransform(RollPitchYaw(0.1, -0.2, 0.7), [0.3, -0.4, 0.66])
    plant, model, context = _make(X_WB=X_WB)
    q = np.radians([10, -80, 100, 20, 40, -50])
    plant.SetPositions(context, model.model_instance, np.r_[q, 0.0])
    X_WF = plant.CalcRelativeTransform(context, plant.world_frame(), model.flange_frame)
    expected = X_WB.GetAsMatrix4() @ puma.forward_kinematics(q)
    assert_allclose(X_WF.GetAsMatrix4(), expected, atol=1e-12, rtol=0)
    assert plant.num_positions() == 7  # welded: no floating base


def test_tool_frames_follow_the_prismatic_joint():
    plant, model, context = _make()
    rng = np.random.default_rng(1)
    lower, upper = model.tool_joint.position_lower_limit(), model.tool_joint.position_upper_limit()
    assert (lower, upper) == (-0.03, 0.03)
    for q, d7 in zip(_random_q(rng, 20), rng.uniform(lower, upper, 20)):
        plant.SetPositions(context, model.model_instance, np.r_[q, d7])
        X_BF = puma.forward_kinematics(q)
        for frame, offset in [
            (model.tool_tip_frame, TOOL_TIP_OFFSET),
            (model.tool_sphere_center_frame, TOOL_CYLINDER_LENGTH),
        ]:
            X_BT = plant.CalcRelativeTransform(context, model.base_frame, frame).GetAsMatrix4()
            assert_allclose(X_BT, X_BF @ _dh(0, offset + d7, 0, 0), atol=1e-12, rtol=0)
    assert TOOL_TIP_OFFSET == pytest.approx(0.12) and TOOL_SPHERE_RADIUS == 0.03


@pytest.mark.parametrize("time_step", [1e-3, 0.0])
def test_falls_for_one_second_under_gravity_without_actuation(time_step):
    plant, model, _ = _make(time_step)
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    plant.get_actuation_input_port().FixValue(context, np.zeros(7))
    q0 = np.radians([20, -45, 120, 10, 30, 0])
    plant.SetPositions(context, model.model_instance, np.r_[q0, 0.0])
    simulator.AdvanceTo(1.0)
    x = plant.GetPositionsAndVelocities(context)
    assert np.all(np.isfinite(x))
    assert np.abs(x[:6] - np.r_[q0]).max() > 0.1  # it really fell: unactuated, undamped


def test_mass_matrix_is_symmetric_positive_definite():
    plant, model, context = _make()
    rng = np.random.default_rng(2)
    for q in _random_q(rng, 20):
        plant.SetPositions(context, model.model_instance, np.r_[q, rng.uniform(-0.03, 0.03)])
        M = plant.CalcMassMatrix(context)
        assert_allclose(M, M.T, atol=1e-14, rtol=0)
        assert np.linalg.eigvalsh(M).min() > 0


def _tool_closed_form():
    """Mass and CoM height of the tool: POM ball + aluminium shaft outside the ball."""
    R, a, h = TOOL_SPHERE_RADIUS, 0.02, TOOL_CYLINDER_LENGTH
    w_a = np.sqrt(R**2 - a**2)
    v_lens = 2 * np.pi / 3 * (R**3 - w_a**3)  # shaft ∩ ball
    z_lens = h * v_lens - np.pi * (R**2 * a**2 / 2 - a**4 / 4)  # ∫ z dV over the lens
    m_ball = 1410 * 4 / 3 * np.pi * R**3
    v_cyl = np.pi * a**2 * h
    mass = m_ball + 2700 * (v_cyl - v_lens)
    z_cm = (m_ball * h + 2700 * (v_cyl * h / 2 - z_lens)) / mass
    return mass, z_cm


def test_total_mass_is_table2_plus_link1_and_tool():
    plant, model, context = _make()
    tool_mass, tool_z_cm = _tool_closed_form()
    assert_allclose(model.tool_body.default_mass(), tool_mass, rtol=1e-12)
    assert_allclose(model.tool_body.default_com()[2], tool_z_cm, rtol=1e-10)
    expected = sum(TABLE2_MASS.values()) + LINK1_MASS + tool_mass
    assert_allclose(plant.CalcTotalMass(context, [model.model_instance]), expected, rtol=1e-12)
    for name, mass in TABLE2_MASS.items():
        assert plant.GetBodyByName(name).default_mass() == mass


def _central_moments(body):
    """Principal moments about the CoM and the rotational inertia about the CoM (in B)."""
    M_BBo_B = body.default_spatial_inertia()
    I_BBcm_B = M_BBo_B.Shift(M_BBo_B.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    return np.sort(np.linalg.eigvalsh(I_BBcm_B)), I_BBcm_B


def test_inertias_are_table2_and_physically_valid():
    plant, model, _ = _make()
    for i in range(1, 7):
        body = plant.GetBodyByName(f"link{i}")
        assert body.default_spatial_inertia().IsPhysicallyValid()
        moments, I = _central_moments(body)
        assert_allclose(I, np.diag(np.diag(I)), atol=1e-15)  # principal axes = link axes
        if body.name() in TABLE2_MOMENTS:  # a permutation of Table 2 (frames differ)
            assert_allclose(moments, np.sort(TABLE2_MOMENTS[body.name()]), rtol=1e-12)
    # Link 1: 0.35 about the joint-1 axis, which is -y1 in DH frame 1.
    assert _central_moments(plant.GetBodyByName("link1"))[1][1, 1] == pytest.approx(0.35)
    # Link 3: the two transverse moments are Table 2's; only the axial one (about z3, the
    # forearm) was raised, just enough for the triangle inequality.
    _, I3 = _central_moments(plant.GetBodyByName("link3"))
    assert_allclose(np.diag(I3)[:2], (0.066, 0.086), rtol=1e-12)
    assert 0.0125 < I3[2, 2] <= 0.086 - 0.066 + 1e-3 + 1e-12
    assert I3[0, 0] + I3[2, 2] > I3[1, 1]
    assert model.tool_body.default_spatial_inertia().IsPhysicallyValid()


def test_unadjusted_link3_moments_break_the_triangle_inequality():
    for order in [(0.066, 0.0125, 0.086), (0.066, 0.086, 0.0125), (0.0125, 0.066, 0.086)]:
        assert not RotationalInertia(*order).CouldBePhysicallyValid()
    # And Drake refuses the model with them.
    text = SDF_PATH.read_text()
    adjusted = "<iyy>0.086</iyy><iyz>0</iyz><izz>0.021</izz>"
    assert text.count(adjusted) == 1
    # Drake's default parser only warns (and then does not use the given inertia); strict
    # parsing turns that into the error. The committed file parses strictly without a word.
    plants = [MultibodyPlant(0.0), MultibodyPlant(0.0)]  # kept alive for their parsers
    strict = Parser(plants[0])
    strict.SetStrictParsing()
    strict.AddModelsFromString(text, "sdf")
    strict = Parser(plants[1])
    strict.SetStrictParsing()
    with pytest.raises(RuntimeError, match="link3 has invalid inertia"):
        strict.AddModelsFromString(
            text.replace(adjusted, "<iyy>0.086</iyy><iyz>0</iyz><izz>0.0125</izz>"), "sdf"
        )


def _armstrong_com_in_base(q):
    """CoMs of links 2–6 in frame 0 from Armstrong et al. 1986's own frames and numbers.

    Modified DH (Craig) on this arm's lengths: Armstrong's frame 2 origin kept at d2 = 0.2435
    on the shoulder axis, the rest from Table 1.
    """
    mdh = [
        (0, 0, 0),
        (-90, 0, 0.2435),
        (0, 0.4318, 0.14909 - 0.2435),
        (90, -0.02032, 0.43307),
        (-90, 0, 0),
        (90, 0, 0),
    ]  # (alpha_{i-1} deg, a_{i-1}, d_i)
    coms = [
        None,
        (0.068, 0.006, -0.016),
        (0, -0.070, 0.014),
        (0, 0, -0.019),
        (0, 0, 0),
        (0, 0, 0.032),
    ]
    X, out = np.eye(4), {}
    for i, ((alpha, a, d), theta) in enumerate(zip(mdh, q), start=1):
        X = X @ _dh(0, 0, a, np.radians(alpha)) @ _dh(theta, d, 0, 0)
        if coms[i - 1] is not None:
            out[f"link{i}"] = X[:3, :3] @ coms[i - 1] + X[:3, 3]
    return out


def test_centres_of_mass_are_armstrongs_points():
    plant, model, context = _make()
    rng = np.random.default_rng(3)
    for q in _random_q(rng, 5):
        plant.SetPositions(context, model.model_instance, np.r_[q, 0.0])
        for name, p_0C in _armstrong_com_in_base(q).items():
            body = plant.GetBodyByName(name)
            X_0L = plant.CalcRelativeTransform(context, model.base_frame, body.body_frame())
            assert_allclose(X_0L @ body.default_com(), p_0C, atol=1e-12)


def test_joints_limits_and_actuators():
    plant, model, _ = _make()
    for joint, (lower, upper) in zip(model.arm_joints, puma.JOINT_LIMITS):
        assert_allclose(
            [joint.position_lower_limit(), joint.position_upper_limit()], [lower, upper], atol=1e-11
        )
    names = [plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices()]
    assert names == [*PUMA_NAMES.arm_actuators, PUMA_NAMES.tool_actuator]
    assert_allclose(plant.MakeActuationMatrix(), np.eye(7))  # actuation order = joint order
    # High enough that PD actuators never clip eq. (8): stiffness b1·k1 = 4e5 N·m/rad.
    assert all(a.effort_limit() >= 1e6 for a in model.arm_actuators)
    assert model.tool_actuator.effort_limit() >= 1e4
    assert model.tool_actuator.joint().name() == "tool_joint"


def test_no_collision_geometry_in_the_model():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1e-3)
    model = AddPuma(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    assert plant.GetCollisionGeometriesForBody(model.tool_body) == []
    assert all(
        plant.GetCollisionGeometriesForBody(plant.get_body(b)) == []
        for b in plant.GetBodyIndices(model.model_instance)
    )
    assert inspector.num_geometries() > 10  # the visuals are there


def test_bad_input_is_rejected():
    plant = MultibodyPlant(0.0)
    with pytest.raises(WorkbenchInputError, match="X_WB"):
        AddPuma(plant, X_WB=np.eye(4))
    plant.Finalize()
    with pytest.raises(WorkbenchInputError, match="plant"):
        AddPuma(plant)


def test_committed_sdf_is_what_the_generator_writes():
    spec = importlib.util.spec_from_file_location(
        "make_puma560_sdf", SDF_PATH.with_name("make_puma560_sdf.py")
    )
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    assert generator.make_sdf() == SDF_PATH.read_text()
