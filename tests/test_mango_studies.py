"""The chapter-2 studies' quick runs write their files, with metrics that match the runs."""

import copy
import csv
import json

import numpy as np
import pytest

from workbench.claims import CELL_LIMIT, ClaimResult
from workbench.studies import mango_carry, mango_sweep


@pytest.fixture(scope="module")
def carry_quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reports") / mango_carry.NAME
    return out, mango_carry.run(out, quick=True)


@pytest.mark.slow
def test_mango_carry_quick(carry_quick):
    out, summary = carry_quick
    for name in (
        "summary.json",
        "timeseries.csv",
        "timeseries_ideal_lifted.csv",
        "body_and_strokes.png",
        "grasp_forces_mango1.png",
        "grasp_forces_mango2.png",
        "ox_forces_cases.png",
    ):
        assert (out / name).stat().st_size > 0, name
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["study"] == "mango-carry" and set(on_disk["cases"]) == {
        c for c, _ in mango_carry.CASES
    }
    # The closed forms of the quick 2.5 s move: a(0) = 6·0.37/2.5² m/s².
    assert on_disk["closed_forms"]["inertial_force_start_N"][0] == pytest.approx(
        0.6 * 6 * 0.37 / 2.5**2
    )
    lifted = summary["cases"]["ideal_lifted"]["metrics"]
    table = summary["cases"]["ideal_table"]["metrics"]

    # Off the table the grasps carry only m·a and the servos' internal force: far below the
    # friction the table adds.
    def peak(m):
        return max(abs(m["grasp_forces_N"][f"mango{i}_S_x"]["peak"]["value"]) for i in (1, 2))

    assert peak(lifted) < 0.6 < peak(table)
    # Along the grasp line x_G the two start peaks are equal and opposite (a squeeze).
    g = [lifted["grasp_forces_N"][f"mango{i}_G_x"]["start_peak"]["value"] for i in (1, 2)]
    assert g[0] * g[1] < 0 and abs(g[0] + g[1]) < 0.05 * abs(g[0])
    assert summary["cases"]["pneumatic_table"]["metrics"]["air"]["supplied_normal_litres"] > 0
    with open(out / "timeseries.csv") as f:
        header = next(csv.reader(f))
    assert {"t", "box_x", "fx_1", "fx_2", "q1_1", "p_cap1_1"} <= set(header)


@pytest.mark.slow
def test_mango_carry_claims(carry_quick):
    out, summary = carry_quick
    results = mango_carry.claims(summary)
    motion, forces = results
    assert all(isinstance(r, ClaimResult) for r in results)
    assert (motion.claim, forces.claim) == ("C5 motion", "C5 forces")
    # The ideal drive on the table tracks well within the bounds; no case gives the text's
    # mirrored ±1.6 N pair, but along the grasp line x_G the two start peaks have opposite
    # signs in every case.
    assert motion.verdict == "✓" and forces.verdict == "~"
    assert "reproduced by: no case" in forces.detail
    assert {(c.case, c.unit) for c in motion.checks} == {
        ("ideal_table", "mm"),
        ("ideal_table", "°"),
    }
    cases = [c for c, _ in mango_carry.CASES]
    assert [c.case for c in forces.checks] == [
        f"{case} in {{{frame}}}" for case in cases for frame in "SG" for _ in range(3)
    ]
    assert all(
        c.passed
        for c in forces.checks
        if c.case.endswith("{G}") and c.quantity.endswith("(product)")
    )
    assert "1.77 N" in forces.detail and "ideal_lifted" in motion.detail
    for r in results:
        assert len(r.ours) < CELL_LIMIT and r.criterion and r.detail, r.claim
        for link in r.links:
            assert (out.parent / link).exists(), link
    assert [r.ours for r in mango_carry.claims(json.loads((out / "summary.json").read_text()))] == [
        r.ours for r in results
    ]


@pytest.mark.slow
def test_mango_carry_verdicts_follow_the_measured_values(carry_quick):
    _, summary = carry_quick
    flipped = copy.deepcopy(summary)
    flipped["cases"]["ideal_table"]["metrics"]["tracking_during_move"]["max_position_error_m"] = (
        2 * mango_carry.POSITION_BOUND
    )
    motion, _ = mango_carry.claims(flipped)
    assert motion.verdict == "~" and not motion.checks[0].passed
    # Start peaks of the text's size, opposite in sign, in every case and frame: all pass.
    mirrored = copy.deepcopy(summary)
    for data in mirrored["cases"].values():
        f = data["metrics"]["grasp_forces_N"]
        for frame in "SG":
            f[f"mango1_{frame}_x"]["start_peak"]["value"] = mango_carry.TEXT_PEAK_OX
            f[f"mango2_{frame}_x"]["start_peak"]["value"] = -mango_carry.TEXT_PEAK_OX
    _, forces = mango_carry.claims(mirrored)
    assert forces.verdict == "✓"
    assert mango_carry.claims(summary)[1].verdict == "~"  # the copies left the run alone


@pytest.mark.slow
def test_mango_sweep_quick(tmp_path):
    out = tmp_path / mango_sweep.NAME
    summary = mango_sweep.run(out, quick=True, executor="serial")
    for name in ("cases.csv", "summary.json", "tracking_vs_gain.png", "force_vs_duration.png"):
        assert (out / name).stat().st_size > 0, name
    rows = summary["cases"]
    assert len(rows) == 4 and len(list((out / "series").glob("*.csv"))) == 4
    # Doubling k_p (and k_d) about halves the static stroke error k_f·F/k_p, hence the box's.
    for d in mango_sweep.QUICK_DURATIONS:
        e = {r["gain_scale"]: r["max_position_error_mm"] for r in rows if r["duration"] == d}
        assert 0.35 < e[2.0] / e[1.0] < 0.65
    assert mango_sweep.claims(summary) == []
    assert np.all([r["air_normal_litres"] > 0 for r in rows])


@pytest.mark.slow
def test_a_study_gets_typed_overrides_from_the_command_line(tmp_path, capsys):
    """`--set drive.stroke_gains.k_p=3e1` is the default 30: the same sweep, not a failure."""
    import json

    from workbench.cli import main

    for folder, extra in (("default", []), ("typed", ["--set", "drive.stroke_gains.k_p=3e1"])):
        assert (
            main(["study", "mango-sweep", "--quick", "--out", str(tmp_path / folder), *extra]) == 0
        )
    runs = [
        json.loads((tmp_path / f / "mango-sweep" / "summary.json").read_text())
        for f in ("default", "typed")
    ]
    assert runs[0]["parameters"] == runs[1]["parameters"]

    def measured(run):
        return [{k: v for k, v in c.items() if k != "real_time_factor"} for c in run["cases"]]

    assert measured(runs[0]) == measured(runs[1]) and len(runs[0]["cases"]) >= 2
