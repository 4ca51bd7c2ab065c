"""Position–force control in the chapter-1 Diagram: the switches, the sensor, the law in the loop."""

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from workbench.diagrams import get_scenario
from workbench.diagrams.puma_massage import MakePumaMassageDiagram, ReadPumaRun
from workbench.errors import WorkbenchInputError
from workbench.simulation import RunDiagram
from workbench.systems.tool_mode_switch import FORCE_MODE, POSITION_MODE, ToolModeSwitch


def _step(system, context, t):
    """One periodic discrete update of a lone system at time t."""
    context.SetTime(t)
    updated = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(updated.get_vector(0).value())


@pytest.mark.parametrize("switch", ["contact", "schedule"])
def test_mode_switch_latches_once(switch):
    s = ToolModeSwitch(0.001, switch, contact_threshold=1.0, switch_time=0.5, hold_force=-30.0)
    assert [s.get_input_port(i).get_name() for i in range(2)] == ["force_command", "measured_force"]
    assert [s.get_output_port(i).get_name() for i in range(2)] == ["tool_actuation", "mode"]
    c = s.CreateDefaultContext()
    s.GetInputPort("force_command").FixValue(c, [12.5])
    s.GetInputPort("measured_force").FixValue(c, [0.5])
    _step(s, c, 0.1)
    assert s.GetOutputPort("mode").Eval(c)[0] == POSITION_MODE
    assert s.GetOutputPort("tool_actuation").Eval(c)[0] == -30.0
    if switch == "contact":
        s.GetInputPort("measured_force").FixValue(c, [1.0])
    _step(s, c, 0.6)
    assert s.GetOutputPort("mode").Eval(c)[0] == FORCE_MODE
    assert s.GetOutputPort("tool_actuation").Eval(c)[0] == 12.5
    # Latched: losing contact or going back in time does not switch back.
    s.GetInputPort("measured_force").FixValue(c, [0.0])
    _step(s, c, 0.0)
    assert s.GetOutputPort("mode").Eval(c)[0] == FORCE_MODE


def test_mode_switch_rejects_bad_settings():
    with pytest.raises(WorkbenchInputError, match="switch = 'sometimes'"):
        ToolModeSwitch(0.001, "sometimes")
    with pytest.raises(WorkbenchInputError, match="period"):
        ToolModeSwitch(0.0)


def _force_scenario(**overrides):
    entry = get_scenario("puma-sphere-force")
    return entry, entry.load({"contact.model": "kelvin_voigt", **overrides})


def test_tool_normal_velocity_is_the_penetration_rate():
    """ẋ = −n·v_C against the plant's own kinematics, at a state with every joint moving."""
    _, scenario = _force_scenario()
    built = MakePumaMassageDiagram(scenario)
    plant, puma = built.plant, built.puma
    context = built.diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    rng = np.random.default_rng(3)
    v = rng.normal(scale=0.3, size=7)
    plant.SetVelocities(plant_context, puma.model_instance, v)
    sensor = built.controllers.diagram.GetSubsystemByName("tool_normal_velocity")
    xdot = sensor.get_output_port().Eval(sensor.GetMyContextFromRoot(context))[0]
    frame = puma.tool_sphere_center_frame
    p_WC = frame.CalcPoseInWorld(plant_context).translation()
    v_WC = frame.CalcSpatialVelocityInWorld(plant_context).translational()
    n = (p_WC - np.array([0.4, 0.0, 0.3])) / np.linalg.norm(p_WC - np.array([0.4, 0.0, 0.3]))
    assert xdot == pytest.approx(-n @ v_WC, abs=1e-12)
    assert abs(xdot) > 1e-3  # the random state does move the tool


@pytest.mark.parametrize("sensor, seen", [("tool", 0.0), ("relative", 1.0)])
def test_relative_velocity_sensor_subtracts_the_breathing_tissue(sensor, seen):
    """Tool at rest, tissue moving out (towards it) at 10 mm/s along its breathing axis: the
    tool's own sensor sees nothing, the relative one the rate into the tissue."""
    scenario = get_scenario("puma-sphere-breathing").load({"force_control.velocity_sensor": sensor})
    built = MakePumaMassageDiagram(scenario)
    context = built.diagram.CreateDefaultContext()
    plant_context = built.plant.GetMyMutableContextFromRoot(context)
    joint = built.plant.GetJointByName("breathing_joint")
    joint.set_translation_rate(plant_context, 0.01)
    sensor_system = built.controllers.diagram.GetSubsystemByName("tool_normal_velocity")
    xdot = sensor_system.get_output_port().Eval(sensor_system.GetMyContextFromRoot(context))[0]
    # The tissue moves along the normal at the path's middle; at the start the tool sits on
    # another normal, so the component along it is 0.01·(n_mid·n_tool) towards the tool.
    n_mid = joint.translation_axis()
    p_WC = built.puma.tool_sphere_center_frame.CalcPoseInWorld(plant_context).translation()
    n = (p_WC - np.array([0.4, 0.0, 0.3])) / np.linalg.norm(p_WC - np.array([0.4, 0.0, 0.3]))
    assert n_mid @ n > 0.5
    assert xdot == pytest.approx(seen * 0.01 * (n_mid @ n), abs=1e-12)


