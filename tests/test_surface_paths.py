"""Tests of the knot-point surface paths and their joint programme (docs/dissertation.md, "Trajectory
planning", formula (7)).

Independent references: the sphere's geometry in closed form, the zSurface's foot points from
scipy's root finder on the tangency conditions, the PUMA's forward kinematics, and the chord
sag x1 = (R − h)(1 − cos(φ/2)) = 2(R − h)·sin²(φ/4) of formula (7).
"""

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.common.yaml import yaml_load_typed
from scipy.optimize import root

from workbench.contact.surfaces import SphereSurface, ZSurface
from workbench.errors import UnreachablePoseError, WorkbenchInputError
from workbench.kinematics import puma
from workbench.planning.surface_paths import (
    PlanSurfacePath,
    SurfacePathConfig,
    ToolGeometry,
    knot_points,
    make_surface,
    surface_normal_at,
    surface_normal_function,
)
from workbench.puma_model import TOOL_CYLINDER_LENGTH, TOOL_SPHERE_RADIUS, TOOL_TIP_OFFSET

SCENARIOS = Path(__file__).resolve().parents[1] / "diagrams" / "scenarios"
TOOL = ToolGeometry(sphere_center_offset=TOOL_CYLINDER_LENGTH, sphere_radius=TOOL_SPHERE_RADIUS)
X_WB = np.eye(4)
X_WB[2, 3] = 0.66  # the scenarios' robot base: the shoulder 0.66 m above the floor
SPHERE = SphereSurface()
ZSURF = ZSurface()


def _scenario_path(name: str) -> SurfacePathConfig:
    return yaml_load_typed(
        schema=SurfacePathConfig,
        filename=str(SCENARIOS / f"puma-{name}-position.yaml"),
        child_name="path",
        allow_yaml_with_no_schema=True,
    )


_PLANS: dict = {}


def _plan(name: str):
    """The plan of a real scenario (cached: planning takes ~0.25 s)."""
    if name not in _PLANS:
        config = _scenario_path(name)
        _PLANS[name] = (PlanSurfacePath(make_surface(config.surface), config, TOOL, X_WB), config)
    return _PLANS[name]


def _zsurface_foot(p: np.ndarray) -> np.ndarray:
    """(x, y) of the nearest zSurface point: (p − S)·S_x = (p − S)·S_y = 0 (scipy)."""

    def tangency(xy):
        gx, gy = ZSURF.gradient(*xy)
        r = p - ZSURF.point(*xy)
        return [r[0] + gx * r[2], r[1] + gy * r[2]]

    solution = root(tangency, p[:2], method="hybr", tol=1e-14)
    assert np.max(np.abs(tangency(solution.x))) < 1e-13
    return solution.x


def _independent_normals(surface, points: np.ndarray) -> np.ndarray:
    if isinstance(surface, SphereSurface):
        d = points - surface.p_WC
        return d / np.linalg.norm(d, axis=1, keepdims=True)
    return np.array([ZSURF.normal(*_zsurface_foot(p)) for p in points])


def _traverse(plan):
    t2, t3 = plan.traverse_window
    return (plan.times >= t2 - 1e-12) & (plan.times <= t3 + 1e-12)


# --- knots -----------------------------------------------------------------------------------


@pytest.mark.parametrize("tilt", [0.0, math.pi / 4, -0.3])
def test_sphere_knots_are_depth_below_evenly_spaced_on_a_plane_through_the_centre(tilt):
    config = SurfacePathConfig(knots=9, depth=0.003, arc_angle=2.0, arc_azimuth=0.7, arc_tilt=tilt)
    knots, reference = knot_points(SPHERE, config)
    r = knots - SPHERE.p_WC
    assert knots.shape == (9, 3)
    assert_allclose(np.linalg.norm(r, axis=1), SPHERE.radius - 0.003, rtol=0, atol=1e-15)
    unit = r / np.linalg.norm(r, axis=1, keepdims=True)
    angles = np.arccos(np.clip(np.einsum("ij,ij->i", unit[:-1], unit[1:]), -1, 1))
    assert_allclose(angles, 2.0 / 8, rtol=0, atol=1e-12)
    total = np.arccos(unit[0] @ unit[-1])
    assert_allclose(total, 2.0, atol=1e-12)
    # The arc's plane contains the centre: every r is perpendicular to one plane normal.
    plane_normal = np.cross(r[0], r[-1])
    plane_normal /= np.linalg.norm(plane_normal)
    assert_allclose(r @ plane_normal, 0.0, atol=1e-15)
    assert_allclose(abs(plane_normal @ reference), 1.0, atol=1e-12)
    # Centred on the apex: tilt 0 is the top, a tilt moves it by that angle away from z.
    mid = unit[4]
    assert_allclose(mid[2], math.cos(tilt), atol=1e-12)
    # The horizontal diameter runs along the azimuth.
    chord = unit[-1] - unit[0]
    assert_allclose(chord / np.linalg.norm(chord), [math.cos(0.7), math.sin(0.7), 0], atol=1e-12)


