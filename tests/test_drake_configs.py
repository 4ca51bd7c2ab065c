"""Drake's MultibodyPlantConfig and SimulatorConfig as the scenarios' `plant:` and
`simulator:` fields: reachable from `--set`, used by the builders and the Simulator, and
checked before any work with one line naming the key."""

import json

import numpy as np
import pytest

from workbench.diagrams import get_scenario, scenarios
from workbench.drake_configs import pose_of
from workbench.errors import WorkbenchInputError
from workbench.scenario_io import parse_overrides, scenario_to_dict
from workbench.simulation import RunDiagram

ONE_PER_CHAPTER = ["puma-sphere-position", "mango-carry", "snake-tunnel-lab"]


@pytest.mark.parametrize("name", sorted(scenarios()))
def test_every_scenario_has_a_discrete_sap_plant_and_plain_data_settings(name):
    scenario = get_scenario(name).load()
    assert scenario.plant.time_step == scenario.time_step > 0
    assert scenario.plant.discrete_contact_approximation in ("sap", "lagged", "similar")
    data = scenario_to_dict(scenario)
    assert data["plant"]["time_step"] == scenario.time_step
    assert data["simulator"]["target_realtime_rate"] == 0.0
    json.dumps(data)


@pytest.mark.parametrize("name", ONE_PER_CHAPTER)
def test_set_reaches_the_built_plant(name):
    entry = get_scenario(name)
    overrides = parse_overrides(
        [
            "plant.time_step=0.002",
            "plant.sap_near_rigid_threshold=0.5",
            "plant.contact_surface_representation=triangle",
            "log_period=0.01",
        ]
    )
    built = entry.build(entry.load(overrides))
    plant = built.plant
    assert plant.time_step() == 0.002
    assert plant.get_contact_model().name == "kHydroelasticWithFallback"
    assert plant.get_sap_near_rigid_threshold() == 0.5
    assert plant.get_contact_surface_representation().name == "kTriangle"


def test_set_reaches_the_simulator():
    entry = get_scenario("snake-tunnel-lab")
    scenario = entry.load({"simulator.target_realtime_rate": 2.5, "duration": 0.02})
    built = entry.build(scenario)
    simulator = RunDiagram(built.diagram, 0.02, progress=False, config=scenario.simulator)
    assert simulator.get_target_realtime_rate() == 2.5
    assert simulator.get_context().get_time() == pytest.approx(0.02)


@pytest.mark.parametrize(
    "name, overrides, message",
    [
        (
            "puma-sphere-position",
            {"plant.time_step": 0.05},
            r"plant\.time_step = 0\.05: a value in \(0, 0\.01\] s",
        ),
        ("puma-sphere-position", {"plant.time_step": 0.0}, r"plant\.time_step = 0\.0"),
        (
            "snake-tunnel-lab",
            {"plant.discrete_contact_approximation": "tamsi"},
            r"plant\.discrete_contact_approximation = 'tamsi': one of sap, similar, lagged",
        ),
        ("mango-carry", {"plant.contact_model": "soft"}, r"plant\.contact_model = 'soft': one of"),
        (
            "mango-carry",
            {"plant.use_sampled_output_ports": True},
            r"plant\.use_sampled_output_ports = True: false for this chapter",
        ),
        (
            "puma-sphere-force",
            {"plant.use_sampled_output_ports": False},
            r"plant\.use_sampled_output_ports = False: true for this chapter",
        ),
        (
            "puma-sphere-position",
            {"plant.contact_surface_representation": "quad"},
            r"one of polygon, triangle",
        ),
        (
            "snake-tunnel-lab",
            {"simulator.integration_scheme": "rk9"},
            r"simulator\.integration_scheme = 'rk9': one of .*runge_kutta3",
        ),
        (
            "snake-tunnel-lab",
            {"simulator.target_realtime_rate": -1.0},
            r"simulator\.target_realtime_rate = -1\.0",
        ),
        ("snake-tunnel-lab", {"simulator.start_time": 1.0}, r"simulator\.start_time = 1\.0: 0 s"),
        (
            "puma-sphere-position",
            {"plant.discrete_contact_approximation": "lagged"},
            r"plant\.discrete_contact_approximation = 'lagged': one of sap$",
        ),
        (
            "mango-carry",
            {"plant.bogus": 1},
            r"'bogus' is not a field of plant; allowed: time_step, use_sampled_output_ports",
        ),
        ("mango-carry", {"plant": 3}, r"plant = 3: expected a mapping of fields"),
        (
            "mango-carry",
            {"plant.time_step": "fast"},
            r"plant\.time_step = 'fast': expected a number",
        ),
        (
            "puma-sphere-position",
            {"time_step": 0.002},
            r"'time_step' is not a field of the scenario",
        ),
    ],
)
def test_bad_settings_are_one_line_naming_the_key(name, overrides, message):
    with pytest.raises(WorkbenchInputError, match=message) as error:
        get_scenario(name).load(overrides)
    assert "\n" not in str(error.value)


