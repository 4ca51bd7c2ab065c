"""Chapter 2's pneumatic drive: PneumaticCylinder, the orifice flow, CylinderLinkage,
StrokeController and their parameters.

Independent references used here: the textbook form of the subsonic orifice flow
(ṁ = A·p_u·√(2k/(R·T·(k−1))·(r^(2/k) − r^((k+1)/k)))); the Richer & Hurmuzlu ODE in pressure
form, ṗ = (n·R·T/V)·ṁ − (n·p/V)·V̇, integrated by scipy's Radau (the system integrates the
equivalent d(p·V^n)/dt form in its own discrete way); the air-spring stiffness n·Σ p_i·A_i²/V_i;
finite differences of the linkage; `workbench.kinematics.mango`.
"""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    LogVectorOutput,
    Multiplexer,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial
from scipy.integrate import solve_ivp

from workbench.errors import WorkbenchInputError
from workbench.kinematics.mango import cylinder_strokes, joint_angles, moment_arms
from workbench.pneumatic_params import (
    AirParams,
    PneumaticDriveParams,
    StrokeControllerGains,
)
from workbench.systems.linkage import CylinderLinkage, mango_mounts
from workbench.systems.pneumatic_cylinder import (
    PneumaticCylinder,
    balanced_pressures,
    orifice_flow_function,
    orifice_mass_flow,
    valve_effective_area,
)
from workbench.systems.stroke_controller import StrokeController, check_stroke_reference

PARAMS = PneumaticDriveParams()
AIR, CYL = PARAMS.air, PARAMS.cylinder
H = 1e-3  # [s] the cylinder's and the plant's step


def _fixed(system, context, **inputs):
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, float)))


def _volumes(s):
    return (
        CYL.dead_volume_cap + CYL.cap_area * s,
        CYL.dead_volume_rod + CYL.annulus_area * (CYL.stroke - s),
    )


# ---------------------------------------------------------------- parameters


def test_catalogue_geometry_and_valve_area():
    assert (CYL.bore, CYL.rod_diameter, CYL.stroke) == (0.032, 0.012, 0.150)
    assert CYL.cap_area == pytest.approx(8.0425e-4, rel=1e-4)
    assert CYL.annulus_area == pytest.approx(CYL.cap_area - math.pi * 0.012**2 / 4, rel=1e-12)
    assert AIR.supply_pressure == pytest.approx(701_325.0)
    assert AIR.critical_pressure_ratio == pytest.approx(0.5283, abs=1e-4)
    # 700 standard l/min at 6 bar gauge in, 5 bar gauge out, with ISO 8778 density 1.185.
    area = valve_effective_area(PARAMS.valve, AIR)
    p_in = 6e5 + AIR.atmospheric_pressure
    flow = orifice_mass_flow(p_in, p_in - 1e5, area, AIR)
    assert flow == pytest.approx(700e-3 / 60 * 1.185, rel=1e-12)
    assert area == pytest.approx(11.63e-6, rel=1e-3)


def test_params_load_as_typed_yaml():
    data = "cylinder:\n  bore: 0.04\n  rod_diameter: 0.016\nair:\n  supply_pressure_gauge: 5.0e5\n"
    params = yaml_load_typed(
        schema=PneumaticDriveParams, data=data, defaults=PneumaticDriveParams()
    )
    assert (params.cylinder.bore, params.cylinder.rod_diameter) == (0.04, 0.016)
    assert params.cylinder.stroke == 0.150 and params.air.supply_pressure_gauge == 5e5
    params.validate()


