"""Chapter 1 drive: DcMotor, PdRegulator (eq. 8), DriveConfig, and the implicit realisation.

The equivalence tests run the text's drive law two independent ways on a 2-DOF arm built here
(a heavy link with joint 1's gains and a light, wrist-like link with joint 6's gains):
(a) Drake's PD-controlled actuators + joint damping on a discrete 1 ms SAP plant, and
(b) the explicit chain PdRegulator → DcMotor → actuation on a continuous plant integrated by
the L-stable radau3 with error control (feasible with the text's full gains).
"""

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, SpatialInertia
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from workbench.errors import WorkbenchInputError
from workbench.systems import (
    AddDriveMonitor,
    ApplyDrivePdGains,
    DcMotor,
    DriveConfig,
    PdRegulator,
    joint_damping,
    plant_pd_gains,
)

RNG_SEEDS = [0, 1, 2]


# ---------------------------------------------------------------- the LeafSystems


def test_dc_motor_ports_and_no_state():
    motor = DcMotor(b1=[4000.0] * 3, b2=[1000.0] * 3)
    assert motor.num_input_ports() == 2 and motor.num_output_ports() == 1
    assert motor.GetInputPort("voltage").size() == 3
    assert motor.GetInputPort("joint_velocity").size() == 3
    assert motor.GetOutputPort("torque").size() == 3
    context = motor.CreateDefaultContext()
    assert context.num_continuous_states() == 0 and context.num_discrete_state_groups() == 0
    assert motor.HasDirectFeedthrough(0, 0) and motor.HasDirectFeedthrough(1, 0)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_dc_motor_matches_eq_8(seed):
    rng = np.random.default_rng(seed)
    b1, b2 = rng.uniform(1, 5000, 4), rng.uniform(0, 2000, 4)
    u, theta_dot = rng.normal(0, 10, 4), rng.normal(0, 3, 4)
    motor = DcMotor(b1, b2)
    context = motor.CreateDefaultContext()
    motor.GetInputPort("voltage").FixValue(context, u)
    motor.GetInputPort("joint_velocity").FixValue(context, theta_dot)
    M = motor.GetOutputPort("torque").Eval(context)
    assert_allclose(M, [b1[i] * u[i] - b2[i] * theta_dot[i] for i in range(4)], rtol=1e-14)


def test_dc_motor_constants_are_per_context_parameters():
    motor = DcMotor(b1=[4000.0], b2=[1000.0])
    context = motor.CreateDefaultContext()
    motor.GetInputPort("voltage").FixValue(context, [0.5])
    motor.GetInputPort("joint_velocity").FixValue(context, [2.0])
    assert_allclose(motor.GetOutputPort("torque").Eval(context), [4000 * 0.5 - 1000 * 2.0])
    context.get_mutable_numeric_parameter(1).SetFromVector([10.0])  # b2
    assert_allclose(motor.GetOutputPort("torque").Eval(context), [4000 * 0.5 - 10 * 2.0])


def test_pd_regulator_ports_and_no_state():
    regulator = PdRegulator(k1=[100.0, 90.0], k2=[0.2, 0.05])
    assert regulator.num_input_ports() == 2 and regulator.num_output_ports() == 1
    assert regulator.GetInputPort("desired_state").size() == 4
    assert regulator.GetInputPort("estimated_state").size() == 4
    assert regulator.GetOutputPort("control").size() == 2
    context = regulator.CreateDefaultContext()
    assert context.num_continuous_states() == 0 and context.num_discrete_state_groups() == 0


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_pd_regulator_matches_text_law(seed):
    rng = np.random.default_rng(seed)
    n = 6
    k1, k2 = rng.uniform(0, 100, n), rng.uniform(0, 0.3, n)
    phi_star, phi_dot_star = rng.normal(size=n), rng.normal(size=n)
    phi, phi_dot = rng.normal(size=n), rng.normal(size=n)
    regulator = PdRegulator(k1, k2)
    context = regulator.CreateDefaultContext()
    regulator.GetInputPort("desired_state").FixValue(context, np.r_[phi_star, phi_dot_star])
    regulator.GetInputPort("estimated_state").FixValue(context, np.r_[phi, phi_dot])
    u = regulator.GetOutputPort("control").Eval(context)
    expected = [
        -k1[i] * (phi[i] - phi_star[i]) - k2[i] * (phi_dot[i] - phi_dot_star[i]) for i in range(n)
    ]
    assert_allclose(u, expected, rtol=1e-13, atol=1e-15)


