"""The case cache: a rerun takes its cases from the cache with the same tables, anything that
could change a result misses it, a broken entry is recomputed, an interrupted sweep resumes,
and the `workbench cache` and `--fresh` commands."""

from __future__ import annotations

import csv
import importlib
import json
import time
from pathlib import Path

import numpy as np
import pytest

import workbench
import workbench.studies
from workbench.cli import main
from workbench.errors import WorkbenchInputError
from workbench.studies import Study
from workbench.sweeps import CaseList, Grid, cache, run_sweep
from workbench.sweeps._selftest import closed_form, counted

N = 5


def _calls(path: Path) -> list[int]:
    return [int(x) for x in path.read_text().split()] if path.exists() else []


def _sweep(tmp_path: Path, out: str, case_cache, **kwargs):
    calls = tmp_path / "calls.txt"
    fixed = {"calls": str(calls), **kwargs.pop("fixed", {})}
    return run_sweep(
        counted,
        Grid(k=list(range(N))),
        tmp_path / out,
        executor=kwargs.pop("executor", "serial"),
        fixed=fixed,
        cache=case_cache,
        **kwargs,
    )


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _without_cached(path: Path) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "cached"} for row in _rows(path)]


def _series(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted((folder / "series").iterdir())}


@pytest.fixture
def case_cache(tmp_path) -> cache.CaseCache:
    return cache.CaseCache(tmp_path / "cases")


def test_a_rerun_takes_every_case_from_the_cache_with_the_same_tables(tmp_path, case_cache):
    first = _sweep(tmp_path, "first", case_cache)
    assert _calls(tmp_path / "calls.txt") == list(range(N)) and not first.cached.any()
    assert case_cache.stored == N and case_cache.info().entries == N
    second = _sweep(tmp_path, "second", case_cache)
    assert _calls(tmp_path / "calls.txt") == list(range(N))  # no case ran again
    assert second.cached.all() and case_cache.hits == N
    # cases.csv the same but the cached column (wall_time_s included: the first run's),
    # the series byte for byte, the metrics bit for bit
    assert _without_cached(tmp_path / "first/cases.csv") == _without_cached(
        tmp_path / "second/cases.csv"
    )
    assert {r["cached"] for r in _rows(tmp_path / "first/cases.csv")} == {"false"}
    assert {r["cached"] for r in _rows(tmp_path / "second/cases.csv")} == {"true"}
    assert _series(tmp_path / "first") == _series(tmp_path / "second")
    for a, b in zip(first, second):
        assert json.dumps(a.metrics) == json.dumps(b.metrics)
        assert [type(v) for v in a.metrics.values()] == [type(v) for v in b.metrics.values()]
        assert list(a.series) == list(b.series)
        for name in a.series:
            assert a.series[name].tobytes() == b.series[name].tobytes()
        assert (a.wall_time_s, a.pid, a.host) == (b.wall_time_s, b.pid, b.host)


def test_cases_a_process_pool_stored_are_served_to_a_serial_rerun(tmp_path, case_cache):
    _sweep(tmp_path, "pool", case_cache, executor="process:2")
    served = _sweep(tmp_path, "serial", case_cache)
    assert sorted(_calls(tmp_path / "calls.txt")) == list(range(N)) and served.cached.all()
    assert _series(tmp_path / "pool") == _series(tmp_path / "serial")


def test_a_partly_new_sweep_runs_only_its_new_cases(tmp_path, case_cache):
    _sweep(tmp_path, "first", case_cache)
    calls = str(tmp_path / "calls.txt")
    more = CaseList([{"k": k} for k in range(N + 2)])
    result = run_sweep(
        counted,
        more,
        tmp_path / "more",
        executor="serial",
        fixed={"calls": calls},
        cache=case_cache,
    )
    assert _calls(tmp_path / "calls.txt") == list(range(N)) + [N, N + 1]
    assert result.cached.tolist() == [True] * N + [False, False]


def _edited(name: str, monkeypatch):
    """Makes the cache see a source file as edited: `name` is a module ("workbench.x.y") or
    a name of `loaded_code` ("package/relative path")."""
    if "/" in name:
        package, _, relative = name.partition("/")
        path = (dict(cache._digest_roots())[package] / relative).resolve()
    else:
        path = Path(importlib.import_module(name).__file__).resolve()
    real = cache._file_digest
    monkeypatch.setattr(cache, "_file_digest", lambda p: "0" * 64 if p == path else real(p))


