"""Chapter 1's input contract: every value either runs or ends, before any simulation, in one
line naming the parameter, its value and what is allowed (exit code 2).

Every numeric field of the PUMA schema declares a lower and an upper bound with its unit in
its `quantity(...)`; the cross-field checks (mesh sizes, knot spacing, sample counts) sit in
the configs' `validate`. The registered scenarios and every case the chapter-1 studies sweep
stay inside the bounds.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing

import numpy as np
import pytest

from workbench.cli import main
from workbench.contact.config import MAX_MESH_ELEMENTS, TOOL_SPHERE_RADIUS, ContactConfig
from workbench.contact.meshes import (
    slab_tetrahedron_count,
    slab_vertices_and_tetrahedra,
    sphere_mesh_element_count,
)
from workbench.diagrams import ScenarioEntry, get_scenario, scenarios
from workbench.diagrams.puma_scenario import PumaScenario
from workbench.errors import WorkbenchInputError
from workbench.fields import Range, field_range

PUMA_SCENARIOS = sorted(n for n, e in scenarios().items() if e.chapter_name == "puma")


@pytest.fixture(autouse=True)
def no_simulation(monkeypatch):
    """A refused input must be refused before the Diagram is built or run."""

    def simulate(self, *args, **kwargs):
        raise AssertionError(f"{self.name} was simulated: the input was not refused on loading")

    monkeypatch.setattr(ScenarioEntry, "simulate", simulate)


def _run(capsys, *argv: str) -> tuple[int, list[str]]:
    code = main(list(argv))
    return code, capsys.readouterr().err.strip().splitlines()


# --- every numeric field is bounded on both sides ----------------------------------------------


def _numeric_entry_type(annotation) -> type | None:
    """int or float for a numeric field (also Optional, or a list of them), else None."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union:
        return _numeric_entry_type(args[0]) if len(args) == 1 else None
    if typing.get_origin(annotation) is list:
        return _numeric_entry_type(args[0])
    return annotation if annotation in (int, float) else None


def _numeric_fields(schema: type, prefix: str = ""):
    """(dotted key, schema, field name, entry type, is a list) of every numeric field of the
    dataclass `schema` and its nested dataclasses. Drake's own structs (plant, simulator,
    robot_base) are checked by `workbench.drake_configs`, not by ranges."""
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        annotation = hints[f.name]
        if dataclasses.is_dataclass(annotation):
            yield from _numeric_fields(annotation, f"{prefix}{f.name}.")
            continue
        entry = _numeric_entry_type(annotation)
        if entry is not None:
            is_list = typing.get_origin(annotation) is list
            yield f"{prefix}{f.name}", schema, f.name, entry, is_list


NUMERIC_FIELDS = list(_numeric_fields(PumaScenario))


def test_the_walk_finds_the_fields_of_every_nested_config():
    keys = {key for key, *_ in NUMERIC_FIELDS}
    assert {"duration", "gravity", "log_period", "path.arc_angle", "path.section_start"} <= keys
    assert {"contact.slab_spacing", "drive.b1", "tool.standoff", "breathing.frequency"} <= keys
    assert {"force_control.k_pf", "force_control.k_vf", "path.knots"} <= keys
    assert len(keys) >= 41


@pytest.mark.parametrize(
    "key, schema, name, entry, is_list", NUMERIC_FIELDS, ids=[f[0] for f in NUMERIC_FIELDS]
)
def test_every_numeric_field_declares_a_unit_and_both_bounds(key, schema, name, entry, is_list):
    bounds = field_range(schema, name)
    assert isinstance(bounds, Range), f"{key} has no quantity(...) range"
    low = bounds.above if bounds.above is not None else bounds.at_least
    high = bounds.below if bounds.below is not None else bounds.at_most
    assert low is not None and high is not None, f"{key}: {bounds.describe()}"
    assert math.isfinite(low) and math.isfinite(high) and low < high, key
    assert bounds.integer == (entry is int), key
    default = getattr(schema(), name)
    for value in default if is_list else [default]:
        assert value is None or bounds.admits(float(value)), f"{key}'s default {value}"