def test_zsurface_knots_are_depth_below_the_surface_along_its_normal():
    config = SurfacePathConfig(
        surface="zsurface", knots=6, depth=0.004, section_start=[-0.2, 0.3], section_end=[0.1, 0.6]
    )
    knots, _ = knot_points(ZSURF, config)
    xy = np.linspace([-0.2, 0.3], [0.1, 0.6], 6)
    S, n = ZSURF.point_and_normal(xy[:, 0], xy[:, 1])
    assert_allclose(knots, S - 0.004 * n, atol=1e-15)
    # The foot point of each knot is its section point, found independently.
    for knot, expected in zip(knots, xy):
        assert_allclose(_zsurface_foot(knot), expected, atol=1e-12)


def test_surface_normal_is_the_normal_at_the_nearest_point():
    rng = np.random.default_rng(1)
    xy = rng.uniform([-0.6, 0.15], [0.6, 0.85], size=(20, 2))
    S, n = ZSURF.point_and_normal(xy[:, 0], xy[:, 1])
    d = rng.uniform(-0.01, 0.05, size=20)  # inside the tissue and above it
    p = S + d[:, None] * n
    assert_allclose(surface_normal_at(ZSURF, p), n, atol=1e-12)
    single = surface_normal_function(ZSURF)
    assert_allclose(np.array([single(q) for q in p]), n, atol=1e-12)
    # Not the normal straight below p: that one differs by up to milliradians here.
    below = ZSURF.normal(p[:, 0], p[:, 1])
    assert np.max(np.linalg.norm(below - n, axis=1)) > 1e-3
    q = SPHERE.p_WC + rng.normal(size=(5, 3))
    expected = (q - SPHERE.p_WC) / np.linalg.norm(q - SPHERE.p_WC, axis=1, keepdims=True)
    assert_allclose(surface_normal_at(SPHERE, q), expected, atol=1e-15)
    assert_allclose([surface_normal_function(SPHERE)(x) for x in q], expected, atol=1e-15)


# --- the planned programme on the real scenarios ---------------------------------------------


@pytest.mark.parametrize("name", ["sphere", "zsurface"])
def test_fk_of_the_programme_puts_the_tool_axis_along_minus_normal_through_the_tip(name):
    plan, config = _plan(name)
    surface = make_surface(config.surface)
    X_WF = X_WB @ puma.forward_kinematics_batch(plan.q)
    assert_allclose(X_WF, plan.X_WF, atol=1e-9)  # q solves the IK at every sample
    z = X_WF[:, :3, 2]
    tip = X_WF[:, :3, 3] + TOOL_TIP_OFFSET * z
    assert_allclose(tip, plan.p_WTip, atol=1e-9)
    every = slice(None, None, 5) if name == "zsurface" else slice(None)  # scipy is slow-ish
    normals = _independent_normals(surface, plan.p_WTip[every])
    assert_allclose(z[every], -normals, atol=1e-9)
    assert_allclose(plan.normals[every], normals, atol=1e-9)


@pytest.mark.parametrize("name", ["sphere", "zsurface"])
def test_programme_is_continuous_and_within_the_joint_limits(name):
    plan, config = _plan(name)
    assert puma.within_limits(plan.q, wrap=False).all()
    # 10 ms samples of a 3 s traverse: a 2π (or branch) jump would show as a huge step.
    assert np.max(np.abs(np.diff(plan.q, axis=0))) < 0.02
    # One branch all along: the labels of the IK solution matching the last sample.
    X_0F = puma.forward_kinematics(plan.q[-1])
    labels = {
        f"{s.shoulder},{s.elbow},{s.wrist}"
        for s in puma.inverse_kinematics_labelled(X_0F, respect_limits=True)
        if np.allclose(np.angle(np.exp(1j * (s.q - plan.q[-1]))), 0.0, atol=1e-7)
    }
    assert plan.branch in labels


