"""Chapter 1's Diagram end to end: smoke runs, determinism, and physics a wrong wiring breaks."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from pydrake.systems.analysis import Simulator

from workbench.diagrams import get_scenario, scenarios
from workbench.diagrams.puma_massage import MakeBarePumaDiagram, MakePumaMassageDiagram
from workbench.kinematics import puma


def _tiers(names):
    """Building a zSurface tissue's hydroelastic mesh takes ~17 s: those runs are the slow tier."""
    return [pytest.param(n, marks=pytest.mark.slow) if "zsurface" in n else n for n in names]


@pytest.mark.parametrize(
    "name", _tiers(sorted(n for n, e in scenarios().items() if e.chapter_name == "puma"))
)
def test_every_chapter_1_scenario_runs(name):
    entry = get_scenario(name)
    run, built = entry.simulate(entry.load({"duration": 0.05}))
    assert 0.05 - 0.01 < run.t[-1] <= 0.05 + 1e-12
    assert np.all(np.isfinite(run.q)) and np.all(np.isfinite(run.contact))
    assert built.diagram.get_name().startswith("puma_massage")


def _kv(overrides=None):
    entry = get_scenario("puma-sphere-position")
    return entry, entry.load({"contact.model": "kelvin_voigt", **(overrides or {})})


def test_same_scenario_twice_gives_identical_csv(tmp_path):
    from workbench.outputs import write_csv

    entry, scenario = _kv({"duration": 0.3})
    paths = []
    for k in range(2):
        run, _ = entry.simulate(scenario)
        paths.append(tmp_path / f"run{k}.csv")
        write_csv(paths[-1], run.columns())
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_monitors_and_loggers_do_not_act_on_the_plant():
    _, scenario = _kv({"duration": 0.3})
    full = MakePumaMassageDiagram(scenario)
    bare, station = MakeBarePumaDiagram(scenario)
    states = []
    for diagram, plant in [(full.diagram, full.plant), (bare, station.plant)]:
        simulator = Simulator(diagram)
        simulator.AdvanceTo(0.3)
        states.append(
            plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(simulator.get_context()))
        )
    assert_array_equal(states[0], states[1])


def test_arm_starts_on_the_programme_at_rest():
    _, scenario = _kv()
    built = MakePumaMassageDiagram(scenario)
    context = built.plant.CreateDefaultContext()
    q = built.plant.GetPositions(context, built.puma.model_instance)
    assert_allclose(q[:6], built.plan.q[0])
    assert q[6] == 0.0
    X_BF = puma.forward_kinematics(q[:6])
    X_WF = built.plant.EvalBodyPoseInWorld(
        context, built.plant.GetBodyByName("link6")
    ).GetAsMatrix4()
    assert_allclose(X_WF[:3, 3], X_BF[:3, 3] + scenario.robot_base.translation, atol=1e-12)
    assert_allclose(X_WF, built.plan.X_WF[0], atol=1e-9)


def test_dwell_on_first_knot_presses_with_c_times_depth():
    """At rest on the first knot the Kelvin–Voigt force is c·h, up to the arm's gravity sag.

    Breaks if the planner's depth, the tool geometry, the contact law or the sensor's sign
    disagree.
    """
    entry, scenario = _kv()
    t_dwell_end = scenario.path.approach_time + scenario.path.dwell_time
    run, _ = entry.simulate(entry.load({"contact.model": "kelvin_voigt", "duration": t_dwell_end}))
    expected = scenario.contact.stiffness * scenario.path.depth
    f_n = run.contact[-1, 4]
    assert f_n == pytest.approx(expected, rel=0.1)
    # What friction holds at rest lies inside the Coulomb cone of (10).
    assert run.contact[-1, 5] <= scenario.contact.friction * f_n
    # The tool rests on its stop: rigid to microns under 20 N.
    assert abs(run.tool_joint[-1, 0]) < 1e-5


def test_monitor_torque_holds_gravity_at_rest():
    """At rest the drive torque M of (8) equals the gravity torque plus the contact's."""
    entry, scenario = _kv()
    t_dwell_end = scenario.path.approach_time + scenario.path.dwell_time
    # The softest tissue allowed (1 N/m): 2 mN at the 2 mm immersion, a torque far under the
    # tolerance, so the drive holds gravity alone.
    run, built = entry.simulate(
        entry.load(
            {"contact.model": "kelvin_voigt", "duration": t_dwell_end, "contact.stiffness": 1.0}
        )
    )
    plant = built.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(
        context, built.puma.model_instance, np.append(run.q[-1], run.tool_joint[-1, 0])
    )
    tau_g = plant.CalcGravityGeneralizedForces(context)[:6]
    assert_allclose(run.torque[-1], -tau_g, atol=0.05 + 0.01 * np.abs(tau_g).max())


def test_the_logged_torque_at_t0_is_the_drive_s_not_a_zero_programme_s():
    """The arm starts at rest on the programme's first sample, so the PD torque the drive
    applies over the first step is ~0; a monitor hold left at zero would log ~1e6 N·m."""
    entry, scenario = _kv({"duration": 0.01})
    run, _ = entry.simulate(scenario)
    assert np.abs(run.torque[0]).max() < 0.1
    assert np.abs(run.torque[1:]).max() < 100.0  # the run itself: gravity-scale torques
