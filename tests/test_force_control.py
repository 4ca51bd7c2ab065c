"""ForceControlLaw (dissertation (12)–(14)): the law at fixed inputs, and the closed loop of one
tool on a prismatic joint pressing a pure-spring tissue in a discrete (SAP) MultibodyPlant.

The closed-loop model: a ball of the PUMA tool's mass on a prismatic joint whose axis points
into the tissue (−z, no gravity), so the joint coordinate is the penetration x and the joint
actuation is f of (11). The tissue is a Drake point contact with pair stiffness k_p and zero
relaxation time, chosen over a hand-written spring LeafSystem because it is the path the
chapter's Diagrams use (contact results → ToolContactForce → law → actuation), with the same
sampling of the measured force; a separate test checks that the contact force it reports is
exactly k_p·x. Gains: the text's k_p = 10⁴ N/m and f_d = 20 N, k_pf = 100, 400, 1600 s⁻².
"""

import functools
import math

import numpy as np
import pytest
from pydrake.geometry import AddContactMaterial, Box, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, MatrixGain

from workbench.errors import WorkbenchInputError
from workbench.puma_model import TOOL_SPHERE_RADIUS, AddPuma
from workbench.systems.force_control import ForceControlLaw, critical_damping
from workbench.systems.tool_contact_force import OUTPUT_NAMES, ToolContactForce

K_P = 1.0e4  # [N/m] tissue stiffness c of (9), the k_p of (11)
F_D = 20.0  # [N] desired force of experiment 1.2.9
K_PF_VALUES = (100.0, 400.0, 1600.0)  # [1/s²]
DAMPING_RATIOS = (0.5, 1.0, 2.0)  # under-, critically and over-damped (13)


@functools.cache
def tool_mass() -> float:
    """The PUMA model's tool mass [kg] (0.375 kg), read from the SDF."""
    plant = MultibodyPlant(time_step=0.0)
    puma = AddPuma(plant)
    return puma.tool_body.default_mass()


def law_14(m, k_p, k_pf, k_vf, f_d, f_e, x_dot):
    return m * ((k_pf / k_p) * (f_d - f_e) - k_vf * x_dot) + f_e


def _eval(law, inputs, context=None):
    context = law.CreateDefaultContext() if context is None else context
    for name, value in inputs.items():
        law.GetInputPort(name).FixValue(context, [value])
    return law.GetOutputPort("tool_force").Eval(context)[0]


# ---- the law at fixed inputs --------------------------------------------------------------


def test_ports_and_state():
    law = ForceControlLaw(tool_mass(), K_P, 400.0)
    assert [law.get_input_port(i).get_name() for i in range(law.num_input_ports())] == [
        "desired_force",
        "measured_force",
        "tool_velocity",
    ]
    assert [law.get_input_port(i).size() for i in range(3)] == [1, 1, 1]
    assert law.num_output_ports() == 1
    assert law.get_output_port(0).get_name() == "tool_force"
    assert law.get_output_port(0).size() == 1
    context = law.CreateDefaultContext()
    assert context.num_continuous_states() == 0
    assert context.num_discrete_state_groups() == 0
    assert context.num_abstract_states() == 0
    assert context.num_numeric_parameter_groups() == 4
    assert all(law.HasDirectFeedthrough(i, 0) for i in range(3))

    general = ForceControlLaw(tool_mass(), K_P, 400.0, general=True)
    names = [general.get_input_port(i).get_name() for i in range(general.num_input_ports())]
    assert names[3:] == ["desired_force_rate", "desired_force_accel"]
    assert all(general.HasDirectFeedthrough(i, 0) for i in range(5))
    assert general.general and not law.general


