"""The sweep engine: spaces, executors agreeing case for case, failures, order, recycling."""

from __future__ import annotations

import csv
import math
import socket
import threading
from collections import Counter

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from workbench.errors import WorkbenchInputError
from workbench.sweeps import (
    CaseList,
    Choice,
    Grid,
    IntUniform,
    LogUniform,
    ParameterSpace,
    ProcessExecutor,
    RandomSamples,
    Uniform,
    run_sweep,
)
from workbench.sweeps import _selftest as cases_module

EXECUTORS = [
    pytest.param({"executor": "serial"}, id="serial"),
    pytest.param({"executor": "process:2"}, id="process"),
    pytest.param({"dask": "local:2"}, id="dask"),
]


def _rows(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _without_time(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


# --- spaces ---------------------------------------------------------------------------


def test_grid_is_the_cartesian_product_last_name_fastest():
    space = Grid(a=[1, 2], b=["x", "y", "z"])
    cases = space.cases()
    assert len(space) == len(cases) == 6
    assert [(c.params["a"], c.params["b"]) for c in cases] == [
        (1, "x"),
        (1, "y"),
        (1, "z"),
        (2, "x"),
        (2, "y"),
        (2, "z"),
    ]
    assert [c.index for c in cases] == list(range(6))
    assert [c.id for c in cases] == [f"case_{i:04d}" for i in range(6)]
    assert Grid(a=list(range(12345))).cases()[-1].id == "case_12344"


def test_case_list_keeps_order_and_given_ids():
    space = CaseList(
        [{"k": 3.0, "v": np.array([1.0, 2.0])}, {"k": 1.0, "v": np.zeros(2)}], ids=["stiff", "soft"]
    )
    cases = space.cases()
    assert [c.params["k"] for c in cases] == [3.0, 1.0]
    assert [c.id for c in cases] == ["stiff", "soft"]


def test_random_samples_repeat_with_the_seed_and_respect_ranges():
    def draw(n, seed):
        return RandomSamples(
            n,
            seed=seed,
            k=LogUniform(1e-2, 1e2),
            f=Uniform(2.0, 4.0),
            m=IntUniform(1, 3),
            shape=Choice(["ball", "flat"]),
        ).cases()

    a, b, c = draw(2000, 7), draw(2000, 7), draw(2000, 8)
    assert [x.params for x in a] == [x.params for x in b]
    assert [x.params for x in a] != [x.params for x in c]
    assert [x.params for x in draw(5, 7)] == [x.params for x in a[:5]]  # prefix-stable
    k = np.array([x.params["k"] for x in a])
    f = np.array([x.params["f"] for x in a])
    assert k.min() >= 1e-2 and k.max() < 1e2 and f.min() >= 2.0 and f.max() < 4.0
    # Log-uniform: log10 k uniform on [-2, 2] → mean 0, a quarter per decade-pair.
    assert abs(np.log10(k).mean()) < 0.1
    assert abs(np.mean(k < 1e-1) - 0.25) < 0.04
    # Uniform: mean 3 (a LogUniform mapping would skew it low).
    assert abs(f.mean() - 3.0) < 0.05
    assert Counter(x.params["m"] for x in a).keys() == {1, 2, 3}
    assert Counter(x.params["shape"] for x in a).keys() == {"ball", "flat"}


def test_product_combines_spaces_inner_fastest():
    space = Grid(a=[1, 2]) * RandomSamples(3, seed=1, f=Uniform(0, 1))
    cases = space.cases()
    assert len(space) == 6 and space.names == ("a", "f")
    assert [c.params["a"] for c in cases] == [1, 1, 1, 2, 2, 2]
    assert [c.params["f"] for c in cases[:3]] == [c.params["f"] for c in cases[3:]]


# --- bad input ------------------------------------------------------------------------


def _nested(params):
    return {}


@pytest.mark.parametrize(
    "make, fragment",
    [
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), executor="threads"),
            "executor = 'threads'",
        ),
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), executor="process:0"),
            "executor = 'process:0'",
        ),
        (lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), workers=0), "workers = 0"),
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), dask="local:0"),
            "dask = 'local:0'",
        ),
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), dask="http://h:1"),
            "dask = 'http://h:1'",
        ),
        (
            lambda: run_sweep(
                cases_module.closed_form, Grid(x=[1], y=[1]), executor="serial", dask="local:2"
            ),
            "executor = 'serial'",
        ),
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), max_tasks_per_child=0),
            "max_tasks_per_child = 0",
        ),
        (lambda: run_sweep(cases_module.closed_form, []), "space = []"),
        (lambda: CaseList([]), "cases = []"),
        (lambda: Grid(x=[]), "x = []"),
        (lambda: Grid(x=3.0), "x = 3.0"),
        (lambda: RandomSamples(0, seed=1, x=Uniform(0, 1)), "n = 0"),
        (lambda: RandomSamples(3, seed=1, x=LogUniform(0, 1)), "x = LogUniform"),
        (lambda: run_sweep(lambda p: {}, Grid(x=[1])), "fn = <function"),
        (lambda: run_sweep(_make_closure(), Grid(x=[1])), "fn = <function"),
        (lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), fixed={"y": 2}), "y = 2"),
        (lambda: Grid(x=[1]) * Grid(x=[2]), "x = 'in both spaces'"),
        (lambda: Grid(status=[1]), "parameter name = 'status'"),
        (lambda: Grid(x=[object()]), "x = <object"),
        (lambda: CaseList([{"a": 1}, {"b": 2}]), "cases[1] = ['b']"),
        # Empty or malformed spaces.
        (lambda: Grid(), "Grid = {}"),
        (lambda: Grid([1, 2]), "Grid = [1, 2]"),
        (lambda: Grid({"x": [1]}, x=[2]), "x = [2]"),
        (lambda: Grid(x={"a": 1}), "x = {'a': 1}"),
        (lambda: Grid(x={1, 2}), "x = {1, 2}"),  # a set has no repeatable order
        (lambda: Grid(x=np.array(3.0)), "x = array(3.)"),
        (lambda: Grid(**{"1x": [1]}), "parameter name = '1x'"),
        (lambda: CaseList([{}]), "cases[0] = {}"),
        (lambda: CaseList([1, 2]), "cases[0] = 1"),
        (lambda: CaseList({"x": [1]}), "cases = {'x': [1]}"),
        (lambda: CaseList([{"x": 1}], ids=["a", "b"]), "ids = ['a', 'b']"),
        (lambda: CaseList([{"x": 1}, {"x": 2}], ids=["a", "a"]), "ids = ['a', 'a']"),
        (lambda: CaseList([{"x": 1}], ids=["a b"]), "ids = 'a b'"),
        (lambda: RandomSamples(3, seed=1), "ranges = {}"),
        (lambda: RandomSamples(3, seed=-1, x=Uniform(0, 1)), "seed = -1"),
        (lambda: RandomSamples(3, seed=1, x=Uniform(2, 1)), "x = Uniform(low=2, high=1)"),
        (lambda: RandomSamples(3, seed=1, x=Uniform("a", 1)), "x = Uniform(low='a', high=1)"),
        (lambda: RandomSamples(3, seed=1, x=Uniform(math.nan, 1)), "x = Uniform(low=nan"),
        (lambda: RandomSamples(3, seed=1, x=IntUniform(0.5, 3)), "x = IntUniform(low=0.5"),
        (lambda: RandomSamples(3, seed=1, x=Choice([])), "x = Choice(values=())"),
        (lambda: RandomSamples(3, seed=1, x=[1, 2]), "x = [1, 2]"),
        (lambda: Grid(x=[1]) * [{"y": 1}], "space = [{'y': 1}]"),
        (lambda: run_sweep(cases_module.closed_form, {"x": [1]}), "space = {'x': [1]}"),
        (lambda: run_sweep(cases_module.closed_form, "x"), "space = 'x'"),
        (lambda: run_sweep(cases_module.closed_form, _NoCases()), "space = <"),
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), fixed=[("z", 1)]),
            "fixed = [('z', 1)]",
        ),
        (
            lambda: run_sweep(cases_module.closed_form, Grid(x=[1], y=[1]), fixed={"index": 1}),
            "parameter name = 'index'",
        ),
    ],
)
def test_bad_input_names_parameter_value_and_what_is_allowed(make, fragment):
    with pytest.raises(WorkbenchInputError) as err:
        make()
    assert fragment in str(err.value)
    assert ":" in str(err.value)  # "parameter = value: allowed"


