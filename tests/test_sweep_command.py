"""`workbench sweep`: the axes it declares (grid, zip, samples), the bad input it refuses before
any work (one line, exit 2, no folder), and one tiny real sweep with its outputs and plots."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from types import SimpleNamespace

import matplotlib.pyplot as plt
import pytest
from plot_checks import checked_figures

from workbench.cli import main
from workbench.sweep_command import (
    MAX_CASES,
    check_out,
    flatten_metrics,
    plan_sweep,
    split_values,
)
from workbench.sweep_plots import HEADLINES, headlines, plot_sweep


def params(plan) -> list[dict]:
    return [c.params for c in plan.space.cases()]


# --- the axes ------------------------------------------------------------------------------


def test_grid_is_the_product_in_declared_order_typed_by_the_fields():
    plan = plan_sweep("mango-carry", grid=["path.duration=3e0,4,5", "drive.kind=pneumatic,ideal"])
    assert len(plan.space) == 6
    assert plan.keys == ("path.duration", "drive.kind")
    assert params(plan) == [
        {"path.duration": d, "drive.kind": k}
        for d in (3.0, 4.0, 5.0)
        for k in ("pneumatic", "ideal")
    ]
    assert all(type(p["path.duration"]) is float for p in params(plan))  # 3e0, 4: numbers
    plan.check_cases()
    bools = plan_sweep("puma-sphere-force", grid=["force_control.enabled=true,false"])
    assert [p["force_control.enabled"] for p in params(bools)] == [True, False]


def test_list_values_are_split_at_the_commas_outside_brackets_and_quotes():
    assert split_values("1, [2, 3],'a,b', {k: [1, 2]}", "--grid", "x") == [
        "1",
        "[2, 3]",
        "'a,b'",
        "{k: [1, 2]}",
    ]
    plan = plan_sweep("mango-carry", grid=["path.start=[-0.5,0.1],[-0.4, 0.2]"])
    assert [p["path.start"] for p in params(plan)] == [[-0.5, 0.1], [-0.4, 0.2]]
    plan.check_cases()


def test_zip_pairs_its_lists_as_one_axis_of_the_product():
    plan = plan_sweep(
        "mango-carry",
        grid=["drive.kind=pneumatic,ideal"],
        zip=["plant.time_step=0.002,0.004", "log_period=0.004,0.008"],
    )
    assert len(plan.space) == 4
    pairs = [(p["plant.time_step"], p["log_period"]) for p in params(plan)]
    assert pairs == [(0.002, 0.004), (0.004, 0.008)] * 2
    assert [p["drive.kind"] for p in params(plan)] == ["pneumatic"] * 2 + ["ideal"] * 2
    plan.check_cases()  # each time step with a log period that is a whole multiple of it


def test_samples_are_reproducible_with_a_seed_and_within_their_bounds():
    spec = [
        "path.duration=uniform:2:8",
        "plant.time_step=loguniform:0.001:0.004",
        "drive.kind=choice:pneumatic,ideal",
        "drive.substeps=randint:1:3",
    ]
    a = plan_sweep("mango-carry", sample=spec, samples=40, seed=7)
    b = plan_sweep("mango-carry", sample=spec, samples=40, seed=7)
    c = plan_sweep("mango-carry", sample=spec, samples=40, seed=8)
    assert len(a.space) == 40 and params(a) == params(b) and params(a) != params(c)
    for p in params(a):
        assert 2.0 <= p["path.duration"] < 8.0
        assert 0.001 <= p["plant.time_step"] < 0.004
        assert p["drive.kind"] in ("pneumatic", "ideal")
        assert p["drive.substeps"] in (1, 2, 3)
    assert {p["drive.kind"] for p in params(a)} == {"pneumatic", "ideal"}
    assert {p["drive.substeps"] for p in params(a)} == {1, 2, 3}
    assert a.axes()["seed"] == 7 and a.axes()["samples"] == 40
    assert plan_sweep("mango-carry", sample=spec[:1], samples=3).seed == 0  # the default


def test_metrics_are_flattened_to_dotted_names_and_indexed_list_items():
    import numpy as np

    nested = {"a": {"b": [1, 2.5]}, "c": np.float64(3.0), "d": None, "e": {"f": {"g": "x"}}}
    flat = flatten_metrics(nested)
    assert flat == {"a.b[0]": 1, "a.b[1]": 2.5, "c": 3.0, "d": None, "e.f.g": "x"}
    assert type(flat["c"]) is float


# --- bad input: one line, exit 2, before any work and before any folder --------------------

SCENARIO = "mango-carry"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--grid", "path.colour=1,2"], "key = 'path.colour': 'colour' is not a field of path"),
        (["--grid", "path.duration=3,-1"], "case_0001 (path.duration=-1): path.duration = -1.0"),
        (["--grid", "drive.kind=ideal,hydraulic"], "drive.kind = 'hydraulic': one of"),
        (["--grid", "path.duration=3,,4"], "no empty value"),
        (["--grid", "path.start=[0,1"], "brackets and quotes closed"),
        (["--grid", "path.duration=3,3"], "distinct values"),
        (["--grid", "path.duration"], "KEY=V1,V2,… with KEY a dotted scenario field"),
        (["--grid", "scenario=a,b"], "a key other than"),
        (["--grid", "id=1,2"], "parameter name = 'id'"),
        (
            ["--sample", "path.duration=uniform:5:3", "--samples", "3"],
            "uniform:A:B with numbers A ≤ B",
        ),
        (
            ["--sample", "path.duration=uniform:a:3", "--samples", "3"],
            "uniform:A:B with numbers A ≤ B",
        ),
        (
            ["--sample", "path.duration=loguniform:0:3", "--samples", "3"],
            "loguniform:A:B with 0 < A ≤ B",
        ),
        (["--sample", "path.duration=gauss:0:1", "--samples", "3"], "DIST one of uniform:A:B"),
        (["--sample", "drive.substeps=randint:1:2.5", "--samples", "3"], "integers A ≤ B"),
        (["--sample", "path.duration=uniform:2:3"], "needs --samples N"),
        (["--samples", "3"], "--samples = 3: only with --sample"),
        (["--grid", "path.duration=3,4", "--seed", "1"], "--seed = 1: only with --sample"),
        (
            ["--sample", "path.duration=uniform:2:3", "--samples", str(MAX_CASES + 1)],
            f"a number of cases in [1, {MAX_CASES}]",
        ),
        (
            ["--sample", "drive.substeps=uniform:1:3", "--samples", "2"],
            "expected an integer",  # a number drawn for an integer field: its case says so
        ),
        (
            ["--zip", "path.duration=3,4", "--zip", "path.lift=0,0.01,0.02"],
            "path.duration (2 values), path.lift (3 values)",
        ),
        (["--grid", "path.duration=3,4", "--set", "path.duration=2"], "given by --set already"),
        (["--grid", "path.lift=0,0.01", "--zip", "path.lift=0,0.02"], "given by --grid already"),
        (["--grid", "duration=1,2", "--duration", "1"], "given by --duration already"),
        (
            ["--duration", "1", "--set", "duration=2", "--grid", "path.lift=0,0.01"],
            "one of the two",
        ),
        (["--duration", "-1", "--grid", "path.lift=0,0.01"], "--duration = -1.0"),
        ([], "at least one --grid, --zip or --sample"),
        (
            ["--grid", "path.lift=" + ",".join(f"{k / 1000}" for k in range(20))]
            + ["--grid", "settle_time=" + ",".join(f"0.{k}" for k in range(1, 10))]
            + ["--grid", "path.duration=" + ",".join(str(k) for k in range(2, 60))],
            f"at most {MAX_CASES:,} cases",
        ),
        (
            ["--grid", "plant.time_step=0.001,0.003"],
            "case_0001 (plant.time_step=0.003): log_period = 0.008",
        ),
        (["--grid", "path.lift=0,0.01", "--workers", "0"], "--workers = 0"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_folder(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)  # the default --out would be reports/sweeps/... here
    out = tmp_path / "deep" / "sweep"
    code = main(["sweep", SCENARIO, *argv, "--out", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 2, (stdout, err)
    assert err.count("\n") == 1 and err.startswith("workbench: error: "), err
    assert message in err, err
    assert stdout == ""
    assert list(tmp_path.iterdir()) == [], "a folder was made"
    # The same without --out: the default folder is not made either.
    assert main(["sweep", SCENARIO, *argv]) == 2
    assert list(tmp_path.iterdir()) == []


def test_out_must_be_new_empty_or_a_sweeps_own_folder(capsys, tmp_path):
    keep = tmp_path / "mine"
    keep.mkdir()
    (keep / "notes.txt").write_text("precious")
    code = main(["sweep", SCENARIO, "--grid", "path.lift=0,0.01", "--out", str(keep)])
    assert code == 2 and "holds other files" in capsys.readouterr().err
    assert (keep / "notes.txt").read_text() == "precious"
    a_file = tmp_path / "file"
    a_file.write_text("x")
    assert main(["sweep", SCENARIO, "--grid", "path.lift=0,0.01", "--out", str(a_file)]) == 2
    assert "a folder (this is a file)" in capsys.readouterr().err
    check_out(tmp_path / "new")  # a new folder, an empty one, a sweep's: allowed
    (tmp_path / "empty").mkdir()
    check_out(tmp_path / "empty")
    sweep = tmp_path / "old"
    sweep.mkdir()
    (sweep / "summary.json").write_text(json.dumps({"kind": "sweep"}))
    check_out(sweep)


def test_sweep_has_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--help"])
    assert e.value.code == 0 and "--grid KEY=V1,V2,…" in capsys.readouterr().out


# --- plots on synthetic cases of each chapter ----------------------------------------------


def _metrics(chapter: str, k: float) -> dict:
    """A run's standard metrics of the shape the chapter gives them, flattened."""
    if chapter == "puma":
        nested = {
            "window_s": [0.0, 1.0],
            "normal_force_N": {
                "mean": 5 + k,
                "std": 0.1 * k,
                "min": 4.0,
                "max": 6 + k,
                "cv": 0.01 * k,
                "samples": 100,
            },
            "max_tracking_error_rad": [1e-4 * k] * 6,
            "peak_torque_Nm": [40.0 + k] * 6,
            "max_force_error_rel": 0.05 * k,
            "rms_force_error_rel": 0.02 * k,
        }
    elif chapter == "mango":
        nested = {
            "box_tracking": {
                "max_position_error_m": 1e-3 * k,
                "rms_position_error_m": 5e-4 * k,
                "max_height_error_m": 1e-5,
                "max_yaw_error_rad": 0.01 * k,
                "final_position_error_m": 5e-4,
                "final_yaw_error_rad": 0.001,
            },
            "grasp_force_peaks_N": {
                f"mango{i}_{a}": {"value": -k * i, "time": 0.1} for i in (1, 2) for a in "xy"
            },
        }
    else:
        joints = ["carriage_x", "carriage_y", "psi1", "phi1", "phi2"]
        nested = {
            "min_clearance_m": 0.01 * k,
            "min_clearance_time_s": 1.0 + k,
            "max_contact_force_N": 0.0,
            "peak_torques": {
                j: (
                    {"N": 10.0 * k, "time_s": 1.0}
                    if j.startswith("carriage")
                    else {"N_m": 2.0 * k, "kgf_m": 0.2 * k, "kgf_cm": 20 * k, "time_s": 1.0}
                )
                for j in joints
            },
            "max_tracking_error": [1e-3 * k] * len(joints),
        }
    return flatten_metrics(nested)