@pytest.mark.parametrize("change", ["param", "version", "source", "data"])
def test_a_change_that_could_change_a_result_is_never_served(
    tmp_path, case_cache, monkeypatch, change
):
    _sweep(tmp_path, "first", case_cache)
    kwargs = {}
    if change == "param":
        kwargs["fixed"] = {"offset": 0.5}
    elif change == "version":
        monkeypatch.setattr(workbench, "__version__", workbench.__version__ + ".post1")
    elif change == "source":  # the case function's own module, which surely ran
        _edited("workbench.sweeps._selftest", monkeypatch)
    elif change == "data":
        monkeypatch.setattr(cache, "data_digest", lambda: "0" * 64)
    result = _sweep(tmp_path, "second", case_cache, **kwargs)
    assert _calls(tmp_path / "calls.txt") == list(range(N)) * 2
    assert not result.cached.any() and case_cache.hits == 0
    if change == "source":
        assert case_cache.stale == N and case_cache.corrupt == 0


def test_an_edit_of_a_source_file_the_case_never_loaded_keeps_the_cache(
    tmp_path, case_cache, monkeypatch
):
    first = _sweep(tmp_path, "first", case_cache)
    ran = set(first[0].code)
    assert "workbench/sweeps/_selftest.py" in ran and "workbench/sweeps/cache.py" in ran
    folders = dict(cache._digest_roots())
    every = {
        f"{name}/{p.relative_to(folder).as_posix()}"
        for name, folder in folders.items()
        for p in folder.rglob("*.py")
        if "__pycache__" not in p.parts
    }
    unloaded = sorted(every - ran)
    if not unloaded:
        pytest.skip("this process has loaded every workbench module")
    _edited(unloaded[0], monkeypatch)
    result = _sweep(tmp_path, "second", case_cache)
    assert result.cached.all() and _calls(tmp_path / "calls.txt") == list(range(N))


def test_loaded_code_names_files_that_exist_with_their_content():
    code = cache.loaded_code()
    assert "workbench/sweeps/cache.py" in code and cache.code_unchanged(code)
    assert not cache.code_unchanged({**code, "workbench/sweeps/cache.py": "0" * 64})
    assert not cache.code_unchanged({"workbench/no_such_module.py": "0" * 64})


def test_keys_tell_apart_values_json_would_merge_and_ignore_the_order_of_names():
    def key(params):
        return cache.case_key(counted, params)

    assert key({"a": 1, "b": 2.0}) == key({"b": 2.0, "a": 1})
    assert key({"x": 1.0, "y": 2.0}) != cache.case_key(closed_form, {"x": 1.0, "y": 2.0})
    variants = [
        {"a": 1},
        {"a": 1.0},
        {"a": True},
        {"a": "1"},
        {"a": np.int64(1)},
        {"a": np.float32(1.0)},
        {"a": [1, 2]},
        {"a": (1, 2)},
        {"a": np.array([1, 2])},
        {"a": np.array([1.0, 2.0])},
        {"a": np.array([[1, 2]])},
        {"a": float("nan")},
        {"a": -0.0},
        {"a": 0.0},
    ]
    assert len({key(v) for v in variants}) == len(variants)
    with pytest.raises(TypeError):
        key({"a": object()})


def test_the_source_digest_reads_the_package_files_by_path_and_content(tmp_path, monkeypatch):
    root = tmp_path / "pkg"
    (root / "sub" / "__pycache__").mkdir(parents=True)
    for name in ("a.py", "sub/s.yaml", "sub/m.sdf", "sub/package.xml", "notes.txt"):
        (root / name).write_text(name)
    (root / "sub/__pycache__/a.cpython-311.pyc").write_text("bytecode")
    monkeypatch.setattr(cache, "_digest_roots", lambda: (("workbench", root),))
    digest = cache._source_digest.__wrapped__

    before = digest()
    (root / "notes.txt").write_text("not source")
    (root / "sub/__pycache__/a.cpython-311.pyc").write_text("other bytecode")
    assert digest() == before
    for name in ("a.py", "sub/s.yaml", "sub/m.sdf", "sub/package.xml"):
        (root / name).write_text(name + " edited")
        assert digest() != before, name
        (root / name).write_text(name)
        assert digest() == before
    (root / "a.py").rename(root / "b.py")  # the same content under another name
    assert digest() != before


