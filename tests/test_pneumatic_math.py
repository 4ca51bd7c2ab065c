"""The pneumatic drive's plain maths (workbench/pneumatics/): the objects on their own, against
the LeafSystems that run them (the same numbers to the bit), and on the physics they model."""

import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.framework import System

from workbench.errors import WorkbenchInputError
from workbench.pneumatic_params import (
    AirParams,
    PneumaticDriveParams,
    StrokeControllerGains,
)
from workbench.pneumatics import (
    CylinderBank,
    LinkageGeometry,
    StrokeLaw,
    balanced_pressures,
)
from workbench.systems.linkage import CylinderLinkage, mango_mounts
from workbench.systems.pneumatic_cylinder import PneumaticCylinder
from workbench.systems.pneumatic_drive import PneumaticDrive
from workbench.systems.stroke_controller import StrokeController

PARAMS = PneumaticDriveParams()
CYL, AIR = PARAMS.cylinder, PARAMS.air
N = 4
# Four cylinders: inside the stroke, at both stops (and beyond), valves closed, over-driven
# and part-open both ways; pressures over choked, subsonic and laminar ratios to the supply.
STROKES = [0.03, -0.001, 0.151, 0.1]
VELOCITIES = [0.2, -0.4, 0.0, 0.01]
COMMANDS = [1.3, -0.4, 0.0, 0.999]
P_CAP, P_ROD = [1.3e5, 5.5e5, 3.0e5, 7.0e5], [6.9e5, 2.0e5, 4.0e5, 1.1e5]
S_REF = [0.05, 0.0, 0.15, 0.09]


def _fix(system, context, **inputs):
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))


@pytest.mark.parametrize("substeps", [1, 3])
def test_cylinder_bank_is_the_systems_arithmetic(substeps):
    system = PneumaticCylinder(PARAMS, N, time_step=2e-3, substeps=substeps)
    bank = CylinderBank(PARAMS, N, time_step=2e-3, substeps=substeps)
    context = system.CreateDefaultContext()
    assert context.get_discrete_state_vector().CopyToVector().tolist() == bank.initial_state()
    system.SetChamberPressures(context, P_CAP, P_ROD, S_REF)
    system.SetSupplyPressure(context, [6e5, 5e5, 4e5, 6.5e5])
    _fix(system, context, stroke=STROKES, stroke_velocity=VELOCITIES, valve_command=COMMANDS)
    supply = context.get_numeric_parameter(0).get_value().tolist()
    for _ in range(3):  # three states: the pre-charge and two updates on
        x = context.get_discrete_state_vector().CopyToVector().tolist()
        out = {
            name: system.GetOutputPort(name).Eval(context).tolist()
            for name in ("force", "chamber_pressures", "supply_mass_flow")
        }
        assert out["force"] == bank.piston_forces(x, STROKES, VELOCITIES)
        assert out["chamber_pressures"] == bank.pressure_list(x, STROKES)
        assert out["supply_mass_flow"] == bank.supply_flows(x, STROKES, COMMANDS, supply)
        x_next = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        assert x_next.tolist() == bank.chamber_update(x, STROKES, COMMANDS, supply)
        pressures = bank.pressure_list(x, STROKES)  # the merged drive's shortcut, same numbers
        assert bank.chamber_update(x, STROKES, COMMANDS, supply, pressures) == x_next.tolist()
        context.SetDiscreteState(x_next)
    assert system.effective_area.tolist() == bank.effective_areas
    assert system.chamber_volumes(STROKES).tolist() == bank.chamber_volumes(STROKES).tolist()
    assert system.cylinders.num_cylinders == N


def test_stroke_law_is_the_controllers_arithmetic():
    gains = StrokeControllerGains(k_i=100.0, integral_limit=0.3)
    system = StrokeController(gains, PARAMS, N, time_step=2e-3)
    law = StrokeLaw(gains, PARAMS, N, time_step=2e-3)
    context = system.CreateDefaultContext()
    desired = [0.05, 0.10, 0.149, 0.07, 0.0, 0.1, -0.2, 0.05]
    estimated = [0.051, 0.09, 0.0, 0.0695, 0.02, 0.0, 0.0, 0.04]
    pressures = P_CAP + P_ROD
    _fix(system, context, desired_state=desired, estimated_state=estimated)
    _fix(system, context, chamber_pressures=pressures)
    other = StrokeControllerGains(k_p=40.0, k_f=1e-3, k_i=50.0)
    for z, own in (([0.0] * N, True), ([1e-3, -2e-3, 0.0, 5e-4], True), ([1e-3] * N, False)):
        if not own:  # a context's gains of its own (a numeric parameter): the law takes them
            system.set_gains(context, other)
        context.SetDiscreteState(z)
        u, z_next = law.law(
            desired, estimated, pressures, z, None if own else law.gain_lists(other)
        )
        assert system.GetOutputPort("valve_command").Eval(context).tolist() == u
        assert (
            system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector().tolist()
            == z_next
        )
    assert max(abs(v) for v in u) == 1.0 and z_next != z  # saturated and integrating
    assert system.stroke_range.tolist() == law.stroke_range.tolist()