@pytest.mark.parametrize(
    "part, change, message",
    [
        (
            "cylinder",
            {"bore": 0.0},
            r"pneumatic\.cylinder\.bore = 0\.0: a diameter in \[0\.002, 0\.5\] m",
        ),
        ("cylinder", {"bore": -0.03}, r"pneumatic\.cylinder\.bore = -0\.03"),
        (
            "cylinder",
            {"rod_diameter": 0.032},
            r"pneumatic\.cylinder\.rod_diameter = 0\.032: .*< "
            r"the bore",
        ),
        ("cylinder", {"rod_diameter": 0.05}, r"pneumatic\.cylinder\.rod_diameter = 0\.05"),
        ("cylinder", {"stroke": float("nan")}, r"pneumatic\.cylinder\.stroke = nan"),
        ("cylinder", {"dead_volume_cap": 0.0}, r"pneumatic\.cylinder\.dead_volume_cap = 0\.0"),
        ("cylinder", {"coulomb_friction": -1.0}, r"pneumatic\.cylinder\.coulomb_friction"),
        ("cylinder", {"friction_velocity_scale": 0.0}, r"friction_velocity_scale = 0\.0"),
        ("air", {"supply_pressure_gauge": 0.0}, r"pneumatic\.air\.supply_pressure_gauge = 0\.0"),
        ("air", {"supply_pressure_gauge": -2e5}, r"pneumatic\.air\.supply_pressure_gauge"),
        (
            "air",
            {"polytropic_exponent": 1.5},
            r"pneumatic\.air\.polytropic_exponent = 1\.5: "
            r".*between 1 .* and k = 1\.4",
        ),
        ("air", {"temperature": 0.0}, r"pneumatic\.air\.temperature = 0\.0"),
        (
            "air",
            {"atmospheric_pressure": "1 bar"},
            r"atmospheric_pressure = '1 bar': an absolute pressure in \[10000, 200000\] Pa",
        ),
        ("valve", {"nominal_flow_rate": 0.0}, r"pneumatic\.valve\.nominal_flow_rate = 0\.0"),
        ("valve", {"laminar_pressure_ratio": 0.5}, r"laminar_pressure_ratio = 0\.5: .*critical"),
    ],
)
def test_bad_parameters_name_the_field(part, change, message):
    params = PneumaticDriveParams()
    setattr(params, part, dataclasses.replace(getattr(params, part), **change))
    with pytest.raises(WorkbenchInputError, match=message):
        params.validate()
    with pytest.raises(WorkbenchInputError, match=message):
        PneumaticCylinder(params)


def test_bad_system_arguments():
    with pytest.raises(WorkbenchInputError, match="num_cylinders = 0"):
        PneumaticCylinder(PARAMS, 0)
    with pytest.raises(WorkbenchInputError, match="time_step = 0"):
        PneumaticCylinder(PARAMS, time_step=0)
    with pytest.raises(WorkbenchInputError, match="substeps = 0"):
        PneumaticCylinder(PARAMS, substeps=0)
    with pytest.raises(WorkbenchInputError, match=r"stroke_controller\.k_p = -1"):
        StrokeController(StrokeControllerGains(k_p=-1.0))
    with pytest.raises(WorkbenchInputError, match=r"stroke_controller\.k_f = nan"):
        StrokeController(StrokeControllerGains(k_f=float("nan")))
    with pytest.raises(WorkbenchInputError, match="mounts"):
        CylinderLinkage(np.ones((2, 2)))
    cylinder = PneumaticCylinder(PARAMS)
    context = cylinder.CreateDefaultContext()
    with pytest.raises(WorkbenchInputError, match="stroke"):
        cylinder.SetChamberPressures(context, 3e5, 3e5, 0.2)
    with pytest.raises(WorkbenchInputError, match="supply_pressure_gauge"):
        cylinder.SetSupplyPressure(context, -1.0)


# ---------------------------------------------------------------- the orifice


def _textbook_subsonic(p_up, p_down, area):
    k, r_gas, t = AIR.heat_capacity_ratio, AIR.gas_constant, AIR.temperature
    r = p_down / p_up
    return (
        area * p_up * np.sqrt(2 * k / (r_gas * t * (k - 1)) * (r ** (2 / k) - r ** ((k + 1) / k)))
    )


def test_choked_flow_is_independent_of_downstream_pressure():
    k, r_gas, t = AIR.heat_capacity_ratio, AIR.gas_constant, AIR.temperature
    area, p_up = 1e-5, 7e5
    ratios = np.linspace(0.05, 0.528, 25)
    flow = orifice_mass_flow(p_up, ratios * p_up, area, AIR)
    c1 = np.sqrt(k / r_gas * (2 / (k + 1)) ** ((k + 1) / (k - 1)))
    closed_form = area * p_up / np.sqrt(t) * c1
    assert_allclose(flow, closed_form, rtol=1e-12)
    # Above the critical ratio the flow falls: choking is what made it flat.
    assert orifice_mass_flow(p_up, 0.6 * p_up, area, AIR) < 0.99 * closed_form


def test_unchoked_flow_matches_the_textbook_formula_and_is_continuous():
    area, p_up = 1e-5, 7e5
    ratios = np.linspace(0.53, 0.999, 40)
    assert_allclose(
        orifice_mass_flow(p_up, ratios * p_up, area, AIR),
        _textbook_subsonic(p_up, ratios * p_up, area),
        rtol=1e-12,
    )
    r_crit = AIR.critical_pressure_ratio
    below, above = (
        orifice_mass_flow(p_up, (r_crit - 1e-10) * p_up, area, AIR),
        orifice_mass_flow(p_up, (r_crit + 1e-10) * p_up, area, AIR),
    )
    assert above == pytest.approx(below, rel=1e-9)
    # Laminar end: continuous at r_lam, linear to zero at r = 1; reverse flow is negative.
    r_lam = PARAMS.valve.laminar_pressure_ratio
    psi = orifice_flow_function(np.array([r_lam - 1e-12, r_lam + 1e-12, 1.0]), AIR)
    assert psi[1] == pytest.approx(psi[0], rel=1e-6) and psi[2] == 0.0
    assert orifice_mass_flow(3e5, 5e5, area, AIR) == -orifice_mass_flow(5e5, 3e5, area, AIR)


