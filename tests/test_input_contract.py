"""The input contract, drawn at random: any value for any field of any chapter's scenario,
given through the command line, either runs or ends in one line on stderr and exit 2; no
traceback, no signal, no hang."""

import os
import time

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench.cli import main
from workbench.diagrams import get_scenario
from workbench.scenario_io import _fields, _item_schema, _nested_schema

# CI draws the same examples every run; WORKBENCH_FUZZ=1 draws new ones for a search.
DERANDOMIZE = os.environ.get("WORKBENCH_FUZZ") != "1"

SCENARIOS = {"puma": "puma-sphere-position", "mango": "mango-carry", "snake": "snake-tunnel-lab"}


def _leaf_keys(schema: type, prefix: str = "") -> list[str]:
    """The dotted key of every field of `schema` and its nested configs (lists of mappings,
    like `robots`, are set whole)."""
    keys = []
    for name, field_type in _fields(schema).items():
        nested = _nested_schema(field_type)
        if nested is not None and _item_schema(field_type) is None:
            keys += _leaf_keys(nested, f"{prefix}{name}.")
        else:
            keys.append(f"{prefix}{name}")
    return keys


KEYS = {chapter: _leaf_keys(get_scenario(name).schema) for chapter, name in SCENARIOS.items()}

_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1.0, 1e308, -1e308, 1e-300, -1e-300, 0.5, 3.0, 1e6]),
    st.integers(min_value=-(10**12), max_value=10**12),
)
_scalars = st.one_of(_numbers, st.booleans(), st.none(), st.text(max_size=12))
VALUES = st.one_of(
    _scalars,
    st.lists(_numbers, max_size=8),
    st.dictionaries(st.sampled_from(["x", "kp", "deg", "translation"]), _scalars, max_size=2),
    st.lists(st.lists(_numbers, max_size=3), max_size=3),
)


def _yaml(value) -> str:
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6)
    return text.removesuffix("\n").removesuffix("\n...").strip()


@pytest.mark.slow
@pytest.mark.parametrize("chapter", list(SCENARIOS))
@settings(
    max_examples=60,
    deadline=None,
    derandomize=DERANDOMIZE,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_any_value_for_any_field_runs_or_is_one_line_and_exit_2(chapter, data, capsys):
    key = data.draw(st.sampled_from(KEYS[chapter]), label="key")
    value = data.draw(VALUES, label="value")
    argv = ["run", SCENARIOS[chapter], "--set", f"{key}={_yaml(value)}"]
    if key != "duration":
        argv += ["--set", "duration=0.01"]
    start = time.perf_counter()
    code = main(argv)
    elapsed = time.perf_counter() - start
    out, err = capsys.readouterr()
    assert code in (0, 2), (argv, code, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("workbench: error: "), (argv, err)
        assert "Traceback" not in err
        if "diverged" not in err:
            assert elapsed < 10.0, (argv, elapsed)  # refused before any simulation
    else:
        assert out.startswith(f"{SCENARIOS[chapter]}: simulated ") and err == "", (argv, err)
