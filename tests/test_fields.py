"""Numeric fields with their ranges as metadata (workbench/fields.py): `quantity` declares a
range, `check_fields` rejects a value outside it, NaN or ±inf with one line naming the key,
the value and the range; and every ranged field of the chapters' schemas rejects NaN."""

import dataclasses
from dataclasses import dataclass, field

import pytest

from workbench.diagrams import get_scenario
from workbench.errors import WorkbenchInputError
from workbench.fields import Range, check_fields, field_range, quantity

NAN, INF = float("nan"), float("inf")


@dataclass
class Inner:
    depth: float = quantity(0.002, "m", at_least=0.0, noun="depth")


@dataclass
class Sample:
    stroke: float = quantity(0.03, "m", above=0.0, at_most=0.1, noun="travel")
    load: float = quantity(1.0, "N", at_least=0.0, below=2.0, noun="force")
    k_vf: float | None = quantity(None, "1/s", at_least=0.0, noun="gain")
    count: int = quantity(3, at_least=1, at_most=10, integer=True)
    gains: list[float] = quantity(
        unit="V/rad", above=0.0, noun="gain", default_factory=lambda: [1.0, 2.0]
    )
    angle: float = quantity(0.0, "rad", noun="angle")
    plain: float = 5.0
    inner: Inner = field(default_factory=Inner)


def _message(prefix="s.", **values) -> str:
    with pytest.raises(WorkbenchInputError) as error:
        check_fields(Sample(**values), prefix)
    return str(error.value)


def test_defaults_pass_and_the_declared_default_is_the_fields():
    sample = Sample()
    check_fields(sample, "s.")
    assert (sample.stroke, sample.k_vf, sample.count, sample.gains) == (0.03, None, 3, [1.0, 2.0])
    assert Sample().gains is not sample.gains  # default_factory: a fresh list each time


def test_the_message_is_one_line_with_key_value_and_range():
    assert _message(stroke=0.5) == "s.stroke = 0.5: a travel in (0, 0.1] m"
    assert _message(load=2.0) == "s.load = 2.0: a force in [0, 2) N"
    assert _message(k_vf=-1.0) == "s.k_vf = -1.0: a finite gain ≥ 0 1/s"
    assert _message(count=0) == "s.count = 0: an integer in [1, 10]"
    assert _message(angle=NAN) == "s.angle = nan: a finite angle [rad]"
    assert _message("", stroke=0.0) == "stroke = 0.0: a travel in (0, 0.1] m"


@pytest.mark.parametrize(
    "name, inside, outside",
    [
        ("stroke", [1e-12, 0.05, 0.1], [0.0, -0.01, 0.1 + 1e-12]),  # (0, 0.1]
        ("load", [0.0, 1, 2.0 - 1e-12], [-1e-12, 2.0, 3.0]),  # [0, 2)
        ("k_vf", [0.0, 1e9], [-1e-9]),  # [0, ∞)
        ("angle", [-1e300, 0.0, 1e300], []),  # any finite number
    ],
)
def test_open_and_closed_bounds(name, inside, outside):
    for value in inside:
        check_fields(Sample(**{name: value}), "s.")
    for value in outside:
        assert _message(**{name: value}).startswith(f"s.{name} = {value!r}: ")


@pytest.mark.parametrize("name", ["stroke", "load", "k_vf", "count", "angle"])
@pytest.mark.parametrize("value", [NAN, INF, -INF])
def test_nan_and_infinities_are_rejected(name, value):
    message = _message(**{name: value})
    assert message.startswith(f"s.{name} = {value!r}: ")
    assert message == f"s.{name} = {value!r}: {field_range(Sample, name).describe()}"


@pytest.mark.parametrize("name, value", [("load", True), ("count", True), ("stroke", False)])
def test_a_bool_is_not_a_number(name, value):
    # True == 1 lies in [0, 2) and in [1, 10], yet a bool is refused.
    assert _message(**{name: value}).startswith(f"s.{name} = {value!r}: ")


def test_a_string_is_not_a_number():
    assert _message(stroke="0.05") == "s.stroke = '0.05': a travel in (0, 0.1] m"
    assert _message(gains=[1.0, "2"]) == "s.gains[1] = '2': a finite gain > 0 V/rad"


def test_list_entries_are_checked_one_by_one_and_named_by_index():
    check_fields(Sample(gains=[]), "s.")
    check_fields(Sample(gains=(0.5, 3.0)), "s.")
    assert _message(gains=[1.0, -1.0]) == "s.gains[1] = -1.0: a finite gain > 0 V/rad"
    assert _message(gains=[0.0, NAN]) == "s.gains[0] = 0.0: a finite gain > 0 V/rad"
    assert _message(gains=[1.0, INF]).startswith("s.gains[1] = inf: ")