@pytest.mark.parametrize("command", [1.0, 0.4, -0.7])
def test_system_flow_matches_the_orifice_function(command):
    # The LeafSystem's scalar flow code against the vectorised function: supply into the cap
    # side for u > 0, into the rod side for u < 0, over choked, subsonic and laminar ratios.
    n = 5
    cylinder = PneumaticCylinder(PARAMS, n)
    context = cylinder.CreateDefaultContext()
    p_chamber = np.array([1.2e5, 3.6e5, 5.5e5, 6.99e5, 7.0132e5])
    s = np.full(n, 0.07)
    side = "cap" if command > 0 else "rod"
    other = np.full(n, 2e5)
    cylinder.SetChamberPressures(
        context, p_chamber if side == "cap" else other, other if side == "cap" else p_chamber, s
    )
    _fixed(cylinder, context, stroke=s, stroke_velocity=np.zeros(n), valve_command=[command] * n)
    flow = cylinder.GetOutputPort("supply_mass_flow").Eval(context)
    area = valve_effective_area(PARAMS.valve, AIR) * abs(command)
    assert_allclose(flow, orifice_mass_flow(AIR.supply_pressure, p_chamber, area, AIR), rtol=1e-12)


# ---------------------------------------------------------------- the cylinder at rest


def test_ports_state_and_feedthrough():
    cylinder = PneumaticCylinder(PARAMS, 4)
    inputs = [cylinder.get_input_port(i) for i in range(cylinder.num_input_ports())]
    outputs = [cylinder.get_output_port(i) for i in range(cylinder.num_output_ports())]
    assert [(p.get_name(), p.size()) for p in inputs] == [
        ("stroke", 4),
        ("stroke_velocity", 4),
        ("valve_command", 4),
    ]
    assert [(p.get_name(), p.size()) for p in outputs] == [
        ("force", 4),
        ("chamber_pressures", 8),
        ("supply_mass_flow", 4),
        ("cumulative_air_mass", 8),
    ]
    context = cylinder.CreateDefaultContext()
    assert context.num_continuous_states() == 0
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state_vector().size() == 20
    feedthrough = {
        (i, o) for i in range(3) for o in range(4) if cylinder.HasDirectFeedthrough(i, o)
    }
    assert feedthrough == {(0, 0), (1, 0), (0, 1), (0, 2), (2, 2)}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_force_is_the_pressure_balance_at_zero_velocity(seed):
    # Sign/area convention: F > 0 extends; p1 acts on A1 (cap side), p2 on A2 = A1 − A_rod,
    # the atmosphere on the rod's end A_rod; absolute pressures.
    rng = np.random.default_rng(seed)
    n = 4
    cylinder = PneumaticCylinder(PARAMS, n)
    context = cylinder.CreateDefaultContext()
    s = rng.uniform(0.0, CYL.stroke, n)
    p1, p2 = rng.uniform(1.0e5, 7.0e5, n), rng.uniform(1.0e5, 7.0e5, n)
    cylinder.SetChamberPressures(context, p1, p2, s)
    _fixed(cylinder, context, stroke=s, stroke_velocity=np.zeros(n), valve_command=np.zeros(n))
    expected = p1 * CYL.cap_area - p2 * CYL.annulus_area - AIR.atmospheric_pressure * CYL.rod_area
    assert_allclose(cylinder.GetOutputPort("force").Eval(context), expected, rtol=1e-12)
    assert_allclose(
        cylinder.GetOutputPort("chamber_pressures").Eval(context),
        np.concatenate([p1, p2]),
        rtol=1e-14,
    )
    # Moving: the seal friction F_c·tanh(v/v_s) + b·v opposes the velocity.
    v = rng.uniform(-0.5, 0.5, n)
    cylinder.GetInputPort("stroke_velocity").FixValue(context, v)
    friction = (
        CYL.coulomb_friction * np.tanh(v / CYL.friction_velocity_scale) + CYL.viscous_friction * v
    )
    assert_allclose(cylinder.GetOutputPort("force").Eval(context), expected - friction, rtol=1e-12)


def test_balanced_pressures_give_zero_force():
    p1, p2 = balanced_pressures(PARAMS)
    cylinder = PneumaticCylinder(PARAMS)
    context = cylinder.CreateDefaultContext()
    cylinder.SetChamberPressures(context, p1, p2, 0.03)
    _fixed(cylinder, context, stroke=0.03, stroke_velocity=0.0, valve_command=0.0)
    assert abs(cylinder.GetOutputPort("force").Eval(context)[0]) < 1e-10


