"""The chapter-3 studies' quick runs: they write CSV, PNG and summary.json, state the gravity
assumption, and their claims carry the measured numbers (C7–C9)."""

import copy
import csv
import json

import pytest

from workbench.claims import CELL_LIMIT
from workbench.snake_metrics import KGF, horizontal_static_torques


@pytest.fixture(scope="module")
def tunnel_quick(tmp_path_factory):
    from workbench.studies import snake_tunnel

    out = tmp_path_factory.mktemp("studies") / snake_tunnel.NAME
    return out, snake_tunnel.run(out, quick=True, executor="serial")


@pytest.mark.slow
def test_snake_tunnel_quick_writes_its_files(tunnel_quick):
    out, summary = tunnel_quick
    assert set(summary["runs"]) == {"lab_folded_in_plane", "lab_folded_normal"}
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["runs"].keys() == summary["runs"].keys()
    for run_id, r in summary["runs"].items():
        for plot in (
            "keyframes",
            "joint_angles",
            "joint_velocities",
            "joint_accelerations",
            "joint_torques",
            "clearance",
        ):
            assert (out / f"{run_id}_{plot}.png").stat().st_size > 10_000
        with open(out / r["timeseries"]) as f:
            header = next(csv.reader(f))
        assert {"t", "torque_phi1", "torque_id_phi1", "a_sim_phi7", "clearance"} <= set(header)
        assert (out / r["jumps"]["file"]).exists()
        assert r["gravity"].startswith(r["parameters"]["gravity_direction"])
    assert (out / "peak_torques.png").exists() and (out / "cases.csv").exists()


@pytest.mark.slow
def test_snake_tunnel_quick_numbers(tunnel_quick):
    _, summary = tunnel_quick
    plane, normal = summary["runs"]["lab_folded_in_plane"], summary["runs"]["lab_folded_normal"]
    for r in (plane, normal):
        c = r["clearance"]
        assert c["min_surface_clearance_m"] > 0 and r["max_contact_force_N"] == 0.0
        # Surface = centre line − ρ − w/2 at every resolved sample, to Drake's accuracy.
        assert c["surface_vs_centerline_max_difference_m"] < 1e-4
        assert c["min_centerline_clearance_m"] <= c["planned_centerline_clearance_m"] + 1e-3
        j = r["jumps"]
        assert j["count"] > 20 and j["closed_form_max_error_m_per_s2"] < 1e-6
        # The tip onto an arc: ṡ²/r exactly.
        for tip in j["tip_segment_to_arc"]:
            speed = tip["joint_speed_m_per_s"]
            assert tip["point_jump_m_per_s2"] == pytest.approx(speed**2 / 0.057, rel=1e-8)
        cont = r["continuity"]
        assert cont["q_coarse_step_ratio"] < 1.01 and cont["v_coarse_step_ratio"] < 1.01
        assert cont["q_step_shrink"] > 3.5 and cont["v_step_shrink"] > 3.0
        assert cont["a_step_shrink"] < 1.2  # the jumps of q̈ do not shrink with the period
    # In-plane gravity loads φ1, normal gravity ψ1; the same motion either way.
    assert plane["peak_joint"] == "phi1" and normal["peak_joint"] == "psi1"
    assert plane["jumps"]["count"] == normal["jumps"]["count"]
    # ψ1 under normal gravity holds the static moment of the horizontal start, m g l n²/2;
    # under in-plane gravity φ1 holds the same moment at rest and more while the arm moves.
    static = horizontal_static_torques([0.1] * 7, [0.15] * 7, 9.81)[0]
    assert static < plane["peak_N_m"] < 1.25 * static
    assert plane["peak_kgf_cm"] <= 45.0  # the dissertation's bound for the lab arm (C9)
    assert normal["peak_N_m"] == pytest.approx(static, rel=1e-3)
    assert plane["peak_torque"]["kgf_m"]["phi1"] == pytest.approx(plane["peak_N_m"] / KGF)


@pytest.mark.slow
def test_snake_tunnel_claims_carry_the_numbers(tunnel_quick):
    from workbench.studies import snake_tunnel

    out, summary = tunnel_quick
    results = snake_tunnel.claims(summary)
    c7, c8, c9 = results  # quick: the lab arm only, so no "C9 UM"
    assert (c7.claim, c8.claim, c9.claim) == ("C7", "C8", "C9 lab")
    assert [r.verdict for r in results] == ["✓", "✓", "✓"]
    runs = list(summary["runs"])
    assert [(c.case, c.unit) for c in c7.checks] == [
        (run, unit) for run in runs for unit in ("mm", "N")
    ]
    assert [c.case for c in c8.checks] == [run for run in runs for _ in range(7)]
    assert [(c.case, c.comparison, c.threshold, c.unit) for c in c9.checks] == [
        (run, "<=", pytest.approx(45.0), "kgf·cm") for run in runs
    ]
    plane = summary["runs"]["lab_folded_in_plane"]
    assert c9.checks[0].measured == pytest.approx(plane["peak_kgf_cm"])
    assert f"{plane['peak_kgf_cm']:.1f} kgf·cm" in c9.ours
    assert f"{plane['clearance']['min_surface_clearance_m'] * 1e3:.2f} mm" in c7.ours
    assert "test_every_link_clears_every_wall_in_random_tunnels" in c7.detail
    assert "in_plane" in c9.detail and "normal" in c9.detail
    assert str(plane["jumps"]["count"]) in c8.ours
    assert {f"snake-tunnel/jumps_{run}.csv" for run in runs} <= set(c8.links)
    for r in results:
        assert len(r.ours) < CELL_LIMIT and r.criterion and r.detail, r.claim
        for link in r.links:
            assert (out.parent / link).exists(), link