def test_force_control_holds_the_desired_force_at_rest():
    entry, scenario = _force_scenario()
    t_dwell = scenario.path.approach_time + scenario.path.dwell_time
    run, _ = entry.simulate(entry.load({"contact.model": "kelvin_voigt", "duration": t_dwell}))
    assert run.mode[-1] == FORCE_MODE
    assert run.contact[-1, 4] == pytest.approx(scenario.force_control.desired_force, rel=5e-3)
    # The tool is off its stops: the law, not a limit, balances the tissue.
    assert 0.0 < run.tool_joint[-1, 0] < scenario.tool.stroke
    # At rest the joint force balances the tissue less the tool's weight along its axis:
    # f = F_n + m·g·z_T,z (z_T the tool axis, pointing down into the sphere here).
    z_T = run.plan.X_WF[-1, :3, 2]
    mass = 0.37537
    assert run.tool_force[-1] == pytest.approx(run.contact[-1, 4] + mass * 9.81 * z_T[2], abs=0.1)


def test_switch_on_first_contact_has_no_force_jump():
    """Position mode presses c·h = 10 N; on first contact the law takes over towards 20 N."""
    entry = get_scenario("puma-sphere-force")
    scenario = entry.load(
        {
            "contact.model": "kelvin_voigt",
            "log_period": 0.001,
            "path.depth": 0.001,
            "tool.standoff": 0.0,
            "force_control.switch": "contact",
            "force_control.contact_threshold": 6.0,
            "duration": 1.2,
        }
    )
    run, _ = entry.simulate(scenario)
    assert run.switch_time is not None and 0.2 < run.switch_time < 0.6
    i = int(np.argmax(run.mode == FORCE_MODE))
    f = run.contact[:, 4]
    assert 6.0 <= f[i] and f[i - 1] < 6.0 + 1.0  # switched as the force crossed the threshold
    # The tool was already in contact (law (9)'s damping jumps the force at first touch, not
    # the switch): across the switch the force changes step by step no faster than it did
    # while the arm pressed it in before.
    before = np.max(np.abs(np.diff(f[i - 15 : i])))
    after = np.max(np.abs(np.diff(f[i - 1 : i + 15])))
    assert before > 0.0 and after <= 1.5 * before, (before, after)
    # And the law then brings it to f_d.
    assert f[-1] == pytest.approx(20.0, rel=0.01)


class _PushHarder(LeafSystem):
    """A force law of the test's own, with ForceControlLaw's ports: a PD that aims the
    normal force at 1.5·f_d, f = f_e + K·(1.5·f_d − f_e) − B·ẋ."""

    def __init__(self, tool_mass: float, stiffness: float):
        super().__init__()
        omega = 50.0  # [rad/s] m·ẍ + B·ẋ + K·k_p·x = K·1.5·f_d
        self._K, self._B = omega**2 * tool_mass / stiffness, 2.0 * omega * tool_mass
        for name in ("desired_force", "measured_force", "tool_velocity"):
            self.DeclareVectorInputPort(name, 1)
        self.DeclareVectorOutputPort("tool_force", 1, self._calc)

    def _calc(self, context, output):
        f_d = self.GetInputPort("desired_force").Eval(context)[0]
        f_e = self.GetInputPort("measured_force").Eval(context)[0]
        x_dot = self.GetInputPort("tool_velocity").Eval(context)[0]
        output.SetAtIndex(0, f_e + self._K * (1.5 * f_d - f_e) - self._B * x_dot)


def test_a_force_law_of_ones_own_is_swapped_in_without_editing_the_diagram():
    entry, scenario = _force_scenario()
    t_dwell = scenario.path.approach_time + scenario.path.dwell_time
    scenario = entry.load({"contact.model": "kelvin_voigt", "duration": t_dwell})

    def law(scenario, tool_mass):
        return _PushHarder(tool_mass, scenario.contact.stiffness)

    built = MakePumaMassageDiagram(scenario, force_law=law)
    assert isinstance(built.controllers.law, _PushHarder)
    simulator = RunDiagram(built.diagram, t_dwell, progress=False)
    run = ReadPumaRun(built, simulator.get_context())
    assert run.mode[-1] == FORCE_MODE
    f_d = scenario.force_control.desired_force
    assert run.contact[-1, 4] == pytest.approx(1.5 * f_d, rel=5e-3)
    # The same scenario under law (14) holds f_d: the swap is what changed the force.
    default, _ = entry.simulate(scenario)
    assert default.contact[-1, 4] == pytest.approx(f_d, rel=5e-3)


@pytest.mark.slow
def test_live_scenario_keeps_the_force_of_the_default_meshes_and_step():
    """`puma-sphere-force-live` (0.01 m meshes, 2 ms) against `puma-sphere-force` (0.005 m,
    1 ms) over the first 2 s of the force-controlled traverse: the same force within 1 % and
    the same joint angles within 1e-4 rad (bench_hydro_force: 0.43 % and 1.3e-5 rad against
    the finest setting over the whole traverse). Force control holds f_d on any calibration,
    so the force bound catches the ripple of meshes too coarse (0.02 m: 2 % off) and a law
    broken by the step; the joint bound a step too large for the drives (4 ms: 7e-4 rad)."""
    runs = {}
    for name in ("puma-sphere-force", "puma-sphere-force-live"):
        entry = get_scenario(name)
        scenario = entry.load({"duration": 3.0})
        assert scenario.contact.model == "hydroelastic"
        runs[name], _ = entry.simulate(scenario, progress=False)
    reference, live = runs["puma-sphere-force"], runs["puma-sphere-force-live"]
    assert live.plan.traverse_window == reference.plan.traverse_window
    t0 = reference.plan.traverse_window[0]
    inside = reference.t >= t0
    f_ref = reference.contact[inside, 4]
    f_live = np.interp(reference.t[inside], live.t, live.contact[:, 4])
    assert f_ref.min() > 15.0  # in contact, under force control, all along
    assert np.max(np.abs(f_live - f_ref)) < 0.01 * f_ref.mean()
    q_live = np.column_stack([np.interp(reference.t, live.t, live.q[:, i]) for i in range(6)])
    assert np.max(np.abs(q_live - reference.q)) < 1e-4