def test_pd_regulator_sign_pulls_back_onto_the_programme():
    # The text's Δφ = φ − φ*: a joint ahead of its programme gets a negative voltage.
    regulator = PdRegulator(k1=[100.0], k2=[0.2])
    context = regulator.CreateDefaultContext()
    regulator.GetInputPort("desired_state").FixValue(context, [0.0, 0.0])
    regulator.GetInputPort("estimated_state").FixValue(context, [0.01, 0.0])
    assert_allclose(regulator.GetOutputPort("control").Eval(context), [-1.0])
    regulator.GetInputPort("estimated_state").FixValue(context, [0.0, -1.0])
    assert_allclose(regulator.GetOutputPort("control").Eval(context), [0.2])


@pytest.mark.parametrize("system", [DcMotor, PdRegulator])
def test_leaf_systems_reject_mismatched_lengths(system):
    with pytest.raises(WorkbenchInputError, match="one value per joint"):
        system([1.0, 2.0], [1.0])


# ---------------------------------------------------------------- DriveConfig


def test_default_config_is_the_text_values_and_the_numerical_note():
    config = DriveConfig()
    config.validate(num_joints=6)
    assert config.b1 == [4000.0] * 6 and config.b2 == [1000.0] * 6
    assert config.k1 == [100, 100, 100, 90, 90, 90]
    assert config.k2 == [0.2, 0.17, 0.14, 0.11, 0.08, 0.05]
    kp, kd = plant_pd_gains(config)
    damping = joint_damping(config)
    # "a joint stiffness of 3.6–4·10⁵ N·m/rad and damping of 1200–1800 N·m·s/rad".
    assert_allclose([kp.min(), kp.max()], [3.6e5, 4.0e5])
    assert_allclose([(kd + damping).min(), (kd + damping).max()], [1200.0, 1800.0])
    assert_allclose(kd, [800, 680, 560, 440, 320, 200])


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(k1=[100.0] * 5), r"drive\.k1 = \[.*\]: a list with one value per joint \(6 joints\)"),
        (dict(b2=[1000.0] * 7), r"drive\.b2 = .*one value per joint \(6 joints\)"),
        (
            dict(b1=[4000.0] * 5 + [0.0]),
            r"drive\.b1\[5\] = 0\.0: a torque per volt in \[0\.001, 1e\+06\] N·m/V",
        ),
        (
            dict(b2=[1000.0, -1.0] + [1000.0] * 4),
            r"drive\.b2\[1\] = -1\.0: .*\[0, 100000\] N·m·s/rad",
        ),
        (
            dict(k1=[100.0] * 3 + [float("nan")] + [90.0] * 2),
            r"drive\.k1\[3\] = nan: .*\[0, 1e\+06\] V/rad",
        ),
        (dict(k2=[0.2, 0.17, 0.14, -0.11, 0.08, 0.05]), r"drive\.k2\[3\] = -0\.11: .*V·s/rad"),
    ],
)
def test_bad_config_names_parameter_index_value_and_rule(change, message):
    config = dataclasses.replace(DriveConfig(), **change)
    with pytest.raises(WorkbenchInputError, match=message):
        config.validate(num_joints=6)


def test_config_loads_as_a_typed_yaml_scenario_field():
    @dataclasses.dataclass
    class Scenario:
        drive: DriveConfig = dataclasses.field(default_factory=DriveConfig)

    scenario = yaml_load_typed(
        schema=Scenario, data="drive:\n  k1: [1, 2, 3, 4, 5, 6]\n", defaults=Scenario()
    )
    assert scenario.drive.k1 == [1, 2, 3, 4, 5, 6]
    assert scenario.drive.k2 == DriveConfig().k2  # Untouched fields keep the text's values.
    scenario.drive.validate(num_joints=6)


# ---------------------------------------------------------------- the test arm

L1, L2 = 0.4, 0.2  # link lengths [m]
M1, M2 = 5.0, 0.1  # link masses [kg]; link 2: I = M2·L2²/3 ≈ 1.3·10⁻³ kg·m², wrist-like
TEST_DRIVE = DriveConfig(b1=[4000.0] * 2, b2=[1000.0] * 2, k1=[100.0, 90.0], k2=[0.2, 0.05])
H = 1e-3  # the discrete plant's step [s]
T_END = 1.0
AMPLITUDE = np.array([0.5, 0.8])  # desired φ* = A·sin(2π·t) [rad]
OMEGA = 2 * np.pi


def _add_arm(builder: DiagramBuilder, time_step: float):
    """A vertical 2-link arm (revolute joints about y, gravity on) with one actuator a joint."""
    plant = builder.AddSystem(MultibodyPlant(time_step))
    heavy = plant.AddRigidBody("heavy", SpatialInertia.ThinRodWithMassAboutEnd(M1, L1, [1, 0, 0]))
    light = plant.AddRigidBody("light", SpatialInertia.ThinRodWithMassAboutEnd(M2, L2, [1, 0, 0]))
    tip = plant.AddFrame(FixedOffsetFrame("tip", heavy.body_frame(), RigidTransform([L1, 0, 0])))
    joint1 = plant.AddJoint(RevoluteJoint("j1", plant.world_frame(), heavy.body_frame(), [0, 1, 0]))
    joint2 = plant.AddJoint(RevoluteJoint("j2", tip, light.body_frame(), [0, 1, 0]))
    actuators = [plant.AddJointActuator("a1", joint1), plant.AddJointActuator("a2", joint2)]
    return plant, actuators


