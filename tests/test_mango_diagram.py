"""Chapter 2's Diagram (diagrams/mango_carry.py) and its scenarios mango-carry, mango-carry-3.

The carried box's own dynamics fix what the grasps transmit: with the box off the table,
Σ f_i + m·g = m·a exactly (SAP's discrete step: m·(v_k − v_{k−1})/h with the reactions of
step k), and at rest Σ f_z = m·g. Tracking bounds are the measured values with a margin.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.diagrams import get_scenario
from workbench.diagrams.mango_carry import MakeMangoCarryDiagram
from workbench.errors import WorkbenchInputError
from workbench.mango_metrics import pose_tracking_error
from workbench.mango_model import BOX_MASS

G = 9.81


def _entry(name="mango-carry"):
    return get_scenario(name)


def _run(name="mango-carry", **overrides):
    entry = _entry(name)
    return entry.simulate(entry.load(overrides))


def test_entry_loads_and_the_diagram_has_its_ports():
    entry = _entry()
    assert "two ManGo robots" in entry.description
    scenario = entry.load()
    assert scenario.drive.kind == "pneumatic" and scenario.num_robots == 2
    assert scenario.sim_duration == pytest.approx(5.5)
    built = MakeMangoCarryDiagram(scenario)
    diagram = built.diagram
    names = [diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())]
    assert names == ["mango1.state", "mango2.state", "box.pose_state", "grasp.forces"]
    assert diagram.GetOutputPort("grasp.forces").size() == 6
    assert diagram.GetOutputPort("mango1.state").size() == 8  # θ1, θ2, d3, θ4 and rates
    assert built.plant.num_constraints() == 2
    systems = _system_names(built)
    assert {"drive", "stroke_programme", "grasp_forces"} <= systems
    ideal = MakeMangoCarryDiagram(entry.load({"drive.kind": "ideal"}))
    assert "drive" not in _system_names(ideal)


def _system_names(built):
    """The names of the systems in the station, the controllers and the monitors."""
    parts = (built.station, built.controllers, built.monitors)
    return {s.get_name() for part in parts for s in part.diagram.GetSystems()}


@pytest.mark.parametrize("kind", ["ideal", "pneumatic"])
def test_held_still_in_the_air_the_grasps_carry_the_weight(kind):
    run, _ = _run(
        **{"drive.kind": kind, "path.lift": 0.02, "path.start_time": 10.0, "duration": 0.4}
    )
    late = run.t >= 0.2
    total = run.grasp_forces[:, late].sum(axis=0)
    assert_allclose(total[:, 2], BOX_MASS * G, atol=1e-4)  # upwards, on the box
    assert_allclose(total[:, :2], 0.0, atol=1e-4)
    # Symmetric grasps about the centre of mass, no moments: half the weight each.
    assert_allclose(run.grasp_forces[:, late, 2], BOX_MASS * G / 2, atol=1e-3)


def test_moving_in_the_air_the_grasp_forces_obey_newton():
    h = 0.001
    run, _ = _run(
        **{
            "drive.kind": "ideal",
            "path.lift": 0.02,
            "duration": 1.0,
            "log_period": h,
            "plant.time_step": h,
        }
    )
    a = np.diff(run.box_velocity[:, 3:], axis=0) / h  # the plant's own discrete step
    # Unsampled ports (mango_plant_config): the forces logged at t_k are those of the step
    # from t_k to t_k+1.
    total = run.grasp_forces.sum(axis=0)[:-1]
    residual = BOX_MASS * a - total - [0.0, 0.0, -BOX_MASS * G]
    assert np.abs(residual[5:]).max() < 1e-8  # measured 4e-11 N
    # A real load along Ox: m·a_x(0) = 0.6·0.0888 N at the start, and the servos' fight.
    assert np.abs(total[:, 0]).max() > 0.05


def test_ideal_drive_tracks_the_planned_box_path():
    run, _ = _run(**{"drive.kind": "ideal"})
    e = pose_tracking_error(run.box_pose, run.box_pose_planned)
    assert e["max_position_error_m"] < 0.5e-3  # measured 0.13 mm
    assert e["max_yaw_error_rad"] < np.radians(0.2)  # measured 0.06°
    assert abs(run.box_pose[-1, 0] - (-0.175)) < 0.5e-3  # corner to corner (Appendix 1)
    assert abs(run.box_pose[-1, 1] - 0.545) < 0.5e-3
    # Lying on the table the box slides: the grasps pull μ·m·g = 1.77 N between them.
    moving = (run.t > 1.0) & (run.t < 4.0)
    pull = run.grasp_forces[:, moving, :2].sum(axis=0) @ (np.array([1.0, 1.0]) / np.sqrt(2))
    assert_allclose(pull, 0.3 * BOX_MASS * G, rtol=0.05)


def test_pneumatic_drive_tracks_within_its_static_error():
    run, _ = _run()
    e = pose_tracking_error(run.box_pose, run.box_pose_planned)
    # PD + force feedback alone left k_f·F/k_p ≈ 2 mm of stroke against the seal friction,
    # ×11 at the box (16 mm, 9°); the friction feedforward and the integral (k_i = 100 in the
    # scenario) take it to 0.29 mm of stroke, 1.7 mm and 1.4° at the box (measured).
    assert e["max_position_error_m"] < 3e-3
    assert e["max_yaw_error_rad"] < np.radians(2.0)
    assert np.abs(run.strokes - run.strokes_planned).max() < 0.5e-3
    assert np.all((run.strokes >= 0.0) & (run.strokes <= 0.150))
    assert np.all(run.air_mass_supplied[:, -1] > 0.0)


def test_same_scenario_same_run():
    a, _ = _run(duration=0.5)
    b, _ = _run(duration=0.5)
    for name, column in a.columns().items():
        assert np.array_equal(column, b.columns()[name], equal_nan=True), name


def test_three_robots_carry_the_box():
    run, built = _run("mango-carry-3", **{"drive.kind": "ideal", "duration": 1.5})
    assert run.num_robots == 3 and run.grasp_forces.shape[0] == 3
    assert built.plant.num_constraints() == 3
    e = pose_tracking_error(run.box_pose, run.box_pose_planned)
    assert e["max_position_error_m"] < 0.5e-3
    assert e["max_yaw_error_rad"] < np.radians(0.2)
    # The table bears the weight; three grippers share the pull.
    assert np.all(np.abs(run.grasp_forces[:, run.t >= 0.1, 2]) < 0.2)


@pytest.mark.parametrize(
    "overrides, match",
    [
        (
            {"drive.pneumatic.air.supply_pressure_gauge": 0.0},
            r"drive\.pneumatic\.air\.supply_pressure_gauge = 0\.0",
        ),
        ({"drive.pneumatic.cylinder.bore": -0.032}, r"drive\.pneumatic\.cylinder\.bore = -0\.032"),
        (
            {"drive.pneumatic.cylinder.stroke": 0.1},
            r"stroke reference q1 of robot mango1 at t = .* outside .*cylinder\.stroke \[0, 100\] mm",
        ),
        (
            {"path.travel": [1.0, 1.0]},
            r"robot mango2: at the start pose the grasp point out of "
            r"its workspace at t = 0 s, point p_S = \(",
        ),
        ({"drive.kind": "hydraulic"}, r"drive\.kind = 'hydraulic'"),
        ({"path.lift": -0.01}, r"path\.lift"),
        ({"robots": [{"base": {"translation": [0, 0, 0]}}]}, r"robots"),
        (
            {"log_period": 0.01},
            r"log_period = 0\.01: a whole multiple of plant\.time_step = 0\.004 s",
        ),
        ({"log_period": 0.0080001}, r"log_period = 0\.0080001: a whole multiple"),
    ],
)
def test_bad_input_names_the_parameter(overrides, match):
    entry = _entry()
    with pytest.raises(WorkbenchInputError, match=match):
        entry.check(overrides)


def test_a_body_path_leaving_a_workspace_names_robot_time_and_point():
    with pytest.raises(
        WorkbenchInputError,
        match=r"robot mango2: the body path takes the grasp "
        r"point out of its workspace at t = 3\.7 s, point p_S = \(-0\.08094, "
        r"0\.7098, 0\.025\) m",
    ):
        _entry("mango-carry-3").check({"path.travel": [0.6, 0.6]})


def test_meshcat_scene_and_replay():
    from workbench.viz.meshcat_tools import StartMeshcat

    meshcat = StartMeshcat(port=0)
    entry = _entry()
    run, built = entry.simulate(entry.load({"duration": 0.1}), meshcat=meshcat, record=True)
    assert built.meshcat is not None and built.meshcat.meshcat is meshcat
    assert meshcat.HasPath("/plan/box_path")
    built.meshcat.illustration.StopRecording()
    built.meshcat.illustration.PublishRecording()
    assert len(meshcat.StaticHtml()) > 100_000