@pytest.mark.parametrize("name", ["sphere", "zsurface"])
def test_joint_trajectory_passes_through_the_samples_with_continuous_derivatives(name):
    plan, _ = _plan(name)
    traj = plan.trajectory
    assert_allclose(traj.start_time(), 0.0)
    assert_allclose(traj.end_time(), plan.times[-1])
    values = np.array([traj.value(t).ravel() for t in plan.times[::7]])
    assert_allclose(values, plan.q[::7], atol=1e-12)
    eps = 1e-7
    breaks = plan.times[1:-1:11]
    for order in (1, 2):
        d = traj.derivative(order)
        left = np.array([d.value(t - eps).ravel() for t in breaks])
        right = np.array([d.value(t + eps).ravel() for t in breaks])
        scale = np.max(np.abs(left)) + 1e-3
        assert np.max(np.abs(left - right)) < 1e-4 * scale
    # Starts and ends at rest.
    v = traj.derivative(1)
    assert_allclose(v.value(0.0).ravel(), 0.0, atol=1e-12)
    assert_allclose(v.value(plan.times[-1]).ravel(), 0.0, atol=1e-12)


def test_spline_through_the_knots_stays_on_the_arc():
    # 1.2.5: 9 knots over π/2 at h = 2 mm. The cubic stays within a few µm of the arc
    # R − h; straight segments would sag by x1 = 2(R − h)·sin²(π/64) ≈ 0.57 mm.
    plan, config = _plan("sphere")
    window = _traverse(plan)
    r = np.linalg.norm(plan.p_WTip[window] - SPHERE.p_WC, axis=1)
    phi = config.arc_angle / (config.knots - 1)
    sag = 2 * (SPHERE.radius - config.depth) * math.sin(phi / 4) ** 2
    assert np.max(np.abs(r - (SPHERE.radius - config.depth))) < 1e-5  # measured 4.9 µm
    assert np.max(np.abs(r - (SPHERE.radius - config.depth))) < 0.01 * sag
    # The spline of coplanar knots stays in the arc's plane.
    k = plan.knots - SPHERE.p_WC
    plane_normal = np.cross(k[0], k[-1])
    plane_normal /= np.linalg.norm(plane_normal)
    assert_allclose((plan.p_WTip[window] - SPHERE.p_WC) @ plane_normal, 0.0, atol=1e-12)


# --- formula (7): straight segments on the sphere ---------------------------------------------


def test_mid_chord_immersion_is_depth_plus_the_chord_sag_of_formula_7():
    # One chord of 1.2.9's spacing φ = π/6 at h = 5 mm; its midpoint is the traverse's middle
    # sample (t = 0.75 + 1.5 s). The chord lies inside the convex sphere: deeper by x1.
    h, phi = 0.005, math.pi / 6
    config = SurfacePathConfig(knots=2, depth=h, arc_angle=phi, interpolation="segments")
    plan = PlanSurfacePath(SPHERE, config, TOOL, X_WB)
    i = int(np.argmin(np.abs(plan.times - 2.25)))
    assert_allclose(plan.times[i], 2.25, atol=1e-12)
    immersion = SPHERE.radius - np.linalg.norm(plan.p_WTip[i] - SPHERE.p_WC)
    x1 = (SPHERE.radius - h) * (1 - math.cos(phi / 2))
    assert_allclose(x1, 2 * (SPHERE.radius - h) * math.sin(phi / 4) ** 2, rtol=1e-12)
    assert_allclose(immersion, h + x1, rtol=0, atol=1e-12)
    # Formula (7) writes x1 = 2R·sin²(φ/4), the sag of an arc of radius R; the knots' arc has
    # radius R − h, so its sag is that times (1 − h/R) (4 % less here).
    assert_allclose(x1, (1 - h / SPHERE.radius) * 2 * SPHERE.radius * math.sin(phi / 4) ** 2)


def test_segments_through_seven_knots_over_pi_sag_between_every_pair():
    # 1.2.9's path: 7 knots over an arc of π, h = 5 mm (plane tilted 45°: the vertical plane
    # passes the wrist singularity with this base). Immersion h at the knots, h + x1 mid-chord.
    h, phi = 0.005, math.pi / 6
    config = SurfacePathConfig(
        knots=7,
        depth=h,
        arc_angle=math.pi,
        arc_tilt=math.pi / 4,
        interpolation="segments",
        sample_period=0.002,
    )
    plan = PlanSurfacePath(SPHERE, config, TOOL, X_WB)
    window = _traverse(plan)
    p = plan.p_WTip[window]
    immersion = SPHERE.radius - np.linalg.norm(p - SPHERE.p_WC, axis=1)
    x1 = (SPHERE.radius - h) * (1 - math.cos(phi / 2))
    # Every sample lies on one of the chords between consecutive knots.
    k = plan.knots
    a, b = k[:-1], k[1:]  # (6, 3) chord ends
    t = np.einsum("pij,ij->pi", p[:, None] - a, b - a) / np.sum((b - a) ** 2, axis=1)
    foot = a + np.clip(t, 0, 1)[..., None] * (b - a)
    distance = np.linalg.norm(p[:, None] - foot, axis=2).min(axis=1)
    assert np.max(distance) < 1e-12
    # The deepest samples reach h + x1 up to the sampling: |Δs|²/(8·(R − h)) at most.
    step = np.max(np.linalg.norm(np.diff(p, axis=0), axis=1))
    sampling = step**2 / (8 * (SPHERE.radius - h - x1))
    assert h + x1 - sampling <= immersion.max() <= h + x1 + 1e-12
    assert_allclose(immersion.min(), h, atol=1e-12)
    assert sampling < 1e-3 * x1