def _make_closure():
    def inner(params):
        return {}

    return inner


class _NoCases(ParameterSpace):
    """A custom space that declares no case (e.g. a filter that removed them all)."""

    names = ("x",)

    def _param_dicts(self) -> list[dict]:
        return []


@pytest.mark.slow
@pytest.mark.parametrize("listener", ["refused", "silent"])
def test_unreachable_dask_address_fails_within_10_s_naming_it(listener):
    # "refused": a bound port nobody listens on. "silent": a port that accepts TCP but never
    # speaks Dask's handshake, where distributed's own Client(timeout=...) waits forever.
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        if listener == "silent":
            sock.listen()
        address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
        outcome: dict = {}

        def attempt():  # in a thread, so a regression fails the test instead of hanging it
            try:
                run_sweep(cases_module.closed_form, Grid(x=[1.0], y=[1.0]), dask=address)
            except BaseException as exc:  # noqa: BLE001 — checked below
                outcome["error"] = exc

        thread = threading.Thread(target=attempt, daemon=True)
        thread.start()
        thread.join(10.0)
        assert not thread.is_alive(), f"run_sweep still waiting for {address} after 10 s"
    error = outcome.get("error")
    assert isinstance(error, WorkbenchInputError), repr(error)
    assert str(error).startswith(f"dask = {address!r}: no Dask scheduler answered at this address")