def test_the_digest_covers_the_package_and_its_three_mapped_folders():
    import importlib.util

    roots = [folder for _, folder in cache._digest_roots()]
    for name in ("workbench", "workbench.diagrams", "workbench.studies", "workbench.models"):
        spec = importlib.util.find_spec(name)
        for location in spec.submodule_search_locations:
            assert any(Path(location).resolve().is_relative_to(r) for r in roots), name
    assert cache.code_digest() == cache.code_digest() and len(cache.code_digest()) == 64


def _entry(case_cache, result, i: int = 2) -> tuple[Path, Path]:
    key = case_cache.key(counted, result[i].params)
    return case_cache._paths(key)


def _truncate(json_path, npz_path):
    json_path.write_bytes(json_path.read_bytes()[:-40])


def _other_key(json_path, npz_path):
    entry = json.loads(json_path.read_text())
    entry["key"] = "f" * 64
    json_path.write_text(json.dumps(entry))


def _edited_metric(json_path, npz_path):
    entry = json.loads(json_path.read_text())
    entry["payload"]["metrics"]["third"] = 1.0  # checksum now wrong
    json_path.write_text(json.dumps(entry))


def _not_utf8(json_path, npz_path):
    json_path.write_bytes(b"\xff\xfe\x00garbage")


def _edited_series(json_path, npz_path):
    data = bytearray(npz_path.read_bytes())
    data[-200] ^= 0xFF
    npz_path.write_bytes(bytes(data))


def _lost_series(json_path, npz_path):
    npz_path.unlink()


@pytest.mark.parametrize(
    "corrupt",
    [_truncate, _other_key, _edited_metric, _not_utf8, _edited_series, _lost_series],
)
def test_a_corrupt_entry_is_recomputed_never_trusted(tmp_path, case_cache, corrupt):
    first = _sweep(tmp_path, "first", case_cache)
    corrupt(*_entry(case_cache, first))
    second = _sweep(tmp_path, "second", case_cache)
    assert _calls(tmp_path / "calls.txt") == list(range(N)) + [2]
    assert second.cached.tolist() == [True, True, False, True, True]
    assert case_cache.corrupt == 1
    assert (
        _without_cached(tmp_path / "first/cases.csv")[:2]
        == _without_cached(tmp_path / "second/cases.csv")[:2]
    )
    assert _series(tmp_path / "first") == _series(tmp_path / "second")
    third = _sweep(tmp_path, "third", case_cache)  # the recomputed case was stored again
    assert third.cached.all() and len(_calls(tmp_path / "calls.txt")) == N + 1


def test_an_interrupted_sweep_resumes_with_its_finished_cases(tmp_path, case_cache):
    stop = tmp_path / "calls.txt.stop"
    stop.write_text("3")
    with pytest.raises(KeyboardInterrupt):
        _sweep(tmp_path, "interrupted", case_cache)
    assert _calls(tmp_path / "calls.txt") == [0, 1, 2] and case_cache.info().entries == 3
    assert not list(case_cache.folder.rglob(".*.tmp"))  # every entry whole
    stop.unlink()
    resumed = _sweep(tmp_path, "resumed", case_cache)
    assert _calls(tmp_path / "calls.txt") == list(range(N))
    assert resumed.cached.tolist() == [True, True, True, False, False]
    assert resumed.ok.all()


def test_failed_cases_are_not_stored_and_run_again(tmp_path, case_cache):
    first = _sweep(tmp_path, "first", case_cache, fixed={"fail": 1})
    assert first.status[1] == "error" and case_cache.info().entries == N - 1
    second = _sweep(tmp_path, "second", case_cache, fixed={"fail": 1})
    assert _calls(tmp_path / "calls.txt") == list(range(N)) + [1]
    assert second.cached.tolist() == [True, False, True, True, True]


def test_fresh_recomputes_and_overwrites(tmp_path, case_cache):
    _sweep(tmp_path, "first", case_cache)
    fresh = _sweep(tmp_path, "fresh", case_cache, fresh=True)
    assert _calls(tmp_path / "calls.txt") == list(range(N)) * 2
    assert not fresh.cached.any() and case_cache.stored == 2 * N
    assert case_cache.info().entries == N


