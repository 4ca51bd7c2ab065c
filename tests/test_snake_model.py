"""The SnakeMan Drake model (workbench/snake_model.py) against the scenario and closed forms:
joint count and masses, FK of the plant against (31)–(33), the holding torques under gravity
(Σ m_k g x_k, an independent statics check), and the scene-graph clearance against the plain
centre-line distance of workbench/planning/tunnel.py; bad scenario input."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.diagrams import SCENARIO_DIR
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.diagrams.snake_tunnel import MakeSnakeTunnelDiagram, PlanSnakePath, tip_positions
from workbench.errors import WorkbenchInputError
from workbench.kinematics.snake import forward_kinematics, forward_kinematics_planar
from workbench.planning.tunnel import segment_segment_distance
from workbench.scenario_io import load_scenario


def _scenario(name="snake-tunnel-lab", **overrides) -> SnakeScenario:
    return load_scenario(SnakeScenario, SCENARIO_DIR / f"{name}.yaml", overrides)


@pytest.fixture(scope="module")
def lab():
    return MakeSnakeTunnelDiagram(_scenario(duration=0.1))


@pytest.mark.parametrize(
    "name, links, length, mass",
    [
        ("snake-tunnel-lab", 7, 0.1, 0.15),
        ("snake-tunnel-um", 17, 1.0, 1.5),
    ],
)
def test_scenarios_are_the_dissertations_arms(name, links, length, mass):
    scenario = _scenario(name)
    assert scenario.arm.links == links
    assert_allclose(scenario.arm.lengths(), length)
    assert_allclose(scenario.arm.masses(), mass)


def test_model_matches_the_scenario(lab):
    plant, snake = lab.plant, lab.snake
    n = 7
    assert plant.num_positions() == plant.num_velocities() == n + 3
    assert plant.num_actuators() == n + 3  # fully actuated: carriage x, y, ψ1, φ1 … φ7
    assert snake.joint_names == ["carriage_x", "carriage_y", "psi1"] + [
        f"phi{k}" for k in range(1, 8)
    ]
    assert [j.position_start() for j in snake.joints] == list(range(n + 3))
    assert [a.input_start() for a in snake.actuators] == list(range(n + 3))
    context = plant.CreateDefaultContext()
    assert_allclose([link.get_mass(context) for link in snake.links], 0.15)
    assert_allclose(plant.CalcTotalMass(context), 7 * 0.15 + 0.5)  # + carriage
    assert len(snake.link_geometries) == n
    # Walls: a box per segment, a cylinder and a sphere per vertex (2 walls × 6 vertices).
    assert len(lab.station.wall_geometries) == 2 * (5 + 6 + 6)


def test_plant_kinematics_is_31_33(lab):
    # Link frames of the plant at random q against the FK of (31)–(33) and its planar sums.
    plant, snake = lab.plant, lab.snake
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(5)
    lengths = snake.link_lengths
    for _ in range(5):
        q = np.concatenate(
            [rng.uniform(-1, 1, 2), rng.uniform(-0.8, 0.8, 1), rng.uniform(-2, 2, 7)]
        )
        plant.SetPositions(context, q)
        origins = np.array(
            [plant.EvalBodyPoseInWorld(context, link).translation() for link in snake.links]
        )
        tip = plant.EvalBodyPoseInWorld(context, snake.links[-1]).multiply([lengths[-1], 0, 0])
        joints = np.vstack([origins, tip])
        # (31)–(33) with our axes: their u (z at ψ1 = 0) is our x, so px ↔ pz and the sign of
        # the tilt flips: ours = base + (pz, py, −px) of theirs.
        theirs = forward_kinematics(q[2], q[3:], lengths)
        expected = np.stack([theirs[:, 2], theirs[:, 1], -theirs[:, 0]], axis=1)
        expected[:, :2] += q[:2]
        assert_allclose(joints, expected, atol=1e-14)
        assert_allclose(tip_positions(q[None], lengths)[0], tip, atol=1e-14)
    # ψ1 = 0: the arm lies in the tunnel plane z = 0, on the planar sums.
    q[2] = 0.0
    plant.SetPositions(context, q)
    origins = np.array(
        [plant.EvalBodyPoseInWorld(context, link).translation() for link in snake.links]
    )
    planar = forward_kinematics_planar(q[3:], lengths, base=q[:2])[:-1]
    assert_allclose(origins, np.hstack([planar, np.zeros((7, 1))]), atol=1e-14)


def _lever_arms(q, lengths):
    """Link centres' positions relative to each joint J_{j−1}, from the planar sums alone."""
    joints = forward_kinematics_planar(q[3:], lengths, base=q[:2])
    centres = (joints[:-1] + joints[1:]) / 2
    return joints, centres