def test_none_passes_for_an_optional_field():
    check_fields(Sample(k_vf=None), "s.")
    check_fields(Sample(k_vf=0.0), "s.")
    assert _message(k_vf=NAN).startswith("s.k_vf = nan: ")


def test_integer_fields_take_integers_only():
    for value in (1, 10):
        check_fields(Sample(count=value), "s.")
    for value in (2.0, 11, 0, -3):
        assert _message(count=value) == f"s.count = {value!r}: an integer in [1, 10]"
    check_fields(Sample(load=1), "s.")  # an int is a number for a float field


def test_the_first_bad_field_is_reported_and_unranged_or_nested_fields_are_not_checked():
    assert _message(stroke=0.0, load=-1.0).startswith("s.stroke = 0.0: ")
    check_fields(Sample(plain=NAN, inner=Inner(depth=-1.0)), "s.")  # not Sample's own ranges
    with pytest.raises(WorkbenchInputError, match=r"^s\.inner\.depth = -1\.0: a finite depth"):
        check_fields(Inner(depth=-1.0), "s.inner.")


def test_field_range_and_describe():
    assert field_range(Sample, "stroke") == Range("m", above=0.0, at_most=0.1, noun="travel")
    assert field_range(Sample, "plain") is None and field_range(Sample, "nope") is None
    assert Range("kg", above=0.0, noun="mass").describe() == "a finite mass > 0 kg"
    assert Range("s", at_most=1.0, noun="time").describe() == "a finite time ≤ 1 s"
    assert Range("", below=1.0, noun="ratio").describe() == "a finite ratio < 1"
    assert Range("m", noun="amplitude", at_least=0.0, at_most=0.02).describe() == (
        "an amplitude in [0, 0.02] m"
    )
    assert Range("m/s²", at_least=0.0).describe() == "a finite value ≥ 0 m/s²"


# --- every ranged field of the chapters' schemas ---------------------------------------------

ONE_PER_CHAPTER = ["puma-sphere-force", "mango-carry", "snake-tunnel-lab"]


def _ranged_keys(obj, prefix=""):
    """(dotted key, current value) of every field of `obj` and its nested configs that has a
    `quantity` range."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            yield from _ranged_keys(value, f"{prefix}{f.name}.")
        elif field_range(type(obj), f.name) is not None:
            yield f"{prefix}{f.name}", value


CASES = [
    (name, key, value)
    for name in ONE_PER_CHAPTER
    for key, value in _ranged_keys(get_scenario(name).load())
]


def test_the_chapters_declare_their_ranges():
    keys = {name: {key for n, key, _ in CASES if n == name} for name in ONE_PER_CHAPTER}
    assert {"duration", "gravity", "tool.stroke", "force_control.k_pf", "contact.stiffness"} <= (
        keys["puma-sphere-force"]
    )
    assert {"path.knots", "drive.b1", "breathing.amplitude"} <= keys["puma-sphere-force"]
    assert {"path.lift", "drive.z.kp", "drive.ideal.kp", "drive.substeps"} <= keys["mango-carry"]
    assert {"drive.pneumatic.air.gas_constant", "drive.stroke_gains.k_p"} <= keys["mango-carry"]
    assert {"arm.links", "arm.link_lengths", "motion.hold_time"} <= keys["snake-tunnel-lab"]
    assert {"drive.torque_limit", "contact.friction"} <= keys["snake-tunnel-lab"]


@pytest.mark.parametrize("name, key, value", CASES, ids=[f"{n}:{k}" for n, k, _ in CASES])
def test_every_ranged_field_rejects_nan_in_one_line_naming_its_key(name, key, value):
    # A list field gets NaN as its first entry (its length kept); a scalar gets NaN itself. An
    # integer field is refused by the loader ("expected an integer"), also naming the key.
    if isinstance(value, list):
        bad, named = [NAN, *value[1:]], f"{key}[0]"
    else:
        bad, named = NAN, key
    with pytest.raises(WorkbenchInputError) as error:
        get_scenario(name).load({key: bad})
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith(f"{named} = nan: "), message


@pytest.mark.parametrize(
    "name, key, value, message",
    [
        ("puma-sphere-force", "path.knots", 1, "path.knots = 1: an integer in [2, 1000]"),
        ("mango-carry", "drive.substeps", 101, "drive.substeps = 101: an integer in [1, 100]"),
        ("snake-tunnel-lab", "arm.links", 0, "arm.links = 0: an integer in [1, 200]"),
    ],
)
def test_integer_fields_of_the_schemas(name, key, value, message):
    # NaN is refused for them by the loader already ("expected an integer"); an integer out of
    # range by the field's own range.
    with pytest.raises(WorkbenchInputError) as error:
        get_scenario(name).load({key: value})
    assert str(error.value) == message
