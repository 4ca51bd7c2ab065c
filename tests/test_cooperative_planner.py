"""Cooperative planner (workbench.planning.cooperative): (28)–(30), IK, strokes, N robots."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.math import RigidTransform, RotationMatrix

from workbench.errors import WorkbenchInputError
from workbench.kinematics import mango
from workbench.planning.cooperative import (
    SQUARE,
    BodyPath,
    appendix1_bases,
    appendix1_body_path,
    appendix1_grasps,
    plan_cooperative_carry,
)

TIMES = np.linspace(0.0, 5.0, 501)
THIRD_BASE = RigidTransform(RotationMatrix.MakeZRotation(np.radians(-60)), [-0.4, -0.05, 0.0])
THIRD_GRASP = np.array([0.0, 0.05, 0.0])  # the box's front face (+y_G, along the path)


def _plan(n=2, times=TIMES):
    path = appendix1_body_path()
    grasps, bases = appendix1_grasps(), appendix1_bases(path)
    if n == 3:
        grasps, bases = grasps + [THIRD_GRASP], bases + [THIRD_BASE]
    return path, grasps, bases, plan_cooperative_carry(path, grasps, bases, times)


def test_appendix1_path_is_the_texts_polynomial():
    X_SG, v, _, a = appendix1_body_path().sample(TIMES)
    t = TIMES
    p = np.array([X.translation() for X in X_SG])
    assert_allclose(p[:, 0], -0.375 + (-0.17 + 0.0444 * t**2 - 0.00592 * t**3), atol=1e-14)
    assert_allclose(p[:, 1], 0.375 + (-0.2 + 0.0444 * t**2 - 0.00592 * t**3), atol=1e-14)
    assert_allclose(v[:, 0], 0.0888 * t - 0.01776 * t**2, atol=1e-14)
    assert_allclose(a[:, 1], 0.0888 - 0.03552 * t, atol=1e-14)
    R_set = RotationMatrix.MakeZRotation(-np.pi / 4).matrix()  # the set orientation
    assert all(np.abs(X.rotation().matrix() - R_set).max() < 1e-15 for X in X_SG)
    (lo_x, hi_x), (lo_y, hi_y) = SQUARE  # corner to corner inside the 0.5 × 0.5 m square
    assert np.all((p[:, 0] > lo_x) & (p[:, 0] < hi_x) & (p[:, 1] > lo_y) & (p[:, 1] < hi_y))


@pytest.mark.parametrize("n", [2, 3])
def test_planned_joints_put_every_gripper_on_its_grasp_point(n):
    path, grasps, bases, plan = _plan(n)
    assert plan.theta.shape == (n, TIMES.size, 4) and plan.strokes.shape == (n, TIMES.size, 2)
    for i in range(n):
        p_B, yaw = mango.forward_kinematics(*plan.theta[i].T)
        p_S = np.array([bases[i] @ p for p in p_B])
        target = np.array([X @ np.asarray(grasps[i]) for X in plan.X_SG])
        assert np.abs(p_S - target).max() <= 1e-9
        # θ4 keeps the gripper's yaw fixed in the body: the box's yaw less the base's.
        box_yaw = -np.pi / 4 - bases[i].rotation().ToRollPitchYaw().yaw_angle()
        assert_allclose(np.cos(yaw - box_yaw), 1.0, atol=1e-12)


def test_rates_are_the_derivatives_of_the_references():
    fine = np.linspace(0.0, 5.0, 5001)
    *_, plan = _plan(3, fine)
    h = fine[1] - fine[0]
    for values, rates in [(plan.theta, plan.theta_dot), (plan.strokes, plan.stroke_rates)]:
        central = (values[:, 2:] - values[:, :-2]) / (2 * h)
        assert_allclose(central, rates[:, 1:-1], atol=1e-6)  # O(h²) ≈ 1e-7 here
    assert_allclose(plan.strokes, mango.cylinder_strokes(plan.theta[..., :2]), atol=0)
    trajectory = plan.joint_trajectory(0)
    assert_allclose(trajectory.value(2.5).ravel(), plan.theta[0, 2500], atol=1e-15)
    # Zero velocity at both ends of the cubic law.
    assert_allclose(plan.theta_dot[:, [0, -1]], 0.0, atol=1e-15)


def test_second_base_mirrors_the_first_and_keeps_margins():
    path, _, bases, plan = _plan(2)
    assert_allclose(bases[1].translation(), [-0.72, 0.72, 0.0], atol=1e-15)
    assert_allclose(
        bases[1].rotation().matrix(), RotationMatrix.MakeZRotation(np.pi).matrix(), atol=1e-15
    )
    # Robot 2 runs robot 1's joint path backwards (θ1, θ2, d3): the same ranges and margins.
    assert_allclose(plan.theta[1, :, :3], plan.theta[0, ::-1, :3], atol=1e-12)
    # Margins over the whole path: ≥ 7° to every joint limit, ≥ 8 mm to every stroke end.
    for j in range(2):
        lo, hi = mango.JOINT_LIMITS[j]
        margin = min((plan.theta[:, :, j] - lo).min(), (hi - plan.theta[:, :, j]).min())
        assert margin > np.radians(7.0)
    assert plan.strokes.min() > 0.008 and plan.strokes.max() < mango.STROKE - 0.0079


def _shifted_path(dx, dy, duration=5.0):
    path = appendix1_body_path()
    shift = RigidTransform([dx, dy, 0.0])
    return BodyPath(path.X_SG_start, shift @ path.X_SG_end, duration)


def test_a_path_leaving_a_workspace_names_robot_time_and_point():
    path = _shifted_path(0.6, 0.6)  # robot 1's grasp point ends near its joint-1 axis
    with pytest.raises(
        WorkbenchInputError,
        match=r"robot mango\d: the body path .* t = [\d.]+ s, "
        r"point p_S = \(.*\) m",
    ):
        plan_cooperative_carry(path, appendix1_grasps(), appendix1_bases(), TIMES)


def test_a_stroke_reference_beyond_150_mm_is_refused():
    # Robot 1's grasp point moved towards its base's +x: θ1 falls below 44.19°, which would
    # need q1 > 150 mm.
    path = _shifted_path(0.25, -0.1)
    with pytest.raises(WorkbenchInputError, match=r"mango\d.*stroke q1 = 1[5-9]\d.*\[0, 150\] mm"):
        plan_cooperative_carry(path, appendix1_grasps(), appendix1_bases(), TIMES)


def test_grasp_points_the_robots_cannot_reach_together():
    far = [np.array([0.05, 0.0, 0.0]), np.array([-0.6, 0.0, 0.0])]  # 0.65 m apart
    with pytest.raises(
        WorkbenchInputError,
        match=r"grasps = .*cannot reach their grasp points "
        r"together: robot mango2",
    ):
        plan_cooperative_carry(appendix1_body_path(), far, appendix1_bases(), TIMES)
    same = [np.array([0.05, 0.0, 0.0])] * 2
    with pytest.raises(WorkbenchInputError, match="same point"):
        plan_cooperative_carry(appendix1_body_path(), same, appendix1_bases(), TIMES)


def test_gripper_height_out_of_the_rod_stroke():
    path = appendix1_body_path(z=0.2)  # d3 = 0.19 m > 0.09 m
    with pytest.raises(WorkbenchInputError, match=r"d3 = 0\.19 m outside"):
        plan_cooperative_carry(path, appendix1_grasps(), appendix1_bases(), TIMES)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(bases=[RigidTransform()]), "bases"),
        (dict(times=[0.0, 1.0, 1.0]), "times"),
        (dict(grasps=[[0.05, 0], [0, 0, 0]]), r"grasps\[0\]"),
        (dict(elbows=[1, 0]), "elbows"),
        (dict(body_path="appendix1"), "body_path"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = dict(
        body_path=appendix1_body_path(),
        grasps=appendix1_grasps(),
        bases=appendix1_bases(),
        times=TIMES,
    )
    args.update(kwargs)
    with pytest.raises(WorkbenchInputError, match=match):
        plan_cooperative_carry(**args)
    with pytest.raises(WorkbenchInputError, match="duration"):
        BodyPath(RigidTransform(), RigidTransform(), 0.0)