# --- out-of-range values, field by field, through the command line -----------------------------


def _outside(bounds: Range) -> list:
    """A value just past each bound, and the extremes a typo gives."""
    low = bounds.above if bounds.above is not None else bounds.at_least
    high = bounds.below if bounds.below is not None else bounds.at_most
    if bounds.integer:
        return [int(low) - 1, int(high) + 1]
    values = [
        low if bounds.above is not None else low - max(abs(low), 1e-3),
        high if bounds.below is not None else high + max(abs(high), 1e-3),
        1e308,
        -1e308,
    ]
    if low > 0:
        values.append(1e-300)  # "positive" is not enough: a meaningless value of that sign
    return [float(v) for v in values if not bounds.admits(float(v))]


def _yaml(value) -> str:
    return repr(value) if not isinstance(value, list) else "[" + ",".join(map(repr, value)) + "]"


def _field_cases():
    for key, schema, name, _, is_list in NUMERIC_FIELDS:
        default = getattr(schema(), name)
        for bad in _outside(field_range(schema, name)):
            if is_list:
                yield key, [bad, *default[1:]], f"{key}[0] = "
            else:
                yield key, bad, f"{key} = "


FIELD_CASES = list(_field_cases())


@pytest.mark.parametrize(
    "key, value, named", FIELD_CASES, ids=[f"{k}={_yaml(v)}" for k, v, _ in FIELD_CASES]
)
def test_an_out_of_range_value_is_one_line_naming_the_field(capsys, key, value, named):
    code, err = _run(capsys, "run", "puma-sphere-force", "--set", f"{key}={_yaml(value)}")
    assert code == 2 and len(err) == 1, err
    assert named in err[0] and ": a" in err[0], err[0]


# --- the inputs a review found broken -----------------------------------------------------------

SIX = ",".join(["4000"] * 5)


def _sets(*items: str) -> list[str]:
    return [arg for item in items for arg in ("--set", item)]