def _result(chapter: str, grid: dict[str, list], failed: int | None = None):
    import itertools

    keys = list(grid)
    records = []
    for i, combo in enumerate(itertools.product(*grid.values())):
        ok = i != failed
        records.append(
            SimpleNamespace(
                params=dict(zip(keys, combo)),
                metrics=_metrics(chapter, 1.0 + i) if ok else {},
                ok=ok,
            )
        )
    return SimpleNamespace(records=records)


@pytest.mark.parametrize("chapter", sorted(HEADLINES))
def test_plots_of_every_chapter_pass_the_checks(chapter, tmp_path, monkeypatch):
    grid = {"path.duration": [2.0, 3.0, 5.0], "contact.model": ["hydroelastic", "kelvin_voigt"]}
    result = _result(chapter, grid, failed=4)
    units = {"path.duration": "s", "contact.model": None}
    with checked_figures(monkeypatch) as saved:
        names = plot_sweep(
            tmp_path, result, list(grid), chapter=chapter, title="t", units=units, grid=list(grid)
        )
    metrics = headlines(chapter, result.records)
    assert [h.id for h in metrics] == [h.id for h in HEADLINES[chapter]]  # every one has data
    assert names == ["metrics_vs_path.duration.png", "metrics_vs_contact.model.png"] + [
        f"heatmap_{h.id}.png" for h in metrics
    ]
    assert [Path(p).name for p, _ in saved] == names
    assert not [(Path(p).name, problems) for p, problems in saved if problems]
    assert not plt.get_fignums(), "a figure left open"


