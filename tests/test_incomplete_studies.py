"""A study never loses finished cases: a failed case is recorded and the others are kept; an
interrupt leaves the earlier result intact and no temporary folders; a Dask sweep with no
worker fails its pending cases after a settable wait instead of blocking."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import workbench.studies.puma_force as puma_force
from workbench.cli import main
from workbench.errors import StudyIncomplete
from workbench.sweeps import engine
from workbench.sweeps.executors import SerialExecutor

_CASE = puma_force.case


def position_mode_fails(params):
    """The study's own case, but position control raises (module level: the engine imports
    it by name)."""
    if params["mode"] == "position":
        raise RuntimeError("boom in position mode")
    return _CASE(params)


def interrupted_case(params):
    raise KeyboardInterrupt


def _hidden(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_a_failed_case_keeps_the_finished_ones_and_marks_the_study_incomplete(
    tmp_path, monkeypatch
):
    monkeypatch.setattr(puma_force, "case", position_mode_fails)
    out = tmp_path / "puma-force"
    with pytest.raises(StudyIncomplete) as error:
        puma_force.run(out, quick=True, executor="serial")
    message = str(error.value)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["message"] == message
    status = {c["params"]["mode"]: (case, c["status"]) for case, c in summary["cases"].items()}
    failed_id, _ = status["position"]
    assert len(message.splitlines()) == 1 and f"failed: {failed_id} (error)" in message
    assert status["position"][1] == "error" and status["position_force"][1] == "ok"
    kept = summary["cases"][status["position_force"][0]]["metrics"]
    assert kept["max_rel_error"] < 0.1  # the finished case's result, not a placeholder
    rows = (out / "cases.csv").read_text().splitlines()
    assert len(rows) == 3 and sum(",ok," in r for r in rows) == 1
    assert "boom in position mode" in (out / "errors.txt").read_text()
    assert "Traceback" in (out / "errors.txt").read_text()
    assert _hidden(tmp_path) == []


def test_the_command_exits_1_with_one_line_naming_the_failed_cases(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(puma_force, "case", position_mode_fails)
    monkeypatch.setattr(engine, "make_executor", lambda *a, **k: SerialExecutor())
    code = main(["study", "puma-force", "--quick", "--out", str(tmp_path)])
    # Progress lines come every 10 s off a terminal (a loaded machine may take that long).
    lines = [x for x in capsys.readouterr().err.splitlines() if "ETA" not in x]
    assert code == 1 and len(lines) == 1, lines
    assert lines[0].startswith(
        "workbench: incomplete: puma-force: 2 cases: 1 ok, 1 error; failed: "
    )
    # reproduce --report-only reports the incomplete study as failed, not as a crash
    code = main(["reproduce", "--report-only", "--out", str(tmp_path)])
    assert code == 2  # the other studies have no summary.json: the one-line input error


def test_an_interrupt_keeps_the_earlier_result_and_leaves_no_temporary_folder(
    tmp_path, monkeypatch
):
    out = tmp_path / "puma-force"
    out.mkdir()
    (out / "summary.json").write_text('{"study": "puma-force", "earlier": true}')
    stale = tmp_path / ".puma-force.999999999.abcd"  # a killed run's, its process long gone
    stale.mkdir()
    monkeypatch.setattr(puma_force, "case", interrupted_case)
    with pytest.raises(KeyboardInterrupt):
        puma_force.run(out, quick=True, executor="serial")
    assert json.loads((out / "summary.json").read_text())["earlier"] is True
    assert _hidden(tmp_path) == []


@pytest.mark.slow
def test_sigterm_unwinds_a_study_on_a_pool_without_tracebacks(tmp_path):
    out = tmp_path / "reports"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    study = subprocess.Popen(
        [sys.executable, "-m", "workbench.cli", "study", "puma-force", "--quick"]
        + ["--workers", "2", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while not (out.exists() and _hidden(out)) and time.monotonic() < deadline:
        time.sleep(0.05)  # until the study has made its temporary folder
    assert study.poll() is None, study.communicate()
    time.sleep(1.0)  # the workers are busy with their cases
    os.killpg(study.pid, signal.SIGTERM)  # the whole group, as a terminal or a scheduler does
    _, err = study.communicate(timeout=60)
    assert study.returncode == 143, err
    assert "Traceback" not in err.decode() and "BrokenPipe" not in err.decode(), err
    assert _hidden(out) == [] and not (out / "puma-force").exists()


@pytest.mark.slow
def test_a_dask_sweep_whose_only_worker_vanishes_fails_its_cases_after_the_timeout(monkeypatch):
    distributed = pytest.importorskip("distributed")
    import threading

    from workbench.sweeps import CaseList, executors, run_sweep
    from workbench.sweeps._selftest import sleeper

    monkeypatch.setattr(executors, "DASK_WORKER_TIMEOUT_S", 2.0)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:
        # the worker leaves while the first case runs; no worker ever joins again
        threading.Timer(1.0, lambda: cluster.scale(0)).start()
        start = time.monotonic()
        result = run_sweep(
            sleeper,
            CaseList([{"k": k, "delay": 3.0} for k in range(3)]),
            dask=cluster.scheduler_address,
        )
        elapsed = time.monotonic() - start
    assert [r.status for r in result] == ["error"] * 3
    assert any("no Dask worker for 2 s" in r.error for r in result), [r.error for r in result]
    assert elapsed < 30.0
