"""Several sweeps' cases on one pool into the case cache (`workbench.sweeps.prefetch`): each
case runs once, costliest first, the sweeps then find every case with the same tables as a
run of their own, a failed case is left to its sweep, and every registered study declares
the cases its run gives the engine."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from workbench.studies import studies
from workbench.sweeps import CaseList, Grid, cache, run_sweep
from workbench.sweeps._selftest import closed_form, counted, faulty
from workbench.sweeps.engine import declared_cases
from workbench.sweeps.prefetch import Job, prefetch


def _calls(path: Path) -> list[int]:
    return [int(x) for x in path.read_text().split()] if path.exists() else []


def _table(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        skip = ("cached", "wall_time_s")  # where the row came from, and how long it took there
        return [{k: v for k, v in row.items() if k not in skip} for row in csv.DictReader(f)]


def _jobs(tmp_path: Path) -> list[Job]:
    calls = str(tmp_path / "calls.txt")
    return [
        Job(counted, Grid(k=[0, 1, 2]), {"calls": calls}, cost=1.0),
        Job(closed_form, Grid(x=[0.5, 1.5], y=[2.0]), None, cost=5.0),
    ]


def test_each_case_runs_once_and_each_sweep_then_finds_all_of_its_cases(tmp_path):
    jobs = _jobs(tmp_path)
    store = cache.CaseCache(tmp_path / "cases")
    report = prefetch(jobs, store, executor="process:2", progress=False)
    assert (report.cases, report.cached, report.ran, report.failed) == (5, 0, 5, 0)
    assert sorted(_calls(tmp_path / "calls.txt")) == [0, 1, 2]
    for i, job in enumerate(jobs):
        served = cache.CaseCache(store.folder)
        result = run_sweep(
            job.fn, job.space, tmp_path / f"served{i}", fixed=job.fixed, cache=served
        )
        assert (served.hits, served.misses) == (len(result.records), 0)
        run_sweep(job.fn, job.space, tmp_path / f"own{i}", fixed=job.fixed, cache=None)
        assert _table(tmp_path / f"served{i}/cases.csv") == _table(tmp_path / f"own{i}/cases.csv")
    assert sorted(_calls(tmp_path / "calls.txt")) == [0, 0, 1, 1, 2, 2]  # + the uncached runs
    again = prefetch(jobs, store, executor="serial", progress=False)
    assert (again.cached, again.ran) == (5, 0)


def test_the_costliest_cases_run_first_and_a_job_keeps_its_order(tmp_path, monkeypatch):
    order = []
    import workbench.sweeps.prefetch as module

    real = module.run_named

    def spy(params):
        order.append(params["fn"].rsplit(":", 1)[1])
        return real(params)

    monkeypatch.setattr(module, "run_named", spy)
    monkeypatch.setattr(module, "make_executor", lambda *a, **k: _Serial())
    prefetch(_jobs(tmp_path), cache.CaseCache(tmp_path / "cases"), progress=False)
    assert order == ["closed_form"] * 2 + ["counted"] * 3
    assert _calls(tmp_path / "calls.txt") == [0, 1, 2]


class _Serial:
    """The serial executor, calling whatever `run_named` the module holds now."""

    def run(self, fn, cases):
        from workbench.sweeps import prefetch as module
        from workbench.sweeps.results import run_case

        for case in cases:
            yield run_case(module.run_named, case.index, case.params)


def test_fresh_runs_every_case_again(tmp_path):
    jobs, store = _jobs(tmp_path), cache.CaseCache(tmp_path / "cases")
    prefetch(jobs, store, executor="serial", progress=False)
    report = prefetch(jobs, store, executor="serial", fresh=True, progress=False)
    assert (report.cached, report.ran) == (0, 5)
    assert _calls(tmp_path / "calls.txt") == [0, 1, 2] * 2


def test_a_failed_case_is_not_stored_and_its_sweep_runs_it_again(tmp_path):
    space = CaseList([{"mode": "ok", "k": 1}, {"mode": "raise", "k": 2}])
    store = cache.CaseCache(tmp_path / "cases")
    fine = CaseList([{"mode": "ok", "k": 3}])
    jobs = [Job(faulty, fine), Job(faulty, space)]
    report = prefetch(jobs, store, executor="serial", progress=False)
    assert (report.ran, report.failed, report.failed_jobs) == (3, 1, {1})  # the second job's
    served = cache.CaseCache(store.folder)
    result = run_sweep(faulty, space, None, executor="serial", cache=served)
    assert (served.hits, served.misses) == (1, 1)
    assert [r.status for r in result.records] == ["ok", "error"]


@pytest.mark.parametrize("name", [n for n, s in studies().items() if s.cases is not None])
def test_every_study_declares_cases_the_engine_accepts(name):
    """`reproduce` prefetches these; the cache tests below show a study's run finds them."""
    spec = studies()[name].cases(True, None)
    cases = declared_cases(spec.fn, spec.space, spec.fixed)
    assert cases and len({c.id for c in cases}) == len(cases)


