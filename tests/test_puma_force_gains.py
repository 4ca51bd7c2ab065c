"""Study puma-force-gains (claim C4): the quick run's files and its physics.

One quick run (6 force steps on the PUMA, ≈ 12 s serial) backs every test.
"""

import copy
import csv
import json
import math

import pytest

from workbench.claims import CELL_LIMIT, ClaimResult
from workbench.studies import puma_force_gains as study


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / study.NAME
    summary = study.run(out, quick=True, executor="serial")
    return out, summary


def _case(summary, k_pf, zeta, damping=100.0):
    return summary["cases"][f"kpf{k_pf:g}_zeta{zeta:g}_kv{damping:g}"]


@pytest.mark.slow
def test_quick_run_writes_its_files(result):
    out, summary = result
    for name in (
        "cases.csv",
        "summary.json",
        "force_responses.png",
        "settling_vs_kpf.png",
        "zeta_sweep.png",
    ):
        assert (out / name).stat().st_size > 0, name
    with open(out / "cases.csv") as f:
        rows = list(csv.DictReader(f))
    expected = len(study.QUICK_K_PF) + len(study.QUICK_ZETAS) - 1 + 1  # ζ = 1 shared; k_v = 0
    assert len(rows) == expected and all(r["status"] == "ok" for r in rows)
    assert len(list((out / "series").glob("*.csv"))) == expected
    on_disk = json.loads((out / "summary.json").read_text())
    assert (
        on_disk["study"] == study.NAME
        and on_disk["parameters"]["contact"]["model"] == "kelvin_voigt"
    )


@pytest.mark.slow
def test_the_step_starts_from_the_position_mode_force(result):
    # Position mode presses the 1 mm knot: ≈ c·h = 10 N (10.44 N measured); the law holds
    # 20 N after the step (gravity compensated), all cases within 0.2 % of f_d at the end.
    _, summary = result
    for r in summary["cases"].values():
        assert r["f_start_N"] == pytest.approx(10.0, abs=0.6)
        assert abs(r["steady_error_rel"]) < 2e-3
        assert r["switch_time_s"] == pytest.approx(1.0, abs=1.5e-3)


@pytest.mark.slow
def test_puma_force_is_the_one_dof_discrete_loop(result):
    # The arm parked, the tool joint and Kelvin–Voigt contact are the 1-DOF recursion
    # (an independent model): F_n within 0.5 % of the step, settling within 5 ms.
    _, summary = result
    for r in summary["cases"].values():
        assert r["max_dev_discrete_N"] < 0.05
        assert r["t_s"] == pytest.approx(r["t_s_discrete"], abs=5e-3)
        assert r["overshoot"] == pytest.approx(r["overshoot_discrete"], abs=2e-3)


@pytest.mark.slow
def test_large_gain_settles_between_the_designed_and_the_effective_closed_forms(result):
    # k_pf = 10⁴, k_vf = 2√k_pf: the extra damping makes the loop slower than (13)'s
    # 5.834/√k_pf (58 ms; 83 ms measured), but the closed form at ζ_eff = 1.63 (118 ms)
    # overestimates it: the implicit tissue damper's added mass speeds it back up. Stated
    # factor: within 1.5× of the ζ_eff form.
    _, summary = result
    r = _case(summary, 10000.0, 1.0)
    assert r["t_s_nominal"] == pytest.approx(5.834 / 100.0, rel=1e-3)
    assert r["zeta_eff"] == pytest.approx((200 + 100 + 10 / 0.3754) / 200, rel=2e-3)
    assert r["t_s_nominal"] * 1.2 < r["t_s"] < r["t_s_zeff"]
    assert r["t_s"] > r["t_s_zeff"] / 1.5


@pytest.mark.slow
def test_tissue_damping_slows_the_critical_loop(result):
    # k_v = 0 removes k_pf·k_v/k_p = 25 1/s of damping (and the added mass): faster, and
    # ζ_eff = 1 + h·k_p/(2m√k_pf) = 1.27.
    _, summary = result
    damped, bare = _case(summary, 2500.0, 1.0), _case(summary, 2500.0, 1.0, 0.0)
    assert bare["zeta_eff"] == pytest.approx(1.0 + 10 / 0.3754 / 100, rel=1e-3)
    assert bare["t_s"] < damped["t_s"] - 0.01
    assert bare["t_s_nominal"] < bare["t_s"] < bare["t_s_zeff"]


@pytest.mark.slow
def test_overshoot_falls_as_zeta_rises(result):
    _, summary = result
    overshoot = [_case(summary, 2500.0, z)["overshoot"] for z in study.QUICK_ZETAS]
    assert overshoot[0] > 0.02  # ζ = 0.3: ζ_eq = 0.73, 4.1 % measured
    assert all(a > b for a, b in zip(overshoot, overshoot[1:]) if a > 0)
    assert overshoot[-1] == 0.0
    # the exact discrete poles with the tissue's zero predict it (4.16 % at ζ = 0.3)
    r = _case(summary, 2500.0, 0.3)
    assert r["overshoot"] == pytest.approx(r["overshoot_zeq_zero"], abs=2e-3)


@pytest.mark.slow
def test_claim_c4(result):
    out, summary = result
    (c,) = study.claims(summary)
    assert isinstance(c, ClaimResult) and c.claim == "C4"
    best = summary["fastest_non_oscillating"]["2500"]
    # quick ζ ∈ {0.3, 0.5, 1}: 0.5 (≈ 0.1 % overshoot) beats ζ = 1, so C4 fails on nominal ζ
    assert best["zeta"] == 0.5 and best["t_s"] < 0.7 * best["t_s_at_zeta_1"]
    assert c.verdict == "✗"
    assert len(c.ours) < CELL_LIMIT
    assert "ζ_eq" in c.ours and math.isfinite(best["zeta_eq"])
    # One check per ζ sweep, on the nominal ζ of its fastest response below the limit.
    assert [(k.case, k.comparison, k.threshold) for k in c.checks] == [
        (f"ζ sweep at k_pf = {k:g} 1/s²", "==", 1.0) for k in study.QUICK_ZETA_K_PF
    ]
    assert [k.measured for k in c.checks] == [
        summary["fastest_non_oscillating"][f"{k:g}"]["zeta"] for k in study.QUICK_ZETA_K_PF
    ]
    assert "ζ_eff" in c.detail and c.criterion
    for link in c.links:  # relative to the reports folder, the study folder's parent
        assert (out.parent / link).is_file(), link


@pytest.mark.slow
def test_claim_c4_follows_the_fastest_zeta(result):
    _, summary = result
    (before,) = study.claims(summary)
    critical = copy.deepcopy(summary)
    for best in critical["fastest_non_oscillating"].values():
        best["zeta"] = 1.0
    (at_one,) = study.claims(critical)
    assert at_one.verdict == "✓" != before.verdict
    # The measured nominal ζ back in one sweep fails its check again.
    key = next(iter(critical["fastest_non_oscillating"]))
    critical["fastest_non_oscillating"][key]["zeta"] = summary["fastest_non_oscillating"][key][
        "zeta"
    ]
    (again,) = study.claims(critical)
    assert not again.checks[0].passed and again.verdict != "✓"
    # A sweep with no case under the limit cannot confirm C4.
    critical["fastest_non_oscillating"][key] = {}
    (empty,) = study.claims(critical)
    assert not empty.checks[0].passed and math.isnan(empty.checks[0].measured)
