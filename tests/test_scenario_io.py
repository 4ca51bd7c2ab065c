"""Typed scenario loading: overrides and the one-line messages for bad input."""

from dataclasses import dataclass, field

import pytest

from workbench.errors import WorkbenchInputError
from workbench.scenario_io import load_scenario, parse_overrides


@dataclass
class Inner:
    depth: float = 0.002
    model: str = "a"

    def validate(self):
        if self.depth < 0:
            raise WorkbenchInputError(f"inner.depth = {self.depth}: a depth >= 0")


@dataclass
class Outer:
    time_step: float = 0.001
    inner: Inner = field(default_factory=Inner)

    def validate(self):
        self.inner.validate()


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("time_step: 0.002\ninner:\n  model: b\n")
    return path


def test_file_and_overrides(scenario_file):
    s = load_scenario(Outer, scenario_file, parse_overrides(["inner.depth=0.005"]))
    assert s.time_step == 0.002 and s.inner.model == "b" and s.inner.depth == 0.005


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["inner.dept=1"], r"--set key = 'inner.dept'.*allowed: depth, model"),
        (["nope=1"], r"'nope' is not a field.*allowed: time_step, inner"),
        (["inner.depth=-1"], r"inner.depth = -1"),
        (["inner.depth=deep"], r"inner.depth = .deep.: expected a number"),
        (["time_step.x=1"], r"'time_step' has no sub-fields"),
        (["novalue"], r"expected key=value"),
    ],
)
def test_bad_overrides(scenario_file, overrides, message):
    with pytest.raises(WorkbenchInputError, match=message):
        load_scenario(Outer, scenario_file, parse_overrides(overrides))


@pytest.mark.parametrize(
    "text, message",
    [
        ("inner: [1\n", "malformed YAML"),
        ("inner:\n  colour: red\n", r"scenario key = 'inner.colour'.*allowed: depth, model"),
        ("time_step: fast\n", "time_step = .fast.: expected a number"),
        ("- 1\n- 2\n", "YAML mapping"),
    ],
)
def test_bad_files(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(WorkbenchInputError, match=message):
        load_scenario(Outer, path)
    assert "\n" not in str(pytest.raises(WorkbenchInputError, load_scenario, Outer, path).value)


def test_missing_file(tmp_path):
    with pytest.raises(WorkbenchInputError, match="cannot be read"):
        load_scenario(Outer, tmp_path / "missing.yaml")


def test_numpy_override_values_are_accepted(scenario_file):
    import numpy as np

    s = load_scenario(
        Outer,
        scenario_file,
        {"inner.depth": np.float64(0.004), "time_step": np.linspace(0, 1, 3)[1]},
    )
    assert s.inner.depth == 0.004 and s.time_step == 0.5 and type(s.inner.depth) is float


def test_exponent_without_a_dot_is_a_number(scenario_file):
    s = load_scenario(Outer, scenario_file, parse_overrides(["inner.depth=3e-3", "time_step=1e-3"]))
    assert s.inner.depth == 0.003 and s.time_step == 0.001


def test_empty_file_is_all_defaults(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("")
    assert load_scenario(Outer, path) == Outer()


def test_overrides_are_typed_by_the_fields_they_name():
    from workbench.diagrams import get_scenario
    from workbench.scenario_io import typed_overrides

    schema = get_scenario("mango-carry").schema
    raw = parse_overrides(
        ["drive.stroke_gains.k_p=3e1", "path.travel=[1e-1, 2e-1]", "drive.kind=ideal", "nope.x=1e3"]
    )
    assert raw["drive.stroke_gains.k_p"] == "3e1"  # YAML 1.1 reads it as a string
    typed = typed_overrides(schema, raw)
    assert typed["drive.stroke_gains.k_p"] == 30.0
    assert typed["path.travel"] == [0.1, 0.2]
    assert typed["drive.kind"] == "ideal" and typed["nope.x"] == "1e3"  # left to the loader