@pytest.mark.parametrize(
    "m, k_pf, k_vf, f_d, f_e, x_dot",
    [
        (0.375, 400.0, 40.0, 20.0, 0.0, 0.0),  # first touch: f = m·k_pf·f_d/k_p
        (0.375, 400.0, 40.0, 20.0, 20.0, 0.0),  # at the set point: f = f_e
        (0.375, 100.0, 5.0, 20.0, 27.5, 0.013),  # pressing too hard, moving in
        (1.2, 1600.0, 120.0, 5.0, 3.0, -0.2),  # other mass, moving out
    ],
)
def test_output_is_law_14(m, k_pf, k_vf, f_d, f_e, x_dot):
    law = ForceControlLaw(m, K_P, k_pf, k_vf)
    f = _eval(law, {"desired_force": f_d, "measured_force": f_e, "tool_velocity": x_dot})
    assert f == pytest.approx(law_14(m, K_P, k_pf, k_vf, f_d, f_e, x_dot), rel=1e-14, abs=1e-14)


@pytest.mark.parametrize(
    "f_d, f_e, x_dot", [(20.0, 0.0, 0.0), (20.0, 12.0, 0.004), (5.0, 9.0, -0.1)]
)
def test_general_form_reduces_to_14_for_constant_desired_force(f_d, f_e, x_dot):
    inputs = {"desired_force": f_d, "measured_force": f_e, "tool_velocity": x_dot}
    simple = ForceControlLaw(tool_mass(), K_P, 400.0)
    general = ForceControlLaw(tool_mass(), K_P, 400.0, general=True)
    f_general = _eval(general, inputs | {"desired_force_rate": 0.0, "desired_force_accel": 0.0})
    assert f_general == pytest.approx(_eval(simple, inputs), rel=1e-13, abs=1e-13)


def test_general_form_is_law_12():
    m, k_pf, k_vf = tool_mass(), 400.0, 30.0
    f_d, f_d_dot, f_d_ddot, f_e, x_dot = 20.0, 50.0, -300.0, 14.0, 0.002
    law = ForceControlLaw(m, K_P, k_pf, k_vf, general=True)
    f = _eval(
        law,
        {
            "desired_force": f_d,
            "measured_force": f_e,
            "tool_velocity": x_dot,
            "desired_force_rate": f_d_dot,
            "desired_force_accel": f_d_ddot,
        },
    )
    e_dot = f_d_dot - K_P * x_dot  # ė_f = ḟ_d − ḟ_e with ḟ_e = k_p·ẋ
    expected = (m / K_P) * (f_d_ddot + k_vf * e_dot + k_pf * (f_d - f_e)) + f_e
    assert f == pytest.approx(expected, rel=1e-14)
    # And the rate inputs matter: the (14) value differs.
    assert abs(f - law_14(m, K_P, k_pf, k_vf, f_d, f_e, x_dot)) > 0.01


@pytest.mark.parametrize("k_pf", K_PF_VALUES)
def test_default_k_vf_is_critical(k_pf):
    law = ForceControlLaw(tool_mass(), K_P, k_pf)
    assert law.get_gains(law.CreateDefaultContext()) == (k_pf, 2.0 * math.sqrt(k_pf))
    assert critical_damping(k_pf) == 2.0 * math.sqrt(k_pf)


def test_set_gains_is_per_context_and_invalidates_the_output():
    law = ForceControlLaw(tool_mass(), K_P, 100.0)
    inputs = {"desired_force": 20.0, "measured_force": 5.0, "tool_velocity": 0.01}
    a, b = law.CreateDefaultContext(), law.CreateDefaultContext()
    f_before = _eval(law, inputs, a)  # caches the output in a
    law.set_gains(a, 1600.0, 10.0)
    assert law.get_gains(a) == (1600.0, 10.0)
    assert law.get_gains(b) == (100.0, 20.0)
    # The parameter tickets must invalidate the cached output.
    f_after = law.GetOutputPort("tool_force").Eval(a)[0]
    assert f_after != f_before
    assert f_after == pytest.approx(law_14(tool_mass(), K_P, 1600.0, 10.0, 20.0, 5.0, 0.01))
    law.set_gains(a, 900.0)  # k_vf omitted: critical for the new k_pf
    assert law.get_gains(a) == (900.0, 60.0)
    law.set_model(a, mass=2.0)
    assert law.get_model(a) == (2.0, K_P)
    assert law.get_model(b) == (tool_mass(), K_P)


