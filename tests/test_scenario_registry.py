"""Every registered scenario, whatever its chapter, honours the contract the CLI relies on."""

import numpy as np
import pytest

from workbench.diagrams import get_scenario, scenarios


def _tiers(names):
    """Building a zSurface tissue's hydroelastic mesh takes ~17 s: those runs are the slow tier."""
    return [pytest.param(n, marks=pytest.mark.slow) if "zsurface" in n else n for n in names]


@pytest.mark.parametrize("name", _tiers(sorted(scenarios())))
def test_every_scenario_simulates_and_writes_columns(name):
    entry = get_scenario(name)
    assert entry.file.is_file() and entry.description
    run, built = entry.simulate(entry.load({"duration": 0.05}))
    assert 0.05 - 0.025 < run.t[-1] <= 0.05 + 1e-12
    assert built.diagram is not None and run.wall_time > 0
    columns = run.columns()
    assert list(columns)[0] == "t"
    lengths = {len(np.asarray(c)) for c in columns.values()}
    assert lengths == {len(run.t)}, {k: len(v) for k, v in columns.items()}
    assert all(np.all(np.isfinite(np.asarray(c, float))) for c in columns.values())
