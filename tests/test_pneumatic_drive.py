"""PneumaticDrive (workbench/systems/pneumatic_drive.py): the merged pneumatic drive against
the Diagram of the three systems it replaces (CylinderLinkage, StrokeController,
PneumaticCylinder, tested on their own in tests/test_pneumatic.py).

The reference is independent in its wiring: there the Simulator routes the signals between
six systems and applies two separate updates; here one system does both by hand. Any
difference in the order of evaluation (e.g. a controller fed pressures after the update) or
in the layout of states and ports would show as plant trajectories that drift apart.

The other tests pin the timing the merged system adds: the controller's own period apart
from the plant's step, the step as numerics only, and the Drake behaviour it relies on.
"""

import numpy as np
import pytest
from composed_drive import AddComposedPneumaticDrive
from numpy.testing import assert_allclose
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from workbench.diagrams import get_scenario, scenarios
from workbench.diagrams.mango_carry import (
    MakeMangoCarryDiagram,
    PlanMangoCarry,
    ReadMangoRun,
)
from workbench.errors import WorkbenchInputError
from workbench.mango_model import mango_plant_config
from workbench.pneumatic_params import PneumaticDriveParams, StrokeControllerGains
from workbench.studies.mango_carry import case_metrics
from workbench.systems.linkage import mango_mounts
from workbench.systems.pneumatic_drive import PneumaticDrive


def _run(composed: bool, duration: float = 0.8):
    scenario = scenarios()["mango-carry"].load(
        {  # the composed systems' timing: T_c = h
            "log_period": 0.005,
            "plant.time_step": 0.001,
            "drive.substeps": 1,
            "drive.control_period": 0.001,
        }
    )
    built = MakeMangoCarryDiagram(
        scenario, drive_builder=AddComposedPneumaticDrive if composed else None
    )
    simulator = Simulator(built.diagram, built.CreateInitialContext())
    simulator.Initialize()
    samples = []
    plant = built.plant
    for t in np.arange(0.05, duration + 1e-9, 0.05):
        simulator.AdvanceTo(t)
        samples.append(
            plant.GetPositionsAndVelocities(
                plant.GetMyContextFromRoot(simulator.get_context())
            ).copy()
        )
    run = ReadMangoRun(built, simulator.get_context())
    _check_the_last_log_against_the_outputs(run, built, simulator.get_context())
    return np.array(samples), run, built


def _check_the_last_log_against_the_outputs(run, built, root_context):
    """ReadMangoRun's split of the one logged drive port against the named outputs evaluated
    now (the run ends on a log instant)."""
    assert run.t[-1] == pytest.approx(root_context.get_time())
    n = run.num_robots

    def now(name):
        port = built.station.drive_output(name)
        return port.Eval(port.get_system().GetMyContextFromRoot(root_context))

    p, w = now("chamber_pressures"), now("supply_mass_flow")
    air, u = now("cumulative_air_mass"), now("valve_command")
    c = 2 * n  # cylinder 2i + j is robot i's joint j + 1
    assert_allclose(run.chamber_pressures[:, -1, :, 0], p[:c].reshape(n, 2), rtol=1e-15)
    assert_allclose(run.chamber_pressures[:, -1, :, 1], p[c:].reshape(n, 2), rtol=1e-15)
    assert_allclose(run.supply_mass_flow[:, -1], w.reshape(n, 2), rtol=1e-15)
    assert_allclose(run.air_mass_supplied[:, -1], air[:c].reshape(n, 2), rtol=1e-15)
    assert_allclose(run.valve_command[:, -1], u.reshape(n, 2), rtol=1e-15)


def test_merged_drive_reproduces_the_composed_diagram():
    x_composed, run_composed, built_composed = _run(True)
    x_merged, run_merged, built_merged = _run(False)
    names = {s.get_name() for s in built_composed.station.diagram.GetSystems()}
    assert {"cylinders", "linkage", "stroke_controller"} <= names
    assert "cylinders" not in {s.get_name() for s in built_merged.station.diagram.GetSystems()}
    # The robots move (a run where nothing happens would match trivially).
    assert np.abs(x_merged[-1] - x_merged[0]).max() > 1e-3
    assert_allclose(x_merged, x_composed, rtol=0, atol=1e-12)
    for name in ("chamber_pressures", "air_mass_supplied", "valve_command", "supply_mass_flow"):
        a, b = getattr(run_merged, name), getattr(run_composed, name)
        assert np.all(np.isfinite(a))
        assert_allclose(a, b, rtol=1e-12, atol=1e-15, err_msg=name)
    assert np.abs(run_merged.valve_command).max() > 1e-3  # the valves open (measured 5e-3)