def test_set_gains_accepts_a_root_context():
    builder = DiagramBuilder()
    law = builder.AddNamedSystem("force_control", ForceControlLaw(tool_mass(), K_P, 100.0))
    for name in ("desired_force", "measured_force", "tool_velocity"):
        builder.ExportInput(law.GetInputPort(name), name)
    builder.ExportOutput(law.GetOutputPort("tool_force"), "tool_force")
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    law.set_gains(root, 400.0, 7.0)
    assert law.get_gains(law.GetMyContextFromRoot(root)) == (400.0, 7.0)


# ---- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, parameter",
    [
        ({"mass": 0.0}, "force_control.mass"),
        ({"mass": -0.375}, "force_control.mass"),
        ({"mass": float("nan")}, "force_control.mass"),
        ({"environment_stiffness": 0.0}, "force_control.environment_stiffness"),
        ({"environment_stiffness": float("inf")}, "force_control.environment_stiffness"),
        ({"k_pf": 0.0}, "force_control.k_pf"),
        ({"k_pf": -100.0}, "force_control.k_pf"),
        ({"k_pf": float("inf")}, "force_control.k_pf"),
        ({"k_pf": "fast"}, "force_control.k_pf"),
        ({"k_vf": -1.0}, "force_control.k_vf"),
        ({"k_vf": float("nan")}, "force_control.k_vf"),
        ({"general": 1}, "force_control.general"),
    ],
)
def test_bad_constructor_input_names_parameter_value_and_rule(kwargs, parameter):
    args = {"mass": 0.375, "environment_stiffness": K_P, "k_pf": 400.0} | kwargs
    with pytest.raises(WorkbenchInputError) as info:
        ForceControlLaw(**args)
    message = str(info.value)
    value = next(iter(kwargs.values()))
    assert message.startswith(f"{parameter} = {value!r}: ")
    if parameter != "force_control.general":
        assert "finite and" in message


def test_zero_damping_is_allowed_but_bad_gains_in_set_gains_are_not():
    law = ForceControlLaw(0.375, K_P, 400.0, 0.0)
    context = law.CreateDefaultContext()
    assert law.get_gains(context) == (400.0, 0.0)
    with pytest.raises(WorkbenchInputError, match=r"^force_control\.k_pf = -1\.0: .*> 0 1/s²"):
        law.set_gains(context, -1.0)
    with pytest.raises(WorkbenchInputError, match=r"^force_control\.k_vf = -2\.0: .*≥ 0 1/s"):
        law.set_gains(context, 100.0, -2.0)
    with pytest.raises(WorkbenchInputError, match=r"^force_control\.mass = 0: "):
        law.set_model(context, mass=0)
    assert law.get_gains(context) == (400.0, 0.0)  # a refused call changes nothing
    assert law.get_model(context) == (0.375, K_P)


# ---- closed loop on a discrete plant --------------------------------------------------------


def _contact_properties(stiffness: float) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(
        point_stiffness=stiffness, friction=CoulombFriction(0.0, 0.0), properties=props
    )
    props.AddProperty("material", "relaxation_time", 0.0)  # SAP's only dissipation: none
    return props


