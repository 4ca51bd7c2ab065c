"""PneumaticDrive (workbench/systems/pneumatic_drive.py): the merged pneumatic drive against
the Diagram of the three systems it replaces (CylinderLinkage, StrokeController,
PneumaticCylinder, tested on their own in tests/test_pneumatic.py).

The reference is independent in its wiring: there the Simulator routes the signals between
six systems and applies two separate updates; here one system does both by hand. Any
difference in the order of evaluation (e.g. a controller fed pressures after the update) or
in the layout of states and ports would show as plant trajectories that drift apart.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.analysis import Simulator

from diagrams import scenarios
from diagrams.mango_carry import MakeMangoCarryDiagram, ReadMangoRun
from workbench.errors import WorkbenchInputError
from workbench.pneumatic_params import PneumaticDriveParams, StrokeControllerGains
from workbench.systems.linkage import mango_mounts
from workbench.systems.pneumatic_drive import PneumaticDrive


def _run(composed: bool, duration: float = 0.8):  # the path starts at 0.5 s
    scenario = scenarios()["mango-carry"].load({"log_period": 0.005})
    built = MakeMangoCarryDiagram(scenario, composed_drive=composed)
    simulator = Simulator(built.diagram, built.CreateInitialContext())
    simulator.Initialize()
    samples = []
    plant = built.plant
    for t in np.arange(0.05, duration + 1e-9, 0.05):
        simulator.AdvanceTo(t)
        samples.append(plant.GetPositionsAndVelocities(
            plant.GetMyContextFromRoot(simulator.get_context())).copy())
    return np.array(samples), ReadMangoRun(built, simulator.get_context()), built


def test_merged_drive_reproduces_the_composed_diagram():
    x_composed, run_composed, built_composed = _run(True)
    x_merged, run_merged, built_merged = _run(False)
    names = {s.get_name() for s in built_composed.diagram.GetSystems()}
    assert {"cylinders", "linkage", "stroke_controller"} <= names
    assert "cylinders" not in {s.get_name() for s in built_merged.diagram.GetSystems()}
    # The robots move (a run where nothing happens would match trivially).
    assert np.abs(x_merged[-1] - x_merged[0]).max() > 1e-3
    assert_allclose(x_merged, x_composed, rtol=0, atol=1e-12)
    for name in ("chamber_pressures", "air_mass_supplied", "valve_command", "supply_mass_flow"):
        a, b = getattr(run_merged, name), getattr(run_composed, name)
        assert np.all(np.isfinite(a))
        assert_allclose(a, b, rtol=1e-12, atol=1e-15, err_msg=name)
    assert np.abs(run_merged.valve_command).max() > 1e-3  # the valves open (measured 5e-3)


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
        PneumaticDrive(PneumaticDriveParams(), StrokeControllerGains(), mango_mounts(1),
                       state_size=4, position_indices=[0, 7])
    with pytest.raises(WorkbenchInputError, match="actuation_offset"):
        PneumaticDrive(PneumaticDriveParams(), StrokeControllerGains(), mango_mounts(1),
                       actuation_offset=[0.0, 0.0, 1.0])
