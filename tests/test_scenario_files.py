"""Scenario files anywhere on disk (`chapter:` or `base:`), and run folders that record
themselves: `workbench run DIR/scenario.yaml` reruns a run byte for byte."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from workbench.cli import main
from workbench.diagrams import get_scenario, is_scenario_path, resolve_scenario, scenarios
from workbench.runs import RUN_FILES, scenario_data, write_run_folder
from workbench.scenario_io import (
    HEADER_KEYS,
    dump_scenario,
    load_scenario,
    merge_fields,
    scenario_to_dict,
)


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# Part 1: scenario files anywhere.


def test_base_is_a_header_key():
    assert HEADER_KEYS == ("chapter", "base")


@pytest.mark.parametrize(
    "arg, is_path",
    [
        ("puma-sphere-force", False),
        ("mine.yaml", True),
        ("mine.yml", True),
        ("runs/a/scenario", True),
        ("./x", True),
    ],
)
def test_a_file_is_told_from_a_name_by_its_suffix_or_a_separator(arg, is_path):
    assert is_scenario_path(arg) is is_path


def test_a_registered_name_resolves_to_its_entry():
    assert resolve_scenario("mango-carry") == get_scenario("mango-carry")


def test_a_file_naming_its_chapter_loads_on_the_schema_defaults(tmp_path):
    path = write(tmp_path / "mine.yaml", "chapter: puma\npath: {depth: 0.003}\n")
    entry = resolve_scenario(str(path))
    assert entry.chapter_name == "puma" and entry.base is None
    scenario = entry.load()
    defaults = entry.schema()
    assert scenario.path.depth == 0.003
    assert scenario.path.knots == defaults.path.knots and scenario.gravity == defaults.gravity


def test_a_base_file_changes_only_the_fields_it_names(tmp_path):
    path = write(
        tmp_path / "deeper.yaml",
        "base: puma-sphere-force\n"
        "description: deeper\n"
        "path:\n  depth: 0.004\n  section_start: [0.15, 0.25]\n"
        "force_control: {desired_force: 15.0}\n",
    )
    entry = resolve_scenario(str(path))
    assert entry.chapter_name == "puma" and entry.base.name == "puma-sphere-force"
    base, mine = get_scenario("puma-sphere-force").load(), entry.load()
    assert mine.path.depth == 0.004 and mine.force_control.desired_force == 15.0
    assert mine.path.section_start == [0.15, 0.25]  # a list replaces the base's
    assert mine.description == "deeper" and entry.description == "deeper"
    # Everything the file does not name is the base's (mappings merge field by field).
    assert mine.path.knots == base.path.knots == 7
    assert mine.force_control.k_pf == base.force_control.k_pf
    assert mine.contact.operating_depth == base.contact.operating_depth
    mine.path.depth, mine.path.section_start = base.path.depth, base.path.section_start
    mine.force_control.desired_force, mine.description = 20.0, base.description
    assert scenario_to_dict(mine) == scenario_to_dict(base)


def test_a_base_file_may_repeat_its_base_chapter(tmp_path):
    path = write(tmp_path / "s.yaml", "base: snake-tunnel-lab\nchapter: snake\ngravity: 1.62\n")
    assert resolve_scenario(str(path)).load().gravity == 1.62


def test_set_applies_on_top_of_a_base_file(tmp_path):
    path = write(tmp_path / "m.yaml", "base: mango-carry\npath: {lift: 0.01, yaw: -30.0}\n")
    scenario = resolve_scenario(str(path)).load({"path.lift": 0.02, "drive.kind": "ideal"})
    assert scenario.path.lift == 0.02 and scenario.path.yaw == -30.0
    assert scenario.drive.kind == "ideal"
    assert scenario.path.travel == get_scenario("mango-carry").load().path.travel


def test_merge_fields_merges_mappings_and_replaces_the_rest():
    base = {
        "a": {"x": 1, "y": [1, 2]},
        "pose": {"translation": [0, 0, 1], "rotation": {"_tag": "!Rpy", "deg": [0, 0, 90]}},
        "n": 3,
    }
    over = {
        "a": {"y": [5]},
        "pose": {"rotation": {"_tag": "!AngleAxis", "angle_deg": 10, "axis": [0, 0, 1]}},
        "m": None,
    }
    assert merge_fields(base, over) == {
        "a": {"x": 1, "y": [5]},
        "pose": {
            "translation": [0, 0, 1],
            "rotation": {"_tag": "!AngleAxis", "angle_deg": 10, "axis": [0, 0, 1]},
        },
        "n": 3,
        "m": None,
    }
    assert base["a"] == {"x": 1, "y": [1, 2]}  # the base's data is left as it was


BAD_FILES = {
    "no chapter": (
        "path: {depth: 0.003}\n",
        "a file that names its chapter (chapter: puma | mango | snake) or the registered "
        "scenario it starts from (base: NAME); it has neither",
    ),
    "unknown chapter": ("chapter: hexapod\n", "chapter = 'hexapod': one of puma, mango, snake"),
    "unknown base": (
        "base: puma-nowhere\n",
        "base = 'puma-nowhere': unknown; valid names: " + ", ".join(sorted(scenarios())),
    ),
    "base that is a file": (
        "base: {other}\n",
        "a registered scenario, not a file; valid names: mango-carry, ",
    ),
    "chapter against base": (
        "base: puma-sphere-force\nchapter: snake\n",
        "chapter = 'snake': puma, the chapter of base puma-sphere-force",
    ),
    "unknown key": (
        "base: puma-sphere-force\npath: {colour: red}\n",
        "scenario key = 'path.colour': unknown; allowed: surface, knots, depth,",
    ),
    "unknown top key": (
        "base: mango-carry\nrobot: 2\n",
        "scenario key = 'robot': unknown; allowed: description, duration, settle_time,",
    ),
    "out of range": ("base: puma-sphere-force\npath: {depth: -0.001}\n", "path.depth = -0.001"),
    "wrong type": ("base: snake-tunnel-lab\narm: {links: many}\n", "arm.links = 'many'"),
    "malformed": ("base: [puma\n", "scenario file = 'bad.yaml': malformed YAML"),
    "not a mapping": ("- base\n", "must hold a YAML mapping of fields"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
@pytest.mark.parametrize("command", ["run", "diagram"])
def test_a_bad_scenario_file_is_one_line_and_exit_2(tmp_path, capsys, case, command):
    text, message = BAD_FILES[case]
    other = write(tmp_path / "other.yaml", "chapter: puma\n")
    path = write(tmp_path / "bad.yaml", text.replace("{other}", str(other)))
    tail = ["--duration", "0.01"] if command == "run" else ["--out", tmp_path / "d.dot"]
    code, out, err = run_cli(capsys, command, path, *tail)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("workbench: error: ")
    assert message in err, err


def test_a_missing_scenario_file_is_one_line_and_exit_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "run", tmp_path / "nowhere.yaml")
    assert code == 2 and err.count("\n") == 1
    assert f"scenario file = '{tmp_path / 'nowhere.yaml'}': not found" in err


def test_a_folder_in_place_of_a_scenario_file(tmp_path, capsys):
    (tmp_path / "folder.yaml").mkdir()
    code, _, err = run_cli(capsys, "run", tmp_path / "folder.yaml")
    assert code == 2 and "cannot be read (Is a directory)" in err


def test_a_set_key_unknown_to_a_base_file_names_the_valid_ones(tmp_path, capsys):
    path = write(tmp_path / "m.yaml", "base: mango-carry\n")
    code, _, err = run_cli(capsys, "run", path, "--set", "path.height=1")
    assert code == 2 and "'height' is not a field of path; allowed: start, travel," in err


def test_bases_do_not_chain(tmp_path, monkeypatch):
    import workbench.diagrams

    registry = tmp_path / "registry"
    registry.mkdir()
    write(registry / "first.yaml", "chapter: snake\n")
    write(registry / "second.yaml", "base: first\n")
    monkeypatch.setattr(workbench.diagrams, "SCENARIO_DIR", registry)
    path = write(tmp_path / "third.yaml", "base: second\n")
    with pytest.raises(Exception, match=r"base = 'second': a scenario without a base \(bases do"):
        resolve_scenario(str(path))


def test_diagram_of_a_base_file_with_set(tmp_path, capsys):
    path = write(tmp_path / "kv.yaml", "base: puma-sphere-position\n")
    out = tmp_path / "kv.dot"
    code, _, _ = run_cli(
        capsys, "diagram", path, "--out", out, "--depth", "2", "--set", "contact.model=kelvin_voigt"
    )
    assert code == 0 and "tool_contact_force" in out.read_text()


# Part 2: runs that record themselves.


def test_every_registered_scenario_round_trips_through_its_written_form(tmp_path):
    rotation = {
        "robot_base.rotation": {"_tag": "!AngleAxis", "angle_deg": 1 / 3, "axis": [0, 0, 1]}
    }
    for name, entry in scenarios().items():
        scenario = entry.load(rotation if entry.chapter_name == "puma" else {})
        data = scenario_data(scenario, entry.chapter)
        assert (
            list(data)[:2] == ["chapter", "description"] and data["chapter"] == entry.chapter_name
        )
        assert data["duration"] == scenario.sim_duration  # never null: the run's length
        path = write(tmp_path / f"{name}.yaml", dump_scenario(data))
        again = resolve_scenario(str(path)).load()
        assert scenario_to_dict(again) == {
            **scenario_to_dict(scenario),
            "duration": data["duration"],
        }
        assert load_scenario(entry.schema, path).sim_duration == scenario.sim_duration


PUMA_METRICS = ["normal_force_N", "max_tracking_error_rad", "max_force_error_rel"]
CHAPTER_RUNS = {
    # Kelvin-Voigt tissue builds in a quarter of the time of the hydroelastic mesh (below, slow).
    "puma": ("puma-sphere-force", {"contact.model": "kelvin_voigt", "duration": 0.05}),
    "mango": ("mango-carry", {"duration": 0.2}),
    "snake": ("snake-tunnel-lab", {"duration": 0.2}),
}
METRICS = {
    "puma": [*PUMA_METRICS, "rms_force_error_rel", "peak_torque_Nm"],
    "mango": ["box_tracking", "grasp_force_peaks_N"],
    "snake": ["min_clearance_m", "peak_torques", "max_contact_force_N"],
}


@pytest.mark.parametrize(
    "chapter, name, overrides",
    [
        *[pytest.param(c, *CHAPTER_RUNS[c], id=c) for c in CHAPTER_RUNS],
        pytest.param(
            "puma", "puma-sphere-force", {"duration": 0.05}, marks=pytest.mark.slow, id="puma-hydro"
        ),
    ],
)
def test_a_run_folder_reruns_byte_for_byte(tmp_path, capsys, chapter, name, overrides):
    first, second = tmp_path / "first", tmp_path / "second"
    sets = [a for key, value in overrides.items() for a in ("--set", f"{key}={value}")]
    code, out, err = run_cli(capsys, "run", name, *sets, "--out", first)
    assert code == 0, err
    assert f"run folder: {first}" in out
    assert sorted(p.name for p in first.iterdir()) == sorted(RUN_FILES)
    text = (first / "scenario.yaml").read_text()
    duration = overrides["duration"]
    assert f"\nchapter: {chapter}\n" in text and f"\nduration: {duration}\n" in text
    assert "\nplant:\n" in text and "\nsimulator:\n" in text

    code, _, err = run_cli(capsys, "run", first / "scenario.yaml", "--out", second)
    assert code == 0, err
    assert (second / "timeseries.csv").read_bytes() == (first / "timeseries.csv").read_bytes()
    assert (second / "scenario.yaml").read_text().split("\n", 3)[3] == text.split("\n", 3)[3]

    summary = json.loads((first / "summary.json").read_text())
    assert summary["kind"] == "run" and summary["scenario"] == name
    assert summary["chapter"] == chapter and summary["overrides"] == overrides
    assert duration - 0.02 < summary["duration_s"] <= duration + 1e-12
    assert summary["wall_time_s"] > 0 and summary["real_time_factor"] > 0
    assert set(METRICS[chapter]) <= set(summary["metrics"])
    assert summary["provenance"]["drake"]
    rerun = json.loads((second / "summary.json").read_text())
    assert rerun["scenario"] == str(first / "scenario.yaml") and rerun["overrides"] == {}
    assert rerun["metrics"] == summary["metrics"]


def test_snake_metrics_hold_the_least_clearance_and_peak_torques(tmp_path, capsys):
    code, _, err = run_cli(
        capsys, "run", "snake-tunnel-lab", "--duration", "0.1", "--out", tmp_path
    )
    assert code == 0, err
    metrics = json.loads((tmp_path / "summary.json").read_text())["metrics"]
    assert np.isfinite(metrics["min_clearance_m"]) and 0 <= metrics["min_clearance_time_s"] <= 0.1
    assert metrics["peak_torques"]


def test_duration_and_set_on_a_base_file_are_written_into_the_run_folder(tmp_path, capsys):
    path = write(tmp_path / "lifted.yaml", "base: mango-carry\npath: {lift: 0.01}\n")
    out = tmp_path / "run"
    code, _, err = run_cli(
        capsys, "run", path, "--duration", "0.1", "--set", "drive.kind=ideal", "--out", out
    )
    assert code == 0, err
    again = resolve_scenario(str(out / "scenario.yaml")).load()
    assert again.duration == 0.1 and again.path.lift == 0.01 and again.drive.kind == "ideal"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == str(path) and summary["chapter"] == "mango"
    assert summary["overrides"] == {"drive.kind": "ideal", "duration": 0.1}


# Writing a run folder whole or not at all (with a stand-in run: no simulation needed).


@dataclasses.dataclass
class _Scenario:
    description: str = "stand-in"
    duration: float | None = None
    gain: float = 2.0

    @property
    def sim_duration(self) -> float:
        return 1.5


class _Run:
    t = np.array([0.0, 0.5, 1.0, 1.5])
    wall_time = 0.25

    def columns(self):
        return {"t": self.t, "x": 2 * self.t}


@dataclasses.dataclass(frozen=True)
class _Chapter:
    name: str = "puma"

    def metrics(self, run, scenario):
        return {"x_max": float(np.max(run.columns()["x"]))}


def _write(folder):
    return write_run_folder(folder, "stand-in", _Scenario(), _Run(), _Chapter(), {"gain": 2.0})


def test_write_run_folder_writes_the_three_files(tmp_path):
    folder = _write(tmp_path / "a" / "run")
    assert sorted(p.name for p in folder.iterdir()) == sorted(RUN_FILES)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["metrics"] == {"x_max": 3.0} and summary["real_time_factor"] == 6.0
    assert summary["duration_s"] == 1.5 and summary["overrides"] == {"gain": 2.0}
    assert "duration: 1.5\n" in (folder / "scenario.yaml").read_text()
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["run"]  # no temporary sibling


def test_an_earlier_run_folder_is_replaced_whole(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    write(folder / "summary.json", "{}")
    inode = folder.stat().st_ino
    _write(folder)
    assert sorted(p.name for p in folder.iterdir()) == sorted(RUN_FILES)
    assert folder.stat().st_ino != inode  # a new folder renamed into place
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_a_folder_holding_other_files_keeps_them(tmp_path):
    write(tmp_path / "notes.txt", "mine")
    write(tmp_path / "summary.json", "{}")
    _write(tmp_path)
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*RUN_FILES, "notes.txt"])
    assert json.loads((tmp_path / "summary.json").read_text())["kind"] == "run"


@pytest.mark.parametrize("holds_other_files", [False, True])
def test_an_interrupted_write_leaves_the_earlier_folder(tmp_path, monkeypatch, holds_other_files):
    import workbench.runs

    folder = tmp_path / "run"
    _write(folder)
    if holds_other_files:
        write(folder / "notes.txt", "mine")
    before = {p.name: p.read_bytes() for p in folder.iterdir()}

    def interrupted(path, data):
        raise KeyboardInterrupt

    monkeypatch.setattr(workbench.runs, "write_json", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_run_folder(folder, "other", _Scenario(gain=3.0), _Run(), _Chapter(), {})
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