def test_a_direct_call_has_no_cache_unless_given_or_set_by_use(tmp_path, case_cache):
    default = cache.DEFAULT
    _sweep(tmp_path, "a", default)
    _sweep(tmp_path, "b", default)
    assert len(_calls(tmp_path / "calls.txt")) == 2 * N
    assert cache.active() == (None, False) and not case_cache.folder.exists()
    with cache.use(case_cache):
        _sweep(tmp_path, "c", default)
        served = _sweep(tmp_path, "d", default)
        assert served.cached.all() and len(_calls(tmp_path / "calls.txt")) == 3 * N
        assert not _sweep(tmp_path, "e", None).cached.any()  # None: no cache, even here
    with cache.use(case_cache, fresh=True):
        assert not _sweep(tmp_path, "f", default).cached.any()
    assert cache.active() == (None, False)
    with pytest.raises(WorkbenchInputError):
        _sweep(tmp_path, "g", "yes")


def test_the_progress_line_counts_the_cases_from_the_cache(tmp_path, case_cache, capsys):
    _sweep(tmp_path, "first", case_cache, fixed={"fail": 4})
    _sweep(tmp_path, "second", case_cache, fixed={"fail": 4}, progress=True, label="s")
    err = capsys.readouterr().err
    assert "s (4 of 5 cases from the cache)" in err and "5/5 cases" in err


# --- the command line ---------------------------------------------------------------------


def _fake_study(tmp_path):
    """A study of five cheap cases on the sweep engine, as the registered ones run theirs."""
    calls = str(tmp_path / "calls.txt")

    def run(out_dir, *, quick=False, overrides=None, progress=None, **executor):
        result = run_sweep(
            counted,
            Grid(k=list(range(N))),
            out_dir,
            executor="serial",
            fixed={"calls": calls},
            progress=False,
        )
        return {"study": "fake", "metrics": {r.id: r.metrics for r in result}}

    return Study("fake", "cheap cases", 1, (), run, lambda summary: [], (1.0, 1.0))


@pytest.fixture
def user_cache(tmp_path, monkeypatch) -> Path:
    """$WORKBENCH_CACHE of this test: the CLI's cache is the user's."""
    monkeypatch.setenv("WORKBENCH_CACHE", str(tmp_path / "user-cache"))
    return tmp_path / "user-cache" / "cases"


def test_study_takes_the_cases_from_the_cache_and_fresh_recomputes(
    tmp_path, monkeypatch, capsys, user_cache
):
    study = _fake_study(tmp_path)
    monkeypatch.setattr(workbench.studies, "get_study", lambda name: study)
    out = str(tmp_path / "reports")
    assert main(["study", "fake", "--out", out]) == 0
    assert capsys.readouterr().out.strip() == f"fake: wrote {tmp_path / 'reports' / 'fake'}"
    assert main(["study", "fake", "--out", out]) == 0
    assert "(5 of 5 cases from the cache)" in capsys.readouterr().out
    assert _calls(tmp_path / "calls.txt") == list(range(N))
    assert {r["cached"] for r in _rows(tmp_path / "reports/fake/cases.csv")} == {"true"}
    assert main(["study", "fake", "--out", out, "--fresh"]) == 0
    assert "from the cache" not in capsys.readouterr().out
    assert _calls(tmp_path / "calls.txt") == list(range(N)) * 2
    assert cache.CaseCache(user_cache).info().entries == N


