"""`workbench compare RUN_A RUN_B [--out DIR]`: the metrics table and its differences, the
overlay plots, sweep cases, and bad input (one line, exit code 2).

The run and sweep folders here are written file by file in the format `workbench run --out`
and `workbench sweep` write, so these tests read only files; the one slow test makes two
real run folders.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from plot_checks import checked_figures

from workbench import plotting
from workbench.cli import main
from workbench.compare import figure_groups, flatten

METRICS_A = {
    "box_tracking": {"max_position_error_m": 0.5, "max_yaw_error_rad": 2.0},
    "peaks": [1.0, -4.0],
    "zero": 0.0,
    "only_a": 3,
    "drive": "pneumatic",
    "flag": True,
}
METRICS_B = {
    "box_tracking": {"max_position_error_m": 0.75, "max_yaw_error_rad": 1.0},
    "peaks": [1.5, -2.0],
    "zero": 2.5,
    "drive": "ideal",
    "flag": False,
    "only_b": 7,
}
#: metric: (A, B, B − A, relative) as metrics.csv holds them; exact in binary floating point.
EXPECTED = {
    "box_tracking.max_position_error_m": ("0.5", "0.75", "0.25", "0.5"),
    "box_tracking.max_yaw_error_rad": ("2.0", "1.0", "-1.0", "-0.5"),
    "peaks[0]": ("1.0", "1.5", "0.5", "0.5"),
    "peaks[1]": ("-4.0", "-2.0", "2.0", "0.5"),  # relative to |A|
    "zero": ("0.0", "2.5", "2.5", ""),  # A = 0: no relative difference
    "only_a": ("3", "", "", ""),
    "drive": ("pneumatic", "ideal", "", ""),
    "flag": ("true", "false", "", ""),
    "only_b": ("", "7", "", ""),
}


def _series(t, offset=0.0, extra=()) -> dict:
    columns = {
        "t": t,
        "box_x": 0.1 * t + offset,
        "box_x_planned": 0.1 * t,
        "box_yaw": 0.2 * t,
        "fx_1": np.sin(t) + offset,
        "fx_2": np.cos(t),
        "q1_1": 0.05 + 0.01 * t,
        "mystery": t**2,  # a column no rule knows: unit "[?]"
    }
    for name in extra:
        columns[name] = 1e5 + 0 * t
    return columns


def write_series(path: Path, columns: dict, fmt=lambda v: repr(float(v))) -> None:
    """As a sweep writes series/<case>.csv (round-trip floats), or with `fmt` another way."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(list(columns))
        for row in np.column_stack(list(columns.values())):
            writer.writerow([fmt(v) for v in row])


def make_run(root: Path, name: str, metrics: dict, *, chapter="mango", series=None) -> Path:
    folder = root / name
    folder.mkdir(parents=True)
    summary = {
        "kind": "run",
        "scenario": f"{chapter}-test",
        "chapter": chapter,
        "duration_s": 1.0,
        "wall_time_s": 0.5,
        "real_time_factor": 2.0,
        "metrics": metrics,
        "overrides": {"duration": 1.0},
        "provenance": {},
    }
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "scenario.yaml").write_text(f"chapter: {chapter}\nduration: 1.0\n")
    series = series if series is not None else _series(np.linspace(0.0, 1.0, 11))
    # 9 significant digits, as `workbench run --out` writes them.
    write_series(folder / "timeseries.csv", series, fmt=lambda v: f"{v:.9g}")
    return folder


FIXED = json.dumps({"drive.kind": "pneumatic", "log_period": 0.01})