def test_end_stops_push_back_and_never_pull():
    cylinder = PneumaticCylinder(PARAMS, 4)
    context = cylinder.CreateDefaultContext()
    p1, p2 = balanced_pressures(PARAMS)
    cylinder.SetChamberPressures(context, p1, p2, [0.0, 0.0, CYL.stroke, CYL.stroke])
    s = np.array([-0.001, -0.001, CYL.stroke + 0.002, CYL.stroke + 0.002])
    v = np.array([0.0, 1.0, 0.0, -1.0])  # the last: leaving the stops fast
    _fixed(cylinder, context, stroke=s, stroke_velocity=v, valve_command=np.zeros(4))
    force = cylinder.GetOutputPort("force").Eval(context)
    friction = (
        CYL.coulomb_friction * np.tanh(v / CYL.friction_velocity_scale) + CYL.viscous_friction * v
    )
    stop = force + friction  # the pressure part is 0 (balanced, volumes clipped at the stop)
    k = CYL.end_stop_stiffness
    assert stop[0] == pytest.approx(k * 0.001) and stop[2] == pytest.approx(-k * 0.002)
    assert stop[1] == pytest.approx(0.0, abs=1e-9)  # k·δ − c·v < 0: released, not pulled
    assert stop[3] == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------- dynamics


class _Motion(LeafSystem):
    """Prescribed stroke s(t), its rate and a valve command u(t), for open-loop runs."""

    def __init__(self, stroke, rate, command, n=1):
        super().__init__()
        self.DeclareVectorOutputPort(
            "stroke", n, lambda c, o: o.SetFromVector(np.full(n, stroke(c.get_time())))
        )
        self.DeclareVectorOutputPort(
            "stroke_velocity", n, lambda c, o: o.SetFromVector(np.full(n, rate(c.get_time())))
        )
        self.DeclareVectorOutputPort(
            "valve_command", n, lambda c, o: o.SetFromVector(np.full(n, command(c.get_time())))
        )


def _open_loop(params, stroke, rate, command, t_end, p0, *, time_step=H):
    builder = DiagramBuilder()
    motion = builder.AddSystem(_Motion(stroke, rate, command))
    cylinder = builder.AddSystem(PneumaticCylinder(params, time_step=time_step))
    for i in range(3):
        builder.Connect(motion.get_output_port(i), cylinder.get_input_port(i))
    ports = [motion.get_output_port(0)] + [cylinder.get_output_port(i) for i in range(4)]
    logs = [LogVectorOutput(port, builder, publish_period=H) for port in ports]
    simulator = Simulator(builder.Build())
    cylinder.SetChamberPressures(simulator.get_mutable_context(), p0[0], p0[1], stroke(0.0))
    simulator.AdvanceTo(t_end)
    found = [log.FindLog(simulator.get_context()) for log in logs]
    return found[0].sample_times(), [f.data() for f in found]


def test_closed_valve_stiffness_is_the_air_spring():
    # Valves closed, the piston pushed ±0.1 mm about s0 over many steps: the force–stroke slope
    # must be n·Σ p_i·A_i²/V_i. A model without the V̇ term (or with n where it should not be)
    # would give 0 (or a wrong) stiffness.
    s0, amplitude = 0.06, 1e-4
    p1, p2 = balanced_pressures(PARAMS)
    t, (s, force, pressures, _, _) = _open_loop(
        PARAMS,
        lambda t: s0 + amplitude * math.sin(2 * math.pi * 5 * t),
        lambda t: 0.0,
        lambda t: 0.0,
        0.4,
        (p1, p2),
    )
    slope = np.polyfit(s[0] - s0, force[0], 1)[0]
    v1, v2 = _volumes(s0)
    n = AIR.polytropic_exponent
    k_air = n * (p1 * CYL.cap_area**2 / v1 + p2 * CYL.annulus_area**2 / v2)
    assert -slope == pytest.approx(k_air, rel=1e-5)  # measured 1.4e-6
    # And the state did not drift: back at s0 the pressures are the initial ones.
    at_s0 = np.abs(s[0] - s0) < 1e-9
    assert_allclose(pressures[:, at_s0], [[p1], [p2]] * np.ones((1, at_s0.sum())), rtol=1e-12)


