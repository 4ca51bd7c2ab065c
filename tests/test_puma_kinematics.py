"""PUMA 560 kinematics (Table 1, eqs (1)–(6)) against independent formulations."""

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.errors import UnreachablePoseError, WorkbenchInputError
from workbench.kinematics import puma

DEG = np.pi / 180.0
# Table 1 as printed (mm, degrees): alpha, a, d. Typed again so the module's table is checked.
TABLE_1_MM = [
    (-90, 0.0, 0.0),
    (0, 431.8, 149.09),
    (90, -20.32, 0.0),
    (-90, 0.0, 433.07),
    (90, 0.0, 0.0),
    (0, 0.0, 56.25),
]
A2, A3, D2, D4, D6 = 0.4318, -0.02032, 0.14909, 0.43307, 0.05625


def rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rot_x(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def dh_frames(q, table=TABLE_1_MM, scale=1e-3):
    """X_0i for i = 1..6 as the plain product of Rz(θ)·Tz(d)·Tx(a)·Rx(α)."""
    T, frames = np.eye(4), []
    for theta, (alpha, a, d) in zip(q, table):
        T = T @ rot_z(theta) @ trans(0, 0, d * scale) @ trans(a * scale, 0, 0) @ rot_x(alpha * DEG)
        frames.append(T)
    return frames


def wrap(angle):
    return np.pi - np.remainder(np.pi - angle, 2 * np.pi)


RNG = np.random.default_rng(20130)
GENERIC_Q = RNG.uniform(-np.pi, np.pi, size=(200, 6))


def near_singular_q(rng, n=20):
    """Joint vectors within 1e-6 of the wrist, elbow and shoulder singularities."""
    out = []
    for _ in range(n):  # wrist: θ5 ≈ 0 or ≈ π
        q = rng.uniform(-np.pi, np.pi, 6)
        q[4] = rng.choice([0.0, np.pi]) + rng.choice([-1, 1]) * rng.uniform(1e-7, 1e-6)
        out.append(q)
    for _ in range(n):  # elbow stretched: θ3 ≈ atan2(d4, a3)
        q = rng.uniform(-np.pi, np.pi, 6)
        q[2] = np.arctan2(D4, A3) + rng.choice([-1, 1]) * rng.uniform(1e-7, 1e-6)
        out.append(q)
    for _ in range(n):  # wrist centre within ~1e-6 m of the line u = 0 (shoulder singularity)
        q = rng.uniform(-np.pi, np.pi, 6)
        gx = A2 + A3 * np.cos(q[2]) + D4 * np.sin(q[2])
        gy = A3 * np.sin(q[2]) - D4 * np.cos(q[2])
        u_target = rng.choice([-1, 1]) * rng.uniform(1e-7, 1e-6)
        q[1] = wrap(
            rng.choice([-1, 1]) * np.arccos(u_target / np.hypot(gx, gy)) - np.arctan2(gy, gx)
        )
        out.append(q)
    return np.array(out)


SINGULAR_Q = near_singular_q(np.random.default_rng(7))


def test_dh_table_is_table_1():
    for row, (alpha, a, d) in zip(puma.DH_TABLE, TABLE_1_MM):
        assert_allclose([row.alpha, row.a, row.d], [alpha * DEG, a * 1e-3, d * 1e-3], atol=1e-15)
    assert_allclose(puma.POSE_DRAWN, np.array([90, 0, 90, 0, 0, 0]) * DEG)


@pytest.mark.parametrize("q", [np.zeros(6), puma.POSE_DRAWN, *GENERIC_Q[:8]], ids=str)
def test_fk_equals_dh_product(q):
    assert_allclose(puma.forward_kinematics(q), dh_frames(q)[-1], atol=1e-14)


@pytest.mark.parametrize("q", GENERIC_Q[:8], ids=str)
def test_fk_equals_printed_closed_form(q):
    c, s = np.cos(q), np.sin(q)
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    px = c[0] * (D6 * (c23 * c[3] * s[4] + s23 * c[4]) + D4 * s23 + A3 * c23 + A2 * c[1]) - s[0] * (
        D6 * s[3] * s[4] + D2
    )
    pz = -D6 * (s23 * c[3] * s[4] - c23 * c[4]) + D4 * c23 - A3 * s23 - A2 * s[1]
    p = puma.forward_kinematics(q)[:3, 3]
    assert_allclose([p[0], p[2]], [px, pz], atol=1e-14)


def test_s23_is_sine_of_sum_not_difference():
    q = np.array([0.3, 0.5, 1.0, 0.2, 0.6, 0.1])  # θ3 well away from 0 and π
    s_diff, c_diff = np.sin(q[1] - q[2]), np.cos(q[1] - q[2])
    pz_misprint = -D6 * (s_diff * np.cos(q[3]) * np.sin(q[4]) - c_diff * np.cos(q[4])) + (
        D4 * c_diff - A3 * s_diff - A2 * np.sin(q[1])
    )
    assert abs(puma.forward_kinematics(q)[2, 3] - pz_misprint) > 0.1


def test_drawn_pose_is_wrist_singular_and_nearly_stretched():
    X = puma.forward_kinematics(puma.POSE_DRAWN)
    p_W = X[:3, 3] - D6 * X[:3, 2]
    # Flange along +y0, arm horizontal: the wrist centre is a2 + d4 out, a3 off the axis.
    assert_allclose(p_W, [-D2, A2 + D4, -A3], atol=1e-15)
    assert_allclose(X[:3, 2], [0, 1, 0], atol=1e-15)
    # Exactly stretched only at θ3 = atan2(d4, a3) ≈ 92.69°, where the reach is a2 + √(a3²+d4²).
    assert puma.THETA3_STRETCHED / DEG == pytest.approx(92.6864, abs=1e-4)
    q = puma.POSE_DRAWN.copy()
    q[2] = puma.THETA3_STRETCHED
    X = puma.forward_kinematics(q)
    p_W = X[:3, 3] - D6 * X[:3, 2]
    rho = np.hypot(np.sqrt(p_W[0] ** 2 + p_W[1] ** 2 - D2**2), p_W[2])
    assert rho == pytest.approx(A2 + np.hypot(A3, D4), abs=1e-12)
    # Wrist singular: θ4 is the requested reference, θ6 completes the pose.
    solutions = puma.inverse_kinematics_labelled(
        puma.forward_kinematics(puma.POSE_DRAWN), theta4_singular=0.3
    )
    noflip = [s for s in solutions if s.wrist == "noflip" and abs(s.q[4]) < 1e-9]
    assert noflip and all(s.q[3] == pytest.approx(0.3) for s in noflip)
    assert any(
        np.abs(wrap(s.q - puma.POSE_DRAWN - [0, 0, 0, 0.3, 0, -0.3])).max() < 1e-9 for s in noflip
    )


def test_batch_fk_equals_single():
    X = puma.forward_kinematics_batch(GENERIC_Q)
    assert X.shape == (200, 4, 4)
    for q, Xi in zip(GENERIC_Q[:20], X[:20]):
        assert_allclose(Xi, puma.forward_kinematics(q), atol=0, rtol=0)


@pytest.mark.parametrize("q", np.concatenate([GENERIC_Q, SINGULAR_Q]), ids=str)
def test_ik_round_trip(q):
    X = puma.forward_kinematics(q)
    Q = puma.inverse_kinematics(X)
    for qi in Q:  # independent check by the plain DH product
        assert_allclose(dh_frames(qi)[-1], X, atol=1e-9)
    # Conditioning ~ 1e-16 / (distance to singularity) ≤ 1e-9 here; 1e-7 leaves margin.
    assert np.abs(wrap(Q - q)).max(axis=1).min() < 1e-7


@pytest.mark.parametrize("q", GENERIC_Q[:10], ids=str)
def test_eight_branches_with_geometric_labels(q):
    X = puma.forward_kinematics(q)
    solutions = puma.inverse_kinematics_labelled(X)
    assert len(solutions) == 8
    labels = {(s.shoulder, s.elbow, s.wrist) for s in solutions}
    assert labels == set(puma.BRANCH_LABELS)
    Q = np.array([s.q for s in solutions])
    assert np.min([np.abs(wrap(a - b)).max() for i, a in enumerate(Q) for b in Q[i + 1 :]]) > 1e-6
    for s in solutions:
        frames = dh_frames(s.q)
        p_shoulder = np.array([0.0, 0.0, 0.0])
        p_elbow, p_wrist = frames[1][:3, 3], frames[3][:3, 3]
        # Shoulder: sign of the wrist centre's reach u along x1 (FGL: "right" ⇔ ∂pz/∂θ2 > 0).
        x1 = frames[0][:3, 0]
        u = p_wrist @ x1
        assert s.shoulder == ("left" if u > 0 else "right")
        # Elbow: above or below the shoulder→wrist line, in the arm plane (x1 outward, z0 up).
        e_u, e_z = (p_elbow - p_shoulder) @ x1, p_elbow[2]
        t = e_u / u  # the line's point straight above/below the elbow, as a fraction
        assert s.elbow == ("up" if e_z > t * p_wrist[2] else "down")
        assert s.wrist == ("noflip" if s.q[4] > 0 else "flip")


def test_zero_pose_is_left_elbow_down():
    labels = {
        (s.shoulder, s.elbow)
        for s in puma.inverse_kinematics_labelled(puma.forward_kinematics(np.zeros(6)))
        if np.abs(wrap(s.q)).max() < 1e-9
    }
    assert labels == {("left", "down")}


def test_batch_equals_single():
    Q_true = np.concatenate([GENERIC_Q[:50], SINGULAR_Q])
    X = puma.forward_kinematics_batch(Q_true)
    Q, valid = puma.inverse_kinematics_batch(X)
    assert Q.shape == (len(X), 8, 6) and valid.shape == (len(X), 8)
    assert np.isnan(Q[~valid]).all() and not np.isnan(Q[valid]).any()
    for Xi, Qi, vi in zip(X, Q, valid):
        for s in puma.inverse_kinematics_labelled(Xi):
            assert vi[s.branch]
            assert puma.BRANCH_LABELS[s.branch] == (s.shoulder, s.elbow, s.wrist)
            assert_allclose(Qi[s.branch], s.q, atol=0, rtol=0)
    residual = np.abs(puma.forward_kinematics_batch(Q[valid]) - np.repeat(X, 8, 0)[valid.ravel()])
    assert residual.max() < 1e-9


def test_batch_marks_unreachable_and_limits():
    X = puma.forward_kinematics_batch(GENERIC_Q[:40])
    X[0, 0, 3] += 2.0  # far out of reach
    Q, valid = puma.inverse_kinematics_batch(X, respect_limits=True)
    assert not valid[0].any() and np.isnan(Q[0]).all()
    assert puma.within_limits(Q[valid]).all()
    for Xi, vi in zip(X[1:], valid[1:]):
        if vi.any():
            assert len(puma.inverse_kinematics(Xi, respect_limits=True)) <= vi.sum()
        else:
            with pytest.raises(UnreachablePoseError, match="violate JOINT_LIMITS"):
                puma.inverse_kinematics(Xi, respect_limits=True)


def test_unreachable_far_names_position_and_reach():
    X = np.eye(4)
    X[:3, 3] = (1.2, 0.3, 0.5)
    with pytest.raises(UnreachablePoseError) as error:
        puma.inverse_kinematics(X)
    message = str(error.value)
    assert "p_0F = (1.2, 0.3, 0.5) m" in message
    assert re.search(r"outside the reach range \[0\.00174\d*, 0\.8653\d*\] m", message)
    assert isinstance(error.value, WorkbenchInputError)


def test_unreachable_inside_shoulder_offset_cylinder():
    X = np.eye(4)
    X[:3, 3] = (0.05, -0.02, 0.4)  # wrist centre 5.4 cm from the joint-1 axis, d2 = 14.9 cm
    expected = r"closer than the shoulder offset d2 = 0\.14909"
    with pytest.raises(UnreachablePoseError, match=expected):
        puma.inverse_kinematics(X)


def test_boundary_pose_is_clamped_not_rejected():
    q = np.array([0.2, -0.4, puma.THETA3_STRETCHED, 0.3, 0.7, -0.1])  # on the outer boundary
    Q = puma.inverse_kinematics(puma.forward_kinematics(q))
    assert np.abs(wrap(Q - q)).max(axis=1).min() < 1e-6
    assert len(Q) == 4  # the two elbow branches merge when stretched


@pytest.mark.parametrize(
    "X",
    [
        np.eye(3),
        np.full((4, 4), np.nan),
        np.diag([1.0, 1.0, -1.0, 1.0]),
        np.diag([2.0, 1.0, 1.0, 1.0]),
    ],
    ids=["shape", "nan", "reflection", "scaled"],
)
def test_bad_pose_input(X):
    with pytest.raises(WorkbenchInputError, match="X_0F"):
        puma.inverse_kinematics(X)


# Corke's PUMA 560 (Robotics Toolbox for MATLAB, mdl_puma560.m; Paul's convention): d, a, alpha.
CORKE_DH = [
    (0.0, 0.0, 90),
    (0.0, 431.8, 0),
    (150.05, 20.3, -90),
    (431.8, 0.0, 90),
    (0.0, 0.0, -90),
    (0.0, 0.0, 0),
]
CORKE_QLIM_DEG = np.array(
    [[-160, 160], [-45, 225], [-225, 45], [-110, 170], [-100, 100], [-266, 266]]
)


def test_joint_limits_are_corke_ranges_in_this_convention():
    rng = np.random.default_rng(3)
    lo, hi = CORKE_QLIM_DEG[:, 0] * DEG, CORKE_QLIM_DEG[:, 1] * DEG
    corke_table = [(alpha, a, d) for d, a, alpha in CORKE_DH]
    offsets = []
    for q_corke in rng.uniform(lo, hi, size=(30, 6)):
        q = q_corke + puma.PAUL_TO_TABLE_OFFSET
        assert puma.within_limits(q)
        corke, ours = dh_frames(q_corke, corke_table), dh_frames(q)
        R_turn = rot_z(np.pi)[:3, :3]  # our base frame is Corke's turned by 180° about z
        offsets.append([c[:3, :3].T @ R_turn @ o[:3, :3] for c, o in zip(corke, ours)])
        # Same physical wrist centre, up to the two tables' ~1 mm differences in d2, a3, d4.
        assert np.linalg.norm(corke[3][:3, 3] - R_turn @ ours[3][:3, 3]) < 2e-3
    # Each link's two frames differ by one constant rotation, and every joint axis keeps its sense.
    offsets = np.array(offsets)
    assert_allclose(offsets, np.broadcast_to(offsets[0], offsets.shape), atol=1e-12)
    assert_allclose(offsets[0, :, 2, 2], 1.0, atol=1e-12)
    # Just outside Corke's range is outside ours (modulo 2π only where the range is < 360°).
    for j in range(6):
        for q_j in (lo[j] - 1e-3, hi[j] + 1e-3):
            q_corke = np.zeros(6)
            q_corke[j] = q_j
            q = q_corke + puma.PAUL_TO_TABLE_OFFSET
            assert puma.within_limits(q) == (j == 5)  # θ6 spans 532°: every angle, modulo 2π


def test_within_limits_wraps_and_vectorises():
    assert puma.within_limits(puma.POSE_DRAWN)
    q = np.zeros(6)
    q[1] = np.pi  # −180° is inside [−225°, 45°]: inside modulo 2π, outside as given
    assert puma.within_limits(q) and not puma.within_limits(q, wrap=False)
    q[4] = 101 * DEG
    assert not puma.within_limits(q)
    assert puma.within_limits(np.zeros((3, 6))).tolist() == [True, True, True]


def test_closest_solution_is_continuous_across_pi():
    q = np.array([0.4, -0.6, 1.2, 0.5, 0.8, np.pi - 1e-3])
    q_ref = q + [1e-3, -1e-3, 1e-3, 1e-3, -1e-3, 2e-3]  # θ6 reference just past +π
    result = puma.closest_solution(puma.forward_kinematics(q), q_ref)
    assert_allclose(result, q, atol=1e-9)
    # A reference one turn up on θ1 gets the representative one turn up.
    result = puma.closest_solution(puma.forward_kinematics(q), q_ref + [2 * np.pi, 0, 0, 0, 0, 0])
    assert_allclose(result, q + [2 * np.pi, 0, 0, 0, 0, 0], atol=1e-9)


def test_closest_solution_keeps_theta4_at_wrist_singularity():
    q = np.array([0.4, -0.6, 1.2, 0.0, 0.0, 0.0])
    result = puma.closest_solution(puma.forward_kinematics(q), [0.4, -0.6, 1.2, 0.9, 0.0, 0.0])
    assert result[3] == pytest.approx(0.9)
    assert_allclose(puma.forward_kinematics(result), puma.forward_kinematics(q), atol=1e-12)


def test_accepts_drake_rigid_transform():
    from pydrake.math import RigidTransform

    X = puma.forward_kinematics(GENERIC_Q[1])
    assert_allclose(puma.inverse_kinematics(RigidTransform(X)), puma.inverse_kinematics(X))