@pytest.mark.parametrize("gravity", ["in_plane", "normal"])
def test_holding_torque_is_sum_of_weights_times_lever_arms(gravity):
    # The arm held still in a known pose: the computed-torque drive's output (reference = the
    # pose, zero velocity and acceleration) must equal the statics of the weights alone.
    scenario = _scenario(duration=0.1, gravity_direction=gravity)
    built = MakeSnakeTunnelDiagram(scenario)
    controller = built.controllers.controller
    context = controller.CreateDefaultContext()
    lengths, masses = scenario.arm.lengths(), scenario.arm.masses()
    g = scenario.gravity
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = np.concatenate([[0.03, -0.02, 0.0], rng.uniform(-1.2, 1.2, 7)])
        x = np.concatenate([q, np.zeros(10)])
        controller.get_input_port_estimated_state().FixValue(context, x)
        controller.get_input_port_desired_state().FixValue(context, x)
        controller.get_input_port_desired_acceleration().FixValue(context, np.zeros(10))
        tau = controller.get_output_port_control().Eval(context)
        joints, centres = _lever_arms(q, lengths)
        weight = masses * g
        carriage_weight = scenario.arm.carriage_mass * g
        if gravity == "in_plane":
            # g = −g ŷ: φ_j holds Σ_{k≥j} m_k g (x_k − x_{J_{j−1}}); the carriage the whole weight.
            expected_phi = [np.sum(weight[j:] * (centres[j:, 0] - joints[j, 0])) for j in range(7)]
            assert_allclose(tau[3:], expected_phi, rtol=1e-12, atol=1e-14)
            assert_allclose(tau[:3], [0.0, weight.sum() + carriage_weight, 0.0], atol=1e-12)
        else:
            # g = −g ẑ: the φ axes are parallel to g, so they hold nothing; ψ1 (axis y) holds
            # −Σ m_k g (x_k − x_0), and the carriage axes in the plane carry no weight.
            assert_allclose(tau[3:], 0.0, atol=1e-12)
            assert_allclose(tau[2], -np.sum(weight * (centres[:, 0] - joints[0, 0])), rtol=1e-12)
            assert_allclose(tau[:2], 0.0, atol=1e-12)


def test_clearance_monitor_equals_centerline_distance(lab):
    # The scene graph's least link–wall signed distance + ρ + w/2 equals the plain planar
    # distance between each link's centre line and the wall polylines (tunnel.py's
    # segment_segment_distance), at plan samples and at poses disturbed off the path.
    # Tolerance: Drake's GJK-based box–capsule distance (its accuracy table: ~3e-6 m for
    # 2 mm gaps; we measure up to 1.4e-4 m with a link parallel to a wall face). Vertices
    # (the fin tips) are exact (sphere–capsule).
    plant, monitor, plan = lab.plant, lab.clearance, lab.plan
    context = lab.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    monitor_context = monitor.GetMyContextFromRoot(context)
    scenario = _scenario()
    inflation = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    segments = [(w[i], w[i + 1]) for w in plan.walls for i in range(len(w) - 1)]
    rng = np.random.default_rng(2)
    compared = 0
    for i, index in enumerate(np.linspace(0, len(plan.q) - 1, 24).astype(int)):
        q = plan.q[index].copy()
        if i % 2:
            q[3:] += rng.normal(0.0, 0.04, 7)
        plant.SetPositions(plant_context, q)
        measured = monitor.link_clearance.Eval(monitor_context)
        joints = forward_kinematics_planar(q[3:], plan.link_lengths, base=q[:2])
        centerline = np.array(
            [
                min(segment_segment_distance(joints[k], joints[k + 1], a, b) for a, b in segments)
                for k in range(7)
            ]
        )
        separated = centerline > inflation  # penetration depth is another quantity
        expected = np.minimum(centerline - inflation, plan.tunnel_width)  # the monitor's range
        assert_allclose(measured[separated], expected[separated], atol=2e-4)
        assert monitor.clearance.Eval(monitor_context)[0] == measured.min()
        compared += separated.sum()
        if not i % 2:  # on the plan no link may touch
            assert separated.all()
    assert compared > 150