BROKEN = [
    # Aborted the process (free(): invalid pointer): knots 0 apart, a spline over NaN.
    (
        "puma-sphere-breathing",
        [*_sets("path.arc_angle=1e-300"), "--duration", "0.2"],
        "path.arc_angle",
    ),
    (
        "puma-sphere-position",
        [*_sets("path.arc_angle=1e-300"), "--duration", "0.2"],
        "path.arc_angle",
    ),
    ("puma-sphere-position", _sets("path.knots=1000", "path.arc_angle=0.05"), "path.arc_angle"),
    ("puma-zsurface-position", _sets("path.section_end=[0.0,0.35]"), "path.section_end"),
    # Hung: meshes of 10⁵–10¹⁸ elements, 10³⁰⁸ IK samples, a loop over 10³⁰⁰ samples.
    ("puma-sphere-force", _sets("contact.tissue_resolution_hint=1e-300"), "tissue_resolution_hint"),
    ("puma-sphere-force", _sets("contact.tissue_resolution_hint=0.001"), "tissue_resolution_hint"),
    ("puma-sphere-force", _sets("contact.tool_resolution_hint=0.0002"), "tool_resolution_hint"),
    ("puma-sphere-force", _sets("path.hold_time=1e308"), "path.hold_time"),
    ("puma-sphere-force", _sets("path.sample_period=1e-300"), "path.sample_period"),
    (
        "puma-sphere-force",
        _sets("path.sample_period=0.0001", "path.hold_time=100"),
        "sample_period",
    ),
    ("puma-sphere-force", _sets("contact.slab_spacing=1e-300"), "contact.slab_spacing"),
    ("puma-zsurface-force", _sets("contact.slab_spacing=0.002"), "contact.slab_spacing"),
    ("puma-sphere-force", _sets("log_period=0.001", "duration=3000"), "log_period"),
    # Tracebacks: Drake's assertion on an infinite PD gain; huge and tiny times.
    ("puma-sphere-force", _sets(f"drive.b1=[1e308,{SIX}]"), "drive.b1[0]"),
    ("puma-sphere-force", _sets(f"drive.k1=[{SIX},1e308]"), "drive.k1[5]"),
    ("puma-sphere-force", _sets("path.traverse_time=1e308"), "path.traverse_time"),
    ("puma-sphere-force", _sets("path.approach_time=1e-300"), "path.approach_time"),
    ("puma-sphere-force", _sets("force_control.switch_time=1e308"), "force_control.switch_time"),
    ("puma-sphere-force", _sets("duration=1e-300"), "duration"),
    ("puma-sphere-breathing", _sets("breathing.frequency=1e308"), "breathing.frequency"),
    # Accepted, though meaningless (a run logging 1e304 N).
    ("puma-sphere-force", _sets("force_control.k_pf=1e308"), "force_control.k_pf"),
    ("puma-sphere-force", _sets("force_control.k_vf=1e308"), "force_control.k_vf"),
    ("puma-sphere-force", _sets("force_control.desired_force=1e308"), "desired_force"),
    ("puma-sphere-force", _sets("force_control.desired_force=1e-300"), "desired_force"),
    ("puma-sphere-force", _sets("force_control.environment_stiffness=1e-300"), "environment"),
    ("puma-sphere-force", _sets("contact.stiffness=1e308"), "contact.stiffness"),
    ("puma-sphere-force", _sets("contact.stiffness=1e-300"), "contact.stiffness"),
    ("puma-sphere-force", _sets("tool.preload=1e308"), "tool.preload"),
    ("puma-sphere-force", _sets("tool.preload=1e-300"), "tool.preload"),
    ("puma-sphere-force", _sets("contact.friction=1e308"), "contact.friction"),
    ("puma-sphere-force", _sets("gravity=1e308"), "gravity"),
    ("puma-sphere-force", _sets("gravity=1e-300"), "gravity"),
    # NaN in a list field.
    ("puma-zsurface-force", _sets("path.section_start=[.nan,.nan]"), "path.section_start[0]"),
    ("puma-sphere-force", _sets(f"drive.b2=[{SIX},.nan]"), "drive.b2[5]"),
]


@pytest.mark.parametrize(
    "name, args, key", BROKEN, ids=[" ".join(a[1::2] or a) for _, a, _ in BROKEN]
)
def test_a_broken_input_now_ends_in_one_line_naming_it(capsys, name, args, key):
    code, err = _run(capsys, "run", name, *args)
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("workbench: error: ") and key in err[0], err[0]


# --- the cross-field checks ---------------------------------------------------------------------


def test_the_mesh_counts_are_the_meshes_drake_and_the_slab_writer_build():
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddRigidHydroelasticProperties,
        GeometryInstance,
        ProximityProperties,
        SceneGraph,
        Sphere,
    )
    from pydrake.math import RigidTransform

    for radius, hint, soft in [(0.12, 0.005, True), (0.12, 0.04, True), (0.03, 0.005, False)]:
        scene_graph = SceneGraph()
        source = scene_graph.RegisterSource("bounds")
        instance = GeometryInstance(RigidTransform(), Sphere(radius), "sphere")
        properties = ProximityProperties()
        if soft:
            AddCompliantHydroelasticProperties(hint, 1e6, properties)
        else:
            AddRigidHydroelasticProperties(hint, properties)
        instance.set_proximity_properties(properties)
        mesh = scene_graph.model_inspector().maybe_get_hydroelastic_mesh(
            scene_graph.RegisterAnchoredGeometry(source, instance)
        )
        count = mesh.num_elements() if soft else mesh.num_triangles()
        assert sphere_mesh_element_count(radius, hint) == count
    from workbench.studies.puma_tissue import Z_PATCH

    _, tets = slab_vertices_and_tetrahedra(Z_PATCH, 0.04, 0.03)
    assert slab_tetrahedron_count(Z_PATCH, 0.03) == len(tets)


