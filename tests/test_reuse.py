"""What sweep cases share: the plan cache (`workbench.reuse`) and parsed scenario files."""

import dataclasses

import numpy as np
import pytest

from workbench.diagrams import get_scenario
from workbench.diagrams.puma_station import PlanPumaPath
from workbench.reuse import ReprCache
from workbench.scenario_io import read_mapping


@dataclasses.dataclass
class _Made:
    values: np.ndarray
    label: str


def _counting_cache(maxsize=8):
    calls = []

    def make(*inputs):
        calls.append(inputs)
        return _Made(np.arange(3.0), str(len(calls)))

    return ReprCache(make, maxsize), calls


def test_equal_inputs_share_one_result_and_others_do_not():
    cache, calls = _counting_cache()
    a = cache(1.0, [2, 3], {"k": 0.5})
    assert cache(1.0, [2, 3], {"k": 0.5}) is a
    assert len(calls) == 1
    assert cache(1.0 + 1e-15, [2, 3], {"k": 0.5}) is not a  # floats compared exactly
    assert cache(1.0, (2, 3), {"k": 0.5}) is not a  # a tuple is not a list
    assert len(calls) == 3


def test_arrays_are_keyed_by_every_digit():
    """numpy's repr rounds to 8 digits; two poses that differ in the 12th are still two."""
    cache, calls = _counting_cache()
    X = np.eye(4)
    X[0, 3] = 0.1234567890123
    Y = X.copy()
    Y[0, 3] = 0.1234567890124
    assert repr(X) == repr(Y)
    assert cache(X) is not cache(Y)
    assert len(calls) == 2


def test_kept_results_are_read_only():
    cache, _ = _counting_cache()
    made = cache(1)
    with pytest.raises(ValueError, match="read-only"):
        made.values[0] = 5.0


def test_failures_and_unkeyable_inputs_are_not_kept():
    calls = []

    def make(x):
        calls.append(x)
        if isinstance(x, int) and x < 0:
            raise ValueError("negative")
        return x

    cache = ReprCache(make)
    for _ in range(2):
        with pytest.raises(ValueError):
            cache(-1)
    assert len(calls) == 2 and len(cache) == 0

    class Opaque:
        pass

    thing = Opaque()
    cache(thing)
    cache(thing)
    assert calls[-2:] == [thing, thing] and len(cache) == 0


def test_the_oldest_result_goes_first():
    cache, calls = _counting_cache(maxsize=2)
    a = cache(1)
    cache(2)
    assert cache(1) is a  # 1 is now the newest
    cache(3)  # evicts 2
    assert len(cache) == 2
    cache(2)
    assert len(calls) == 4
    assert cache(1) is not a  # evicted by 2


def test_a_gain_sweep_plans_once_and_a_path_change_replans():
    entry = get_scenario("puma-sphere-force")
    plan = PlanPumaPath(entry.load({"force_control.k_pf": 900.0}))
    assert PlanPumaPath(entry.load({"force_control.k_pf": 2500.0, "contact.damping": 0.0})) is plan
    deeper = PlanPumaPath(entry.load({"path.depth": 0.006}))
    assert deeper is not plan
    assert not np.allclose(deeper.p_WTip, plan.p_WTip)
    assert not plan.q.flags.writeable and not plan.times.flags.writeable


def test_a_rewritten_scenario_file_is_read_again(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("chapter: puma\nduration: 1.0\n")
    first = read_mapping(path)
    first["duration"] = 99.0  # the caller's copy; the next read is not changed by it
    assert read_mapping(path) == {"chapter": "puma", "duration": 1.0}
    path.write_text("chapter: puma\nduration: 2.0\n")  # same size, same instant
    assert read_mapping(path)["duration"] == 2.0
