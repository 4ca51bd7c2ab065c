"""Sweep workers start on the allocator a Drake step wants (`workbench.sweeps.allocator`):
tcmalloc where the system has it, else glibc's deep thread cache; the user's choice and
WORKBENCH_MALLOC=system are kept; the parent's own environment is left as it was; and the
numbers of a simulated case are the same bit for bit."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from workbench.sweeps import Grid, allocator, run_sweep
from workbench.sweeps._selftest import environment


@pytest.mark.parametrize(
    "environ, tcmalloc, expected",
    [
        ({}, "/lib/libtcmalloc_minimal.so.4", {"LD_PRELOAD": "/lib/libtcmalloc_minimal.so.4"}),
        ({"LD_PRELOAD": "/x.so"}, "t.so", {"LD_PRELOAD": "/x.so:t.so"}),
        ({}, None, {"GLIBC_TUNABLES": allocator.TCACHE}),
        ({"GLIBC_TUNABLES": "a=1"}, None, {"GLIBC_TUNABLES": f"a=1:{allocator.TCACHE}"}),
        ({"GLIBC_TUNABLES": "glibc.malloc.tcache_count=7"}, None, {}),
        ({"LD_PRELOAD": "/usr/lib/libjemalloc.so.2"}, "t.so", {}),
        ({"WORKBENCH_MALLOC": "system"}, "t.so", {}),
    ],
)
def test_the_worker_environment(monkeypatch, environ, tcmalloc, expected):
    monkeypatch.setattr(allocator, "_tcmalloc", lambda: tcmalloc)
    monkeypatch.setattr(allocator.sys, "platform", "linux")
    assert allocator.worker_environment(environ) == expected


def test_process_workers_get_it_and_the_parent_keeps_its_own(tmp_path):
    before = dict(os.environ)
    expected = allocator.worker_environment()
    result = run_sweep(environment, Grid(k=[0, 1]), None, executor="process:2")
    for record in result.records:
        assert record.metrics["pid"] != os.getpid()
        assert record.metrics["ld_preload"] == expected.get("LD_PRELOAD", "")
        if "GLIBC_TUNABLES" in expected:
            assert record.metrics["glibc_tunables"] == expected["GLIBC_TUNABLES"]
    assert dict(os.environ) == before


@pytest.mark.slow
def test_a_simulated_case_is_the_same_bit_for_bit_under_either_allocator(monkeypatch):
    from workbench.studies.puma_position import simulate_case

    settings = {"contact.model": "kelvin_voigt", "duration": 1.0, "path.hold_time": 0.05}
    space = [{"scenario": "puma-sphere-position", "overrides": json.dumps(settings)}]
    tuned = run_sweep(simulate_case, space, None, executor="process:1").records[0]
    monkeypatch.setenv("WORKBENCH_MALLOC", "system")
    plain = run_sweep(simulate_case, space, None, executor="process:1").records[0]
    assert tuned.ok and plain.ok and tuned.series.keys() == plain.series.keys()
    for name, values in plain.series.items():
        assert np.array_equal(values, tuned.series[name]), name