# --- time law --------------------------------------------------------------------------------


def test_phases_are_contiguous_and_sum_to_the_duration():
    plan, config = _plan("sphere")
    phases = [plan.phases[name] for name in ("approach", "dwell", "traverse", "hold")]
    assert phases[0][0] == 0.0
    for (_, end), (start, _) in zip(phases[:-1], phases[1:]):
        assert end == start
    assert_allclose(phases[-1][1], config.duration)
    assert_allclose([e - s for s, e in phases], [0.5, 0.25, 3.0, 0.5])
    assert_allclose(plan.times[[0, -1]], [0.0, config.duration])
    assert_allclose(np.diff(plan.times), config.sample_period, rtol=1e-9)


@pytest.mark.parametrize("name", ["sphere", "zsurface"])
def test_tip_rests_at_the_ends_of_the_traverse_and_during_dwell_and_hold(name):
    plan, config = _plan(name)
    t2, t3 = plan.traverse_window
    dwell = (plan.times >= plan.phases["dwell"][0]) & (plan.times <= t2)
    hold = plan.times >= t3
    assert_allclose(plan.p_WTip[dwell] - plan.knots[0], 0.0, atol=1e-15)
    assert_allclose(plan.p_WTip[hold] - plan.knots[-1], 0.0, atol=1e-15)
    # Quintic blend: the first step of the traverse moves ≈ 10·L·(Δt/T)³, not L·Δt/T.
    i2 = int(np.argmin(np.abs(plan.times - t2)))
    i3 = int(np.argmin(np.abs(plan.times - t3)))
    length = np.sum(np.linalg.norm(np.diff(plan.p_WTip[i2 : i3 + 1], axis=0), axis=1))
    u = config.sample_period / config.traverse_time
    for a, b in ((i2, i2 + 1), (i3 - 1, i3)):
        moved = np.linalg.norm(plan.p_WTip[b] - plan.p_WTip[a])
        assert 0 < moved < 1.01 * 10 * length * u**3
    # Velocity peaks mid-traverse at 15/8·L/T (quintic), within the sampling.
    speed = np.linalg.norm(np.diff(plan.p_WTip[i2 : i3 + 1], axis=0), axis=1) / config.sample_period
    assert_allclose(speed.max(), 1.875 * length / config.traverse_time, rtol=2e-3)


@pytest.mark.parametrize("name", ["sphere", "zsurface"])
def test_approach_descends_along_the_first_knots_normal_with_a_fixed_tool(name):
    plan, config = _plan(name)
    surface = make_surface(config.surface)
    approach = plan.times <= plan.phases["approach"][1]
    n0 = _independent_normals(surface, plan.knots[:1])[0]
    surface_point = plan.knots[0] + config.depth * n0
    # Starts approach_height above the surface, on the normal, and ends on the first knot.
    assert_allclose(plan.p_WTip[0], surface_point + config.approach_height * n0, atol=1e-12)
    assert_allclose(plan.p_WTip[approach][-1], plan.knots[0], atol=1e-12)
    offset = plan.p_WTip[approach] - plan.knots[0]
    height = offset @ n0
    assert_allclose(offset - height[:, None] * n0, 0.0, atol=1e-12)
    assert np.all(np.diff(height) <= 0.0)
    # The tool does not turn while it descends along one normal line.
    R = plan.X_WF[approach, :3, :3]
    assert_allclose(R, np.broadcast_to(R[0], R.shape), atol=1e-9)
    assert_allclose(R[0][:, 2], -n0, atol=1e-12)


# --- IK branch -------------------------------------------------------------------------------