def test_only_a_study_of_kinematics_declares_no_cases():
    assert [n for n, s in studies().items() if s.cases is None] == ["mango-workspace"]


def _round_trip(run):
    """`run.arrays()` as a sweep series comes back from a worker or the cache."""
    from workbench.sweeps.results import _plain_series

    return _plain_series(run.arrays())


def _assert_same_run(a, b):
    import dataclasses

    import numpy as np

    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True), field.name
        elif field.name not in ("plan",):
            assert x == y, field.name


@pytest.mark.parametrize(
    "scenario, overrides",
    [
        ("puma-sphere-position", {"contact.model": "kelvin_voigt", "duration": 0.6}),
        ("puma-sphere-force", {"contact.model": "kelvin_voigt", "duration": 0.6}),
    ],
)
def test_a_puma_run_comes_back_whole_from_its_series(scenario, overrides):
    from workbench.diagrams import get_scenario
    from workbench.diagrams.puma_massage import PumaRun

    entry = get_scenario(scenario)
    s = entry.load({"path.hold_time": 0.05, "path.dwell_time": 0.05, **overrides})
    run, built = entry.simulate(s, progress=False)
    back = PumaRun.from_arrays(_round_trip(run), entry.plan(s), run.wall_time)
    _assert_same_run(run, back)
    assert back.plan.traverse_window == built.plan.traverse_window


@pytest.mark.parametrize("drive", ["pneumatic", "ideal"])
def test_a_mango_run_comes_back_whole_from_its_series(drive):
    from workbench.diagrams import get_scenario
    from workbench.diagrams.mango_carry import MangoRun

    entry = get_scenario("mango-carry")
    s = entry.load({"drive.kind": drive, "path.duration": 0.5, "settle_time": 0.05})
    run, _ = entry.simulate(s, progress=False)
    back = MangoRun.from_arrays(_round_trip(run), entry.plan(s), run.drive_kind, run.wall_time)
    _assert_same_run(run, back)


@pytest.mark.slow
def test_a_prefetched_study_takes_every_case_from_the_cache_with_the_same_summary(
    tmp_path, monkeypatch
):
    from workbench.studies import get_study

    study = get_study("mango-carry")
    own = study.run(tmp_path / "own", quick=True)
    store = cache.CaseCache(tmp_path / "cases")
    spec = study.cases(True, None)
    prefetch([Job(spec.fn, spec.space, spec.fixed)], store, progress=False)
    with cache.use(cache.CaseCache(store.folder)) as served:
        prefetched = study.run(tmp_path / "prefetched", quick=True)
    assert (served.hits, served.misses) == (4, 0)
    for case, data in own["cases"].items():
        mine = {k: v for k, v in data["metrics"].items() if k != "real_time_factor"}
        theirs = {k: v for k, v in prefetched["cases"][case]["metrics"].items()}
        theirs.pop("real_time_factor")
        assert mine == theirs, case
    for name in ("timeseries.csv", "timeseries_ideal_lifted.csv"):
        own_text = (tmp_path / "own" / name).read_text()
        assert own_text == (tmp_path / "prefetched" / name).read_text()


def test_a_cache_that_cannot_be_written_costs_one_warning_not_the_cases(tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    with pytest.warns(RuntimeWarning, match="could not store"):
        report = prefetch(_jobs(tmp_path), cache.CaseCache(blocked), executor="serial")
    assert (report.ran, report.failed) == (5, 0)
    assert sorted(_calls(tmp_path / "calls.txt")) == [0, 1, 2]