@pytest.mark.slow
def test_snake_tunnel_verdicts_follow_the_measured_values(tunnel_quick):
    from workbench.studies import snake_tunnel

    _, summary = tunnel_quick
    flipped = copy.deepcopy(summary)
    plane = flipped["runs"]["lab_folded_in_plane"]
    plane["max_contact_force_N"] = 0.5
    plane["continuity"]["a_step_shrink"] = snake_tunnel.REFINE  # q̈ steps shrinking: no jumps
    c7, c8, c9 = snake_tunnel.claims(flipped)
    assert (c7.verdict, c8.verdict, c9.verdict) == ("~", "~", "✓")
    assert [c.passed for c in c7.checks[:2]] == [True, False]
    # Two runs relabelled as the UM arm, one within 60 kgf·m and one above: "C9 UM" is ~.
    um = copy.deepcopy(summary)
    bound = snake_tunnel.BOUNDS_N_M["um"]
    for (run_id, r), peak in zip(list(um["runs"].items()), (0.5 * bound, bound)):
        um["runs"][run_id] = {**r, "scale": "um", "bound_N_m": bound, "peak_N_m": peak}
    *_, c9_um = snake_tunnel.claims(um)
    assert c9_um.claim == "C9 UM" and c9_um.verdict == "~"
    assert [(c.measured, c.comparison, c.unit) for c in c9_um.checks] == [
        (pytest.approx(30.0), "<", "kgf·m"),
        (pytest.approx(60.0), "<", "kgf·m"),  # the text's bound is strict
    ]
    assert [r.verdict for r in snake_tunnel.claims(summary)] == ["✓", "✓", "✓"]


@pytest.mark.slow
def test_snake_links_quick(tmp_path, tunnel_quick):
    from workbench.studies import snake_links

    out = tmp_path / snake_links.NAME
    summary = snake_links.run(out, quick=True, executor="serial")
    assert summary["counts"]["ok"] == summary["counts"]["cases"] == 9
    for plot in (
        "peak_torque_vs_links",
        "peak_torque_vs_radius",
        "clearance_vs_radius",
        "peak_torque_heatmap",
    ):
        assert (out / f"{plot}.png").stat().st_size > 10_000
    with open(out / "cases.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 9 and "peak_in_plane_kgf_cm" in rows[0]
    cases = summary["cases"]
    # 7 links at r_4 is the lab scenario: its inverse-dynamics peak is the simulated
    # computed-torque run's of snake-tunnel (an independent path: plant, drive, loggers).
    simulated = tunnel_quick[1]["runs"]["lab_folded_in_plane"]["peak_kgf_cm"]
    assert cases["n7_r4"]["peak_in_plane_kgf_cm"] == pytest.approx(simulated, rel=0.01)
    # Simulated and inverse-dynamics peaks agree (the validation case).
    (check,) = summary["validation"]
    assert check["sim_vs_id_in_plane_rel"] < 1e-3 and check["sim_vs_id_normal_rel"] < 1e-3
    assert check["sim_max_contact_force_in_plane_N"] == 0.0
    # Normal gravity: ψ1 holds the horizontal start's static moment, whatever r.
    for n in (5, 7, 25):
        static = horizontal_static_torques([0.1] * n, [0.15] * n, 9.81)[0]
        for i in (1, 4, 9):
            assert cases[f"n{n}_r{i}"]["peak_normal_N_m"] == pytest.approx(static, rel=1e-6)
    # The clearance is the plan's, independent of n, and Appendix 2's r_4 has the most.
    clear = summary["headline"]["clearance_by_radius_m"]
    assert clear["0.057"] == pytest.approx(0.023, abs=1e-9)
    assert max(clear.values()) == clear["0.057"]
    (c9,) = snake_links.claims(summary)
    # The text's 7 links keep within 45 kgf·cm at every radius, under both gravities.
    assert c9.claim == "C9 lab" and c9.verdict == "✓"
    assert [c.case for c in c9.checks] == [
        f"n = 7, r = {cases[f'n7_r{i}']['radius']:.3f} m, gravity {g}"
        for g in ("in_plane", "normal")
        for i in (1, 4, 9)
    ]
    assert {(c.comparison, c.unit) for c in c9.checks} == {("<=", "kgf·cm")}
    assert c9.checks[0].measured == pytest.approx(cases["n7_r1"]["peak_in_plane_kgf_cm"])
    assert len(c9.ours) < CELL_LIMIT and "gravity in_plane" in c9.detail
    for link in c9.links:
        assert (out.parent / link).exists(), link
    flipped = copy.deepcopy(summary)
    flipped["cases"]["n7_r4"]["peak_normal_N_m"] = 0.46 * KGF  # 46 kgf·cm
    assert snake_links.claims(flipped)[0].verdict == "~"
    # A rejected n = 7 case has no peak: its checks fail.
    flipped["cases"]["n7_r1"]["status"] = "failed"
    assert sum(not c.passed for c in snake_links.claims(flipped)[0].checks) == 3
    assert snake_links.claims(summary)[0].verdict == "✓"