def test_poses_are_drake_schema_transforms_with_units():
    puma = get_scenario("puma-sphere-position").load(
        parse_overrides(["robot_base.translation=[0.05, 0, 0.66]"])
    )
    assert puma.robot_base.translation.tolist() == [0.05, 0.0, 0.66]
    mango = get_scenario("mango-carry-3").load()
    yaws = [pose_of("base", r.base).rotation().ToRollPitchYaw().yaw_angle() for r in mango.robots]
    assert np.degrees(yaws) == pytest.approx([0.0, 180.0, -60.0])
    data = scenario_to_dict(mango)
    assert data["robots"][1]["base"] == {
        "translation": [-0.72, 0.72, 0.0],
        "rotation": {"_tag": "!Rpy", "deg": [0.0, 0.0, 180.0]},
    }
    json.dumps(data)  # plain data for summary.json
    # ...in the form it is read from: the written-out robots load back as they were.
    again = get_scenario("mango-carry-3").load({"robots": data["robots"]})
    assert scenario_to_dict(again) == data


@pytest.mark.parametrize(
    "name, overrides, message",
    [
        (
            "puma-sphere-position",
            ["robot_base=[0, 0, 0.66]"],
            r"robot_base = \[0, 0, 0\.66\]: expected a mapping",
        ),
        (
            "puma-sphere-position",
            ["robot_base.translation=[0, 0]"],
            r"robot_base\.translation = \[0, 0\]: \[x, y, z\], finite metres",
        ),
        (
            "puma-sphere-position",
            ["robot_base.translation=[0, .nan, 1]"],
            r"robot_base\.translation = \[0, nan, 1\]",
        ),
        (
            "puma-sphere-position",
            ["robot_base.rotation=!Rpy {deg: [0, 0]}"],
            r"robot_base\.rotation\.deg = \[0, 0\]: \[roll, pitch, yaw\], finite degrees",
        ),
        (
            "puma-sphere-position",
            ["robot_base.rotation=!Rpy {rad: [0, 0, 1]}"],
            r"robot_base\.rotation = .*a pose \{translation",
        ),
        (
            "puma-sphere-position",
            ["robot_base.rotation=!AngleAxis {angle_deg: 10, axis: [0, 0, 0]}"],
            r"non-zero axis",
        ),
        (
            "puma-sphere-position",
            ["robot_base.base_frame=link1"],
            r"robot_base\.base_frame = 'link1': .* in the world frame",
        ),
        (
            "mango-carry",
            ["robots=[{base: {translation: [0, 0, 0.1]}}, {base: {translation: [1, 1, 0]}}]"],
            r"robots\[0\]\.base = \[0\.0, 0\.0, 0\.1\]: a pose on the work plane",
        ),
        (
            "mango-carry",
            [
                "robots=[{base: {rotation: !Rpy {deg: [10, 0, 0]}}}, {base: {translation: [1, 1, 0]}}]"
            ],
            r"robots\[0\]\.base = .*: a pose on the work plane",
        ),
    ],
)
def test_bad_poses_are_one_line_naming_the_key(name, overrides, message):
    with pytest.raises(WorkbenchInputError, match=message) as error:
        get_scenario(name).load(parse_overrides(overrides))
    assert "\n" not in str(error.value)