def make_sweep(root: Path, name: str = "sweep") -> Path:
    """Three cases over `duration`: case_0001 is METRICS_B flattened (its list a JSON cell),
    case_0002 failed; every case has the study's fixed overrides as a JSON object cell."""
    folder = root / name
    (folder / "series").mkdir(parents=True)
    summary = {"kind": "sweep", "chapter": "mango", "grid": {"duration": [1.0, 2.0, 3.0]}}
    (folder / "summary.json").write_text(json.dumps(summary))
    header = ["index", "id", "duration", "overrides", "box_tracking.max_position_error_m"]
    header += ["box_tracking.max_yaw_error_rad", "peaks", "zero", "drive", "flag", "only_b"]
    header += ["status", "error", "wall_time_s", "cached"]
    rows = [
        [
            0,
            "case_0000",
            "1.0",
            FIXED,
            "0.5",
            "2.0",
            "[1.0, -4.0]",
            "0.0",
            "pneumatic",
            "true",
            "7",
        ],
        [1, "case_0001", "2.0", FIXED, "0.75", "1.0", "[1.5, -2.0]", "2.5", "ideal", "false", "7"],
        [2, "case_0002", "3.0", FIXED, "", "", "", "", "", "", ""],
    ]
    status = [["ok", "", "1.5", "false"], ["ok", "", "1.5", "true"]]
    status += [["error", "RuntimeError: boom", "0.1", "false"]]
    with open(folder / "cases.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(row + tail for row, tail in zip(rows, status))
    for k in range(2):
        t = np.linspace(0.0, 1.0 + k, 21)
        write_series(folder / "series" / f"case_000{k}.csv", _series(t, offset=0.01 * k))
    return folder


def run_compare(capsys, *argv):
    code = main(["compare", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def read_metrics(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["metric", "A", "B", "B-A", "relative"]
    return {row[0]: tuple(row[1:]) for row in rows[1:]}


def _table(out: str) -> list[str]:
    lines = out.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("metric"))
    end = next(k for k, line in enumerate(lines) if line.startswith("series:"))
    return lines[start:end]


# --- the table ---------------------------------------------------------------------------------


def test_flatten_gives_dotted_names_and_indexed_list_items():
    nested = {"a": {"b": [1, {"c": 2.5}], "d": None}, "e": "x"}
    assert flatten(nested) == {"a.b[0]": 1, "a.b[1].c": 2.5, "a.d": None, "e": "x"}


def test_table_and_csv_hold_both_sides_and_exact_differences(tmp_path, capsys):
    a = make_run(tmp_path, "A", METRICS_A)
    b = make_run(tmp_path, "B", METRICS_B)
    code, out, err = run_compare(capsys, a, b, "--out", tmp_path / "cmp")
    assert (code, err) == (0, "")
    assert read_metrics(tmp_path / "cmp" / "metrics.csv") == EXPECTED
    lines = _table(out)
    assert lines[0].split() == ["metric", "A", "B", "B", "−", "A", "relative"]
    assert len({len(line) for line in lines}) == 1, "columns not aligned"
    row = next(line for line in lines if line.startswith("peaks[1]"))
    assert row.split() == ["peaks[1]", "-4", "-2", "2", "+0.5"]
    assert next(line for line in lines if line.startswith("zero")).split() == [
        "zero",
        "0",
        "2.5",
        "2.5",
    ]


def test_without_out_only_the_table_is_printed(tmp_path, capsys, monkeypatch):
    a = make_run(tmp_path, "A", METRICS_A)
    b = make_run(tmp_path, "B", METRICS_B)
    monkeypatch.chdir(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    code, out, _ = run_compare(capsys, a, b)
    assert code == 0 and "box_tracking.max_yaw_error_rad" in out and "wrote" not in out
    assert sorted(tmp_path.rglob("*")) == before


def test_the_same_run_twice_differs_by_nothing(tmp_path, capsys):
    a = make_run(tmp_path, "A", METRICS_A)
    code, _, _ = run_compare(capsys, a, a, "--out", tmp_path / "cmp")
    assert code == 0
    table = read_metrics(tmp_path / "cmp" / "metrics.csv")
    assert {row[2] for row in table.values() if row[2]} == {"0", "0.0"}
    assert table["peaks[1]"][3] == "0.0"  # 0 / |−4|


# --- the plots ---------------------------------------------------------------------------------


def test_overlays_of_the_shared_columns_pass_the_plot_checks(tmp_path, capsys, monkeypatch):
    a = make_run(
        tmp_path, "A", METRICS_A, series=_series(np.linspace(0, 1, 11), extra=["p_cap1_1"])
    )
    # B on another time grid, longer: each side is drawn on its own.
    b = make_run(tmp_path, "B", METRICS_B, series=_series(np.linspace(0, 1.5, 31), offset=0.02))
    with checked_figures(monkeypatch) as saved:
        code, out, _ = run_compare(capsys, a, b, "--out", tmp_path / "cmp")
    assert code == 0
    assert {Path(path).name for path, _ in saved} == {
        "box_pose.png",
        "robot_1_grasp_forces.png",
        "robot_2_grasp_forces.png",
        "robot_1_strokes.png",
        "mystery.png",
    }
    assert not [(Path(path).name, p) for path, p in saved if p]
    assert all(Path(path).stat().st_size > 10_000 for path, _ in saved)
    assert not plt.get_fignums(), "a figure left open"
    assert "series: 7 shared column(s); only in A: p_cap1_1 (1)" in out
    assert "time grids differ (A: 11 samples to 1 s, B: 31 to 1.5 s)" in out


def test_overlay_labels_units_and_styles(tmp_path, capsys, monkeypatch):
    a = make_run(tmp_path, "A", METRICS_A)
    b = make_run(tmp_path, "B", METRICS_B)
    seen = {}  # suptitle: (y labels, (label, colour, line style) of the first panel's lines)
    original = plotting.save_figure

    def save_figure(fig, path, **kwargs):
        lines = fig.axes[0].get_lines()
        seen[fig.get_suptitle()] = (
            [ax.get_ylabel() for ax in fig.axes],
            [(line.get_label(), line.get_color(), line.get_linestyle()) for line in lines],
        )
        return original(fig, path, **kwargs)

    monkeypatch.setattr(plotting, "save_figure", save_figure)
    assert run_compare(capsys, a, b, "--out", tmp_path / "cmp")[0] == 0
    box = seen["mango: box pose, A: A vs B: B"]
    assert box[0] == ["box_x [m]", "box_x_planned [m]", "box_yaw [rad]"]
    (label_a, colour_a, style_a), (label_b, colour_b, style_b) = box[1]
    assert (label_a, label_b) == ("A: A", "B: B")
    assert colour_a != colour_b and style_a != style_b
    assert seen["mango: mystery, A: A vs B: B"][0] == ["mystery [?]"]


def test_a_large_group_is_split_into_near_equal_figures():
    columns = [f"q_phi{k}" for k in range(13)] + ["q_carriage_x"]
    figures = figure_groups("snake", columns)
    assert [(stem, len(panels)) for stem, _, panels in figures] == [
        ("joint_positions_1", 5),
        ("joint_positions_2", 5),
        ("joint_positions_3", 4),
    ]
    assert figures[0][2][0] == ("q_phi0", "rad") and figures[-1][2][-1] == ("q_carriage_x", "m")


# --- sweep cases ---------------------------------------------------------------------------------


def test_a_sweep_case_against_a_run(tmp_path, capsys):
    sweep = make_sweep(tmp_path)
    b = make_run(tmp_path, "B", METRICS_B, series=_series(np.linspace(0, 2, 21), offset=0.01))
    code, out, _ = run_compare(capsys, f"{sweep}:case_0001", b, "--out", tmp_path / "cmp")
    assert code == 0
    assert "A: sweep:case_0001 (mango, case duration=2.0)" in out
    table = read_metrics(tmp_path / "cmp" / "metrics.csv")
    # The swept parameter and the case's bookkeeping are not metrics; the rest match B's.
    assert set(table) == {m for m in EXPECTED if m != "only_a"}
    assert {row[2] for row in table.values() if row[2]} == {"0", "0.0"}
    assert (tmp_path / "cmp" / "box_pose.png").is_file()
    assert "series: 7 shared column(s)" in out and "time grids differ" not in out


def test_two_cases_of_one_sweep(tmp_path, capsys):
    sweep = make_sweep(tmp_path)
    code, out, _ = run_compare(capsys, f"{sweep}:case_0000", f"{sweep}:case_0001")
    assert code == 0
    row = next(line for line in _table(out) if line.startswith("box_tracking.max_position"))
    assert row.split()[1:] == ["0.5", "0.75", "0.25", "+0.5"]


# --- bad input ---------------------------------------------------------------------------------


def _bad(tmp_path: Path, kind: str) -> tuple[list, str]:
    a = make_run(tmp_path, "A", METRICS_A)
    sweep = make_sweep(tmp_path)
    if kind == "empty folder":
        (tmp_path / "empty").mkdir()
        return [a, tmp_path / "empty"], "a run folder with summary.json (it has none)"
    if kind == "no timeseries.csv":
        (tmp_path / "half").mkdir()
        (tmp_path / "half" / "summary.json").write_text((a / "summary.json").read_text())
        return [a, tmp_path / "half"], "a run folder with timeseries.csv (it has none)"
    if kind == "no such path":
        return [tmp_path / "nowhere", a], "a run folder (workbench run ... --out DIR) or SWEEP"
    if kind == "unknown case":
        return [a, f"{sweep}:case_9"], "a case id of " + f"{sweep} (ids: case_0000, case_0001,"
    if kind == "failed case":
        return [f"{sweep}:case_0002", a], "a finished case (this one is error: RuntimeError"
    if kind == "sweep without case":
        return [sweep, a], f"a sweep folder; name one of its cases as {sweep}:CASE_ID"
    if kind == "series csv":
        return [a, sweep / "series" / "case_0000.csv"], "SWEEP_DIR:CASE_ID (not a CSV file)"
    if kind == "other chapter":
        b = make_run(tmp_path, "S", METRICS_B, chapter="snake")
        return [a, b], "a run of RUN_A's chapter 'mango' (this one is 'snake')"
    if kind == "bad summary":
        b = make_run(tmp_path, "B", METRICS_B)
        (b / "summary.json").write_text("{not json")
        return [a, b], "a run folder with a readable summary.json"
    if kind == "out is a file":
        (tmp_path / "file").write_text("")
        return [a, a, "--out", tmp_path / "file"], "--out = "
    raise AssertionError(kind)


BAD = [
    "empty folder",
    "no timeseries.csv",
    "no such path",
    "unknown case",
    "failed case",
    "sweep without case",
    "series csv",
    "other chapter",
    "bad summary",
    "out is a file",
]


@pytest.mark.parametrize("kind", BAD)
def test_bad_input_is_one_line_and_exit_2(kind, tmp_path, capsys):
    argv, message = _bad(tmp_path, kind)
    out_dir = tmp_path / "cmp"
    if "--out" not in argv:
        argv += ["--out", out_dir]
    code, out, err = run_compare(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith("workbench: error: ")
    assert message in err, err
    assert not out_dir.exists(), "a failed compare left a folder"


def test_compare_has_help(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["compare", "--help"])
    assert exit_.value.code == 0 and "SWEEP_DIR:CASE_ID" in capsys.readouterr().out


# --- two real runs ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_two_real_mango_runs(tmp_path, capsys, monkeypatch):
    """Two short mango-carry runs, the second on the ideal drive (fewer columns), compared."""
    a, b = tmp_path / "A", tmp_path / "B"
    assert main(["run", "mango-carry", "--set", "duration=0.5", "--out", str(a)]) == 0
    if not (a / "summary.json").is_file():
        pytest.skip("`workbench run --out` writes no summary.json yet (another part of the issue)")
    argv = ["run", "mango-carry", "--set", "duration=0.5", "--set", "drive.kind=ideal"]
    assert main([*argv, "--out", str(b)]) == 0
    capsys.readouterr()
    with checked_figures(monkeypatch) as saved:
        code, out, err = run_compare(capsys, a, b, "--out", tmp_path / "cmp")
    assert (code, err) == (0, "")
    assert saved and not [(Path(path).name, p) for path, p in saved if p]
    metrics = [flatten(json.loads((f / "summary.json").read_text())["metrics"]) for f in (a, b)]
    table = read_metrics(tmp_path / "cmp" / "metrics.csv")
    assert list(table) == list(metrics[0]) == list(metrics[1])
    for name, (va, vb, diff, _) in table.items():
        assert (float(va), float(vb)) == (metrics[0][name], metrics[1][name])
        assert float(diff) == metrics[1][name] - metrics[0][name]
    assert not math.isclose(
        metrics[0]["box_tracking.max_position_error_m"],
        metrics[1]["box_tracking.max_position_error_m"],
    )
    assert "only in A: p_cap1_1" in out  # the pneumatic drive's columns