def test_clearance_monitor_sees_penetration(lab):
    # A link pushed through a wall reads negative.
    plant, monitor = lab.plant, lab.clearance
    context = lab.diagram.CreateDefaultContext()
    q = lab.plan.q[0].copy()
    plant.SetPositions(plant.GetMyContextFromRoot(context), q)
    assert monitor.clearance.Eval(monitor.GetMyContextFromRoot(context))[0] > 0
    # Base on wall A's segment (−0.16, 0)–(0, 0), arm lying along it.
    q[:2] = [-0.15, 0.0]
    q[3:] = 0.0
    plant.SetPositions(plant.GetMyContextFromRoot(context), q)
    clearance = monitor.clearance.Eval(monitor.GetMyContextFromRoot(context))[0]
    assert clearance < -0.008


# --- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"arm.link_length": 0.0}, r"arm\.link_length = 0\.0: a length in \[0\.001, 10\] m"),
        ({"arm.link_length": -0.1}, r"arm\.link_length = -0\.1"),
        ({"arm.link_mass": 0.0}, r"arm\.link_mass = 0\.0: a mass in \[0\.001, 1000\] kg"),
        ({"arm.link_masses": [0.1, 0.2]}, r"arm\.link_masses = .*7 masses"),
        (
            {"arm.link_lengths": [0.1] * 6 + [-0.1]},
            r"arm\.link_lengths\[6\] = -0\.1: a length in \[0\.001, 10\] m",
        ),
        ({"arm.link_radius": 0.05}, r"arm\.link_radius = 0\.05"),
        ({"arm.links": 0}, r"arm\.links = 0"),
        ({"path.radius": 0.05}, r"path\.radius = 0\.05: must exceed half the longest link"),
        (
            {"gravity_direction": "sideways"},
            r"gravity_direction = 'sideways': one of in_plane, normal",
        ),
        ({"drive.kind": "magic"}, r"drive\.kind = 'magic'"),
        ({"drive.natural_frequency": 1000.0}, r"drive\.natural_frequency = 1000\.0"),
        ({"drive.torque_limit": -1.0}, r"drive\.torque_limit = -1\.0"),
        ({"plant.time_step": 0.0}, r"time_step = 0\.0"),
        ({"motion.traverse_time": 0.0}, r"motion\.traverse_time = 0\.0"),
        ({"tunnel.wall_thickness": 0.0}, r"tunnel\.wall_thickness = 0\.0"),
    ],
)
def test_bad_scenario_values_are_named(overrides, message):
    with pytest.raises(WorkbenchInputError, match=message):
        _scenario(**overrides)


def test_links_longer_than_the_corner_spacing_are_rejected():
    # 0.15 m links with r = 0.077 m (> l/2, < the 0.08 m width): the Appendix 2 corners
    # (0.08, 0) and (0.08, 0.14) are only 0.14 m apart.
    scenario = _scenario(**{"arm.link_length": 0.15, "path.radius": 0.077})
    with pytest.raises(WorkbenchInputError, match=r"tunnel\.corners\[0\]–\[1\] = 0\.14 m apart"):
        PlanSnakePath(scenario)


def test_unknown_tunnel_file_is_named():
    with pytest.raises(WorkbenchInputError, match="tunnel file"):
        PlanSnakePath(_scenario(**{"tunnel.name": "no_such_tunnel"}))


def test_a_radius_above_the_width_is_rejected():
    with pytest.raises(WorkbenchInputError, match=r"radius = 0\.085.*narrowest width"):
        PlanSnakePath(_scenario(**{"path.radius": 0.085, "path.fold": False}))


@pytest.mark.parametrize("overrides", [{"arm.link_radius": 0.03}, {"tunnel.wall_thickness": 0.1}])
def test_links_or_walls_too_thick_for_the_planned_clearance_are_rejected(overrides):
    # Planned centre-line clearance at r = 0.057 m is 23 mm; ρ + w/2 of 31 mm / 58 mm would
    # start the capsules inside the fins.
    with pytest.raises(
        WorkbenchInputError, match=r"arm\.link_radius \+ tunnel\.wall_thickness/2 = .*centre-line"
    ):
        PlanSnakePath(_scenario(**overrides))


def test_the_default_thicknesses_leave_the_links_clear():
    plan = PlanSnakePath(_scenario())
    assert 0.008 + 0.002 / 2 < plan.planned_clearance
