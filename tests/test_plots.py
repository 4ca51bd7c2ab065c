"""Every study's figures have a title, axis labels with units and their legends
(`tests/plot_checks.py` has the rules), and the checker catches a figure that has not.

A study's plot functions are called on synthetic data of the shape its run gives them (real
scenarios, plans and contact configurations where they are cheap to load, made-up time series
and metrics), `full=True` the full study's shape, `full=False` the quick one's. Only
mango-workspace, whose inputs are cheap to compute, runs its own geometry; the quick runs of
the studies take 2–100 s each, too long for this tier.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from plot_checks import checked_figures, figure_problems

from workbench import plotting
from workbench.studies import studies


def _wave(t, amplitude=1.0, frequency=0.5, offset=0.0, phase=0.0):
    return offset + amplitude * np.sin(2 * np.pi * frequency * t + phase)


def _record(params=None, metrics=None, series=None, id=""):
    return SimpleNamespace(params=params or {}, metrics=metrics or {}, series=series, id=id)


# --- one function per study: calls its plot functions on data of the right shape -----------


def plot_mango_carry(folder: Path, full: bool = False) -> None:
    from pydrake.math import RigidTransform

    from workbench.diagrams import get_scenario
    from workbench.studies import mango_carry as m

    del full  # the quick and the full study plot the same four cases
    t = np.linspace(0.0, 2.7, 271)
    cases = []
    for k, (case, overrides) in enumerate(m.CASES):
        scenario = get_scenario(m.SCENARIO).load({**m.QUICK, **overrides})
        planned = np.column_stack([_wave(t, 0.4), _wave(t, 0.3), 0 * t, _wave(t, 0.05) - 0.8])
        r = SimpleNamespace(
            t=t,
            box_pose=planned + 0.002 * (k + 1),
            box_pose_planned=planned,
            strokes=np.stack([np.column_stack([_wave(t, 0.05), _wave(t, 0.02)])] * 2),
            strokes_planned=np.stack([np.column_stack([_wave(t, 0.05), _wave(t, 0.02)])] * 2),
            stroke_speeds=np.stack([np.column_stack([_wave(t, 0.07), _wave(t, 0.02)])] * 2),
            robot_names=["mango1", "mango2"],
            grasp_forces=np.stack([np.column_stack([_wave(t, 1.0), _wave(t, 0.5), 0 * t])] * 2),
        )
        carry = SimpleNamespace(bases=[RigidTransform(), RigidTransform()])
        cases.append((case, scenario, r, carry))
    m._plots(folder, cases)


def plot_mango_sweep(folder: Path, full: bool = False) -> None:
    from workbench.studies import mango_sweep as m

    durations = m.DURATIONS if full else m.QUICK_DURATIONS
    supplies = m.SUPPLY_GAUGE if full else m.QUICK_SUPPLY_GAUGE
    scales = m.GAIN_SCALES if full else m.QUICK_GAIN_SCALES
    rows = [
        {
            "duration": d,
            "supply_gauge": p,
            "gain_scale": g,
            "max_position_error_mm": 6.0 / g / d + 1e-6 * p,
            "max_yaw_error_deg": 5.0 / g / d,
            "peak_planar_force_N": 1.0 + 1.0 / d / g,
        }
        for d in durations
        for p in supplies
        for g in scales
    ]
    m._plots(folder, rows)


def plot_mango_workspace(folder: Path, full: bool = False) -> None:
    from workbench import mango_workspace as ws
    from workbench.studies import mango_workspace as m
    from workbench.studies.mango_workspace_plots import plot_base_frame, plot_square

    settings = m._settings(not full, None)
    placements = ws.square_placements()
    square = placements[settings["placement"]]
    x, y = ws.square_grid(square, settings["grid_points"])
    headline = {e: ws.coverage(x, y, e) for e in m.ELBOWS}
    turned = m._turned_to_fit(square, settings["grid_points"])
    summary = {"headline": {"placement": settings["placement"], "turned_to_fit": turned}}
    plot_square(folder / "workspace_square.png", square, settings, x, y, headline)
    plot_base_frame(folder / "workspace_base_frame.png", placements, summary)


def plot_puma_breathing(folder: Path, full: bool = False) -> None:
    from workbench.studies import puma_breathing as m

    amplitudes = m.AMPLITUDES_MM if full else m.QUICK_AMPLITUDES_MM
    frequencies = m.FREQUENCIES_HZ if full else m.QUICK_FREQUENCIES_HZ
    t = np.linspace(0.0, 7.5, 751)
    scale = {"position": 0.5, "position_force": 0.02, "position_force_relative": 0.003}
    records = [
        _record(
            {"mode": mode, "amplitude_mm": a, "frequency_hz": f},
            {"max_rel_error": scale[mode] * a * (1 + f)},
            {"t": t, "f_normal": _wave(t, 20 * scale[mode] * a, f, 20.0)},
        )
        for mode in m.MODES
        for a in amplitudes
        for f in frequencies
    ]
    scenario = SimpleNamespace(force_control=SimpleNamespace(desired_force=20.0))
    m._plots(folder, SimpleNamespace(records=records), amplitudes, frequencies, scenario)


def plot_puma_force(folder: Path, full: bool = False) -> None:
    from workbench.diagrams import get_scenario
    from workbench.studies import puma_force as m

    models = m.MODELS if full else m.QUICK_MODELS
    scenario = get_scenario(m.SCENARIO).load(m.QUICK)
    t = np.linspace(0.0, 7.0, 701)
    records = {
        f"{mode}/{model}": _record(
            metrics={"window_start_s": 1.0, "window_end_s": 6.5},
            series={
                "t": t,
                "f_normal": _wave(t, 30.0 if mode == "position" else 0.5, 0.8, 20.0),
                "tool_d": _wave(t, 0.003, 0.8, 0.004),
                "tool_d_dot": _wave(t, 0.02, 0.8),
            },
        )
        for mode in m.MODES
        for model in models
    }
    m._plots(folder, records, scenario, models)


def plot_puma_force_gains(folder: Path, full: bool = False) -> None:
    from workbench.diagrams import get_scenario
    from workbench.studies import puma_force_gains as m
    from workbench.studies.puma_force_gains_plots import plots

    scenario = get_scenario(m.SCENARIO).load({})
    k_pfs = m.K_PF if full else m.QUICK_K_PF
    zetas, zeta_k_pf = (m.ZETAS, m.ZETA_K_PF) if full else (m.QUICK_ZETAS, m.QUICK_ZETA_K_PF)
    t = np.linspace(-0.05, 1.5, 1551)
    records, rows, groups = {}, {}, {"kpf_sweep": [], "undamped_tissue": [], "zeta_sweeps": {}}

    def add(group_ids: list, i: str, k_pf: float, zeta: float, damping: float) -> None:
        f = 20.0 - 9.5 * np.exp(-np.sqrt(k_pf) * np.clip(t, 0, None))
        records[i] = _record(series={"t": t, "f_normal": f})
        t_s = 5.83 / np.sqrt(k_pf)
        rows[i] = {
            "k_pf": k_pf,
            "zeta": zeta,
            "tissue_damping": damping,
            "f_start_N": 10.5,
            "t_s": t_s,
            "t_s_zeff": 1.2 * t_s,
            "t_s_discrete": 1.1 * t_s,
            "overshoot": max(0.0, 0.3 - 0.4 * zeta),
        }
        group_ids.append(i)

    for k in k_pfs:
        add(groups["kpf_sweep"], f"kpf_{k:g}", k, 1.0, scenario.contact.damping)
    for k in k_pfs if full else m.QUICK_ZETA_K_PF:
        add(groups["undamped_tissue"], f"bare_{k:g}", k, 1.0, 0.0)
    for k in zeta_k_pf:
        ids = groups["zeta_sweeps"].setdefault(f"{k:g}", [])
        for z in zetas:
            add(ids, f"zeta_{k:g}_{z:g}", k, z, scenario.contact.damping)
    plots(folder, records, rows, groups, scenario)


def plot_puma_knots(folder: Path, full: bool = False) -> None:
    from workbench.studies import puma_knots as m
    from workbench.studies.puma_knots_plots import plots

    segments = m.SEGMENTS if full else m.QUICK_SEGMENTS
    groups = [g for g in m.GROUPS if full or g[0] in m.QUICK_GROUPS]
    t = np.linspace(0.0, 3.7, 371)
    table, result = {}, []
    for k, (group, _, _) in enumerate(groups):
        rows = {}
        for n in segments:
            e = 1400.0 / n**2
            rows[str(n)] = {
                "segments": n,
                "nominal_force_N": 50.0,
                "peak_error_N": e * (1.05 + 0.02 * k),
                "peak_error_over_knots_N": e,
                "predicted_error_N": e * 1.01,
                "predicted_error_linear_N": e,
                "predicted_error_text_N": e * 1.04,
                "peak_error_ratio": segments[0] ** 2 / n**2 * 1.05,
                "peak_error_over_knots_ratio": segments[0] ** 2 / n**2,
                "m_ratio": segments[0] ** 2 / n**2,
                "m_small_angle": segments[0] ** 2 / n**2 * 0.99,
            }
            series = {"t": t, "f_normal": 50.0 + np.abs(_wave(t, e, n / 3.7))}
            result.append(_record({"group": group, "n": n}, series=series))
        table[group] = rows
    plots(folder, result, table, groups)


def plot_puma_position(folder: Path, full: bool = False) -> None:
    from workbench.diagrams import get_scenario
    from workbench.studies import puma_position as m

    del full  # the quick and the full study plot the same three cases
    t = np.linspace(0.0, 3.8, 381)
    cases = []
    for case, name, overrides in m.CASES:
        scenario = get_scenario(name).load({**m.QUICK, **overrides})
        q = np.column_stack([_wave(t, 0.3, 0.2, phase=j) for j in range(6)])
        force = np.column_stack([_wave(t, 2.0, 0.3, 20.0 + j) for j in range(6)])
        r = SimpleNamespace(
            t=t,
            q=q,
            q_desired=q + 1e-4,
            v=np.gradient(q, t, axis=0),
            v_desired=np.gradient(q, t, axis=0),
            torque=10 * q,
            contact=force,
            plan=SimpleNamespace(traverse_window=(0.6, 3.6)),
        )
        cases.append((case, name, scenario, r))
    m._plots(folder, cases)


def plot_puma_tissue(folder: Path, full: bool = False) -> None:
    from workbench.contact.config import ContactConfig
    from workbench.studies import puma_tissue as m
    from workbench.studies.puma_tissue_plots import _LABELS, plot_forces, plot_modulus

    config = ContactConfig()
    depths = m.DEPTH_MAX * m.DEPTH_FRACTIONS[not full]
    operating = m.OPERATING_DEPTHS[not full]
    c = config.stiffness
    curves = {case: c * depths * (1 + k) + 4e6 * k * depths**2 for k, case in enumerate(_LABELS)}
    closed = {
        "linear_law": c * depths,
        "sphere_exact": 4.8e6 * depths**2,
        "sphere_bone_exact": 2e8 * depths**2,
        "sphere_paraboloid": 5.4e6 * depths**2,
    }
    metrics = {
        "hydroelastic_quadratic_fit": {"a_N_per_m2": 4.85e6, "closed_form_a_N_per_m2": 5.4e6},
        "cases": {"sphere_hydroelastic": {"modulus_Pa": 8.6e6}},
    }
    modulus = {
        "operating_depth_m": operating,
        "modulus_Pa": 0.017 / operating * 1e6,
        "modulus_exact_sphere_Pa": 0.016 / operating * 1e6,
        "modulus_paraboloid_Pa": 0.0158 / operating * 1e6,
    }
    plot_forces(folder / "force_depth.png", depths, config, m.THICKNESS, curves, closed, metrics)
    plot_modulus(folder / "modulus_calibration.png", config, modulus)


def plot_snake_links(folder: Path, full: bool = False) -> None:
    from workbench.diagrams import get_scenario
    from workbench.studies import snake_links as m
    from workbench.studies.snake_links_plots import plots

    base = get_scenario(m.SCENARIO).load({})
    links = m.LINKS if full else m.QUICK_LINKS
    radii = [m._radius(i) for i in (m.RADIUS_INDICES if full else m.QUICK_RADIUS_INDICES)]
    ok = [
        {
            "links": n,
            "radius": r,
            "peak_in_plane_kgf_cm": 0.8 * n**2 * (1 + 0.5 / (r * 20)),
            "peak_normal_kgf_cm": 0.75 * n**2,
            "planned_centerline_clearance_m": 0.02 - abs(r - 0.057),
            "planned_surface_clearance_m": 0.011 - abs(r - 0.057),
        }
        for n in links
        for r in radii
    ]
    plots(folder, ok, base)


FULL_SNAKE_RUNS = {"lab_folded_in_plane", "lab_straight_normal", "um_folded_in_plane"}


def plot_snake_tunnel(folder: Path, full: bool = False) -> None:
    from workbench.studies import snake_tunnel as m
    from workbench.studies.snake_tunnel_plots import plot_peak_torques, plot_run

    summary = {"bounds": {k: {"N_m": v, "text": m.BOUND_TEXT[k]} for k, v in m.BOUNDS_N_M.items()}}
    summary["runs"] = {}
    shown = FULL_SNAKE_RUNS if full else {"lab_folded_in_plane"}
    for run_id, params in [(i, p) for i, p in m._runs(False) if i in shown]:
        entry, scenario = m._load(params, {})
        plan = entry.plan(scenario)
        names = ["carriage_x", "carriage_y", "psi1"] + [
            f"phi{k}" for k in range(1, scenario.arm.links + 1)
        ]
        t = plan.times[::10]
        s = {"t": t, "clearance": 0.01 + 0 * t, "contact_force": 0 * t}
        for j, name in enumerate(names):
            q = np.interp(t, plan.times, plan.q[:, j])
            s[f"q_{name}"] = s[f"q_desired_{name}"] = q
            s[f"v_{name}"] = s[f"v_desired_{name}"] = np.gradient(q, t)
            s[f"a_sim_{name}"] = np.gradient(s[f"v_{name}"], t)
            s[f"torque_{name}"] = s[f"torque_id_{name}"] = np.sin(t + j)
        plot_run(folder, _record(params, series=s, id=run_id), scenario, plan, events=[])
        summary["runs"][run_id] = {
            "scale": params["scale"],
            "start": params["start"],
            "parameters": {
                "gravity_direction": params["gravity"],
                "arm": {
                    "links": scenario.arm.links,
                    "link_length": scenario.arm.link_length,
                    "link_mass": scenario.arm.link_mass,
                },
            },
            "peak_torque": {"N_m": {n: 1.0 + k for k, n in enumerate(names[2:])}},
        }
    plot_peak_torques(folder, summary)


PLOTTERS = {
    "mango-carry": plot_mango_carry,
    "mango-sweep": plot_mango_sweep,
    "mango-workspace": plot_mango_workspace,
    "puma-breathing": plot_puma_breathing,
    "puma-force": plot_puma_force,
    "puma-force-gains": plot_puma_force_gains,
    "puma-knots": plot_puma_knots,
    "puma-position": plot_puma_position,
    "puma-tissue": plot_puma_tissue,
    "snake-links": plot_snake_links,
    "snake-tunnel": plot_snake_tunnel,
}
#: Figures each study writes (a prefix for snake-tunnel's per-run ones).
FIGURES = {
    "mango-carry": {
        "body_and_strokes",
        "grasp_forces_mango1",
        "grasp_forces_mango2",
        "ox_forces_cases",
    },
    "mango-sweep": {"tracking_vs_gain", "force_vs_duration"},
    "mango-workspace": {"workspace_square", "workspace_base_frame"},
    "puma-breathing": {"error_map", "force_examples"},
    "puma-force": {"force", "tool_joint"},
    "puma-force-gains": {"force_responses", "settling_vs_kpf", "zeta_sweep"},
    "puma-knots": {"error_vs_segments", "ratio_vs_m", "normal_force"},
    "puma-position": {
        "joint_angles",
        "joint_velocities",
        "joint_torques",
        "contact_forces",
        "normal_force_cases",
    },
    "puma-tissue": {"force_depth", "modulus_calibration"},
    "snake-links": {
        "peak_torque_vs_links",
        "peak_torque_vs_radius",
        "clearance_vs_radius",
        "peak_torque_heatmap",
    },
    "snake-tunnel": {
        "peak_torques",
        *(
            f"lab_folded_in_plane_{p}"
            for p in (
                "keyframes",
                "joint_angles",
                "joint_velocities",
                "joint_accelerations",
                "joint_torques",
                "clearance",
            )
        ),
    },
}


def test_every_study_has_a_plot_test():
    assert set(PLOTTERS) == set(studies()) == set(FIGURES)


@pytest.mark.parametrize("name", sorted(PLOTTERS))
def test_study_plots_have_titles_units_and_legends(name, tmp_path, monkeypatch):
    with checked_figures(monkeypatch) as saved:
        PLOTTERS[name](tmp_path)
    assert {Path(path).stem for path, _ in saved} == FIGURES[name]
    assert not [(Path(path).name, p) for path, p in saved if p]
    assert not plt.get_fignums(), "a figure left open"
    assert all(Path(path).stat().st_size > 10_000 for path, _ in saved)


#: Studies whose full runs put more series on one axes than their quick runs (the rule of
#: distinct styles bites there), cheap enough to plot at full size here.
FULL_SHAPES = ["mango-sweep", "puma-breathing", "puma-force-gains", "puma-knots", "snake-links"]


@pytest.mark.parametrize("name", FULL_SHAPES)
def test_full_study_plots_pass_the_checks(name, tmp_path, monkeypatch):
    with checked_figures(monkeypatch) as saved:
        PLOTTERS[name](tmp_path, full=True)
    assert {Path(path).stem for path, _ in saved} == FIGURES[name]
    assert not [(Path(path).name, p) for path, p in saved if p]


@pytest.mark.slow
def test_a_quick_study_run_passes_the_checks(tmp_path, monkeypatch):
    """One of the cheaper quick runs (≈ 5 s), on real data: the synthetic inputs above stand
    for what a run passes its plot functions."""
    name = "mango-carry"
    with checked_figures(monkeypatch) as saved:
        studies()[name].run(tmp_path / name, quick=True)
    assert {Path(path).stem for path, _ in saved} == FIGURES[name]
    assert not [(Path(path).name, p) for path, p in saved if p]


# --- the checker itself ------------------------------------------------------------------


def test_checker_passes_a_good_figure(tmp_path, monkeypatch):
    fig, ax = plt.subplots()
    t = np.linspace(0, 1, 11)
    for k, style in enumerate(plotting.series_styles(12)):
        ax.plot(t, k * t, label=f"series {k}", **style)
    ax.set(title="Twelve series", xlabel="t [s]", ylabel="F_n [N]")
    ax.legend()
    with checked_figures(monkeypatch) as saved:
        plotting.save_figure(fig, tmp_path / "good.png")
    assert saved == [(str(tmp_path / "good.png"), [])]


def test_checker_fails_a_figure_without_title_units_legend_or_distinct_styles():
    fig, (ax, bar_ax) = plt.subplots(1, 2)
    t = np.linspace(0, 1, 11)
    for k in range(12):
        ax.plot(t, k * t, "o-", color=f"C{k % 10}", label=f"series {k}")
    ax.set_xlabel("time")  # a quantity without unit
    image = bar_ax.imshow(np.ones((2, 2)))
    bar_ax.set(xlabel="x [m]", ylabel="y [m]")
    fig.colorbar(image, ax=bar_ax)
    problems = figure_problems(fig)
    plt.close(fig)
    text = "\n".join(problems)
    assert "no title" in text
    assert "x label 'time' has no quantity with a unit" in text
    assert "y label missing" in text
    assert "not in a legend" in text
    assert "'series 10' drawn as 'series 0'" in text
    assert "colour bar label missing" in text


def test_checker_accepts_shared_ticks_figure_legends_and_named_ticks():
    fig, axes = plt.subplots(2, 1, sharex=True, layout="constrained")
    for ax in axes:
        ax.plot([0, 1], [0, 1], label="simulated")
        ax.plot([0, 1], [0, 2], label="reference")
        ax.set(title="panel", ylabel="q [rad]")
    axes[1].set_xticks([0, 1], ["joint a", "joint b"])
    axes[1].set_xlabel("joint")  # names, no unit needed; the upper panel shows no x ticks
    plotting.figure_legend(fig, axes)
    assert figure_problems(fig) == []
    axes[0].set_ylabel("q")
    assert figure_problems(fig) == [
        "axes 0 ('panel'): y label 'q' has no quantity with a unit in brackets, as 'F_n [N]'"
    ]
    plt.close(fig)


def test_checker_flags_a_save_around_save_figure(tmp_path, monkeypatch):
    fig, ax = plt.subplots()
    ax.set(title="t", xlabel="t [s]", ylabel="x [m]")
    with checked_figures(monkeypatch) as saved:
        fig.savefig(tmp_path / "direct.png")
    plt.close(fig)
    assert saved[0][1] == ["saved without workbench.plotting.save_figure"]


def test_series_styles_are_distinct_and_factor_styles_a_table():
    keys = {(str(s["color"]), s["marker"], s["ls"]) for s in plotting.series_styles(140)}
    assert len(keys) == 140
    table = plotting.factor_styles(4, 3)
    assert len({(s["color"], s["marker"]) for row in table for s in row}) == 12
    assert {row[0]["marker"] for row in table} == {"o"}
