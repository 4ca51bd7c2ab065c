"""Studies end to end (quick mode): files written, and the physics they report."""

import json
import math

import pytest

from workbench.studies import get_study


def _files(folder):
    return {p.name for p in folder.iterdir()}


@pytest.mark.slow
def test_puma_force_position_vs_force_control(tmp_path):
    study = get_study("puma-force")
    out = tmp_path / "puma-force"
    summary = study.run(out, quick=True, executor="process:2")
    assert {"cases.csv", "force.png", "tool_joint.png", "summary.json", "series"} <= _files(out)
    assert json.loads((out / "summary.json").read_text())["study"] == "puma-force"
    p, f = (
        summary["cases"]["position/kelvin_voigt"],
        summary["cases"]["position_force/kelvin_voigt"],
    )
    # Position control: mid-chord the straight segment runs x1 = (R − h)(1 − cos(φ/2)) deeper
    # than the knots, so law (9) peaks near c·(h + x1) (its damping term adds a little).
    R, h, phi, c = 0.12, 0.005, math.pi / 6, 10000.0
    x1 = (R - h) * (1 - math.cos(phi / 2))
    assert p["peak_normal_force_N"] == pytest.approx(c * (h + x1), rel=0.1)
    assert p["min_normal_force_N"] == pytest.approx(c * h, rel=0.1)
    # Position–force control holds f_d far better, with the tool joint doing the work.
    assert f["max_rel_error"] < 0.1 < 1.0 < p["max_rel_error"]
    assert f["tool_stroke_range_mm"] == pytest.approx(x1 * 1e3, rel=0.25)
    claim = study.claims(summary)[0]
    assert claim.claim == "C2" and "kelvin_voigt" in claim.ours


@pytest.mark.slow
def test_puma_breathing_force_control_beats_position_control(tmp_path):
    study = get_study("puma-breathing")
    out = tmp_path / "b"
    summary = study.run(
        out, quick=True, executor="process:2", overrides={"path.traverse_time": 2.0}
    )
    assert {"cases.csv", "error_map.png", "force_examples.png", "summary.json"} <= _files(out)
    by_key = {(c["mode"], c["amplitude_mm"], c["frequency_hz"]): c for c in summary["cases"]}
    for (mode, a, f), case in by_key.items():
        if mode == "position":
            for forced in ("position_force", "position_force_relative"):
                assert by_key[(forced, a, f)]["max_rel_error"] < 0.5 * case["max_rel_error"]
    # Where breathing dominates the error (3 mm), the ideal relative sensor beats the tool's
    # own: the law's damping term no longer fights the tissue's motion. (At 1 mm the arm's own
    # motion errs as much, and the two add with either sign.)
    for f in (0.25, 0.5):
        assert (
            by_key[("position_force_relative", 3.0, f)]["max_rel_error"]
            < by_key[("position_force", 3.0, f)]["max_rel_error"]
        )
    # Position control: breathing of a mm into a 2 mm immersion changes the force by ~c·a.
    small = by_key[("position", 1.0, 0.25)]
    assert small["max_rel_error"] == pytest.approx(10000.0 * 0.001 / 20.0, rel=0.3)
    # The tissue breathes along the normal at the arc's middle knot; the inhale peaks at
    # t = 1 s, as the 2 s traverse leaves the first knot, 45° away: law (9) then gives
    # c·(h + a·cos 45°).
    assert by_key[("position", 3.0, 0.25)]["peak_normal_force_N"] == pytest.approx(
        10000.0 * (0.002 + 0.003 * math.cos(math.pi / 4)), rel=0.1
    )
    # Under force control the tool never loses the tissue.
    assert by_key[("position_force", 3.0, 0.25)]["out_of_contact_share"] == 0.0


def broken_case(params):
    """A study case that always raises (module level, so the sweep engine can import it)."""
    raise RuntimeError("boom")


def test_failed_study_leaves_nothing(tmp_path, monkeypatch):
    import workbench.studies.puma_force as puma_force

    monkeypatch.setattr(puma_force, "case", broken_case)
    with pytest.raises(Exception, match="boom"):
        puma_force.run(tmp_path / "puma-force", quick=True, executor="serial")
    assert not (tmp_path / "puma-force").exists()
    assert [p for p in tmp_path.iterdir() if not p.name.startswith(".")] == []
