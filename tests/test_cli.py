"""The `workbench` command: listing, runs, studies, bad input (one line, exit code 2)."""

import os
import subprocess
import sys

import pytest

from workbench.cli import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_names_every_scenario_and_study(capsys):
    code, out, _ = run_cli(capsys, "list")
    assert code == 0
    for name in ("puma-sphere-position", "puma-zsurface-position", "puma-position"):
        assert name in out


@pytest.mark.parametrize("command", ["list", "run", "study", "reproduce", "diagram"])
def test_every_command_has_help(command):
    out = subprocess.run(
        [sys.executable, "-m", "workbench.cli", command, "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0 and "usage:" in out.stdout


@pytest.mark.parametrize(
    "argv, message",
    [
        (["run", "puma-nowhere"], "scenario = 'puma-nowhere': unknown; valid names: "),
        (["study", "nope"], "study = 'nope': unknown; valid names: "),
        (["run", "puma-sphere-position", "--set", "path.depth=-0.001"], "path.depth = -0.001"),
        (
            ["run", "puma-sphere-position", "--set", "drive.k1=[100, 100, -1, 90, 90, 90]"],
            "drive.k1[2] = -1",
        ),
        (["run", "puma-sphere-position", "--set", "path.colour=red"], "'colour' is not a field"),
        (
            ["run", "puma-sphere-position", "--set", "path.knots=many"],
            "path.knots = 'many': expected an integer",
        ),
        (
            ["run", "puma-sphere-position", "--set", "contact.model=hertz"],
            "contact.model = 'hertz'",
        ),
        (["run", "puma-sphere-position", "--duration", "-1"], "--duration = -1.0"),
        (
            ["run", "puma-sphere-position", "--set", "robot_base.translation=[3, 0, 0.66]"],
            "path knot 1 of 9",
        ),
        (["run", "puma-zsurface-position", "--set", "path.section_end=[0.0, 0.95]"], "y = 0.95"),
        (["run", "puma-zsurface-position", "--set", "contact.model=kelvin_voigt"], "kelvin_voigt"),
        (["diagram", "puma-sphere-position", "--out", "x.png"], "--out = 'x.png'"),
        (["run", "puma-sphere-position", "--duration", "inf"], "--duration = inf: a finite time"),
        (
            ["run", "puma-sphere-position", "--set", "path.traverse_time=.inf"],
            "path.traverse_time = inf",
        ),
        (
            ["run", "puma-sphere-force", "--set", "force_control.desired_force=.inf"],
            "force_control.desired_force = inf",
        ),
        (["run", "puma-sphere-position", "--record", "/nonexistent-dir/r.html"], "--record = "),
        (["run", "puma-sphere-position", "--out", "/etc/hostname"], "--out = '/etc/hostname'"),
        (["study", "puma-force", "--quick", "--out", "/etc/hostname"], "--out = '/etc/hostname'"),
        (["study", "puma-force", "--quick", "--workers", "0"], "--workers = 0"),
        # A knot out of reach inside a study is bad input too, found before any worker runs.
        (
            ["study", "puma-force", "--quick", "--set", "robot_base.translation=[5, 0, 0.66]"],
            "path knot 1 of 7",
        ),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(capsys, argv, message):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("workbench: error: ")
    assert message in err, err


@pytest.mark.parametrize(
    "command",
    [
        ["run", "puma-sphere-position", "--set", "path.depth=-1"],
        ["run", "snake-tunnel-lab", "--duration", "-2"],
        ["study", "puma-force", "--quick", "--set", "path.depth=-1"],
        ["study", "mango-sweep", "--quick", "--workers", "0"],
        ["reproduce", "--quick", "--workers", "0"],
    ],
)
def test_a_command_that_fails_its_checks_makes_no_out_folder(capsys, tmp_path, command):
    out = tmp_path / "new" / "reports"
    code, _, err = run_cli(capsys, *command, "--out", str(out))
    assert code == 2 and err.count("\n") == 1
    assert not (tmp_path / "new").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_an_unwritable_out_is_refused_before_any_work(capsys, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    code, _, err = run_cli(capsys, "study", "puma-force", "--quick", "--out", str(locked / "x"))
    assert code == 2 and "can be written" in err


def test_out_under_a_file_is_refused_before_any_work(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    code, _, err = run_cli(
        capsys, "run", "puma-sphere-position", "--out", str(tmp_path / "file" / "sub")
    )
    assert code == 2 and "is a file" in err


def test_bad_input_leaves_no_report(capsys, tmp_path):
    code, _, _ = run_cli(
        capsys,
        "study",
        "puma-position",
        "--quick",
        "--out",
        str(tmp_path),
        "--set",
        "path.depth=-1",
    )
    assert code == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["puma-sphere-force", "mango-carry", "snake-tunnel-lab"])
def test_diagram_draws_station_controllers_monitors(capsys, tmp_path, name):
    out = tmp_path / "top.dot"
    code, _, _ = run_cli(capsys, "diagram", name, "--out", str(out))
    assert code == 0
    top = out.read_text()
    for block in ("_station", "controllers", "monitors"):
        assert block in top, block
    inner = tmp_path / "inner.dot"
    code, _, _ = run_cli(capsys, "diagram", name, "--out", str(inner), "--depth", "2")
    assert code == 0
    assert "plant" in inner.read_text() and "log." in inner.read_text()
    assert "log." not in top  # the loggers sit inside the monitors


def test_diagram_inner_systems_of_chapter_1(capsys, tmp_path):
    out = tmp_path / "puma.dot"
    code, _, _ = run_cli(
        capsys,
        "diagram",
        "puma-sphere-position",
        "--out",
        str(out),
        "--depth",
        "2",
        "--set",
        "contact.model=kelvin_voigt",
    )
    assert code == 0
    dot = out.read_text()
    for system in (
        "plant",
        "joint_trajectory",
        "drive.pd_regulator",
        "drive.dc_motor",
        "tool_contact_force",
    ):
        assert system in dot
    code, _, err = run_cli(
        capsys, "diagram", "puma-sphere-position", "--out", str(out), "--depth", "0"
    )
    assert code == 2 and "--depth = 0: a level from 1 to 5" in err


def test_run_writes_timeseries(capsys, tmp_path):
    code, out, _ = run_cli(
        capsys,
        "run",
        "puma-sphere-position",
        "--duration",
        "0.05",
        "--set",
        "contact.model=kelvin_voigt",
        "--out",
        str(tmp_path),
    )
    assert code == 0 and "real time" in out
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "q1"] and "f_normal" in header and "error6" in header


def test_unknown_names_list_every_registered_one(capsys):
    from workbench.diagrams import scenarios
    from workbench.studies import studies

    for command, registry in (("run", scenarios()), ("study", studies())):
        code, _, err = run_cli(capsys, command, "nope")
        assert code == 2
        assert err.rstrip().endswith(", ".join(sorted(registry))), err


@pytest.mark.parametrize(
    "x, text",
    [
        (0.0431, "0.043"),
        (0.04, "0.040"),
        (3.04, "3.0"),
        (9.96, "10"),
        (12.3, "12"),
        (153.0, "150"),
        (0.0, "0"),
    ],
)
def test_real_time_factors_print_with_two_significant_digits(x, text):
    from workbench.cli import significant

    assert significant(x) == text


def _fake_run(out_dir, **kwargs):
    return {"study": "fake"}


def _failing_run(out_dir, **kwargs):
    raise RuntimeError("a figure could not be drawn\nsecond line: the axes were empty")


def _refusing_run(out_dir, **kwargs):
    from workbench.errors import bad_value

    raise bad_value("path.depth", -1.0, "a depth ≥ 0 m")


def test_a_study_that_fails_on_the_pool_is_reported_and_the_others_kept(
    capsys, tmp_path, monkeypatch
):
    import workbench.studies
    from workbench.studies import Study

    runs = {"good": _fake_run, "bad": _failing_run}
    fake = {n: Study(n, f"a {n} study", 1, (), r, lambda summary: []) for n, r in runs.items()}
    monkeypatch.setattr(workbench.studies, "studies", lambda: fake)
    code, out, err = run_cli(capsys, "reproduce", "--out", str(tmp_path))
    assert code == 1
    assert "reproduce: bad FAILED: RuntimeError: a figure could not be drawn" in err
    assert any(x.startswith("reproduce: good done in ") for x in out.splitlines())
    report = (tmp_path / "REPORT.md").read_text()
    assert "a figure could not be drawn" in report and "a good study" in report
    assert "the axes were empty" in err  # the whole message, as a study in this process
    assert not list(tmp_path.glob(".bad.*"))  # no temporary folder left behind

    fake["bad"] = Study("bad", "refuses", 1, (), _refusing_run, lambda summary: [])
    code, _, err = run_cli(capsys, "reproduce", "--out", str(tmp_path))
    assert code == 2 and "path.depth" in err and "Traceback" not in err


def test_reproduce_says_how_long_it_will_take_and_what_is_left(capsys, tmp_path, monkeypatch):
    """Studies a worker can import are written on a pool, the costliest first; one it cannot
    (a closure here) runs in this process, saying what is left."""
    import workbench.studies
    from workbench.studies import Study

    def closure(out_dir, **kwargs):
        return {"study": "third"}

    runs = {"first": _fake_run, "second": _fake_run, "third": closure}
    seconds = {"first": 30.0, "second": 90.0, "third": 60.0}
    fake = {
        name: Study(name, "a fake study", 1, (), run, lambda summary: [], (seconds[name], 2.0))
        for name, run in runs.items()
    }
    monkeypatch.setattr(workbench.studies, "studies", lambda: fake)
    code, out, _ = run_cli(capsys, "reproduce", "--out", str(tmp_path), "--workers", "2")
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == "reproduce: 3 studies, about 3 min 00 s on a 2-core machine"
    assert lines[1] == "reproduce: third (1/1; about 1 min 00 s to go) ..."
    assert lines[2].startswith("reproduce: third done in ")
    assert lines[3] == "reproduce: tables and plots of 2 studies on 2 workers ..."
    assert sorted(x.split()[1] for x in lines[4:6]) == ["first", "second"]
    assert all(" done in " in x for x in lines[4:6])
    assert lines[-1].startswith(f"reproduce: wrote {tmp_path / 'REPORT.md'} after ")
    assert "first" in (tmp_path / "REPORT.md").read_text()
    code, out, _ = run_cli(capsys, "reproduce", "--quick", "--out", str(tmp_path))
    assert out.splitlines()[0] == "reproduce: 3 studies (quick), about 6 s on a 2-core machine"