@functools.cache
def _closed_loop(time_step: float):
    """One Diagram per time step, reused for every gain (set per context)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=time_step, contact_model="point", discrete_contact_approximation="sap"
        ),
        builder,
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    radius = TOOL_SPHERE_RADIUS
    tool = plant.AddRigidBody(
        "tool", SpatialInertia(tool_mass(), np.zeros(3), UnitInertia.SolidSphere(radius))
    )
    # Joint frame one radius above the tissue surface z = 0, axis −z into the tissue: the
    # joint coordinate is the penetration x of the ball, its actuation the force f of (11).
    F = plant.AddFrame(FixedOffsetFrame("F", plant.world_frame(), RigidTransform([0, 0, radius])))
    joint = plant.AddJoint(PrismaticJoint("tool_joint", F, tool.body_frame(), [0.0, 0.0, -1.0]))
    plant.AddJointActuator("tool_actuator", joint)
    # Drake puts the two point stiffnesses in series; a stiff tool and a corrected tissue
    # give the pair exactly K_P.
    k_tool = 1.0e4 * K_P
    plant.RegisterCollisionGeometry(
        tool, RigidTransform(), Sphere(radius), "ball", _contact_properties(k_tool)
    )
    plant.RegisterCollisionGeometry(
        plant.world_body(),
        RigidTransform([0.0, 0.0, -0.1]),
        Box(1.0, 1.0, 0.2),
        "tissue",
        _contact_properties(K_P * k_tool / (k_tool - K_P)),
    )
    plant.Finalize()

    law = builder.AddNamedSystem("force_control", ForceControlLaw(tool_mass(), K_P, 100.0))
    sensor = builder.AddSystem(ToolContactForce(plant, tool, lambda p: np.array([0.0, 0.0, 1.0])))
    pick_normal = builder.AddSystem(
        MatrixGain(np.eye(len(OUTPUT_NAMES))[[OUTPUT_NAMES.index("normal")]])
    )
    pick_velocity = builder.AddSystem(MatrixGain(np.array([[0.0, 1.0]])))
    desired = builder.AddSystem(ConstantVectorSource([F_D]))
    builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
    builder.Connect(sensor.get_output_port(), pick_normal.get_input_port())
    builder.Connect(plant.get_state_output_port(), pick_velocity.get_input_port())
    builder.Connect(desired.get_output_port(), law.GetInputPort("desired_force"))
    builder.Connect(pick_normal.get_output_port(), law.GetInputPort("measured_force"))
    builder.Connect(pick_velocity.get_output_port(), law.GetInputPort("tool_velocity"))
    builder.Connect(law.GetOutputPort("tool_force"), plant.get_actuation_input_port())
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, time_step)
    force_log = LogVectorOutput(pick_normal.get_output_port(), builder, time_step)
    return builder.Build(), law, state_log, force_log


@functools.cache
def _simulate(time_step: float, k_pf: float, damping_ratio: float):
    """Returns (t, x, f_e) of the closed loop from rest at first touch, x = 0, for 10/√k_pf s."""
    diagram, law, state_log, force_log = _closed_loop(time_step)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    law.set_gains(context, k_pf, damping_ratio * critical_damping(k_pf))
    simulator.AdvanceTo(10.0 / math.sqrt(k_pf))
    states = state_log.FindLog(context)
    forces = force_log.FindLog(context)
    return states.sample_times(), states.data()[0].copy(), forces.data()[0].copy()


def _error_closed_form(t, k_pf, k_vf, e0=F_D):
    """e(t) of ë + k_vf·ė + k_pf·e = 0 with e(0) = e0, ė(0) = 0 (the tool starts at rest)."""
    omega = math.sqrt(k_pf)
    if k_vf == 2.0 * omega:
        return e0 * (1.0 + omega * t) * np.exp(-omega * t)
    r1, r2 = np.roots([1.0, k_vf, k_pf]).astype(complex)
    return (e0 * (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1)).real


def _error_recursion(time_step, k_pf, k_vf, num_steps, m=None):
    """Force error of the step the module docstring derives: law (14) on the sampled
    f_e = k_p·x_n, then SAP's implicit spring, m(v⁺ − v) = h(f − k_p·x⁺), x⁺ = x + h·v⁺."""
    m = tool_mass() if m is None else m
    h, x, v = time_step, 0.0, 0.0
    xs = [x]
    for _ in range(num_steps):
        f = law_14(m, K_P, k_pf, k_vf, F_D, K_P * x, v)
        v = (v + h / m * (f - K_P * x)) / (1.0 + h * h * K_P / m)
        x += h * v
        xs.append(x)
    return F_D - K_P * np.array(xs)


def test_sampled_contact_force_is_the_spring_force_at_the_sample():
    t, x, f_e = _simulate(1e-3, 400.0, 1.0)
    assert t[1] == pytest.approx(1e-3)
    assert x[0] == 0.0 and f_e[0] == 0.0
    assert x.max() > 1.5e-3  # it pressed in to about f_d/k_p = 2 mm
    np.testing.assert_allclose(f_e, K_P * x, rtol=0, atol=1e-9)


@pytest.mark.parametrize("k_pf", K_PF_VALUES)
def test_drake_step_is_the_derived_recursion(k_pf):
    # An independent formulation of one plant step: it pins down where the one-step lag sits.
    t, x, _ = _simulate(1e-3, k_pf, 1.0)
    expected = _error_recursion(1e-3, k_pf, critical_damping(k_pf), len(t) - 1)
    np.testing.assert_allclose(F_D - K_P * x, expected, rtol=0, atol=1e-9)  # [N]; 1e-12 measured