def _reference(params, stroke, rate, command, t, p0):
    """Richer & Hurmuzlu in pressure form, ṗ = (nRT/V)·ṁ − (n·p/V)·V̇, by Radau; rows
    p1, p2 [Pa] and the mass drawn from the supply ∫ṁ_supply dt [kg]."""
    air, cyl = params.air, params.cylinder
    area = valve_effective_area(params.valve, air)
    n, rt = air.polytropic_exponent, air.gas_constant * air.temperature

    def rhs(time, y):
        s, s_dot, u = stroke(time), rate(time), command(time)
        v1, v2 = (
            cyl.dead_volume_cap + cyl.cap_area * s,
            cyl.dead_volume_rod + cyl.annulus_area * (cyl.stroke - s),
        )
        src1, src2 = (
            (air.supply_pressure, air.atmospheric_pressure)
            if u > 0
            else (air.atmospheric_pressure, air.supply_pressure)
        )
        m1 = orifice_mass_flow(src1, y[0], area * abs(u), air)
        m2 = orifice_mass_flow(src2, y[1], area * abs(u), air)
        return [
            n * rt / v1 * m1 - n * y[0] * cyl.cap_area * s_dot / v1,
            n * rt / v2 * m2 + n * y[1] * cyl.annulus_area * s_dot / v2,
            m1 if u > 0 else m2,
        ]

    solution = solve_ivp(
        rhs, (t[0], t[-1]), [*p0, 0.0], method="Radau", rtol=1e-8, atol=[1.0, 1.0, 1e-12], t_eval=t
    )
    return solution.y


def test_pressures_follow_the_pressure_form_ode():
    # Moving piston, valve swept smoothly through both directions (choked and subsonic filling,
    # venting, compression above supply while it is near closed).
    def stroke(t):
        return 0.075 + 0.06 * math.sin(2 * math.pi * t)

    def rate(t):
        return 0.06 * 2 * math.pi * math.cos(2 * math.pi * t)

    def command(t):
        return 0.6 * math.sin(2 * math.pi * 2.5 * t + 0.3)

    p0 = (3e5, 3e5)
    errors = {}
    for time_step in (1e-3, 1e-4):
        t, (_, _, pressures, _, _) = _open_loop(
            PARAMS, stroke, rate, command, 0.6, p0, time_step=time_step
        )
        reference = _reference(PARAMS, stroke, rate, command, t, p0)[:2]
        assert np.ptp(reference) > 5e5  # a run that exercises the range 1–8 bar
        errors[time_step] = np.abs(pressures - reference).max()
    # Measured 15 and 1.5 kPa: first order in the step (the held inputs), against 6 bar swings.
    assert errors[1e-3] < 25e3
    assert errors[1e-4] < 3e3
    assert errors[1e-4] < 0.2 * errors[1e-3]


def test_air_mass_is_conserved_isothermally():
    # n = 1: the chamber masses p·V/(R·T) change by exactly what the update books as drawn
    # from the supply minus vented; the logged supply flow integrates to it to O(h).
    params = PneumaticDriveParams(air=AirParams(polytropic_exponent=1.0))

    def stroke(t):
        return 0.075 + 0.05 * math.sin(2 * math.pi * 1.5 * t)

    def rate(t):
        return 0.05 * 3 * math.pi * math.cos(2 * math.pi * 1.5 * t)

    def command(t):
        return 0.8 * math.sin(2 * math.pi * 2 * t)

    t, (s, _, pressures, supply_flow, air_mass) = _open_loop(
        params, stroke, rate, command, 1.0, (2e5, 5e5)
    )
    v1, v2 = _volumes(s[0])
    rt = AIR.gas_constant * AIR.temperature
    chamber_mass = (pressures[0] * v1 + pressures[1] * v2) / rt
    supplied, exhausted = air_mass
    assert supplied[-1] > 1e-3 and exhausted[-1] > 1e-3  # grams of air moved
    assert_allclose(chamber_mass - chamber_mass[0], supplied - exhausted, rtol=0, atol=1e-12)
    # And the booked supply mass is the ODE's ∫ṁ_supply dt (measured: within 0.1 %).
    reference = _reference(params, stroke, rate, command, t, (2e5, 5e5))[2]
    assert supplied[-1] == pytest.approx(reference[-1], rel=5e-3)
    # The supply_mass_flow output is the orifice flow at the sampled state, not the step's
    # average: where a chamber sits near supply pressure (∂ṁ/∂p steep) the two part, so its
    # integral misses air use by O(10 %) at 1 ms — what cumulative_air_mass is for.
    # (Not asserted: a sampled flow that happens to integrate well is no fault.)


# ---------------------------------------------------------------- linkage


