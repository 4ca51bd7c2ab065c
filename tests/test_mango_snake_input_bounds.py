"""Chapters 2 and 3 take any input: it runs, or it ends before any simulation in one line on
stderr naming the parameter, its value and what is allowed (exit 2), fast. Every numeric field
declares a lower and an upper bound in its `quantity(...)`, and the registered scenarios and
the values the studies sweep lie inside them."""

from __future__ import annotations

import copy
import dataclasses
import functools
import time
import types
import typing

import pytest

from workbench.cli import main
from workbench.diagrams import get_scenario, scenarios
from workbench.diagrams.mango_scenario import MangoScenario
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.errors import WorkbenchInputError
from workbench.fields import field_range
from workbench.planning.tunnel import TUNNELS, TunnelConfig
from workbench.scenario_io import read_mapping

# A refusal does no work: far under this on an idle machine (benchmarks/bench_refusals.py
# measures it); the bound only catches a hang or a simulation run on shared CI machines.
REFUSAL_S = 5.0

SCHEMAS = {"mango": MangoScenario, "snake": SnakeScenario, "tunnel file": TunnelConfig}
POINT_LISTS = {(TunnelConfig, "wall_a"), (TunnelConfig, "wall_b"), (TunnelConfig, "corners")}
"""Lists of [x, y] points: bounded point by point (workbench.planning.tunnel.EXTENT) and in
count (MAX_POINTS), not by a `quantity`."""
UNIT_DIRECTION = {(TunnelConfig, "exit_heading")}
"""A direction of any length: bounded entry by entry (EXTENT) in `check_tunnel`."""


# --- every numeric field, found by walking the schemas ----------------------------------------