def test_scheduler_address_runs_cases_and_a_worker_address_is_refused():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:
        worker = next(iter(cluster.scheduler_info["workers"]))
        with pytest.raises(
            WorkbenchInputError,
            match=f"dask = '{worker}': a Dask scheduler's address; a Dask Worker",
        ):
            run_sweep(cases_module.closed_form, Grid(x=[1.0], y=[1.0]), dask=worker)
        result = run_sweep(
            cases_module.closed_form, Grid(x=[2.0, 3.0], y=[-1.0]), dask=cluster.scheduler_address
        )
    np.testing.assert_array_equal(result.metric("f"), [4.0 - 3.0, 9.0 - 3.0])
    np.testing.assert_array_equal(result.metric("g"), [-math.sin(2.0), -math.sin(3.0)])


# --- executors agree ------------------------------------------------------------------


@pytest.fixture(scope="module")
def serial_closed_form(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    result = run_sweep(
        cases_module.closed_form, Grid(x=[0.0, 0.5, 2.0], y=[1.0, -3.0]), out, executor="serial"
    )
    return out, result


def test_closed_form_metrics_and_series(serial_closed_form):
    out, result = serial_closed_form
    x, y = result.param("x"), result.param("y")
    np.testing.assert_array_equal(result.metric("f"), x * x + 3.0 * y)
    np.testing.assert_array_equal(result.metric("g"), np.sin(x) * y)
    assert result.ok.all() and result.summary() == "6 cases: 6 ok"
    rows = _rows(out / "cases.csv")
    header = ["index", "id", "x", "y", "f", "g", "status", "error", "wall_time_s", "cached"]
    assert list(rows[0]) == header and {r["cached"] for r in rows} == {"false"}
    assert [float(r["f"]) for r in rows] == list(result.metric("f"))  # round-trip floats
    series = _rows(out / "series" / "case_0003.csv")  # x = 0.5, y = -3
    np.testing.assert_allclose(
        [float(r["s"]) for r in series], 0.5 * np.linspace(0, 1, 5) - 3.0, rtol=0, atol=1e-15
    )
    assert not (out / "errors.txt").exists()


@pytest.mark.parametrize("kwargs", EXECUTORS[1:])
def test_pool_and_dask_write_the_same_cases_csv_as_serial(serial_closed_form, tmp_path, kwargs):
    out, _ = serial_closed_form
    run_sweep(cases_module.closed_form, Grid(x=[0.0, 0.5, 2.0], y=[1.0, -3.0]), tmp_path, **kwargs)
    assert _without_time(_rows(tmp_path / "cases.csv")) == _without_time(_rows(out / "cases.csv"))
    for i in range(6):
        name = f"series/case_{i:04d}.csv"
        assert (tmp_path / name).read_text() == (out / name).read_text()


def test_drake_pendulum_built_in_workers_matches_serial_and_small_angle_law():
    space = Grid(theta0=[0.01], length=[1.0, 0.25], duration=[0.1])
    results = {
        name: run_sweep(cases_module.pendulum, space, **kw)
        for name, kw in [
            ("serial", {"executor": "serial"}),
            ("process", {"executor": "process:2"}),
            ("dask", {"dask": "local:2"}),
        ]
    }
    serial = results["serial"].metric("theta_final")
    for name in ("process", "dask"):
        np.testing.assert_array_equal(results[name].metric("theta_final"), serial, err_msg=name)
    # Independent reference: θ'' = −(g/L)·sin θ integrated by scipy (g = Drake's 9.81 m/s²).
    for length, theta in zip([1.0, 0.25], serial):
        ref = solve_ivp(
            lambda t, s, length=length: [s[1], -9.81 / length * np.sin(s[0])],
            (0.0, 0.1),
            [0.01, 0.0],
            rtol=1e-12,
            atol=1e-14,
        ).y[0, -1]
        assert theta == pytest.approx(ref, rel=1e-7)
        # ...and the small-angle law θ0·cos(√(g/L)·T) is within its O(θ0²) error.
        assert theta == pytest.approx(0.01 * np.cos(np.sqrt(9.81 / length) * 0.1), rel=1e-5)


# --- failures, order, recycling -------------------------------------------------------


@pytest.mark.parametrize("kwargs", [EXECUTORS[1], EXECUTORS[2]])
def test_errors_and_divergence_are_recorded_while_others_finish(tmp_path, kwargs):
    modes = ["ok", "raise", "nan", "solver", "crash", "ok"]
    space = CaseList([{"mode": m, "k": float(i)} for i, m in enumerate(modes)])
    result = run_sweep(cases_module.faulty, space, tmp_path, **kwargs)
    assert result.status == ["ok", "error", "diverged", "diverged", "error", "ok"]
    np.testing.assert_array_equal(result.ok, [True, False, False, False, False, True])
    assert result[1].error == "ValueError: bad case 1.0"  # one line
    assert result[2].error == "NaN metric(s): value"
    assert result[3].error.startswith("RuntimeError: The SAP solver failed to converge")
    assert "died (exit code 3)" in result[4].error
    twice = result.metric("twice")
    np.testing.assert_array_equal(twice[[0, 2, 5]], [0.0, 4.0, 10.0])
    assert np.isnan(twice[[1, 3, 4]]).all()
    rows = _rows(tmp_path / "cases.csv")
    assert [r["status"] for r in rows] == result.status
    assert rows[1]["twice"] == "" and rows[1]["error"] == "ValueError: bad case 1.0"
    assert "second line" in (tmp_path / "errors.txt").read_text()  # the full traceback


def test_declared_order_kept_when_completion_order_differs(tmp_path):
    space = CaseList([{"k": k, "delay": d} for k, d in [(0, 0.6), (1, 0.0), (2, 0.3), (3, 0.0)]])
    completion = [
        raw["index"] for raw in ProcessExecutor(2).run(cases_module.sleeper, space.cases())
    ]
    assert completion != sorted(completion)
    result = run_sweep(cases_module.sleeper, space, tmp_path, executor="process:2")
    assert [r.index for r in result] == [0, 1, 2, 3]
    np.testing.assert_array_equal(result.metric("k2"), [0.0, 1.0, 4.0, 9.0])
    assert [r["k2"] for r in _rows(tmp_path / "cases.csv")] == ["0.0", "1.0", "4.0", "9.0"]


@pytest.mark.slow
@pytest.mark.parametrize("kwargs", [EXECUTORS[1], EXECUTORS[2]])
def test_workers_are_recycled_after_max_tasks_per_child(kwargs):
    recycled = run_sweep(
        cases_module.worker_pid, Grid(k=list(range(8))), max_tasks_per_child=2, **kwargs
    )
    per_pid = Counter(recycled.metric("pid").astype(int))
    assert max(per_pid.values()) <= 2 and len(per_pid) >= 4
    kept = run_sweep(
        cases_module.worker_pid, Grid(k=list(range(8))), max_tasks_per_child=None, **kwargs
    )
    assert len(set(kept.metric("pid").astype(int))) <= 2


# --- engine details -------------------------------------------------------------------


def test_fixed_parameters_reach_every_case_and_the_table(tmp_path):
    result = run_sweep(
        cases_module.closed_form, Grid(x=[1.0, 2.0]), tmp_path, executor="serial", fixed={"y": 0.5}
    )
    np.testing.assert_array_equal(result.metric("f"), [2.5, 5.5])
    assert [r["y"] for r in _rows(tmp_path / "cases.csv")] == ["0.5", "0.5"]


def test_metric_named_like_a_parameter_fails_that_case_only():
    result = run_sweep(
        cases_module.sleeper, Grid(k=[1.0]), executor="serial", fixed={"delay": 0.0, "k2": 7}
    )
    assert result.status == ["error"] and "collide" in result[0].error


def test_accessors_reject_unknown_names_and_progress_goes_to_stderr(capsys):
    result = run_sweep(
        cases_module.closed_form,
        Grid(x=[1.0], y=[2.0]),
        executor="serial",
        progress=True,
        label="demo sweep",
    )
    assert "demo sweep" in capsys.readouterr().err
    with pytest.raises(WorkbenchInputError, match="metric = 'nope'"):
        result.metric("nope")
    assert math.isclose(result.metric("f")[0], 7.0)


def test_dask_without_dask_installed_says_how_to_get_it(monkeypatch):
    import builtins

    from workbench.errors import WorkbenchInputError
    from workbench.sweeps.engine import make_executor

    real_import = builtins.__import__

    def no_distributed(name, *args, **kwargs):
        if name == "distributed" or name.startswith("distributed."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_distributed)
    with pytest.raises(WorkbenchInputError, match=r"dask = 'local:2': .*pip install '\.\[dask\]'"):
        make_executor(dask="local:2")


def test_a_failed_case_raises_naming_the_counts_and_the_failed_cases():
    from workbench.errors import StudyIncomplete
    from workbench.sweeps.results import CaseRecord, SweepResult

    def record(index, status, error=""):
        return CaseRecord(index, f"c{index}", {"k": index}, {"f": 1.0}, status, error, 0.0)

    ok, bad = record(0, "ok"), record(1, "error", "ValueError: x")
    SweepResult([ok], ()).raise_if_failed("demo")  # nothing failed: no exception
    with pytest.raises(StudyIncomplete) as error:
        SweepResult([ok, bad], ()).raise_if_failed("demo")
    assert str(error.value) == (
        "demo: 2 cases: 1 ok, 1 error; failed: c1 (error); first error: ValueError: x "
        "(the finished cases are kept; tracebacks in errors.txt)"
    )
    assert error.value.summary["complete"] is False
    assert error.value.summary["cases"]["c0"] == {
        "params": {"k": 0},
        "status": "ok",
        "error": "",
        "metrics": {"f": 1.0},
    }
    many = [ok] + [record(i, "diverged", "NaN") for i in range(1, 8)]
    with pytest.raises(
        StudyIncomplete, match=r"failed: c1 \(diverged\), .*c5 \(diverged\) and 2 more;"
    ):
        SweepResult(many, ()).raise_if_failed("demo")