def test_the_mesh_caps_admit_the_defaults_and_the_benchmarks_finest_meshes():
    from workbench.contact.surfaces import SphereSurface, ZSurface

    sphere, zsurface = SphereSurface(), ZSurface()
    ContactConfig().validate(sphere)
    ContactConfig().validate(zsurface)
    # benchmarks/bench_contact_resolution.py: tissue hints to 2.5 mm, tool hints to 1 mm.
    ContactConfig(tissue_resolution_hint=0.0025, tool_resolution_hint=0.001).validate(sphere)
    assert sphere_mesh_element_count(sphere.radius, 0.0025) <= MAX_MESH_ELEMENTS
    assert sphere_mesh_element_count(TOOL_SPHERE_RADIUS, 0.0005) <= MAX_MESH_ELEMENTS
    # Point contact builds no mesh: its hint is only range-checked.
    ContactConfig(model="kelvin_voigt", tissue_resolution_hint=0.001).validate(sphere)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            {"path.knots": 1000, "path.arc_angle": 0.05},
            r"path\.arc_angle = 0\.05: an arc whose 1000",
        ),
        ({"path.knots": 2, "path.arc_angle": 1e-3}, None),  # 0.12 mm apart: allowed
        ({"log_period": 0.001, "duration": 600.0}, r"log_period = 0\.001: .* 500,000 log samples"),
        ({"log_period": 0.002, "duration": 600.0}, None),
        (
            {"path.sample_period": 0.001, "path.hold_time": 100.0},
            r"path\.sample_period = .*100,000",
        ),
        (
            {"contact.tissue_resolution_hint": 0.0014},
            r"at most 150,000 tetrahedra in the R = 0\.12",
        ),
        ({"contact.tissue_resolution_hint": 0.0015}, None),
        ({"tool.standoff": 0.03}, r"tool\.standoff = 0\.03: in \[0, tool\.stroke = 0\.03\) m"),
        ({"plant.time_step": 0.002, "log_period": 0.001}, r"log_period = 0\.001: .*time_step"),
    ],
)
def test_cross_field_checks(overrides, message):
    entry = get_scenario("puma-sphere-position")
    if message is None:
        entry.load(overrides)
        return
    with pytest.raises(WorkbenchInputError, match=message):
        entry.load(overrides)


def test_the_zsurface_section_must_span_its_knots():
    entry = get_scenario("puma-zsurface-position")
    message = r"path\.section_end = \[0\.0, 0\.35005\]: a section from .* 0\.1 mm apart"
    with pytest.raises(WorkbenchInputError, match=message):
        entry.load({"path.section_end": [0.0, 0.35005], "path.knots": 2})
    entry.load({"path.section_end": [0.0, 0.3502], "path.knots": 2})


def test_the_slab_cap_names_the_zsurface_spacing():
    entry = get_scenario("puma-zsurface-position")
    with pytest.raises(
        WorkbenchInputError, match=r"contact\.slab_spacing = 0\.009: .* 150,000 tet"
    ):
        entry.load({"contact.slab_spacing": 0.009})
    entry.load({"contact.slab_spacing": 0.0098})
    # The sphere builds no slab: the spacing is only range-checked there.
    get_scenario("puma-sphere-position").load({"contact.slab_spacing": 0.001})


# --- what the registered scenarios and the chapter-1 studies use stays inside ------------------


@pytest.mark.parametrize("name", PUMA_SCENARIOS)
def test_every_registered_scenario_loads(name):
    assert isinstance(get_scenario(name).load(), PumaScenario)


