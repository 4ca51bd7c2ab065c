"""The chapter interface: scenario files route to their chapter by the `chapter:` key, a new
scenario is a new file, and every chapter runs through the one generic path with its
standard metrics."""

import json
import shutil

import numpy as np
import pytest

import workbench.diagrams
from workbench.diagrams import CHAPTER_MODULES, SCENARIO_DIR, get_chapter, get_scenario, scenarios
from workbench.diagrams.chapter import Chapter, Simulate
from workbench.errors import WorkbenchInputError
from workbench.scenario_io import scenario_to_dict
from workbench.studies import studies


def test_every_chapter_module_defines_its_record():
    for name in CHAPTER_MODULES:
        chapter = get_chapter(name)
        assert isinstance(chapter, Chapter) and chapter.name == name
    assert [get_chapter(n).number for n in CHAPTER_MODULES] == [1, 2, 3]


def test_every_scenario_file_names_a_chapter_and_loads_into_its_schema():
    registry = scenarios()
    assert len(registry) == len(list(SCENARIO_DIR.glob("*.yaml")))
    for name, entry in registry.items():
        assert entry.chapter_name in CHAPTER_MODULES, name
        assert isinstance(entry.load(), entry.chapter.schema)


def test_unknown_chapter_is_one_line_naming_it():
    with pytest.raises(WorkbenchInputError, match=r"chapter = 'arm': one of puma, mango, snake"):
        get_chapter("arm")


def test_a_scenario_is_added_by_adding_a_file(tmp_path, monkeypatch):
    folder = tmp_path / "scenarios"
    shutil.copytree(SCENARIO_DIR, folder)
    text = (SCENARIO_DIR / "snake-tunnel-lab.yaml").read_text()
    (folder / "my-snake.yaml").write_text(text.replace("log_period: ", "log_period: 0.02 #", 1))
    (folder / "no-chapter.yaml").write_text("description: a file that names no chapter\n")
    monkeypatch.setattr(workbench.diagrams, "SCENARIO_DIR", folder)
    registry = scenarios()
    assert {"my-snake", "no-chapter"} <= set(registry)
    mine = get_scenario("my-snake")
    assert mine.chapter is get_chapter("snake")
    lab = scenario_to_dict(get_scenario("snake-tunnel-lab").load())
    assert scenario_to_dict(mine.load()) == {**lab, "log_period": 0.02}
    with pytest.raises(WorkbenchInputError, match="chapter = '': one of puma, mango, snake"):
        get_scenario("no-chapter").load()


def test_the_chapter_key_is_not_a_field_that_set_can_reach():
    with pytest.raises(WorkbenchInputError, match="'chapter' is not a field"):
        get_scenario("mango-carry").load({"chapter": "puma"})


@pytest.mark.parametrize(
    "name, duration", [("puma-sphere-force", 0.6), ("mango-carry", 0.3), ("snake-tunnel-lab", 0.3)]
)
def test_standard_metrics_of_each_chapter(name, duration):
    entry = get_scenario(name)
    scenario = entry.load({"duration": duration})
    run, built = Simulate(entry.chapter, scenario)
    metrics = entry.chapter.metrics(run, scenario)
    json.dumps(metrics)  # plain data, for summary.json
    if entry.chapter_name == "puma":
        window = metrics["window_s"]
        inside = (run.t >= window[0]) & (run.t <= window[1])
        f = run.contact[inside, 4]
        assert metrics["normal_force_N"]["mean"] == pytest.approx(f.mean())
        f_d = scenario.force_control.desired_force
        assert metrics["max_force_error_rel"] == pytest.approx(np.abs(f / f_d - 1).max())
    elif entry.chapter_name == "mango":
        e = np.hypot(*(run.box_pose - run.box_pose_planned)[:, :2].T)
        assert metrics["box_tracking"]["max_position_error_m"] == pytest.approx(e.max())
        peaks = metrics["grasp_force_peaks_N"]
        assert set(peaks) == {f"{r}_{a}" for r in run.robot_names for a in "xy"}
        f = run.grasp_forces[0, 1:, 0]
        assert abs(peaks["mango1_x"]["value"]) == pytest.approx(np.abs(f).max())
    else:
        assert metrics["min_clearance_m"] == pytest.approx(run.clearance.min())
        assert metrics["min_clearance_m"] > 0 and metrics["max_contact_force_N"] == 0
        assert set(metrics["peak_torques"]) == set(run.joint_names)


def test_studies_are_records_that_name_registered_scenarios():
    registry = scenarios()
    chapters = []
    for name, study in studies().items():
        assert study.name == name and study.description
        assert set(study.scenarios) <= set(registry), name
        assert {registry[s].chapter.number for s in study.scenarios} <= {study.chapter}
        chapters.append(study.chapter)
    assert chapters == sorted(chapters)