@pytest.mark.parametrize("theta", [(0.9, 1.0), (1.4, 1.6), (2.2, 2.8), (-1.2, -2.0)])
def test_linkage_matches_eq_21_22_and_virtual_work(theta):
    linkage = CylinderLinkage(mango_mounts(num_robots=2))
    context = linkage.CreateDefaultContext()
    theta = np.array(theta * 2)  # two robots, same pose
    theta_dot = np.array([0.3, -0.7, 1.1, 0.2])
    force = np.array([250.0, -120.0, 480.0, 40.0])
    _fixed(linkage, context, joint_state=np.concatenate([theta, theta_dot]), cylinder_force=force)
    q = linkage.GetOutputPort("stroke").Eval(context)
    assert_allclose(q, cylinder_strokes(theta.reshape(2, 2)).ravel(), rtol=1e-14)
    # dq/dθ by central differences of the system's own stroke output.
    delta = 1e-6

    def stroke_at(angles):
        linkage.GetInputPort("joint_state").FixValue(context, np.concatenate([angles, theta_dot]))
        return linkage.GetOutputPort("stroke").Eval(context).copy()

    dq = np.array(
        [
            (stroke_at(theta + delta * e) - stroke_at(theta - delta * e))[j]
            for j, e in enumerate(np.eye(4))
        ]
    ) / (2 * delta)
    linkage.GetInputPort("joint_state").FixValue(context, np.concatenate([theta, theta_dot]))
    assert_allclose(linkage.GetOutputPort("joint_torque").Eval(context), force * dq, rtol=1e-7)
    assert_allclose(
        linkage.GetOutputPort("stroke_velocity").Eval(context), dq * theta_dot, rtol=1e-7
    )
    assert_allclose(dq, moment_arms(theta.reshape(2, 2)).ravel(), rtol=1e-7)


def test_linkage_ports():
    linkage = CylinderLinkage()
    assert [linkage.get_input_port(i).get_name() for i in range(2)] == [
        "joint_state",
        "cylinder_force",
    ]
    assert [linkage.get_output_port(i).get_name() for i in range(3)] == [
        "stroke",
        "stroke_velocity",
        "joint_torque",
    ]
    assert linkage.get_input_port(0).size() == 4 and linkage.get_output_port(2).size() == 2
    assert not linkage.HasDirectFeedthrough(1, 0) and linkage.HasDirectFeedthrough(1, 2)


# ---------------------------------------------------------------- controller


def test_controller_law_and_saturation():
    n = 3
    controller = StrokeController(
        StrokeControllerGains(k_p=30, k_d=2, k_ff=0.2, k_f=2.5e-3, k_i=100.0, integral_limit=0.3),
        PARAMS,
        n,
    )
    assert [controller.get_input_port(i).get_name() for i in range(3)] == [
        "desired_state",
        "estimated_state",
        "chamber_pressures",
    ]
    context = controller.CreateDefaultContext()
    q_star, q_star_dot = np.array([0.05, 0.10, 0.149]), np.array([0.0, 0.1, -0.2])
    q, q_dot = np.array([0.051, 0.09, 0.0]), np.array([0.02, 0.0, 0.0])
    p1, p2 = np.array([4e5, 3e5, 2e5]), np.array([3e5, 4e5, 2e5])
    _fixed(
        controller,
        context,
        desired_state=np.concatenate([q_star, q_star_dot]),
        estimated_state=np.concatenate([q, q_dot]),
        chamber_pressures=np.concatenate([p1, p2]),
    )
    force = p1 * CYL.cap_area - p2 * CYL.annulus_area - AIR.atmospheric_pressure * CYL.rod_area
    # The seal friction the reference velocity needs (F_c·tanh(q̇*/v_s) + b·q̇*, φ = 1).
    force_ff = (
        CYL.coulomb_friction * np.tanh(q_star_dot / CYL.friction_velocity_scale)
        + CYL.viscous_friction * q_star_dot
    )
    law = (
        30 * (q_star - q)
        + 2 * (q_star_dot - q_dot)
        + 0.2 * q_star_dot
        - 2.5e-3 * (force - force_ff)
    )
    assert np.abs(law[:2]).max() < 1 and law[2] > 1  # two inside, one saturated
    assert_allclose(
        controller.GetOutputPort("valve_command").Eval(context), np.clip(law, -1, 1), rtol=1e-12
    )
    # The integral z of the error: forward Euler, z ← z + h·e, only within |e| < 2 mm
    # (cylinder 1's 10 mm is outside), not where the command is saturated the way the error
    # pushes (cylinder 2: e > 0, u > 1), and bounded by integral_limit / k_i.
    state = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    assert_allclose(state, [1e-3 * (q_star[0] - q[0]), 0.0, 0.0], rtol=1e-12)
    context.SetDiscreteState(0, [0.01, -0.01, 0.0])
    u_i = 100.0 * np.array([0.01, -0.01, 0.0])
    assert_allclose(
        controller.GetOutputPort("valve_command").Eval(context),
        np.clip(law + u_i, -1, 1),
        rtol=1e-12,
    )
    bound = 0.3 / 100.0
    context.SetDiscreteState(0, [bound, bound, 1e-3])
    state = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    # e < 0 unwinds; outside the zone and saturated with e > 0 both stay frozen.
    assert_allclose(state, [bound - 1e-6, bound, 1e-3], rtol=1e-12)