def test_linkage_geometry_is_the_kinematics_strokes_and_arms():
    """The drive's linkage against the kinematics module's (21)–(22) over arrays (written
    separately), and the LeafSystem's output ports against the plain object."""
    from workbench.kinematics import mango

    theta = [1.2, 1.9, 0.4, 3.0]
    strokes, arms = LinkageGeometry(mango_mounts(2)).strokes_and_arms(theta)
    pairs = np.reshape(theta, (2, 2))
    np.testing.assert_allclose(strokes, mango.cylinder_strokes(pairs).ravel(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(arms, mango.moment_arms(pairs).ravel(), rtol=0, atol=1e-15)
    linkage = CylinderLinkage(mango_mounts(2))
    context = linkage.CreateDefaultContext()
    rates, force = [0.1, -0.2, 0.3, 0.5], [10.0, -20.0, 30.0, 5.0]
    linkage.GetInputPort("joint_state").FixValue(context, theta + rates)
    linkage.GetInputPort("cylinder_force").FixValue(context, force)
    assert linkage.GetOutputPort("stroke").Eval(context).tolist() == strokes
    assert linkage.GetOutputPort("stroke_velocity").Eval(context).tolist() == [
        a * v for a, v in zip(arms, rates)
    ]
    assert linkage.GetOutputPort("joint_torque").Eval(context).tolist() == [
        a * f for a, f in zip(arms, force)
    ]


def test_the_merged_drive_holds_no_system_and_runs_the_plain_objects():
    drive = PneumaticDrive(PARAMS, StrokeControllerGains(), mango_mounts(1))
    assert not any(isinstance(v, System) for v in vars(drive).values())
    context = drive.CreateDefaultContext()
    theta, rates = [1.2, 1.9], [0.4, -0.6]
    strokes, arms = LinkageGeometry(mango_mounts(1)).strokes_and_arms(theta)
    drive.SetChamberPressures(context, 4.0e5, 3.6e5, strokes)
    _fix(drive, context, joint_state=theta + rates)
    bank = drive.cylinders
    x = bank.with_chamber_pressures(bank.initial_state(), 4.0e5, 3.6e5, strokes).tolist()
    velocities = [a * v for a, v in zip(arms, rates)]
    force = bank.piston_forces(x, strokes, velocities)
    assert drive.GetOutputPort("actuation").Eval(context).tolist() == [
        0.0 + a * f for a, f in zip(arms, force)
    ]
    assert drive.GetOutputPort("chamber_pressures").Eval(context).tolist() == bank.pressure_list(
        x, strokes
    )


def test_the_plain_package_does_not_import_drake():
    code = "import sys, workbench.pneumatics; print(any('pydrake' in m for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ---------------------------------------------------------------- physics of the plain maths


def test_a_closed_valve_keeps_the_air_and_the_air_spring_keeps_p_v_to_the_n():
    """u = 0, piston held: nothing flows, the pressures and the air used do not move. Then the
    piston moves: p·V^n stays what it was in each chamber (the polytropic air spring)."""
    bank = CylinderBank(PARAMS, 2)
    x = bank.with_chamber_pressures(bank.initial_state(), [4e5, 2e5], [3e5, 6e5], 0.05).tolist()
    held = [0.05, 0.05]
    after = bank.chamber_update(x, held, [0.0, 0.0], bank.supply_pressures())
    assert after == x
    moved = [0.02, 0.13]
    p = bank.pressure_list(after, moved)
    v_held, v_moved = bank.chamber_volumes(held), bank.chamber_volumes(moved)
    n = AIR.polytropic_exponent
    np.testing.assert_allclose(p * v_moved**n, np.array(x[:4]) * v_held**n, rtol=1e-13)
    assert p[0] > 4e5 and p[2] < 3e5  # cylinder 0 retracted: its cap side compressed


def test_a_chamber_fed_from_the_supply_rises_to_the_supply_pressure_and_no_further():
    """u = 1: the cap side fills towards the supply, the rod side vents towards the
    atmosphere, monotonically, and the piston force follows F = p1·A1 − p2·A2 − p_atm·A_rod."""
    bank = CylinderBank(PARAMS, 1, time_step=1e-3)
    p_cap, p_rod = balanced_pressures(PARAMS)
    x = bank.with_chamber_pressures(bank.initial_state(), p_cap, p_rod, 0.05).tolist()
    supply, history = bank.supply_pressures(), []
    for _ in range(400):  # 0.4 s at 1 ms
        x = bank.chamber_update(x, [0.05], [1.0], supply)
        history.append(x[:2])
    p1, p2 = np.array(history).T
    assert np.all(np.diff(p1) >= 0) and np.all(np.diff(p2) <= 0)
    assert p1[-1] <= supply[0] and p2[-1] >= AIR.atmospheric_pressure
    assert p1[-1] == pytest.approx(supply[0], rel=1e-3)
    assert p2[-1] == pytest.approx(AIR.atmospheric_pressure, rel=1e-3)
    assert x[3] > 0 and x[4] > 0  # air drawn from the supply and vented
    expected = p1[-1] * CYL.cap_area - p2[-1] * CYL.annulus_area
    expected -= AIR.atmospheric_pressure * CYL.rod_area
    assert bank.piston_forces(x, [0.05], [0.0]) == [pytest.approx(expected, rel=1e-14)]


def test_a_bank_checks_its_parameters_as_the_system_does():
    mixed = [PARAMS, PneumaticDriveParams(air=AirParams(temperature=300.0))]
    with pytest.raises(WorkbenchInputError, match="share the air"):
        CylinderBank(mixed)
    with pytest.raises(WorkbenchInputError, match="stroke"):
        CylinderBank(PARAMS).with_chamber_pressures([0.0] * 5, 3e5, 3e5, 0.2)
