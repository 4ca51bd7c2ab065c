"""The calibration cache on disk: a stored shape is the measured one bit for bit, a broken or
foreign entry is measured again, and any input that shapes the mesh names another entry."""

from __future__ import annotations

import json

import pytest

from workbench.contact import calibration
from workbench.contact.config import TOOL_SPHERE_RADIUS
from workbench.contact.surfaces import SphereSurface

SURFACE = SphereSurface()
MESH = (None, 0.01, 0.01, 0.01, 0.04)  # coarse hints: a quick probe


@pytest.fixture
def shape_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_CACHE", str(tmp_path))
    calibration._cached_hydroelastic_shape.cache_clear()
    yield tmp_path / "calibration"
    calibration._cached_hydroelastic_shape.cache_clear()


def _shape(mesh=MESH, depth=0.002):
    calibration._cached_hydroelastic_shape.cache_clear()  # as a new process would
    return calibration._cached_hydroelastic_shape(SURFACE, TOOL_SPHERE_RADIUS, depth, mesh)


def test_a_stored_shape_is_the_measured_one(shape_cache, monkeypatch):
    measured = calibration._measure_hydroelastic_shapes(SURFACE, TOOL_SPHERE_RADIUS, [0.002], MESH)[
        0
    ]
    assert _shape() == measured and len(list(shape_cache.glob("*.json"))) == 1

    def fail(*args):
        raise AssertionError("measured again")

    monkeypatch.setattr(calibration, "_measure_hydroelastic_shapes", fail)
    assert _shape() == measured  # from the file


@pytest.mark.parametrize(
    "damage",
    [
        lambda text: text[: len(text) // 2],
        lambda text: json.dumps({**json.loads(text), "key": "0" * 64}),
        lambda text: json.dumps({**json.loads(text), "force_per_modulus": -1.0}),
        lambda text: json.dumps({**json.loads(text), "stiffness_per_modulus": "1"}),
    ],
)
def test_a_broken_entry_is_measured_again(shape_cache, damage):
    measured = _shape()
    (path,) = shape_cache.glob("*.json")
    path.write_text(damage(path.read_text()))
    assert _shape() == measured
    assert json.loads(path.read_text())["force_per_modulus"] == measured[0]


def test_every_input_names_its_own_entry(shape_cache):
    path = calibration._shape_cache_path
    base = path(SURFACE, TOOL_SPHERE_RADIUS, 0.002, MESH)
    others = [
        path(SphereSurface(radius=0.1), TOOL_SPHERE_RADIUS, 0.002, MESH),
        path(SURFACE, 0.02, 0.002, MESH),
        path(SURFACE, TOOL_SPHERE_RADIUS, 0.003, MESH),
        path(SURFACE, TOOL_SPHERE_RADIUS, 0.002, (0.05, *MESH[1:])),
        path(SURFACE, TOOL_SPHERE_RADIUS, 0.002, (None, 0.0075, *MESH[2:])),
    ]
    assert len({base, *others}) == 1 + len(others)


def test_a_source_edit_or_another_drake_names_another_entry(shape_cache, monkeypatch):
    before = calibration._shape_cache_path(SURFACE, TOOL_SPHERE_RADIUS, 0.002, MESH)
    monkeypatch.setattr(calibration, "_drake_version", lambda: "0.0.0")
    assert calibration._shape_cache_path(SURFACE, TOOL_SPHERE_RADIUS, 0.002, MESH) != before
    monkeypatch.undo()
    monkeypatch.setenv("WORKBENCH_CACHE", str(shape_cache.parent))
    import workbench.sweeps.cache as cases

    monkeypatch.setattr(cases, "code_digest", lambda: "edited")
    assert calibration._shape_cache_path(SURFACE, TOOL_SPHERE_RADIUS, 0.002, MESH) != before


def test_moduli_at_many_depths_are_each_depths_own_and_share_the_cache(shape_cache):
    from workbench.contact.config import ContactConfig

    config = ContactConfig(tissue_resolution_hint=0.01, tool_resolution_hint=0.01)
    depths = [0.001, 0.002, 0.004]
    one = calibration.calibrate_hydroelastic_modulus(
        SURFACE, TOOL_SPHERE_RADIUS, 0.002, 1.0e4, config
    )  # measured alone, stored
    many = calibration.calibrate_hydroelastic_moduli(
        SURFACE, TOOL_SPHERE_RADIUS, depths, 1.0e4, config
    )  # two measured on one probe, one read back
    assert len(list(shape_cache.glob("*.json"))) == 3 and many[1] == one
    calibration._cached_hydroelastic_shape.cache_clear()
    alone = [
        calibration.calibrate_hydroelastic_modulus(SURFACE, TOOL_SPHERE_RADIUS, d, 1.0e4, config)
        for d in depths
    ]
    assert many.tolist() == alone
    fresh = [
        1.0e4
        * d
        / calibration._measure_hydroelastic_shapes(SURFACE, TOOL_SPHERE_RADIUS, [d], MESH)[0][0]
        for d in depths
    ]
    assert many.tolist() == fresh  # each its own fresh probe's, bit for bit