def test_a_discrete_update_reads_the_state_the_plants_step_starts_from():
    """The Drake behaviour the drive is written for (mango_plant_config: unsampled output
    ports): a system updated at the plant's instants reads, at t, the state at t — the one
    the plant's own step from t starts from, and the one the drive's direct-feedthrough
    actuation is worked out on. (With Drake's default sampled ports it would read the state
    at t + h.) If a Drake release changes this, this fails first."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(mango_plant_config(0.1), builder)
    plant.AddRigidBody("ball", SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidSphere(0.1)))
    plant.Finalize()
    seen = []

    class Probe(LeafSystem):
        def __init__(self):
            super().__init__()
            self.x = self.DeclareVectorInputPort("x", plant.num_multibody_states())
            self.DeclareDiscreteState(1)
            self.DeclarePeriodicDiscreteUpdateEvent(0.1, 0.0, update=self.read)

        def read(self, context, state):
            seen.append(self.x.Eval(context)[6])  # the ball's z

    probe = builder.AddSystem(Probe())
    builder.Connect(plant.get_state_output_port(), probe.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    before = []
    for k in (1, 2, 3):
        before.append(plant.GetPositions(plant.GetMyContextFromRoot(simulator.get_context()))[6])
        simulator.AdvanceTo(0.1 * k)
    assert seen == pytest.approx(before)  # the update at t read z(t)
    assert before[1] < -0.09  # it fell (g·h² = 0.098 m in SAP's first step)


def test_default_layout_and_bad_indices():
    n = 4
    drive = PneumaticDrive(PneumaticDriveParams(), StrokeControllerGains(), mango_mounts(2))
    assert drive.num_joints == n
    assert drive.GetInputPort("joint_state").size() == 2 * n
    assert drive.GetOutputPort("actuation").size() == n
    assert drive.GetOutputPort("chamber_pressures").size() == 2 * n
    context = drive.CreateDefaultContext()
    drive.SetChamberPressures(context, 4e5, 3e5, 0.05)
    drive.GetInputPort("joint_state").FixValue(context, np.r_[np.full(n, 2.0), np.zeros(n)])
    drive.GetInputPort("desired_state").FixValue(context, np.r_[np.full(n, 0.05), np.zeros(n)])
    pressures = drive.GetOutputPort("chamber_pressures").Eval(context)
    assert np.all(pressures > 1e5)  # the air spring maps them to the present strokes
    with pytest.raises(WorkbenchInputError, match="position_indices"):
        PneumaticDrive(
            PneumaticDriveParams(),
            StrokeControllerGains(),
            mango_mounts(1),
            state_size=4,
            position_indices=[0, 7],
        )
    with pytest.raises(WorkbenchInputError, match="actuation_offset"):
        PneumaticDrive(
            PneumaticDriveParams(),
            StrokeControllerGains(),
            mango_mounts(1),
            actuation_offset=[0.0, 0.0, 1.0],
        )


def _carry_forces(time_step: float, substeps: int, control_period: float = 0.001):
    """Grasp forces in {S} (N, T, 3) of a 2.5 s carry on the table, logged every 10 ms."""
    scenario = scenarios()["mango-carry"].load(
        {
            "plant.time_step": time_step,
            "drive.substeps": substeps,
            "log_period": 0.01,
            "drive.control_period": control_period,
            "path.duration": 2.5,
            "settle_time": 0.3,
        }
    )
    built = MakeMangoCarryDiagram(scenario)
    simulator = Simulator(built.diagram, built.CreateInitialContext())
    simulator.AdvanceTo(scenario.sim_duration)
    return ReadMangoRun(built, simulator.get_context()).grasp_forces


@pytest.mark.slow
def test_the_plant_step_leaves_the_grasp_forces_alone():
    """The controller samples at its own 1 kHz, so a 2 ms plant step (two 1 ms flow steps)
    must give the grasp forces of a 0.5 ms one: the step is numerics, not the model. This
    caught the drive reading the plant's post-step state against the pre-step reference
    (Drake's sampled output ports): the closed chain's integral-wound internal force then
    moved by ~0.1 N per ms of step (0.77 N at 0.25 ms, 0.55 N at 2 ms)."""
    fine, coarse = _carry_forces(0.0005, 1), _carry_forces(0.002, 2)
    scale = np.abs(fine[..., :2]).max()
    assert scale > 0.5  # the robots do push the box (measured ~1.4 N)
    assert np.abs(coarse[..., :2] - fine[..., :2]).max() < 0.05 * scale


@pytest.mark.slow
def test_the_scenarios_own_step_keeps_the_studys_measures():
    """mango-carry's own step (4 ms in four 1 ms flow steps, chosen for speed: benchmarks/
    bench_mango_time_step.py) against a 0.5 ms step over the whole Appendix-1 move, on the
    measures the study reports: every grasp's signed peak along Ox and Oy of {S}, over the run
    and at the start (C5), and the box's tracking errors. The forces' rise in the move's first
    0.1 s lags by about half a step and is left out of the pointwise comparison."""
    own = scenarios()["mango-carry"].load({})
    fine = scenarios()["mango-carry"].load({"plant.time_step": 0.0005, "drive.substeps": 1})
    assert own.time_step / own.drive.substeps == pytest.approx(0.001)
    runs = {
        s.time_step: (get_scenario("mango-carry").simulate(s, progress=False)[0], s)
        for s in (own, fine)
    }
    metrics = {h: case_metrics(run, s, PlanMangoCarry(s)) for h, (run, s) in runs.items()}
    m_own, m_fine = metrics[own.time_step], metrics[fine.time_step]
    peaks = [key for key in m_fine["grasp_forces_N"] if "_S_" in key]
    assert len(peaks) == 4
    for key in peaks:
        a, b = m_own["grasp_forces_N"][key], m_fine["grasp_forces_N"][key]
        # Measured: peaks within 0.011 N of ~1.4 N, start peaks within 0.002 N.
        assert abs(a["peak"]["value"] - b["peak"]["value"]) < 0.03, key
        assert abs(a["start_peak"]["value"] - b["start_peak"]["value"]) < 0.005, key
    for key in ("max_position_error_m", "max_yaw_error_rad"):
        # Measured within 0.7 %.
        assert m_own["tracking"][key] == pytest.approx(m_fine["tracking"][key], rel=0.02), key
    (r_own, _), (r_fine, _) = runs[own.time_step], runs[fine.time_step]
    assert_allclose(r_own.t, r_fine.t)
    late = r_fine.t > own.path.start_time + 0.1
    deviation = np.abs(r_own.grasp_forces[:, late, :2] - r_fine.grasp_forces[:, late, :2])
    # Measured 1.1 % on the 8 ms log against 0.5 ms (2.2 % on a 4 ms log against 0.25 ms,
    # bench_mango_time_step.py).
    assert deviation.max() < 0.025 * np.abs(r_fine.grasp_forces[..., :2]).max()


def test_control_period_is_the_controllers_own():
    """T_c sets the law's rate and the integral's step: with the command held for 2 ms the
    valves get fewer distinct commands than with T_c = 1 ms, on the same 1 ms plant step."""

    def commands(control_period):
        scenario = scenarios()["mango-carry"].load(
            {
                "plant.time_step": 0.001,
                "drive.control_period": control_period,
                "duration": 0.6,
                "log_period": 0.001,
            }
        )
        built = MakeMangoCarryDiagram(scenario)
        simulator = Simulator(built.diagram, built.CreateInitialContext())
        simulator.AdvanceTo(scenario.sim_duration)
        return ReadMangoRun(built, simulator.get_context()).valve_command

    u1, u2 = commands(0.001), commands(0.002)
    moving = np.abs(np.diff(u1[0, :, 0])) > 1e-9
    assert moving.mean() > 0.8  # at 1 kHz nearly every 1 ms sample is a new command
    changes = np.abs(np.diff(u2[0, :, 0])) > 1e-9
    assert 0.3 < changes.mean() < 0.6  # at 500 Hz every other one (held in between)


@pytest.mark.parametrize(
    "overrides, match",
    [
        (
            {"plant.time_step": 0.002, "drive.substeps": 1, "drive.control_period": 0.001},
            "drive.control_period = 0.001: a whole multiple of plant.time_step/drive.substeps = 0.002",
        ),
        ({"drive.control_period": 0.0}, "drive.control_period"),
        ({"drive.control_period": 0.0015}, "whole multiple"),
    ],
)
def test_bad_control_period(overrides, match):
    with pytest.raises(WorkbenchInputError, match=match):
        scenarios()["mango-carry"].load(overrides)


def _standalone(control_period=None, substeps=1):
    """A 2-joint drive (h = 2 ms) with fixed inputs, pre-charged: (drive, context)."""
    params, gains = PneumaticDriveParams(), StrokeControllerGains(k_i=50.0)
    drive = PneumaticDrive(
        params,
        gains,
        mango_mounts(1),
        time_step=0.002,
        substeps=substeps,
        control_period=control_period,
    )
    context = drive.CreateDefaultContext()
    theta, rates = [1.2, 1.9], [0.4, -0.6]
    strokes, _ = drive._linkage.strokes_and_arms(theta)
    drive.SetChamberPressures(context, 4.0e5, 3.6e5, strokes)
    drive.GetInputPort("joint_state").FixValue(context, theta + rates)
    drive.GetInputPort("desired_state").FixValue(
        context, [strokes[0] + 0.0015, strokes[1] - 0.001, 0.01, -0.02]
    )  # within the zone
    return drive, context


def test_held_command_and_integral_step_by_the_control_period():
    """T_c = 2h: the update at t = 0 runs the law (z steps by T_c·e, the command is stored);
    the one at t = h holds both; the one at t = 2h runs it again."""
    drive, context = _standalone(control_period=0.004)
    n = drive.num_joints
    z_u = lambda c: c.get_discrete_state(0).get_value()[5 * n :].copy()  # noqa: E731
    desired = drive.GetInputPort("desired_state").Eval(context)
    _, _, _, strokes, *_ = drive._sample_entry.Eval(context)
    errors = desired[:n] - np.asarray(strokes)
    states = []
    for k in range(3):
        context.SetTime(0.002 * k)
        context.SetDiscreteState(drive.EvalUniquePeriodicDiscreteUpdate(context))
        states.append(z_u(context))
    z = [s[:n] for s in states]
    u = [s[n:] for s in states]
    np.testing.assert_allclose(z[0], 0.004 * errors, rtol=1e-12)  # z += T_c·e, not h·e
    np.testing.assert_array_equal(z[1], z[0])  # no control instant at t = h: held
    np.testing.assert_array_equal(u[1], u[0])
    assert np.abs(u[0]).max() > 1e-3
    assert np.abs(z[2] - z[1]).max() > 0  # t = 2h = T_c: the law again
    np.testing.assert_allclose(z[2] - z[1], 0.004 * errors, rtol=1e-12)  # same e (inputs fixed)
    # Between two updates the port shows the held command, not a fresh law.
    context.SetTime(0.001)
    np.testing.assert_array_equal(drive.GetOutputPort("valve_command").Eval(context), u[2])


def test_a_substep_runs_the_law_on_the_carried_on_sample():
    """h = 2 ms in two 1 ms flow steps under T_c = 1 ms: the second law sees the strokes and
    the reference carried on by q̇·h/2 and the pressures after the first flow step."""
    drive, context = _standalone(control_period=0.001, substeps=2)
    n = drive.num_joints
    x, z, _, strokes, rates, _, pressures = drive._sample_entry.Eval(context)
    desired = drive.GetInputPort("desired_state").Eval(context).tolist()
    u0, z0 = drive._law(context)
    cylinders, h = drive.cylinders, 0.001
    x1 = cylinders.chamber_update(x, strokes, u0, drive._supply, pressures)
    s1 = [s + v * h for s, v in zip(strokes, rates)]
    reference = [q + desired[n + i] * h for i, q in enumerate(desired[:n])] + desired[n:]
    u1, z1 = drive.stroke_law.law(reference, s1 + rates, cylinders.pressure_list(x1, s1), z0)
    x2 = cylinders.chamber_update(x1, s1, u1, drive._supply)
    context.SetDiscreteState(drive.EvalUniquePeriodicDiscreteUpdate(context))
    after = context.get_discrete_state(0).get_value()
    np.testing.assert_allclose(after, x2 + z1 + u1, rtol=1e-14, atol=1e-18)
    assert np.abs(np.subtract(u1, u0)).max() > 1e-6  # the second law did change the command
    np.testing.assert_allclose(after[2 * n : 3 * n], s1)  # the stroke the flow ended at


def test_signals_are_the_four_outputs_side_by_side():
    """The port the loggers read holds exactly the four named outputs, at a control instant
    (the law on the present sample) and between two (the held command)."""
    drive, context = _standalone(control_period=0.004)
    names = ("chamber_pressures", "supply_mass_flow", "cumulative_air_mass", "valve_command")
    for t in (0.0, 0.002, 0.004):
        context.SetTime(t)
        context.SetDiscreteState(drive.EvalUniquePeriodicDiscreteUpdate(context))
        parts = [drive.GetOutputPort(name).Eval(context) for name in names]
        assert [len(p) for p in parts] == [4, 2, 4, 2]
        np.testing.assert_array_equal(
            drive.GetOutputPort("signals").Eval(context), np.concatenate(parts)
        )
        assert np.abs(parts[1]).max() > 0  # air does flow