def _unwrap(hint):
    """(inner type, is_list) of a hint, through Optional."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        hint = args[0] if len(args) == 1 else hint
    if typing.get_origin(hint) is list:
        (item,) = typing.get_args(hint)
        return item, True
    return hint, False


def numeric_fields(schema: type, prefix: str = ""):
    """(schema, field name, dotted key) of every int or float field (or list of them) of
    `schema` and the dataclasses it nests (a list of them as `name[]`); Drake's own config
    structs (plant, simulator, a base Transform) are checked by workbench.drake_configs."""
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        inner, is_list = _unwrap(hints[f.name])
        if dataclasses.is_dataclass(inner):
            yield from numeric_fields(inner, f"{prefix}{f.name}{'[]' if is_list else ''}.")
        elif inner in (int, float) or (typing.get_origin(inner) is list and is_list):
            yield schema, f.name, f"{prefix}{f.name}"


FIELDS = [(chapter, *row) for chapter, schema in SCHEMAS.items() for row in numeric_fields(schema)]


def test_the_walk_finds_the_fields_of_every_nested_config():
    keys = {key for _, _, _, key in FIELDS}
    assert {"drive.pneumatic.air.temperature", "drive.pneumatic.cylinder.bore"} <= keys
    assert {"drive.pneumatic.valve.nominal_pressure_drop", "drive.stroke_gains.k_p"} <= keys
    assert {"robots[].grasp", "robots[].elbow", "path.start", "log_period", "gravity"} <= keys
    assert {"arm.links", "arm.link_radius", "tunnel.wall_height", "path.radius"} <= keys
    assert {"motion.reference_period", "contact.friction", "wall_a", "link_length"} <= keys


@pytest.mark.parametrize(
    "schema, name", [(s, n) for _, s, n, _ in FIELDS], ids=[f"{c}:{k}" for c, _, _, k in FIELDS]
)
def test_every_numeric_field_declares_both_bounds(schema, name):
    if (schema, name) in POINT_LISTS | UNIT_DIRECTION:
        return
    bounds = field_range(schema, name)
    assert bounds is not None, f"{schema.__name__}.{name} has no quantity(...) range"
    assert bounds.above is not None or bounds.at_least is not None, "no lower bound"
    assert bounds.below is not None or bounds.at_most is not None, "no upper bound"
    default = next(f for f in dataclasses.fields(schema) if f.name == name).default
    if isinstance(default, (int, float)) and not isinstance(default, bool):
        assert bounds.admits(float(default)), f"the default {default} is outside its own range"


# --- out-of-range values, one per side of every ranged field ----------------------------------


def _outside(bounds) -> list:
    """A value just below the lower bound and one just above the upper, and the far ends."""
    low = bounds.above if bounds.above is not None else bounds.at_least
    high = bounds.below if bounds.below is not None else bounds.at_most
    if bounds.integer:
        return [low - 1 if bounds.at_least is not None else low, high + 1, 10**9]
    below = low if bounds.above is not None else low - max(abs(low) * 0.01, 1e-9)
    above = high if bounds.below is not None else high + max(abs(high) * 0.01, 1e-9)
    return [below, above, 1e308, -1e308]


SCENARIO_OF = {"mango": "mango-carry", "snake": "snake-tunnel-lab"}


def _override_cases():
    for chapter, schema, name, key in FIELDS:
        bounds = field_range(schema, name)
        if chapter not in SCENARIO_OF or bounds is None:
            continue
        for value in _outside(bounds):
            yield chapter, key, value


OVERRIDE_CASES = list(_override_cases())


def _robots_with(name: str, value) -> list[dict]:
    """mango-carry-3's robots, the first one's field `name` set to `value`."""
    robots = read_mapping(get_scenario("mango-carry-3").file)["robots"]
    robots[0][name] = value
    return robots


@pytest.mark.parametrize(
    "chapter, key, value", OVERRIDE_CASES, ids=[f"{k}={v!r}" for _, k, v in OVERRIDE_CASES]
)
def test_a_value_outside_its_range_is_one_line_naming_the_key(chapter, key, value):
    if key.startswith("robots[]."):
        name = key.split(".", 1)[1]
        entry, named = get_scenario("mango-carry-3"), f"robots[0].{name}"
        given = [value] * 3 if name == "grasp" else value
        overrides = {"robots": _robots_with(name, given)}
    else:
        entry, named = get_scenario(SCENARIO_OF[chapter]), key
        current = _current(entry.load(), key)
        given = [value] * max(len(current), 1) if isinstance(current, list) else value
        overrides = {key: given}
    if isinstance(given, list):
        named = f"{named}[0]"
    with pytest.raises(WorkbenchInputError) as error:
        entry.load(overrides)
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith(f"{named} = "), message


def _current(scenario, key: str):
    value = scenario
    for part in key.split("."):
        value = getattr(value, part)
    return value


# --- the inputs a review found broken, through the command line -------------------------------


@pytest.fixture(scope="module", autouse=True)
def _imported():
    """The chapters' modules imported once, so a case's time is its own checks."""
    for name in SCENARIO_OF.values():
        assert get_scenario(name).chapter.schema is not None


BROKEN = [
    ("snake-tunnel-lab", "arm.links=1000000", "arm.links"),
    ("snake-tunnel-lab", "motion.hold_time=1e308", "motion.hold_time"),
    ("snake-tunnel-lab", "path.hold_time=1e308", "path.hold_time"),
    ("snake-tunnel-lab", "gravity=1e308", "gravity"),
    ("snake-tunnel-lab", "arm.link_mass=1e308", "arm.link_mass"),
    ("mango-carry", "drive.pneumatic.air.temperature=1e308", "drive.pneumatic.air.temperature"),
    ("mango-carry", "drive.pneumatic.air.temperature=1e-300", "drive.pneumatic.air.temperature"),
    (
        "mango-carry",
        "drive.pneumatic.valve.nominal_pressure_drop=1e-300",
        "drive.pneumatic.valve.nominal_pressure_drop",
    ),
    ("mango-carry", "drive.pneumatic.cylinder.bore=1e308", "drive.pneumatic.cylinder.bore"),
    ("snake-tunnel-lab", "tunnel.wall_height=1e308", "tunnel.wall_height"),
    ("snake-tunnel-lab", "arm.link_radius=1e-300", "arm.link_radius"),
    # Gains, masses, pressures and friction at 1e308 or 1e-300.
    ("mango-carry", "drive.stroke_gains.k_p=1e308", "drive.stroke_gains.k_p"),
    ("mango-carry", "drive.stroke_gains.k_p=1e-300", "drive.stroke_gains.k_p"),
    ("mango-carry", "drive.stroke_gains.k_i=1e308", "drive.stroke_gains.k_i"),
    ("mango-carry", "drive.ideal.kp=[1e308, 2000]", "drive.ideal.kp[0]"),
    ("mango-carry", "drive.z.kp=1e-300", "drive.z.kp"),
    ("mango-carry", "gravity=1e308", "gravity"),
    (
        "mango-carry",
        "drive.pneumatic.air.supply_pressure_gauge=1e308",
        "drive.pneumatic.air.supply_pressure_gauge",
    ),
    (
        "mango-carry",
        "drive.pneumatic.air.atmospheric_pressure=1e-300",
        "drive.pneumatic.air.atmospheric_pressure",
    ),
    (
        "mango-carry",
        "drive.pneumatic.cylinder.coulomb_friction=1e308",
        "drive.pneumatic.cylinder.coulomb_friction",
    ),
    (
        "mango-carry",
        "drive.pneumatic.cylinder.viscous_friction=1e308",
        "drive.pneumatic.cylinder.viscous_friction",
    ),
    (
        "mango-carry",
        "drive.pneumatic.cylinder.dead_volume_cap=1e-300",
        "drive.pneumatic.cylinder.dead_volume_cap",
    ),
    ("snake-tunnel-lab", "arm.carriage_mass=1e-300", "arm.carriage_mass"),
    ("snake-tunnel-lab", "drive.natural_frequency=1e-300", "drive.natural_frequency"),
    ("snake-tunnel-lab", "drive.damping_ratio=1e308", "drive.damping_ratio"),
    ("snake-tunnel-lab", "contact.friction=1e308", "contact.friction"),
    ("snake-tunnel-lab", "contact.hydroelastic_modulus=1e-300", "contact.hydroelastic_modulus"),
    # Times and periods that would plan or log for ever.
    ("snake-tunnel-lab", "motion.reference_period=1e-300", "motion.reference_period"),
    ("snake-tunnel-lab", "log_period=1e-300", "log_period"),
    ("mango-carry", "path.duration=1e-300", "path.duration"),
    ("mango-carry", "duration=1e-300", "duration"),
    ("mango-carry", "log_period=1e-300", "log_period"),
]


def _run_cli(capsys, name: str, *settings: str) -> tuple[int, str, str, float]:
    argv = ["run", name]
    for setting in settings:
        argv += ["--set", setting]
    start = time.perf_counter()
    code = main(argv)
    elapsed = time.perf_counter() - start
    out, err = capsys.readouterr()
    return code, out, err, elapsed


def _assert_one_line(code, out, err, elapsed, key):
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and err.startswith("workbench: error: "), err
    assert key in err and "Traceback" not in err, err
    assert elapsed < REFUSAL_S, f"{elapsed:.2f} s"


@pytest.mark.parametrize("name, setting, key", BROKEN, ids=[s for _, s, _ in BROKEN])
def test_a_broken_input_is_one_line_and_exit_2(capsys, name, setting, key):
    _assert_one_line(*_run_cli(capsys, name, setting), key)


def test_the_sample_count_caps_name_the_period(capsys):
    # A long run of a many-link arm at a fine period: planned, it would take hours.
    settings = ["arm.links=200", "duration=600", "motion.reference_period=0.0001"]
    code, out, err, elapsed = _run_cli(capsys, "snake-tunnel-lab", *settings)
    _assert_one_line(code, out, err, elapsed, "motion.reference_period = 0.0001: at least")
    settings = ["duration=600", "log_period=0.001"]
    code, out, err, elapsed = _run_cli(capsys, "snake-tunnel-um", *settings)
    _assert_one_line(code, out, err, elapsed, "log_period = 0.001: at least")
    settings = ["duration=120", "plant.time_step=0.0002", "log_period=0.0002", "drive.substeps=1"]
    code, out, err, elapsed = _run_cli(capsys, "mango-carry", *settings)
    _assert_one_line(code, out, err, elapsed, "log_period = 0.0002: at least 0.00024 s")


def test_too_many_robots_is_one_line(capsys):
    robots = read_mapping(get_scenario("mango-carry-3").file)["robots"]
    with pytest.raises(WorkbenchInputError, match=r"^robots = '9 robots': at most 8$"):
        get_scenario("mango-carry-3").load({"robots": robots * 3})
    far = [dict(robots[0], base={"translation": [1e308, 0.0, 0.0]}), *robots[1:]]
    with pytest.raises(WorkbenchInputError, match=r"^robots\[0\]\.base\.translation = "):
        get_scenario("mango-carry-3").load({"robots": far})


GOOD = (TUNNELS / "appendix2.yaml").read_text()
TUNNEL_FILES = {
    "ragged_point": (GOOD.replace("wall_b: [[0.08, 0.14]", "wall_b: [[0.08]"), "tunnel.wall_b[0]"),
    "three_numbers": ("wall_a: [[1, 2, 3], [0, 0]]\n", "tunnel.wall_a[0] = [1, 2, 3]"),
    "null_corner": (GOOD.replace("corners: [[0.08, 0.0]", "corners: [null"), "tunnel.corners[0]"),
    "string_point": ("wall_a: [[x, 0], [0, 0]]\n", "tunnel.wall_a[0]"),
    "huge_coordinate": (GOOD.replace("-0.16, 0.16", "1e308, 0.16", 1), "tunnel.wall_a[0]"),
    "nan_coordinate": (GOOD.replace("-0.16, 0.16", ".nan, 0.16", 1), "tunnel.wall_a[0]"),
    "km_scale": (GOOD.replace("-0.16, 0.16", "-1600.0, 0.16", 1), "tunnel.wall_a[0]"),
    "huge_heading": (
        GOOD.replace("exit_heading: [0.0, 1.0]", "exit_heading: [1e308, 1e308]"),
        "tunnel.exit_heading",
    ),
    "zero_heading": (
        GOOD.replace("exit_heading: [0.0, 1.0]", "exit_heading: [0.0, 0.0]"),
        "tunnel.exit_heading",
    ),
    "huge_link": (GOOD.replace("link_length: 0.1", "link_length: 1e308"), "tunnel.link_length"),
    "null_link": (GOOD.replace("link_length: 0.1", "link_length: null"), "tunnel.link_length"),
    "scalar_wall": ("wall_a: 5\n", "tunnel.wall_a = 5"),
    "many_points": (
        "wall_a: [" + ", ".join(f"[{i % 10}, 0]" for i in range(10_000)) + "]\n",
        "tunnel.wall_a = 10000 points: must be a list of 2 to 200 points",
    ),
    "too_large": (
        "wall_a: [" + ", ".join(f"[{i}e-3, 0]" for i in range(20_000)) + "]\n",
        "a file of at most 100000 bytes",
    ),
    "empty": ("", "tunnel file = 'empty.yaml': empty"),
    "comments_only": ("# nothing here\n", "empty"),
    "a_list": ("- 1\n- 2\n", "a YAML mapping"),
    "tab_in_a_value": (GOOD.replace("link_length: 0.1", "link_length:\t0.1"), "malformed YAML"),
}


@pytest.mark.parametrize("case", sorted(TUNNEL_FILES))
def test_an_odd_tunnel_file_is_one_line_and_exit_2(tmp_path, capsys, case):
    content, key = TUNNEL_FILES[case]
    path = tmp_path / ("empty.yaml" if case == "empty" else f"{case}.yaml")
    path.write_text(content)
    _assert_one_line(*_run_cli(capsys, "snake-tunnel-lab", f"tunnel.name={path}"), key)


@pytest.mark.parametrize("name", [".", "/", "x" * 300, '"\\t"', "a/b/c"])
def test_a_tunnel_name_no_file_can_have_is_one_line(capsys, name):
    _assert_one_line(*_run_cli(capsys, "snake-tunnel-lab", f"tunnel.name={name}"), "tunnel file")


def test_a_wall_of_the_most_vertices_is_checked_fast():
    # Every pair of segments is compared: 200 vertices a wall take a few milliseconds.
    from workbench.planning.tunnel import MAX_POINTS, check_tunnel

    xs = [10.0 * i / (MAX_POINTS - 1) for i in range(MAX_POINTS)]
    tunnel = TunnelConfig(
        wall_a=[[x, 0.0] for x in xs],
        wall_b=[[x, 1.0] for x in xs],
        corners=[[0.0, 0.0], [10.0, 1.0]],
        link_length=0.1,
    )
    start = time.perf_counter()
    check_tunnel(tunnel)
    assert time.perf_counter() - start < 0.5


# --- the registered scenarios and the studies' values lie inside the bounds -------------------

CHAPTER_2_3 = sorted(n for n, e in scenarios().items() if e.chapter_name in ("mango", "snake"))


def test_chapters_2_and_3_have_their_scenarios():
    assert {"mango-carry", "mango-carry-3", "snake-tunnel-lab", "snake-tunnel-um"} <= set(
        CHAPTER_2_3
    )


@pytest.mark.parametrize("name", CHAPTER_2_3)
def test_every_registered_scenario_loads(name):
    get_scenario(name).load()


def _study_cases():
    """(scenario, overrides) of every case the chapter-2/3 studies load."""
    from workbench.planning.tangent_arc import appendix2_radii
    from workbench.pneumatic_params import StrokeControllerGains
    from workbench.studies import mango_carry, mango_sweep, snake_links, snake_tunnel
    from workbench.studies.snake_tunnel_jumps import REFINE

    for quick in (False, True):
        settings = mango_carry.QUICK if quick else {}
        for _, case in mango_carry.CASES:
            yield mango_carry.SCENARIO, {**settings, **case}
    gains = StrokeControllerGains()
    durations = set(mango_sweep.DURATIONS) | set(mango_sweep.QUICK_DURATIONS)
    supplies = set(mango_sweep.SUPPLY_GAUGE) | set(mango_sweep.QUICK_SUPPLY_GAUGE)
    for scale in set(mango_sweep.GAIN_SCALES) | set(mango_sweep.QUICK_GAIN_SCALES):
        for duration in durations:
            for supply in supplies:
                yield (
                    mango_sweep.SCENARIO,
                    {
                        **mango_sweep.FIXED,
                        "path.duration": duration,
                        "drive.pneumatic.air.supply_pressure_gauge": supply,
                        "drive.stroke_gains.k_p": gains.k_p * scale,
                        "drive.stroke_gains.k_d": gains.k_d * scale,
                    },
                )
    for n in set(snake_links.LINKS) | set(snake_links.QUICK_LINKS):
        for radius in appendix2_radii(0.1):
            for gravity in snake_links.GRAVITIES:
                overrides = {"arm.links": n, "path.radius": float(radius)}
                yield snake_links.SCENARIO, {**overrides, "gravity_direction": gravity}
    for name in snake_tunnel.SCENARIOS.values():
        period = get_scenario(name).load().motion.reference_period
        for gravity in snake_tunnel.GRAVITIES:
            for fold in snake_tunnel.STARTS.values():
                overrides = {"gravity_direction": gravity, "path.fold": fold}
                yield name, overrides
                yield name, {**overrides, "motion.reference_period": period / REFINE}


STUDY_CASES = list(_study_cases())


@functools.cache
def _loaded(name: str):
    return get_scenario(name).load()


def _validated(name: str, overrides: dict) -> None:
    """The scenario with `overrides` set and validated: what `load` checks, without reading
    the file again for each of the hundreds of cases."""
    scenario = copy.deepcopy(_loaded(name))
    for key, value in overrides.items():
        *parents, last = key.split(".")
        node = scenario
        for part in parents:
            node = getattr(node, part)
        setattr(node, last, value)
    scenario.validate()


def test_the_studies_values_lie_inside_the_bounds():
    for name, overrides in STUDY_CASES:
        try:
            _validated(name, overrides)
        except WorkbenchInputError as e:
            pytest.fail(f"{name} {overrides}: {e}")
    assert len(STUDY_CASES) > 400
    with pytest.raises(WorkbenchInputError, match=r"^arm\.links = 201: "):
        _validated("snake-tunnel-lab", {"arm.links": 201})  # the check is not vacuous


@pytest.mark.parametrize(
    "name, overrides",
    [STUDY_CASES[0], STUDY_CASES[-1], max(STUDY_CASES, key=lambda c: c[1].get("arm.links", 0))],
)
def test_a_study_case_loads_through_the_overrides(name, overrides):
    get_scenario(name).load(overrides)


@pytest.mark.parametrize("name", ["mango-carry", "mango-carry-3", "snake-tunnel-lab"])
def test_the_registered_scenarios_plan(name):
    get_scenario(name).check()