def test_auto_branch_has_the_widest_joint_limit_margin_and_a_named_branch_is_honoured():
    plan, config = _plan("zsurface")
    X_0F = np.linalg.inv(X_WB) @ plan.X_WF[0]
    solutions = puma.inverse_kinematics_labelled(X_0F, respect_limits=True)
    lo, hi = puma.JOINT_LIMITS.T

    def margin(s):
        return np.min(np.minimum(s.q - lo, hi - s.q) / (hi - lo))

    best = max(solutions, key=margin)
    assert len(solutions) > 1
    assert plan.branch == f"{best.shoulder},{best.elbow},{best.wrist}"
    assert_allclose(plan.q[0], best.q, atol=1e-12)
    other = next(s for s in solutions if s is not best)
    label = f"{other.shoulder},{other.elbow},{other.wrist}"
    named = SurfacePathConfig(**{**vars(config), "ik_branch": label})
    plan2 = PlanSurfacePath(ZSURF, named, TOOL, X_WB)
    assert plan2.branch == label
    assert_allclose(plan2.q[0], other.q, atol=1e-12)
    assert_allclose(X_WB @ puma.forward_kinematics_batch(plan2.q), plan.X_WF, atol=1e-9)
    assert np.max(np.abs(plan2.q - plan.q)) > 1.0  # really another arm configuration


# --- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"knots": 1}, r"path\.knots = 1: an integer in \[2, 1000\]"),
        ({"depth": -0.001}, r"path\.depth = -0\.001: a depth in \[0, 0\.05\] m"),
        ({"surface": "cube"}, r"path\.surface = 'cube': one of sphere, zsurface"),
        ({"interpolation": "bezier"}, r"path\.interpolation = 'bezier': one of segments, spline"),
        ({"arc_angle": 3.2}, r"path\.arc_angle = 3\.2: an angle in \[0\.001, 3\.14159\] rad"),
        ({"traverse_time": 0.0}, r"path\.traverse_time = 0\.0: a time in \[0\.01, 3600\] s"),
    ],
)
def test_bad_config_names_parameter_value_and_what_is_allowed(changes, message):
    config = SurfacePathConfig(**changes)
    with pytest.raises(WorkbenchInputError, match=message):
        PlanSurfacePath(SPHERE, config, TOOL, X_WB)


def test_make_surface_rejects_an_unknown_name():
    with pytest.raises(WorkbenchInputError, match=r"path\.surface = 'torus'"):
        make_surface("torus")
    assert isinstance(make_surface("zsurface"), ZSurface)
    custom = SphereSurface(center=(0.3, 0.1, 0.2))
    assert make_surface("sphere", sphere=custom) is custom


@pytest.mark.parametrize(
    "field, value", [("section_end", [0.1, 0.95]), ("section_start", [-0.8, 0.3])]
)
def test_zsurface_section_outside_the_domain_is_refused(field, value):
    config = SurfacePathConfig(surface="zsurface", **{field: value})
    with pytest.raises(WorkbenchInputError, match=rf"path\.{field} = .*zSurface's domain"):
        PlanSurfacePath(ZSURF, config, TOOL, X_WB)


def test_unreachable_path_names_its_first_knot():
    far = SphereSurface(center=(2.4, 0.0, 0.3))
    with pytest.raises(UnreachablePoseError, match=r"path knot 1 of 7 at \[2\.4.*out of reach"):
        PlanSurfacePath(far, SurfacePathConfig(), TOOL, X_WB)
    # Only the far end out of reach: the message names that knot, not the first.
    edge = SphereSurface(center=(0.75, 0.0, 0.3))
    config = SurfacePathConfig(knots=5, arc_angle=math.pi, arc_azimuth=0.0)
    with pytest.raises(UnreachablePoseError, match=r"path knot (\d) of 5") as error:
        PlanSurfacePath(edge, config, TOOL, X_WB)
    assert "knot 1 of" not in str(error.value)


def test_unknown_ik_branch_lists_the_valid_ones():
    plan, config = _plan("sphere")
    X_0F = np.linalg.inv(X_WB) @ plan.X_WF[0]
    valid = [
        f"{s.shoulder},{s.elbow},{s.wrist}"
        for s in puma.inverse_kinematics_labelled(X_0F, respect_limits=True)
    ]
    bad = SurfacePathConfig(**{**vars(config), "ik_branch": "left,sideways,noflip"})
    with pytest.raises(WorkbenchInputError, match=r"path\.ik_branch = 'left,sideways,noflip'") as e:
        PlanSurfacePath(SPHERE, bad, TOOL, X_WB)
    for label in valid:
        assert label in str(e.value)
    assert "'auto'" in str(e.value)