# The sampled, explicit f_e cancels SAP's implicit spring only up to −h·k_p·ẋ, so to first order
# the error obeys ë + (k_vf + h·k_p/m)·ė + k_pf·e = 0. What is left is the O(h) error of the
# semi-implicit step itself; measured max |Δe|/f_d over the 9 gains: 0.93 % at 1 ms,
# 0.15 % at 0.1 ms (against 6–57 % and 0.6–11 % from the designed (13) without the shift).
# The tolerance allows that first-order term and must shrink with h.
SHIFTED_TOLERANCE = {1e-3: 0.012, 1e-4: 0.002}


@pytest.mark.slow
@pytest.mark.parametrize("time_step", sorted(SHIFTED_TOLERANCE))
@pytest.mark.parametrize("damping_ratio", DAMPING_RATIOS)
@pytest.mark.parametrize("k_pf", K_PF_VALUES)
def test_closed_loop_follows_13_with_the_steps_damping(k_pf, damping_ratio, time_step):
    t, x, _ = _simulate(time_step, k_pf, damping_ratio)
    k_vf = damping_ratio * critical_damping(k_pf)
    shifted = _error_closed_form(t, k_pf, k_vf + time_step * K_P / tool_mass())
    deviation = np.max(np.abs((F_D - K_P * x) - shifted)) / F_D
    assert deviation < SHIFTED_TOLERANCE[time_step]


@pytest.mark.parametrize("damping_ratio", DAMPING_RATIOS)
@pytest.mark.parametrize("k_pf", K_PF_VALUES)
def test_closed_loop_converges_to_13_as_the_step_shrinks(k_pf, damping_ratio):
    # Against the designed response (13) itself — for critical damping e0·(1 + ωt)·e^(−ωt) —
    # the error is dominated by the step's extra damping δ = h·k_p/m. Its first-order effect is
    # δ·∂e/∂k_vf, and |∂e/∂k_vf| ≤ 0.5·e0/k_vf along these trajectories (about 0.4 measured), so
    # the bound is 0.5·δ/k_vf of f_d at h = 0.1 ms. At 1 ms δ/k_vf is 0.3–2.7, outside that
    # linear range: there the test only asserts the deviation shrinks at least 4× per 10× step
    # (measured 5.1–8.5×; exactly first order would be 10×).
    k_vf = damping_ratio * critical_damping(k_pf)
    deviations = {}
    for h in (1e-3, 1e-4):
        t, x, _ = _simulate(h, k_pf, damping_ratio)
        designed = _error_closed_form(t, k_pf, k_vf)
        deviations[h] = np.max(np.abs((F_D - K_P * x) - designed)) / F_D
    delta = 1e-4 * K_P / tool_mass()
    assert deviations[1e-4] < 0.5 * delta / k_vf
    assert deviations[1e-3] > 4.0 * deviations[1e-4]


@pytest.mark.parametrize("k_pf", K_PF_VALUES)
def test_critical_gains_hold_the_desired_force_without_overshoot(k_pf):
    # The chapter's aim: hold f_d. At 10/ω the designed error is 11·e^(−10)·f_d ≈ 0.01 N; the
    # 0.1 ms loop (damping ratio 1.03–1.13 with the step's share) must be within 1 % by then.
    # The step's extra damping only adds to k_vf, so neither step may overshoot. (At 1 ms and
    # k_pf = 100 the loop is so overdamped, ratio 2.3, that f_e is still 11 % short at 1 s:
    # the slow root of the shifted form, which test_closed_loop_follows_13_with_the_steps_damping
    # covers.)
    _, _, f_e = _simulate(1e-4, k_pf, 1.0)
    assert f_e[-1] == pytest.approx(F_D, abs=0.01 * F_D)
    for h in (1e-3, 1e-4):
        _, _, f_e = _simulate(h, k_pf, 1.0)
        assert f_e.max() < F_D * (1.0 + 1e-9)