def test_reproduce_uses_the_cache_and_fresh_recomputes(tmp_path, monkeypatch, capsys, user_cache):
    study = _fake_study(tmp_path)
    monkeypatch.setattr(workbench.studies, "studies", lambda: {"fake": study})
    out = str(tmp_path / "reports")
    assert main(["reproduce", "--out", out]) == 0
    assert main(["reproduce", "--out", out]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [x for x in lines if "done in" in x][1].endswith("(5 of 5 cases from the cache)")
    assert main(["reproduce", "--out", out, "--fresh"]) == 0
    assert _calls(tmp_path / "calls.txt") == list(range(N)) * 2
    assert main(["reproduce", "--out", out, "--fresh", "--report-only"]) == 2
    assert "--fresh" in capsys.readouterr().err


def test_cache_info_and_clear_touch_only_the_cache_s_own_files(
    tmp_path, capsys, user_cache, monkeypatch
):
    with cache.use(cache.CaseCache.default()):
        _sweep(tmp_path, "first", cache.DEFAULT)
    assert main(["cache"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"cache: {user_cache}" and out[1].startswith(f"cache: {N} entries, ")
    assert main(["cache", "info"]) == 0 and capsys.readouterr().out.splitlines() == out
    shard = next(p for p in user_cache.iterdir() if p.is_dir())
    keep = [user_cache / "README", shard / "notes.txt", user_cache / "zz" / "x.json"]
    for path in keep:
        path.parent.mkdir(exist_ok=True)
        path.write_text("not the cache's")
    (user_cache.parent / "meshes").mkdir()
    (user_cache.parent / "meshes" / "m.vtk").write_text("a mesh")
    assert main(["cache", "clear"]) == 0
    assert capsys.readouterr().out.startswith(f"cache: removed {N} entries (")
    assert all(p.read_text() == "not the cache's" for p in keep)
    assert (user_cache.parent / "meshes" / "m.vtk").exists()
    assert sorted(p.name for p in user_cache.rglob("*") if p.is_file()) == sorted(
        p.name for p in keep
    )
    assert main(["cache"]) == 0 and "cache: 0 entries" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["cache", "nope"])
    assert exit_.value.code == 2


@pytest.mark.slow
def test_a_quick_study_run_twice_is_served_from_the_cache_with_the_same_summary(
    tmp_path, capsys, user_cache
):
    timings, summaries = [], []
    for run in ("first", "second"):
        start = time.perf_counter()
        assert main(["study", "puma-force", "--quick", "--out", str(tmp_path / run)]) == 0
        timings.append(time.perf_counter() - start)
        summaries.append(json.loads((tmp_path / run / "puma-force/summary.json").read_text()))
    out = capsys.readouterr().out.splitlines()
    assert "from the cache" not in out[0] and out[1].endswith("(2 of 2 cases from the cache)")
    assert summaries[0]["cases"] == summaries[1]["cases"]  # every metric, bit for bit
    first, second = (tmp_path / r / "puma-force" for r in ("first", "second"))
    assert _without_cached(first / "cases.csv") == _without_cached(second / "cases.csv")
    assert _series(first) == _series(second)
    assert timings[1] < 0.5 * timings[0], timings


@pytest.mark.slow
def test_an_edit_of_one_study_recomputes_that_study_only(tmp_path, capsys, user_cache, monkeypatch):
    def run_both(folder):
        for name in ("puma-force", "mango-sweep"):
            assert main(["study", name, "--quick", "--out", str(tmp_path / folder)]) == 0
        return capsys.readouterr().out.splitlines()

    run_both("first")
    _edited("workbench.studies.mango_sweep", monkeypatch)  # as if its code had changed
    puma, mango = run_both("second")
    assert puma.endswith("(2 of 2 cases from the cache)")
    assert "from the cache" not in mango


def test_reproduce_runs_declared_cases_once_on_one_pool_and_fresh_once_more(
    tmp_path, monkeypatch, capsys, user_cache
):
    from workbench.studies import StudyCases

    plain = _fake_study(tmp_path)
    calls = str(tmp_path / "calls.txt")

    def declared(quick, overrides):
        return StudyCases(counted, Grid(k=list(range(N))), {"calls": calls})

    study = Study("fake", "cheap cases", 1, (), plain.run, plain.claims, (1.0, 1.0), declared)
    monkeypatch.setattr(workbench.studies, "studies", lambda: {"fake": study})
    out = str(tmp_path / "reports")
    assert main(["reproduce", "--out", out]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "reproduce: 5 cases of 1 study, 0 from the cache, 5 run on one pool" in lines[1]
    assert [x for x in lines if "done in" in x][0].endswith("(5 of 5 cases from the cache)")
    assert sorted(_calls(tmp_path / "calls.txt")) == list(range(N))  # each case once
    assert main(["reproduce", "--out", out, "--fresh"]) == 0
    assert sorted(_calls(tmp_path / "calls.txt")) == sorted(list(range(N)) * 2)