def test_plots_of_many_cases_and_samples_pass_the_checks(tmp_path, monkeypatch):
    grid = {"a": [1.0, 2.0, 3.0], "b": [0.1, 1.0, 10.0], "c": [1, 2, 3]}  # 9 other values
    result = _result("mango", grid)
    with checked_figures(monkeypatch) as saved:
        names = plot_sweep(
            tmp_path,
            result,
            list(grid),
            chapter="mango",
            title="t",
            units={"a": "s", "b": "", "c": None},
            log_keys={"b"},
            sampled={"c"},
        )
    assert names == ["metrics_vs_a.png", "metrics_vs_b.png", "metrics_vs_c.png"]
    assert not [(Path(p).name, problems) for p, problems in saved if problems]
    other = _result("a chapter without headlines", {"a": [1.0, 2.0]})
    other.records[0].metrics = {f"m{k}": float(k) for k in range(12)}
    other.records[1].metrics = dict(other.records[0].metrics)
    with checked_figures(monkeypatch) as saved:
        plot_sweep(tmp_path, other, ["a"], chapter="other", title="t", units={"a": "m"})
    assert not [problems for _, problems in saved if problems]


# --- a tiny real sweep ---------------------------------------------------------------------


@pytest.mark.slow
def test_a_tiny_sweep_writes_cases_series_summary_and_checked_plots(capsys, tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    argv = [
        "sweep",
        SCENARIO,
        "--grid",
        "path.duration=3,4",
        "--grid",
        "path.lift=0,0.01",
        "--set",
        "duration=0.3",
        "--workers",
        "1",
        "--out",
        str(out),
    ]
    with checked_figures(monkeypatch) as saved:
        code = main(argv)
    stdout, err = capsys.readouterr()
    assert code == 0, err
    assert stdout.splitlines()[0] == "sweep: mango-carry, 4 cases: grid path.duration × path.lift"
    assert stdout.splitlines()[-1] == f"sweep: wrote {out} (4 cases: 4 ok)"

    with open(out / "cases.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["path.duration"], r["path.lift"]) for r in rows] == [
        ("3.0", "0.0"),
        ("3.0", "0.01"),
        ("4.0", "0.0"),
        ("4.0", "0.01"),
    ]
    assert {r["status"] for r in rows} == {"ok"}
    assert {r["scenario"] for r in rows} == {SCENARIO}
    assert json.loads(rows[0]["overrides"]) == {"duration": 0.3}
    assert float(rows[0]["box_tracking.max_position_error_m"]) > 0
    assert "grasp_force_peaks_N.mango1_x.value" in rows[0]
    for r in rows:
        series = (out / "series" / f"{r['id']}.csv").read_text().splitlines()
        assert series[0].split(",")[:2] == ["t", "box_x"]
        assert abs(float(series[-1].split(",")[0]) - 0.3) < 0.02

    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "sweep" and summary["complete"] is True
    assert summary["scenario"] == SCENARIO and summary["chapter"] == "mango"
    assert summary["axes"] == {"grid": {"path.duration": [3.0, 4.0], "path.lift": [0.0, 0.01]}}
    assert summary["cases"] == 4 and summary["status"]["ok"] == 4
    assert summary["parameters"] == {"overrides": {"duration": 0.3}, "duration": None}
    m = summary["metrics"]["box_tracking.max_position_error_m"]
    assert m["min"] <= m["median"] <= m["max"]
    assert "git_commit" in summary["provenance"]

    assert summary["plots"] == [Path(p).name for p, _ in saved]
    assert "metrics_vs_path.duration.png" in summary["plots"]
    assert "heatmap_max_position_error.png" in summary["plots"]  # two grid keys: heatmaps
    assert all((out / name).stat().st_size > 10_000 for name in summary["plots"])
    assert not [(Path(p).name, problems) for p, problems in saved if problems]

    # Again: every case from the case cache; with --fresh, none.
    assert main(argv) == 0
    assert capsys.readouterr().out.splitlines()[-1].endswith("(4 of 4 cases from the cache)")
    assert main([*argv, "--fresh"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"sweep: wrote {out} (4 cases: 4 ok)"


def test_a_sweep_whose_case_fails_keeps_the_others_and_exits_1(capsys, tmp_path):
    """The planner refuses a path out of reach in the worker (the checks only load each case)."""
    out = tmp_path / "sweep"
    code = main(
        ["sweep", SCENARIO, "--grid", "path.travel=[0.37,0.37],[3,3]", "--set", "duration=0.2"]
        + ["--workers", "1", "--out", str(out)]
    )
    err = capsys.readouterr().err
    assert code == 1 and "1 ok, 1 error; failed: case_0001 (error)" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "sweep" and summary["complete"] is False
    assert summary["status"] == {"ok": 1, "error": 1, "diverged": 0}
    assert (out / "series" / "case_0000.csv").is_file() and (out / "errors.txt").is_file()
    assert summary["plots"] == ["metrics_vs_path.travel.png"]
