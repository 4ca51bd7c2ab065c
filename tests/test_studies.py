"""Studies end to end (quick mode): files written, and the physics they report."""

import copy
import json
import math

import pytest

from workbench.claims import CELL_LIMIT
from workbench.studies import get_study


def _files(folder):
    return {p.name for p in folder.iterdir()}


def _assert_links_exist(claim, out):
    """Links are relative to the reports folder, the parent of the study's folder."""
    assert claim.links
    for link in claim.links:
        assert (out.parent / link).is_file(), link


@pytest.fixture(scope="module")
def puma_force_run(tmp_path_factory):
    study = get_study("puma-force")
    out = tmp_path_factory.mktemp("reports") / "puma-force"
    return study, out, study.run(out, quick=True, executor="process:2")


@pytest.fixture(scope="module")
def puma_position_run(tmp_path_factory):
    study = get_study("puma-position")
    out = tmp_path_factory.mktemp("reports") / "puma-position"
    return study, out, study.run(out, quick=True, executor="serial")


@pytest.mark.slow
def test_puma_position_claim_c1(puma_position_run):
    from workbench.studies import puma_position

    study, out, summary = puma_position_run
    (claim,) = study.claims(summary)
    assert claim.claim == "C1" and claim.verdict == "✓"
    assert len(claim.ours) < CELL_LIMIT and "\n" not in claim.ours
    assert [(c.case, c.comparison, c.threshold) for c in claim.checks] == [
        (case, "<=", puma_position.NEARLY_CONSTANT)
        for case in ("sphere_hydroelastic", "sphere_kelvin_voigt")
    ]
    for check in claim.checks:
        f = summary["cases"][check.case]["metrics"]["normal_force_N"]
        assert check.measured == pytest.approx(
            max(f["max"] - f["mean"], f["mean"] - f["min"]) / f["mean"]
        )
    assert "c·h" in claim.detail and claim.criterion
    _assert_links_exist(claim, out)


@pytest.mark.slow
def test_puma_position_claim_c1_fails_with_a_spread_force(puma_position_run):
    from workbench.studies import puma_position

    study, _, summary = puma_position_run
    (before,) = study.claims(summary)
    assert before.checks[0].passed
    flipped = copy.deepcopy(summary)
    f = flipped["cases"][before.checks[0].case]["metrics"]["normal_force_N"]
    f["max"] = f["mean"] * (1 + 2 * puma_position.NEARLY_CONSTANT)
    (after,) = study.claims(flipped)
    assert not after.checks[0].passed
    assert [c.passed for c in after.checks[1:]] == [c.passed for c in before.checks[1:]]
    assert after.verdict != before.verdict


@pytest.mark.slow
def test_puma_force_position_vs_force_control(puma_force_run):
    study, out, summary = puma_force_run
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


@pytest.mark.slow
def test_puma_force_claim_c2(puma_force_run):
    from workbench.studies import puma_force

    study, out, summary = puma_force_run
    (claim,) = study.claims(summary)
    assert claim.claim == "C2" and claim.verdict == "✓"
    assert len(claim.ours) < CELL_LIMIT and "kelvin_voigt" in claim.ours
    # Judged on Kelvin–Voigt only; quick runs have no hydroelastic case to report.
    assert [(c.case, c.comparison) for c in claim.checks] == [
        ("position/kelvin_voigt", "in"),
        ("position_force/kelvin_voigt", "<="),
    ]
    position, forced = claim.checks
    band = puma_force.POSITION_ERROR_TOLERANCE * puma_force.POSITION_ERROR_CLAIM
    assert position.threshold == pytest.approx(
        (puma_force.POSITION_ERROR_CLAIM - band, puma_force.POSITION_ERROR_CLAIM + band)
    )
    assert forced.threshold == puma_force.FORCE_ERROR_CLAIM
    for check in claim.checks:
        assert check.quantity.startswith("max |f − f_d| / f_d")
        assert check.measured == summary["cases"][check.case]["max_rel_error"]
    assert "RMS" in claim.detail
    _assert_links_exist(claim, out)


@pytest.mark.slow
def test_puma_force_claim_c2_fails_with_a_large_force_error(puma_force_run):
    from workbench.studies import puma_force

    study, _, summary = puma_force_run
    (before,) = study.claims(summary)
    assert before.checks[1].passed
    flipped = copy.deepcopy(summary)
    flipped["cases"]["position_force/kelvin_voigt"]["max_rel_error"] = (
        2 * puma_force.FORCE_ERROR_CLAIM
    )
    (after,) = study.claims(flipped)
    assert not after.checks[1].passed and after.checks[0].passed == before.checks[0].passed
    assert after.verdict != before.verdict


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


def test_a_study_whose_every_case_fails_says_so_in_its_folder(tmp_path, monkeypatch):
    import workbench.studies.puma_force as puma_force
    from workbench.errors import StudyIncomplete

    monkeypatch.setattr(puma_force, "case", broken_case)
    with pytest.raises(StudyIncomplete, match="boom"):
        puma_force.run(tmp_path / "puma-force", quick=True, executor="serial")
    summary = json.loads((tmp_path / "puma-force" / "summary.json").read_text())
    assert summary["complete"] is False
    assert {c["status"] for c in summary["cases"].values()} == {"error"}
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".")] == []