def _study_cases():
    """(study, scenario, overrides) of every case the chapter-1 studies run."""
    from workbench.studies import (
        puma_breathing,
        puma_force,
        puma_force_gains,
        puma_knots,
        puma_position,
    )

    for _, scenario, overrides in puma_position.CASES:
        yield "puma-position", scenario, overrides
        yield "puma-position", scenario, {**puma_position.QUICK, **overrides}
    for mode in puma_force.MODES:
        for model in puma_force.MODELS:
            for extra in ({}, puma_force.QUICK):
                yield (
                    "puma-force",
                    puma_force.SCENARIO,
                    {
                        **extra,
                        "contact.model": model,
                        "force_control.enabled": mode == "position_force",
                    },
                )
    for mode in puma_breathing.MODES:
        for amplitude in puma_breathing.AMPLITUDES_MM:
            for frequency in puma_breathing.FREQUENCIES_HZ:
                yield (
                    "puma-breathing",
                    puma_breathing.SCENARIO,
                    {
                        "breathing.amplitude": amplitude * 1e-3,
                        "breathing.frequency": frequency,
                        "force_control.enabled": mode != "position",
                        "force_control.velocity_sensor": "relative"
                        if mode.endswith("relative")
                        else "tool",
                    },
                )
    gains = puma_force_gains
    pairs = [(k, 1.0) for k in gains.K_PF] + [(k, z) for k in gains.ZETA_K_PF for z in gains.ZETAS]
    for k_pf, zeta in pairs:
        for damping in (0.0, ContactConfig().damping):  # undamped and the text's tissue
            step = {
                **gains.STEP,
                "force_control.k_pf": k_pf,
                "force_control.k_vf": zeta * 2.0 * math.sqrt(k_pf),
                "contact.damping": damping,
            }
            # A case loads twice: as the study sets it, then with its record (at most
            # RECORD_MAX after the switch) as duration and dwell.
            longest = step["force_control.switch_time"] + gains.RECORD_MAX
            yield "puma-force-gains", gains.SCENARIO, step
            yield (
                "puma-force-gains",
                gains.SCENARIO,
                {**step, "duration": longest, "path.dwell_time": longest},
            )
    for n in sorted({*puma_knots.SEGMENTS, *puma_knots.QUICK_SEGMENTS}):
        for _, model, friction in puma_knots.GROUPS:
            yield "puma-knots", puma_knots.SCENARIO, puma_knots.case_overrides(n, model, friction)


STUDY_CASES = list(_study_cases())


def test_the_study_case_lists_were_found():
    studies = {study for study, _, _ in STUDY_CASES}
    assert studies == {
        "puma-position",
        "puma-force",
        "puma-breathing",
        "puma-force-gains",
        "puma-knots",
    }
    assert len(STUDY_CASES) > 100


def test_every_chapter_1_study_case_loads():
    entries = {name: get_scenario(name) for name in {n for _, n, _ in STUDY_CASES}}
    for study, scenario, overrides in STUDY_CASES:
        try:
            entries[scenario].load(overrides)
        except Exception as e:  # noqa: BLE001 - name the case that fails
            pytest.fail(f"{study}: {scenario} with {overrides}: {e}")


def test_the_studies_extreme_paths_plan():
    # Planning checks what loading cannot (reach, IK branch, sample steps): the gains study's
    # short arc with its longest dwell, and the knots study's fewest and most knots.
    gains = [o for s, _, o in STUDY_CASES if s == "puma-force-gains"]
    knots = [o for s, _, o in STUDY_CASES if s == "puma-knots"]
    get_scenario("puma-sphere-force").check(max(gains, key=lambda o: o.get("duration", 0.0)))
    for pick in (min, max):
        get_scenario("puma-sphere-position").check(pick(knots, key=lambda o: o["path.knots"]))


def test_the_tissue_studys_contact_configs_are_inside_the_bounds():
    from workbench.studies import puma_tissue

    for _, params in puma_tissue._cases(False, puma_tissue.THICKNESS):
        fields = {
            k.removeprefix("contact."): v for k, v in params.items() if k.startswith("contact.")
        }
        config = ContactConfig(**fields)
        if params["tool_hint"] is not None:
            config = dataclasses.replace(config, tool_resolution_hint=params["tool_hint"])
        config.validate(puma_tissue.SURFACES[params["surface"]])
    depth = field_range(ContactConfig, "operating_depth")
    for depths in puma_tissue.OPERATING_DEPTHS.values():
        assert all(depth.admits(float(d)) for d in np.asarray(depths)), depths