def _desired_trajectory() -> PiecewisePolynomial:
    t = np.linspace(0.0, T_END, 401)
    q = AMPLITUDE[:, None] * np.sin(OMEGA * t)[None, :]
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        t, q, AMPLITUDE * OMEGA, AMPLITUDE * OMEGA * np.cos(OMEGA * T_END)
    )


def _run_implicit_discrete():
    """(a): the law realised by Drake's PD actuators + joint damping, SAP, 1 ms."""
    builder = DiagramBuilder()
    plant, actuators = _add_arm(builder, H)
    ApplyDrivePdGains(plant, actuators, TEST_DRIVE)
    plant.Finalize()
    source = builder.AddSystem(TrajectorySource(_desired_trajectory(), output_derivative_order=1))
    builder.Connect(
        source.get_output_port(),
        plant.get_desired_state_input_port(actuators[0].model_instance()),
    )
    monitor = AddDriveMonitor(builder, plant, actuators, source.get_output_port(), TEST_DRIVE)
    logs = [
        LogVectorOutput(port, builder, publish_period=H)
        for port in (
            plant.get_state_output_port(),
            plant.get_net_actuation_output_port(),
            monitor.torque,
        )
    ]
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(T_END)
    return [log.FindLog(simulator.get_context()) for log in logs]


def _run_explicit_continuous():
    """(b): PdRegulator → DcMotor → actuation on a continuous plant, radau3 (L-stable)."""
    builder = DiagramBuilder()
    plant, actuators = _add_arm(builder, 0.0)
    plant.Finalize()
    source = builder.AddSystem(TrajectorySource(_desired_trajectory(), output_derivative_order=1))
    monitor = AddDriveMonitor(builder, plant, actuators, source.get_output_port(), TEST_DRIVE)
    builder.Connect(monitor.torque, plant.get_actuation_input_port())
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=H)
    simulator = Simulator(builder.Build())
    ResetIntegratorFromFlags(simulator, "radau3", H)
    # 1e-5 agrees with 1e-7 to ~1e-9 rad on this run: far below the tolerances used below.
    simulator.get_mutable_integrator().set_target_accuracy(1e-5)
    simulator.AdvanceTo(T_END)
    return state_log.FindLog(simulator.get_context())


@pytest.fixture(scope="module")
def runs():
    state_a, actuation_a, monitor_a = _run_implicit_discrete()
    state_b = _run_explicit_continuous()
    assert_allclose(state_a.sample_times(), state_b.sample_times())
    return dict(
        t=state_a.sample_times(),
        x_a=state_a.data(),
        u_a=actuation_a.data(),
        M_a=monitor_a.data(),
        x_b=state_b.data(),
    )


def test_test_arm_is_as_stiff_as_the_text_wrist():
    # Numerical note: damping pole (b1·k2 + b2)/I near 10⁶ s⁻¹ on a light wrist link.
    _, kd = plant_pd_gains(TEST_DRIVE)
    inertia_2 = M2 * L2**2 / 3
    assert 5e5 < (kd[1] + TEST_DRIVE.b2[1]) / inertia_2 < 2e6


def test_implicit_plant_pd_tracks_like_the_explicit_chain(runs):
    t, x_a, x_b = runs["t"], runs["x_a"], runs["x_b"]
    q_star = AMPLITUDE[:, None] * np.sin(OMEGA * t)[None, :]
    q_a, q_b, v_a, v_b = x_a[:2], x_b[:2], x_a[2:], x_b[2:]
    # The tracking error (lag b2·φ̇*/Kp + dynamics, ~1e-2 rad) must dwarf the tolerances,
    # so a law missing a term (e.g. the b2 back-EMF: 8 mrad on joint 1) could not pass.
    assert np.all(np.abs(q_b - q_star).max(axis=1) > 5e-3)
    # (a)'s step t_n → t_(n+1) uses φ*(t_n): its response lags (b)'s by one step h. Unshifted,
    # that shows as ≈ h·|φ̇*|; measured 3.1 and 5.0 mrad = h·A·2π.
    assert np.all(np.abs(q_a - q_b).max(axis=1) <= 1.05 * H * AMPLITUDE * OMEGA)
    # With the one-step lag removed, after the start transient (slow pole Kp/(Kd + b2) ≈
    # 300 s⁻¹, gone by 0.1 s): positions agree to 2e-4 rad (measured 4–5e-5) and velocities
    # to h·max|φ̈*| (backward Euler's O(h) velocity error; measured 1.0 and 1.6e-2 rad/s).
    late = t >= 0.1
    shifted_a, shifted_b = x_a[:, 1:][:, late[:-1]], x_b[:, :-1][:, late[:-1]]
    assert_allclose(shifted_a[:2], shifted_b[:2], rtol=0, atol=2e-4)
    for joint in range(2):
        assert_allclose(
            shifted_a[2 + joint], shifted_b[2 + joint], rtol=0, atol=H * AMPLITUDE[joint] * OMEGA**2
        )
    assert np.abs(v_a - v_b).max() > 0  # Two genuinely different simulations.


