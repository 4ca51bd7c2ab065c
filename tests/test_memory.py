"""Repeated runs in one process hold their memory: a notebook or a long-lived service that
runs a chapter again and again must not run out (workbench.systems.lifetime says what made
every built Diagram immortal, and what keeps it collectable)."""

import gc
import importlib
import json
import pkgutil
import subprocess
import sys
import weakref
from pathlib import Path

import pytest
from pydrake.systems.framework import LeafSystem

import workbench
import workbench.diagrams
from workbench.systems.lifetime import weak_method

ROOT = Path(__file__).resolve().parent.parent

#: One scenario per chapter; 8 runs of 0.05 s each, the first 2 a warm-up (imports, the
#: contact calibration's cache, generated meshes). RSS is read after glibc has handed its free
#: heap back: a free arena's worth can otherwise appear at any one run and weigh on a slope
#: over six (benchmarks/bench_memory.py).
SCENARIOS = ("puma-sphere-position", "mango-carry", "snake-tunnel-lab")
RUNS, WARMUP, DURATION = 8, 2, 0.05
LIMIT_MB_PER_RUN = 5.0

_CHILD = """
import json, sys
from benchmarks.bench_memory import growth_per_run, repeated_runs
rss = repeated_runs(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), trim=True)
print(json.dumps({"rss": rss, "growth": growth_per_run(rss, int(sys.argv[4]))}))
"""


@pytest.mark.slow
def test_repeated_runs_hold_their_memory():
    # One fresh interpreter per chapter, started together: each heap is its own, and the
    # three take the wall time of the slowest.
    children = {
        name: subprocess.Popen(
            [sys.executable, "-c", _CHILD, name, str(RUNS), str(DURATION), str(WARMUP)],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name in SCENARIOS
    }
    growth = {}
    for name, child in children.items():
        out, err = child.communicate(timeout=300)
        assert child.returncode == 0, f"{name}: {err[-2000:]}"
        result = json.loads(out.strip().splitlines()[-1])
        growth[name] = result["growth"]
        rss = ", ".join(f"{x:.0f}" for x in result["rss"])
        print(f"{name}: {result['growth']:.3f} MB per run (RSS {rss} MB)")
    over = {name: g for name, g in growth.items() if g > LIMIT_MB_PER_RUN}
    assert not over, f"RSS grows by more than {LIMIT_MB_PER_RUN} MB per run: {over}"


def _leaf_system_classes() -> list[type]:
    for package in (workbench, workbench.diagrams):
        for module in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if not module.name.startswith("workbench.studies"):
                importlib.import_module(module.name)
    found, todo = [], [LeafSystem]
    while todo:
        cls = todo.pop()
        for sub in cls.__subclasses__():
            todo.append(sub)
            if sub.__module__.startswith("workbench."):
                found.append(sub)
    return found


def test_every_workbench_leaf_system_declares_slots():
    # Without `__slots__` in a class, CPython 3.11 gives its instances a second dict visit
    # in the collector, and no Diagram holding one is ever freed.
    classes = _leaf_system_classes()
    assert len(classes) >= 12
    missing = [
        f"{c.__module__}.{c.__qualname__}"
        for c in classes
        for k in c.__mro__[: c.__mro__.index(LeafSystem)]
        if "__slots__" not in vars(k)
    ]
    assert not missing, f"LeafSystems without __slots__ = (): {missing}"


class _Counter(LeafSystem):
    __slots__ = ()

    def __init__(self):
        super().__init__()
        self.calls = 0
        self.DeclareVectorOutputPort("y", 1, weak_method(self._calc))

    def _calc(self, context, output):
        self.calls += 1
        output.SetAtIndex(0, float(self.calls))


def test_weak_method_calc_computes_and_lets_its_system_go():
    system = _Counter()
    context = system.CreateDefaultContext()
    assert system.get_output_port().Eval(context)[0] == 1.0
    assert system.calls == 1
    spy = weakref.finalize(system, lambda: None)
    del system, context
    gc.collect()
    assert not spy.alive
