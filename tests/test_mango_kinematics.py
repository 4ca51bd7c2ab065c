"""ManGo kinematics (ch. 2.1: Table 3, (16)–(27)) against independent formulations."""

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import least_squares

from workbench import mango_workspace as ws
from workbench.errors import UnreachablePoseError, WorkbenchInputError
from workbench.kinematics import mango

DEG = np.pi / 180.0
RNG = np.random.default_rng(2013)
# The text's numbers, typed again (mm) so the module's constants are checked.
L, D, D_MIN, A, B, M, N, D_RET = 450.0, 35.0, -60.0, 313.71, 110.0, 83.11, 340.0, 250.0


def modified_dh(alpha, a, d, theta):
    """Craig's ^{i−1}_iT = Rx(α)·Tx(a)·Rz(θ)·Tz(d), as a plain product of four matrices."""

    def rx(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def rz(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def tr(x, z):
        T = np.eye(4)
        T[0, 3], T[2, 3] = x, z
        return T

    return rx(alpha) @ tr(a, 0) @ rz(theta) @ tr(0, d)


def table3_pose(theta1, theta2, d3, theta4):
    rows = [(0, 0, D, theta1), (0, L, D, theta2), (0, L, d3 * 1e3, 0.0), (0, 0, D_MIN, theta4)]
    T = np.eye(4)
    for alpha, a, d, theta in rows:
        T = T @ modified_dh(alpha * DEG, a * 1e-3, d * 1e-3, theta)
    return T


def test_constants_are_the_texts():
    assert (mango.L, mango.D, mango.D_MIN) == (L * 1e-3, D * 1e-3, D_MIN * 1e-3)
    assert_allclose(mango.MOUNTS * 1e3, [[A, B], [M, N]], rtol=0, atol=1e-12)
    assert_allclose([mango.D1, mango.D2, mango.STROKE], [0.25, 0.25, 0.15])
    assert_allclose(np.degrees(mango.JOINT_TRAVEL), [95.0, 130.0])


@pytest.mark.parametrize("sample", range(20))
def test_fk_matches_table3_matrix_product(sample):
    theta1, theta2, theta4 = RNG.uniform(-np.pi, np.pi, 3)
    d3 = RNG.uniform(-0.1, 0.2)
    T = table3_pose(theta1, theta2, d3, theta4)
    p, yaw = mango.forward_kinematics(theta1, theta2, d3, theta4)
    assert_allclose(p, T[:3, 3], atol=1e-14)
    assert_allclose(T[:3, :3] @ [1, 0, 0], [np.cos(yaw), np.sin(yaw), 0.0], atol=1e-14)
    assert_allclose(T[:3, 2], [0, 0, 1.0], atol=1e-15)  # a = z0: the printed "a_x = 1" is a_z
    # the module's own Table 3 transforms agree with the plain product
    product = np.linalg.multi_dot(mango.link_transforms(theta1, theta2, d3, theta4))
    assert_allclose(product, T, atol=1e-14)


def test_fk_broadcasts_over_leading_axes():
    theta1 = RNG.uniform(0, 1, (4, 3))
    p, yaw = mango.forward_kinematics(theta1, 0.5, np.zeros((1, 3)))
    assert p.shape == (4, 3, 3) and yaw.shape == (4, 3)
    assert_allclose(p[..., 2], 2 * mango.D + mango.D_MIN)  # (18) with d3 = 0


def workspace_points():
    """Every outside square on a 41² grid (boundary included) and random annulus points."""
    points = [
        np.stack(ws.square_grid(sq, 41), axis=-1).reshape(-1, 2)
        for name, sq in ws.square_placements().items()
        if name.startswith("outside")
    ]
    r = mango.REACH_MAX * np.sqrt(RNG.uniform(1e-6, 1.0, 500))
    phi = RNG.uniform(-np.pi, np.pi, 500)
    points.append(np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1))
    xy = np.concatenate(points)
    return np.column_stack([xy, RNG.uniform(-0.1, 0.1, len(xy))])


@pytest.mark.parametrize("elbow", [+1, -1])
def test_ik_fk_round_trip_over_the_workspace(elbow):
    p = workspace_points()
    yaw = RNG.uniform(-np.pi, np.pi, len(p))
    theta1, theta2, d3, theta4 = mango.inverse_kinematics(p, elbow, yaw, limits=None)
    assert np.all(elbow * theta2 >= 0.0)  # the branch asked for
    p_back, yaw_back = mango.forward_kinematics(theta1, theta2, d3, theta4)
    assert_allclose(p_back, p, atol=1e-12)
    assert_allclose(np.angle(np.exp(1j * (yaw_back - yaw))), 0.0, atol=1e-12)


@pytest.mark.parametrize("elbow", [+1, -1])
def test_fk_ik_round_trip_in_joint_space(elbow):
    theta = RNG.uniform(0.0, 1.0, (300, 2)) * np.diff(mango.joint_limits(elbow)).T
    theta += mango.joint_limits(elbow)[:, 0]
    theta = theta[np.abs(np.abs(theta[:, 1]) - np.pi) > 1e-6]  # θ1 is free at the fold
    d3 = RNG.uniform(0.0, 0.1, len(theta))
    p, _ = mango.forward_kinematics(theta[:, 0], theta[:, 1], d3)
    theta1, theta2, d3_back = mango.inverse_kinematics(p, elbow)  # inside the stroke ranges
    assert_allclose(np.column_stack([theta1, theta2]), theta, atol=1e-7)
    assert_allclose(d3_back, d3, atol=1e-15)


@pytest.mark.parametrize("sample", range(12))
def test_ik_against_least_squares_on_fk(sample):
    """(23), (25) against a numerical solve of (16)–(17) from a random start."""
    r = RNG.uniform(0.05, 0.89)
    phi = RNG.uniform(-np.pi, np.pi)
    target = np.array([r * np.cos(phi), r * np.sin(phi)])

    def residual(theta):
        return mango.forward_kinematics(theta[0], theta[1], 0.0)[0][:2] - target

    found = least_squares(
        residual, RNG.uniform(-np.pi, np.pi, 2), xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    assert np.abs(found.fun).max() < 1e-12
    theta1_ls, theta2_ls = found.x
    elbow = 1 if np.sin(theta2_ls) >= 0 else -1
    theta1, theta2, _ = mango.inverse_kinematics([*target, 0.0], elbow, limits=None)
    assert np.angle(np.exp(1j * (theta1 - theta1_ls))) == pytest.approx(0.0, abs=1e-7)
    assert np.angle(np.exp(1j * (theta2 - theta2_ls))) == pytest.approx(0.0, abs=1e-7)


def test_elbow_sign_convention():
    """elbow +1: the elbow lies right of the base→tip ray seen from above (y < 0, tip on +x)."""
    for elbow in (+1, -1):
        theta1, theta2, _ = mango.inverse_kinematics([0.6, 0.0, 0.0], elbow, limits=None)
        elbow_point = mango.L * np.array([np.cos(theta1), np.sin(theta1)])
        assert np.sign(elbow_point[1]) == -elbow
        assert np.sign(theta2) == elbow


def test_ik_on_the_boundary_and_at_the_axis():
    theta1, theta2, _ = mango.inverse_kinematics([0.0, mango.REACH_MAX, 0.0], +1, limits=None)
    assert theta2 == pytest.approx(0.0, abs=1e-7) and theta1 == pytest.approx(np.pi / 2)
    _, theta2, _ = mango.inverse_kinematics([0.0, 0.0, 0.0], -1, limits=None)
    assert theta2 == pytest.approx(-np.pi)  # folded on the elbow −1 branch, not +π


def test_strokes_and_joint_angles_are_inverse():
    for elbow in (+1, -1):
        lo, hi = mango.joint_limits(elbow).T
        theta = lo + RNG.uniform(0, 1, (500, 2)) * (hi - lo)
        assert_allclose(
            mango.joint_angles(mango.cylinder_strokes(theta), elbow=elbow), theta, atol=1e-7
        )
    q = mango.STROKE_LIMITS[:, 0] + RNG.uniform(0, 1, (500, 2)) * np.diff(mango.STROKE_LIMITS).T
    assert_allclose(mango.cylinder_strokes(mango.joint_angles(q)), q, atol=1e-14)
    for mode in ((1, -1), (-1, 1), (-1, -1)):
        assert_allclose(
            mango.cylinder_strokes(theta, mode=mode), np.array(mode) * mango.cylinder_strokes(theta)
        )
        assert_allclose(
            mango.joint_angles(mango.cylinder_strokes(theta, mode=mode), elbow=-1, mode=mode),
            theta,
            atol=1e-7,
        )


def test_strokes_are_the_law_of_cosines_of_19_20():
    """(19)–(20) with α = π − θ, from the two pin points of each triangle."""
    theta = RNG.uniform(-np.pi, np.pi, (100, 2))
    k, p = mango.MOUNTS[:, 0], mango.MOUNTS[:, 1]
    alpha = np.pi - theta
    q = np.sqrt(k**2 + p**2 - 2 * k * p * np.cos(alpha)) - mango.RETRACTED
    assert_allclose(mango.cylinder_strokes(theta), q, atol=1e-15)


def test_joint_ranges_from_the_strokes():
    lo, hi = np.degrees(mango.JOINT_LIMITS).T
    assert_allclose([lo[0], hi[0], lo[1], hi[1]], [44.1910, 134.0823, 48.4392, 180.0], atol=1e-4)
    # ends: cylinder 1 uses its full stroke; cylinder 2 reaches 150 mm but bottoms out at the
    # fold, n − m − D2 = 6.89 mm, before it is retracted
    q = mango.cylinder_strokes(mango.JOINT_LIMITS.T)  # rows: lower ends, upper ends
    assert_allclose(q, [[0.150, 0.150], [0.0, (N - M - D_RET) * 1e-3]], atol=1e-12)
    assert_allclose(
        mango.STROKE_LIMITS, [[0.0, 0.150], [(N - M - D_RET) * 1e-3, 0.150]], atol=1e-12
    )
    # travel: 89.89° and 131.56° against the stated 95° and 130°
    assert_allclose(hi - lo, [89.8914, 131.5608], atol=1e-4)
    assert_allclose(mango.joint_limits(-1), -mango.JOINT_LIMITS[:, ::-1])


def test_moment_arm_against_finite_difference_and_pin_geometry():
    theta = RNG.uniform(0.05, np.pi - 0.05, (50, 2)) * RNG.choice([-1, 1], (50, 2))
    arm = mango.moment_arms(theta)
    step = 1e-6
    fd = (mango.cylinder_strokes(theta + step) - mango.cylinder_strokes(theta - step)) / (2 * step)
    assert_allclose(arm, fd, atol=1e-8)
    for j, (k, p) in enumerate(mango.MOUNTS):
        # fixed pin on the previous link at (−k, 0) (α = π − θ), moving pin p·(cos θ, sin θ)
        t = theta[:, j]
        fixed = np.array([-k, 0.0])
        moving = p * np.stack([np.cos(t), np.sin(t)], axis=-1)
        chord = moving - fixed
        h = np.linalg.norm(chord, axis=-1)
        assert_allclose(h, mango.cylinder_lengths(theta)[:, j], atol=1e-15)
        # distance from the joint axis to the cylinder's line
        distance = np.abs(fixed[0] * moving[:, 1] - fixed[1] * moving[:, 0]) / h
        assert_allclose(np.abs(arm[:, j]), distance, atol=1e-15)
        # statics: a force F along the cylinder (extending) at the moving pin, torque about the axis
        F = 100.0
        force = F * chord / h[:, None]
        torque = moving[:, 0] * force[:, 1] - moving[:, 1] * force[:, 0]
        assert_allclose(F * arm[:, j], torque, atol=1e-12)
    assert_allclose(mango.moment_arms(np.array([[0.0, np.pi]])), 0.0, atol=1e-15)  # dead points


def test_mount_solver_round_trips_and_symmetry():
    for _ in range(50):
        k, p = np.sort(RNG.uniform(0.05, 0.5, 2))[::-1]
        t_ext, t_ret = np.sort(RNG.uniform(0.1, np.pi, 2))
        h = np.sqrt(k * k + p * p + 2 * k * p * np.cos([t_ret, t_ext]))
        assert_allclose(mango.solve_mount(h[0], h[1], t_ret, t_ext), (k, p), rtol=1e-9)
        # the swapped mount (p, k) closes the same triangles: (27) cannot tell them apart
        assert_allclose(np.sqrt(p * p + k * k + 2 * p * k * np.cos([t_ret, t_ext])), h)


def test_mount_solver_against_the_texts_mount():
    h_min, h_max = 0.25, 0.40
    # joint 1: the text's a, b from the ranges its strokes imply (retracted end = larger θ)
    k, p = mango.solve_mount(h_min, h_max, mango.JOINT_LIMITS[0, 1], mango.JOINT_LIMITS[0, 0])
    assert_allclose([k, p], [A * 1e-3, B * 1e-3], rtol=1e-12)
    # joint 2: no θ gives h = 0.25 m with the text's m, n (n − m = 256.89 mm); with h_min =
    # 0.25 m at the fold the mount would be (336.97, 86.97) mm, not (340, 83.11)
    k, p = mango.solve_mount(h_min, h_max, np.pi, mango.JOINT_LIMITS[1, 0])
    assert_allclose([k * 1e3, p * 1e3], [336.9721, 86.9721], atol=1e-3)
    assert k - p == pytest.approx(0.25)
    k, p = mango.solve_mount((N - M) * 1e-3, h_max, np.pi, mango.JOINT_LIMITS[1, 0])
    assert_allclose([k, p], [N * 1e-3, M * 1e-3], rtol=1e-9)
    # the stated travel (95°, 130°) leaves a one-parameter family; the text's mount is no member
    for travel, target, gap in ((95.0, (A, B), 4.212), (130.0, (N, M), 4.929)):
        best = ws.nearest_mount_for_travel(h_min, h_max, travel * DEG, np.array(target) * 1e-3)
        assert best["distance"] * 1e3 == pytest.approx(gap, abs=2e-3)
        k, p = best["k"], best["p"]
        h = np.sqrt(
            k * k + p * p + 2 * k * p * np.cos([best["theta_retracted"], best["theta_extended"]])
        )
        assert_allclose(h, [h_min, h_max], atol=1e-12)


def test_mount_solver_rejects_impossible_ends():
    with pytest.raises(WorkbenchInputError, match="theta_min, theta_max"):
        mango.solve_mount(0.25, 0.40, 45 * DEG, 135 * DEG)  # ends swapped: kp < 0
    with pytest.raises(WorkbenchInputError, match="h_min, h_max"):
        mango.solve_mount(0.40, 0.25, 135 * DEG, 45 * DEG)


def test_unreachable_points_are_named():
    with pytest.raises(UnreachablePoseError, match=re.escape("p = (1, 0, 0.2) m (elbow +1)")) as e:
        mango.inverse_kinematics([1.0, 0.0, 0.2])
    assert "annulus" in str(e.value) and "0.9 m" in str(e.value)
    points = np.array([[-0.4, 0.4, 0.0], [-0.6, 0.6, 0.0]])  # the far corner of square Q2
    with pytest.raises(UnreachablePoseError, match=re.escape("p[1] = (-0.6, 0.6, 0) m")) as e:
        mango.inverse_kinematics(points)
    message = str(e.value)
    assert "θ2 = 38.94°" in message and "q2 = 158 mm" in message and "1 of 2" in message
    with pytest.raises(UnreachablePoseError, match="mirror branch"):
        mango.inverse_kinematics([0.3, 0.2, 0.0])  # needs θ1 < 0 on the as-built arm
    assert isinstance(UnreachablePoseError("x"), WorkbenchInputError)
    # without limits the same points solve
    theta1, theta2, _ = mango.inverse_kinematics(points, limits=None)
    assert np.degrees(theta2[1]) == pytest.approx(2 * np.degrees(np.arccos(0.6 * np.sqrt(2) / 0.9)))


def test_bad_inputs_raise():
    with pytest.raises(WorkbenchInputError, match="elbow"):
        mango.inverse_kinematics([0.3, 0.3, 0.0], elbow=0)
    with pytest.raises(WorkbenchInputError, match="p = "):
        mango.inverse_kinematics([0.3, 0.3])
    with pytest.raises(WorkbenchInputError, match="limits"):
        mango.inverse_kinematics([0.3, 0.3, 0.0], limits="travel")
    with pytest.raises(WorkbenchInputError, match="mode"):
        mango.cylinder_strokes([0.5, 0.5], mode=(1, 0))
    with pytest.raises(WorkbenchInputError, match="q2"):
        mango.joint_angles([0.05, -0.01])  # q2 < n − m − D2: no triangle closes
    with pytest.raises(WorkbenchInputError, match="theta1"):
        mango.forward_kinematics(np.nan, 0.0, 0.0)