def test_monitor_torque_equals_the_torque_the_plant_applied(runs):
    # Plant's own split: net actuation (the PD part, evaluated implicitly by SAP) plus the
    # joint damping −b2·v.
    # Monitor: PdRegulator → DcMotor on the logged state. Same algebra, so equal to round-off.
    x_a, u_a, M_a = runs["x_a"], runs["u_a"], runs["M_a"]
    M_plant = u_a - np.asarray(TEST_DRIVE.b2)[:, None] * x_a[2:]
    # Sample 0 (t = 0) precedes the first step: nothing applied yet on either side.
    assert np.abs(M_plant[:, 1:]).max() > 100.0
    assert_allclose(M_a[:, 1:], M_plant[:, 1:], rtol=0, atol=1e-8)
    # Independently of how the plant splits it: the step's equations of motion,
    # M(q_n)·(v_(n+1) − v_n)/h + C(q_n, v_n)·v_n − τ_g(q_n) = τ applied over the step
    # (SAP linearises about x_n), must balance the monitor's M at t_(n+1) — damping included.
    plant, _ = _add_arm(DiagramBuilder(), H)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    tau = np.zeros_like(M_a)
    for n in range(x_a.shape[1] - 1):
        plant.SetPositionsAndVelocities(context, x_a[:, n])
        v_dot = (x_a[2:, n + 1] - x_a[2:, n]) / H
        tau[:, n + 1] = (
            plant.CalcMassMatrix(context) @ v_dot
            + plant.CalcBiasTerm(context)
            - plant.CalcGravityGeneralizedForces(context)
        )
    assert_allclose(tau[:, 1:], M_a[:, 1:], rtol=0, atol=1e-8)


def test_explicit_chain_on_a_1ms_discrete_plant_diverges():
    # Why the implicit realisation: torque held over a 1 ms step multiplies the light
    # joint's velocity by about 1 − h·(b1·k2 + b2)/I ≈ −900 per step.
    builder = DiagramBuilder()
    plant, actuators = _add_arm(builder, H)
    plant.Finalize()
    zero_desired = builder.AddSystem(ConstantVectorSource(np.zeros(4)))
    monitor = AddDriveMonitor(builder, plant, actuators, zero_desired.get_output_port(), TEST_DRIVE)
    builder.Connect(monitor.torque, plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, [0.01, 0.01])
    simulator.AdvanceTo(3 * H)
    assert np.abs(plant.GetVelocities(plant_context)).max() > 1e6  # rad/s, from 10 mrad


# ---------------------------------------------------------------- ApplyDrivePdGains


def test_apply_sets_actuator_gains_and_joint_damping():
    builder = DiagramBuilder()
    plant, actuators = _add_arm(builder, H)
    ApplyDrivePdGains(plant, actuators, TEST_DRIVE)
    for actuator, p, d, b2 in zip(actuators, [4e5, 3.6e5], [800.0, 200.0], TEST_DRIVE.b2):
        gains = actuator.get_controller_gains()
        assert (gains.p, gains.d) == pytest.approx((p, d), rel=1e-15)
        assert_allclose(actuator.joint().default_damping_vector(), [b2])


def test_apply_rejects_continuous_finalized_and_mismatched_inputs():
    builder = DiagramBuilder()
    plant, actuators = _add_arm(builder, 0.0)
    with pytest.raises(WorkbenchInputError, match="plant.time_step = 0.0: > 0"):
        ApplyDrivePdGains(plant, actuators, TEST_DRIVE)
    builder = DiagramBuilder()
    plant, actuators = _add_arm(builder, H)
    wrong_count = r"drive\.b1 = \[4000\.0, 4000\.0\]: .*\(1 joints\)"
    with pytest.raises(WorkbenchInputError, match=wrong_count):
        ApplyDrivePdGains(plant, actuators[:1], TEST_DRIVE)
    with pytest.raises(WorkbenchInputError, match="increasing JointActuatorIndex"):
        ApplyDrivePdGains(plant, actuators[::-1], TEST_DRIVE)
    plant.Finalize()
    with pytest.raises(WorkbenchInputError, match="before Finalize"):
        ApplyDrivePdGains(plant, actuators, TEST_DRIVE)