@pytest.mark.parametrize("bad", [-0.001, 0.1501, float("nan")])
def test_stroke_reference_outside_the_stroke_is_rejected(bad):
    controller = StrokeController(num_cylinders=2)
    context = controller.CreateDefaultContext()
    _fixed(
        controller,
        context,
        desired_state=[0.05, bad, 0, 0],
        estimated_state=np.zeros(4),
        chamber_pressures=np.full(4, 2e5),
    )
    with pytest.raises(WorkbenchInputError, match=r"desired stroke q\*\[1\] = .*\[0, 0\.15\] m"):
        controller.GetOutputPort("valve_command").Eval(context)
    with pytest.raises(WorkbenchInputError, match=r"q\*\[3, 1\]"):
        check_stroke_reference(
            np.array([[0.05, 0.05]] * 3 + [[0.05, bad]]), controller.stroke_range
        )


def _rod_on_mass(mass, gains, reference, q0, t_end, load=0.0):
    """Cylinder + controller pushing a mass on a prismatic joint (discrete SAP plant, 1 ms),
    against a constant force `load` [N] pushing the rod in, the stroke reference [q*, q̇*]
    from the trajectory `reference`: (t, q) logged every step."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(H))
    plant.SetUseSampledOutputPorts(False)  # as the systems need (PneumaticCylinder)
    body = plant.AddRigidBody(
        "load", SpatialInertia(mass, np.zeros(3), UnitInertia.SolidSphere(0.05))
    )
    joint = plant.AddJoint(
        PrismaticJoint("slide", plant.world_frame(), body.body_frame(), [1, 0, 0])
    )
    plant.AddJointActuator("cylinder", joint)
    plant.Finalize()
    cylinder = builder.AddSystem(PneumaticCylinder(PARAMS, time_step=H))
    controller = builder.AddSystem(StrokeController(gains, PARAMS))
    split = builder.AddSystem(Demultiplexer(2, 1))
    source = builder.AddSystem(TrajectorySource(reference, output_derivative_order=1))
    builder.Connect(plant.get_state_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), cylinder.GetInputPort("stroke"))
    builder.Connect(split.get_output_port(1), cylinder.GetInputPort("stroke_velocity"))
    total = builder.AddSystem(Adder(2, 1))
    bias = builder.AddSystem(ConstantVectorSource([-load]))
    builder.Connect(cylinder.GetOutputPort("force"), total.get_input_port(0))
    builder.Connect(bias.get_output_port(), total.get_input_port(1))
    builder.Connect(total.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(source.get_output_port(), controller.GetInputPort("desired_state"))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(
        cylinder.GetOutputPort("chamber_pressures"), controller.GetInputPort("chamber_pressures")
    )
    builder.Connect(
        controller.GetOutputPort("valve_command"), cylinder.GetInputPort("valve_command")
    )
    log = LogVectorOutput(split.get_output_port(0), builder, publish_period=H)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), [q0])
    cylinder.SetChamberPressures(context, *balanced_pressures(PARAMS), q0)
    simulator.AdvanceTo(t_end)
    found = log.FindLog(simulator.get_context())
    return found.sample_times(), found.data()[0]


def _step_on_mass(mass, gains, q0=0.05, q1=0.10, t_end=1.5, load=0.0):
    """`_rod_on_mass` with a step reference q* = q1 from q0 at rest [m]."""
    return _rod_on_mass(mass, gains, PiecewisePolynomial([[q1]]), q0, t_end, load)


@pytest.mark.parametrize("mass", [20.0, 80.0])  # ManGo joints reflect 10–80 kg to the rod
def test_closed_loop_step_settles_on_the_target(mass):
    t, q = _step_on_mass(mass, StrokeControllerGains())
    assert q.min() >= 0.0 and q.max() <= CYL.stroke  # within the stops
    progress = (q - 0.05) / 0.05
    t_rise = t[np.argmax(progress >= 0.9)] - t[np.argmax(progress >= 0.1)]
    assert 0.05 < t_rise < 0.25  # measured 0.13–0.14 s
    assert progress.max() < 1.2  # overshoot: measured 0 % and 17.6 %
    late = t >= 1.2
    assert np.abs(q[late] - 0.10).max() < 0.5e-3  # measured ≤ 0.18 mm
    assert np.ptp(q[late]) < 0.2e-3  # no sustained oscillation


def _ramp_on_mass(mass, gains, speed=0.05, t_end=1.5):
    """`_rod_on_mass` with a ramp q* = 0.05 m + speed·t from rest [m, m/s]: (t, q, q*)."""
    ramp = PiecewisePolynomial.FirstOrderHold([0.0, t_end], [[0.05, 0.05 + speed * t_end]])
    t, q = _rod_on_mass(mass, gains, ramp, 0.05, t_end)
    return t, q, 0.05 + speed * t


@pytest.mark.parametrize("mass", [20.0, 80.0])
def test_friction_feedforward_and_integral_remove_the_following_error(mass):
    # Following a 50 mm/s ramp the seal friction F = F_c·tanh(v/v_s) + b·v = 22 N is a
    # constant load: PD + force feedback balances it by k_p·e = k_f·F, e = 1.83 mm behind
    # (closed form); the friction feedforward asks for it without an error, and the
    # integral takes what is left.
    friction = (
        CYL.coulomb_friction * np.tanh(0.05 / CYL.friction_velocity_scale)
        + CYL.viscous_friction * 0.05
    )
    old = StrokeControllerGains(k_i=0.0, friction_feedforward=0.0)
    t, q, q_star = _ramp_on_mass(mass, old)
    late = t >= 1.0
    assert_allclose((q_star - q)[late].mean(), 2.5e-3 * friction / 30.0, rtol=0.1)
    t, q, q_star = _ramp_on_mass(mass, StrokeControllerGains())  # feedforward only
    assert np.abs(q_star - q)[late].max() < 0.3e-3
    t, q, q_star = _ramp_on_mass(mass, StrokeControllerGains(k_i=100.0))
    assert np.abs(q_star - q)[late].max() < 0.3e-3


def test_plain_pd_limit_cycles_on_the_heavy_load():
    # Why the force-feedback term: without it the same gains keep oscillating (mm-size).
    t, q = _step_on_mass(80.0, StrokeControllerGains(k_f=0.0, k_i=0.0, friction_feedforward=0.0))
    assert np.ptp(q[t >= 1.2]) > 2e-3  # measured 12 mm peak to peak


# ---------------------------------------------------------------- four drives in one Diagram


def test_four_drives_in_one_diagram_reach_their_targets():
    # 2 ManGo robots: 4 cylinders, their controller and linkages, on two inertias per robot
    # (a discrete plant of 4 revolute joints). Speed is measured in benchmarks/bench_mango.py,
    # not here (shared machines make timed tests flaky).
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(H))
    plant.SetUseSampledOutputPorts(False)  # as the systems need (PneumaticCylinder)
    joints = []
    for i in range(4):
        body = plant.AddRigidBody(
            f"link{i}", SpatialInertia(1.0, np.zeros(3), UnitInertia(0.2, 0.2, 0.2))
        )
        joints.append(
            plant.AddJoint(
                RevoluteJoint(f"j{i}", plant.world_frame(), body.body_frame(), [0, 0, 1])
            )
        )
        plant.AddJointActuator(f"a{i}", joints[-1])
    plant.Finalize()
    linkage = builder.AddSystem(CylinderLinkage(mango_mounts(num_robots=2)))
    cylinder = builder.AddSystem(PneumaticCylinder(PARAMS, 4, time_step=H))
    controller = builder.AddSystem(StrokeController(num_cylinders=4))
    estimated = builder.AddSystem(Multiplexer([4, 4]))
    targets = [0.10, 0.08, 0.05, 0.12]
    reference = builder.AddSystem(ConstantVectorSource(targets + [0.0] * 4))
    builder.Connect(plant.get_state_output_port(), linkage.GetInputPort("joint_state"))
    builder.Connect(linkage.GetOutputPort("stroke"), cylinder.GetInputPort("stroke"))
    builder.Connect(
        linkage.GetOutputPort("stroke_velocity"), cylinder.GetInputPort("stroke_velocity")
    )
    builder.Connect(cylinder.GetOutputPort("force"), linkage.GetInputPort("cylinder_force"))
    builder.Connect(linkage.GetOutputPort("joint_torque"), plant.get_actuation_input_port())
    builder.Connect(linkage.GetOutputPort("stroke"), estimated.get_input_port(0))
    builder.Connect(linkage.GetOutputPort("stroke_velocity"), estimated.get_input_port(1))
    builder.Connect(estimated.get_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(reference.get_output_port(), controller.GetInputPort("desired_state"))
    builder.Connect(
        cylinder.GetOutputPort("chamber_pressures"), controller.GetInputPort("chamber_pressures")
    )
    builder.Connect(
        controller.GetOutputPort("valve_command"), cylinder.GetInputPort("valve_command")
    )
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    start = np.array([0.06, 0.06, 0.06, 0.06])
    theta = joint_angles(start.reshape(2, 2)).ravel()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), theta)
    cylinder.SetChamberPressures(context, *balanced_pressures(PARAMS), start)
    simulator.AdvanceTo(0.01)  # warm-up
    simulator.AdvanceTo(1.01)
    strokes = linkage.GetOutputPort("stroke").Eval(
        linkage.GetMyContextFromRoot(simulator.get_context())
    )
    assert_allclose(strokes, targets, atol=1e-3)  # and the four drives got there
