"""Cooperative carrying by N ManGo robots: the body's pose path → every robot's joint references
(dissertation 2.2.2–2.2.3, eq. (28)–(30), Appendix 1).

The body frame G moves along a straight line in {S} with a set orientation and a cubic time law
(`BodyPath`; Appendix 1: `appendix1_body_path`). Robot i holds G at its grasp point ^G r_i
(or a grasp frame X_GQi). Its gripper target in its base frame B_i is (28)–(30):

    ^{Bi}P_i = ^{Bi}_S R (^S_G R·^G r_i + ^S P_GORG) + ^{Bi}P_SORG,  i.e. X_BiQi = X_BiS·X_SG·X_GQi,

and IK (23), (25), (26) of `workbench.kinematics.mango` turns it into θ1, θ2, d3; θ4 is the
passive rod angle that keeps the gripper's yaw fixed in the body (yaw of X_BiQi − θ1 − θ2), the
reference a gripper that turns with the body would follow. Velocities come from the planar
Jacobian; cylinder strokes and their rates from (21)–(22) (`cylinder_strokes`, `moment_arms`).

Base placement of the two-robot problem (`appendix1_bases`): robot 1's base is {S} itself — the
joint-1 axis 100 mm from the two lines bounding the 0.5 × 0.5 m square x ∈ [−0.6, −0.1],
y ∈ [0.1, 0.6] (2.1), which holds the path from corner to corner. Robot 2 is robot 1 turned by π
about the vertical through the path's midpoint (`turned_base`): for a straight path with a set
orientation that turn maps the body path onto itself run backwards and swaps grasp points on
opposite sides, so robot 2's gripper runs robot 1's gripper path in reverse — the same joint
ranges and margins (its base position is also robot 1's mirror image across the path line).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.trajectories import PiecewisePolynomial

from workbench.errors import UnreachablePoseError, WorkbenchInputError, bad_value
from workbench.kinematics import mango
from workbench.mango_model import BOX_SIZE, D3_LIMITS

APPENDIX1_START_XY = (-0.375 - 0.17, 0.375 - 0.2)
"""[m] p_x(0), p_y(0) of Appendix 1: the body centre's start in {S}."""
APPENDIX1_TRAVEL = 0.37
"""[m] Travel along Ox and along Oy: 0.0444·25 − 0.00592·125 = 0.37 (Appendix 1, t = 5 s)."""
APPENDIX1_DURATION = 5.0
"""[s] Appendix 1's cubic stops at t = 5 s (ṗ(5) = 0.0888·5 − 0.01776·25 = 0)."""
APPENDIX1_YAW = -np.pi / 4
"""[rad] The set orientation of G in {S} — chosen (the text shows it only in a figure): G's x
axis along (1, −1)/√2, normal to the path, pointing at robot 1, so grasps at ±x_G face the two
robots."""
SQUARE = ((-0.6, -0.1), (0.1, 0.6))
"""[m] The 0.5 × 0.5 m working square in {S} = robot 1's base frame (x range, y range)."""
SINGULAR_SIN_THETA2 = 1e-6
"""|sin θ2| below which the arm is folded or stretched: joint rates are unbounded there."""


@dataclasses.dataclass(frozen=True)
class BodyPath:
    """Straight-line motion of the body frame G in {S}: X_SG(t) from `X_SG_start` to `X_SG_end`
    with s(τ) = 3τ² − 2τ³, τ = (t − start_time)/duration (zero velocity at both ends; Appendix
    1's cubic for 0.37 m over 5 s: 0.0444t² − 0.00592t³). Orientation turns about the fixed axis
    of R_start⁻¹·R_end by s(τ) times its angle. Before `start_time` the body rests at the start,
    after it at the end."""

    X_SG_start: RigidTransform
    X_SG_end: RigidTransform
    duration: float
    start_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("X_SG_start", "X_SG_end"):
            if not isinstance(getattr(self, name), RigidTransform):
                raise bad_value(name, getattr(self, name), "need a pydrake.math.RigidTransform")
        for name, low in (("duration", 0.0), ("start_time", None)):
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and np.isfinite(value)
            if not ok or (low is not None and not value > low):
                allowed = "a finite number > 0 [s]" if low is not None else "a finite number [s]"
                raise bad_value(f"body_path.{name}", value, f"need {allowed}")

    @property
    def end_time(self) -> float:
        return self.start_time + self.duration

    def _law(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.clip((times - self.start_time) / self.duration, 0.0, 1.0)
        # At the ends the acceleration jumps (a cubic): report the moving side's limit there.
        moving = (times >= self.start_time) & (times <= self.end_time)
        s = tau * tau * (3.0 - 2.0 * tau)
        s_dot = np.where(moving, 6.0 * tau * (1.0 - tau) / self.duration, 0.0)
        s_ddot = np.where(moving, (6.0 - 12.0 * tau) / self.duration**2, 0.0)
        return s, s_dot, s_ddot

    def _rotation_axis_angle(self) -> tuple[np.ndarray, float]:
        R_0 = self.X_SG_start.rotation()
        turn = AngleAxis((R_0.inverse() @ self.X_SG_end.rotation()).matrix())
        return turn.axis(), float(turn.angle())

    def sample(self, times) -> tuple[list[RigidTransform], np.ndarray, np.ndarray, np.ndarray]:
        """(X_SG (T), v_SG (T, 3) [m/s], ω_SG (T, 3) [rad/s], a_SG (T, 3) [m/s²]) at `times`;
        velocities of G's origin and the angular velocity, in {S}."""
        times = np.asarray(times, dtype=float)
        s, s_dot, s_ddot = self._law(times)
        p_0, p_1 = self.X_SG_start.translation(), self.X_SG_end.translation()
        axis, angle = self._rotation_axis_angle()
        R_0 = self.X_SG_start.rotation()
        poses = [
            RigidTransform(
                R_0 @ RotationMatrix(AngleAxis(angle * si, axis)), p_0 + si * (p_1 - p_0)
            )
            for si in s
        ]
        w_S = R_0.matrix() @ axis * angle  # ω = ṡ·angle·(R_0·axis): the axis is fixed in S too
        return (
            poses,
            np.outer(s_dot, p_1 - p_0),
            np.outer(s_dot, w_S),
            np.outer(s_ddot, p_1 - p_0),
        )


def appendix1_body_path(
    duration: float = APPENDIX1_DURATION,
    *,
    yaw: float = APPENDIX1_YAW,
    z: float = BOX_SIZE[2] / 2,
    start_time: float = 0.0,
) -> BodyPath:
    """Appendix 1's body motion: from (−0.545, 0.175) to (−0.175, 0.545) in {S} (0.37 m along
    each axis, corner to corner of `SQUARE`), set orientation `yaw`, centre height `z` (default:
    the box resting on the table). With duration = 5 s, p_x(t) = −0.375 + (−0.17 + 0.0444t² −
    0.00592t³), p_y(t) = 0.375 + (−0.2 + 0.0444t² − 0.00592t³)."""
    R = RotationMatrix.MakeZRotation(yaw)
    x0, y0 = APPENDIX1_START_XY
    return BodyPath(
        RigidTransform(R, [x0, y0, z]),
        RigidTransform(R, [x0 + APPENDIX1_TRAVEL, y0 + APPENDIX1_TRAVEL, z]),
        duration,
        start_time,
    )


def appendix1_grasps(half_width: float = BOX_SIZE[0] / 2) -> list[np.ndarray]:
    """^G r_1, ^G r_2: the centres of the box's two side faces ±x_G (opposite sides, at its
    mid-height, where the ball constraint is made)."""
    return [np.array([half_width, 0.0, 0.0]), np.array([-half_width, 0.0, 0.0])]


def turned_base(X_SB: RigidTransform, body_path: BodyPath) -> RigidTransform:
    """X_SB turned by π about the vertical through the path's midpoint (module docstring)."""
    mid = (body_path.X_SG_start.translation() + body_path.X_SG_end.translation()) / 2
    X_SM = RigidTransform([mid[0], mid[1], 0.0])
    return X_SM @ RigidTransform(RotationMatrix.MakeZRotation(np.pi)) @ X_SM.inverse() @ X_SB


def appendix1_bases(body_path: BodyPath | None = None) -> list[RigidTransform]:
    """[X_SB1, X_SB2]: robot 1 at {S}; robot 2 = `turned_base` of it, at (−0.72, 0.72) with
    yaw π for Appendix 1's path."""
    body_path = appendix1_body_path() if body_path is None else body_path
    X_SB1 = RigidTransform()
    return [X_SB1, turned_base(X_SB1, body_path)]


@dataclasses.dataclass(frozen=True)
class CooperativePlan:
    """Joint references of N robots carrying one body; index order (robot, time, component)."""

    times: np.ndarray  # (T,) [s]
    X_SG: list[RigidTransform]  # (T) body poses in {S}
    robot_names: tuple[str, ...]
    bases: tuple[RigidTransform, ...]  # X_SBi
    grasps: tuple[RigidTransform, ...]  # X_GQi (a point grasp: identity rotation)
    elbows: tuple[int, ...]
    p_B: np.ndarray  # (N, T, 3) gripper targets ^{Bi}P_i in each base frame [m], (28)–(30)
    yaw_B: np.ndarray  # (N, T) gripper yaw in each base frame [rad], continuous
    v_B: np.ndarray  # (N, T, 3) gripper target velocities in each base frame [m/s]
    theta: np.ndarray  # (N, T, 4) θ1, θ2 [rad], d3 [m], θ4 [rad]; θ4 unwrapped in time
    theta_dot: np.ndarray  # (N, T, 4)
    strokes: np.ndarray  # (N, T, 2) cylinder strokes q1, q2 [m], (21)–(22)
    stroke_rates: np.ndarray  # (N, T, 2) [m/s]

    def joint_trajectory(self, robot: int) -> PiecewisePolynomial:
        """Cubic Hermite through (θ, θ̇) of `robot` at `times`: a 4-row reference trajectory."""
        return PiecewisePolynomial.CubicHermite(
            self.times, self.theta[robot].T, self.theta_dot[robot].T
        )


def _as_grasp(grasp, index: int) -> RigidTransform:
    if isinstance(grasp, RigidTransform):
        return grasp
    p = np.asarray(grasp, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise bad_value(f"grasps[{index}]", grasp, "need a RigidTransform X_GQ or a point ^G r_i")
    return RigidTransform(p)


def _check_inputs(body_path, grasps, bases, times, elbows, robot_names):
    if not isinstance(body_path, BodyPath):
        raise bad_value("body_path", body_path, "need a BodyPath (e.g. appendix1_body_path())")
    if isinstance(grasps, (np.ndarray, RigidTransform)) or not isinstance(grasps, Sequence):
        raise bad_value("grasps", grasps, "need a list of grasps, one per robot")
    grasps = [_as_grasp(g, i) for i, g in enumerate(grasps)]
    n = len(grasps)
    if n == 0:
        raise bad_value("grasps", grasps, "need at least one grasp")
    if not isinstance(bases, Sequence) or len(bases) != n:
        raise bad_value("bases", bases, f"need a list of {n} RigidTransform X_SB, one per grasp")
    for i, X_SB in enumerate(bases):
        if not isinstance(X_SB, RigidTransform):
            raise bad_value(f"bases[{i}]", X_SB, "need a pydrake.math.RigidTransform X_SB")
    for i in range(n):
        for j in range(i):
            if np.linalg.norm(grasps[i].translation() - grasps[j].translation()) < 1e-6:
                raise bad_value(
                    "grasps",
                    [g.translation().tolist() for g in grasps],
                    f"grasps {j} and {i} are the same point: two grippers cannot hold it",
                )
    times = np.asarray(times, dtype=float)
    if (
        times.ndim != 1
        or times.size < 2
        or not np.all(np.isfinite(times))
        or np.any(np.diff(times) <= 0)
    ):
        raise bad_value(
            "times",
            times.shape if times.size > 6 else times,
            "need ≥ 2 finite, strictly increasing sample times [s]",
        )
    elbows = (1,) * n if elbows is None else tuple(elbows)
    if len(elbows) != n or any(e not in (1, -1) or isinstance(e, bool) for e in elbows):
        raise bad_value("elbows", elbows, f"need {n} signs, each +1 or −1")
    names = tuple(f"mango{i + 1}" for i in range(n)) if robot_names is None else tuple(robot_names)
    if len(names) != n:
        raise bad_value("robot_names", robot_names, f"need {n} names")
    return grasps, list(bases), times, elbows, names


def _yaw(R: np.ndarray) -> np.ndarray:
    return np.arctan2(R[..., 1, 0], R[..., 0, 0])


def _fmt(p) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in p) + ") m"


def _robot_references(name, X_SB, X_GQ, elbow, times, X_SG, v_SG, w_SG, first_only):
    """(p_B, yaw_B, v_B, θ, θ̇) of one robot; raises WorkbenchInputError naming it."""
    X_BS = X_SB.inverse()
    R_BS = X_BS.rotation().matrix()
    X_BQ = [X_BS @ X @ X_GQ for X in X_SG]  # (28)–(30)
    p_B = np.array([X.translation() for X in X_BQ])
    yaw_B = np.unwrap(_yaw(np.array([X.rotation().matrix() for X in X_BQ])))
    p_SQ = np.array([(X @ X_GQ).translation() for X in X_SG])
    r_S = p_SQ - np.array([X.translation() for X in X_SG])
    v_B = (R_BS @ (v_SG + np.cross(w_SG, r_S)).T).T
    w_z = (R_BS @ w_SG.T).T[:, 2]
    try:
        theta1, theta2, d3 = mango.inverse_kinematics(p_B, elbow)
    except UnreachablePoseError as error:
        k = _first_unreachable(p_B, elbow)
        what = (
            "at the start pose the grasp point"
            if first_only
            else "the body path takes the grasp point"
        )
        raise WorkbenchInputError(
            f"robot {name}: {what} out of its workspace at t = {times[k]:.4g} s, point "
            f"p_S = {_fmt(p_SQ[k])} (p_B = {_fmt(p_B[k])}): {error}"
        ) from None
    outside = (d3 < D3_LIMITS[0] - 1e-12) | (d3 > D3_LIMITS[1] + 1e-12)
    if np.any(outside):
        k = int(np.argmax(outside))
        raise WorkbenchInputError(
            f"robot {name}: gripper height out of reach at t = {times[k]:.4g} s, point "
            f"p_S = {_fmt(p_SQ[k])}: d3 = {d3[k]:.4g} m outside [{D3_LIMITS[0]:g}, "
            f"{D3_LIMITS[1]:g}] m"
        )
    sin2 = np.sin(theta2)
    if np.any(np.abs(sin2) < SINGULAR_SIN_THETA2):
        k = int(np.argmax(np.abs(sin2) < SINGULAR_SIN_THETA2))
        raise WorkbenchInputError(
            f"robot {name}: arm folded or stretched (θ2 = {np.degrees(theta2[k]):.6g}°) at "
            f"t = {times[k]:.4g} s, point p_S = {_fmt(p_SQ[k])}: joint rates unbounded"
        )
    theta4 = yaw_B - theta1 - theta2
    theta4 = theta4 - 2 * np.pi * np.round(theta4[0] / (2 * np.pi))  # start in (−π, π]
    theta = np.stack([theta1, theta2, d3, theta4], axis=-1)
    # Planar Jacobian of (16)–(17): [ẋ, ẏ] = J·[θ̇1, θ̇2], det J = l²·sin θ2.
    s1, c1 = np.sin(theta1), np.cos(theta1)
    s12, c12 = np.sin(theta1 + theta2), np.cos(theta1 + theta2)
    L = mango.L
    det = L * L * sin2
    t1_dot = (L * c12 * v_B[:, 0] + L * s12 * v_B[:, 1]) / det
    t2_dot = (-(L * c1 + L * c12) * v_B[:, 0] - (L * s1 + L * s12) * v_B[:, 1]) / det
    theta_dot = np.stack([t1_dot, t2_dot, v_B[:, 2], w_z - t1_dot - t2_dot], axis=-1)
    return p_B, yaw_B, v_B, theta, theta_dot


def _first_unreachable(p_B, elbow) -> int:
    for k, p in enumerate(p_B):
        try:
            mango.inverse_kinematics(p, elbow)
        except UnreachablePoseError:
            return k
    return 0


def plan_cooperative_carry(
    body_path: BodyPath,
    grasps: Sequence,
    bases: Sequence[RigidTransform],
    times,
    *,
    elbows: Sequence[int] | None = None,
    robot_names: Sequence[str] | None = None,
) -> CooperativePlan:
    """Joint, velocity and cylinder-stroke references of N robots carrying one body.

    Args:
        body_path: X_SG(t), e.g. `appendix1_body_path()`.
        grasps: per robot, its grasp point ^G r_i (3-vector) or grasp frame X_GQi in G.
        bases: per robot, its base pose X_SBi in {S}.
        times: sample times [s], strictly increasing.
        elbows: per robot, the sign of (23) (+1, the as-built arm, by default).
        robot_names: used in error messages ("mango1", … by default).

    Raises:
        WorkbenchInputError: grasp points not all reachable at the start pose ("grasps"), the
            body path taking a grasp point out of a robot's workspace (robot, time, point), a
            joint range or a stroke reference outside 0–150 mm, a folded/stretched arm.
    """
    grasps, bases, times, elbows, names = _check_inputs(
        body_path, grasps, bases, times, elbows, robot_names
    )
    # The start pose first: grasp points the robots cannot hold together are a grasp error.
    X_SG0, v0, w0, _ = body_path.sample(times[:1])
    for name, X_SB, X_GQ, elbow in zip(names, bases, grasps, elbows):
        try:
            _robot_references(name, X_SB, X_GQ, elbow, times[:1], X_SG0, v0, w0, True)
        except WorkbenchInputError as error:
            raise bad_value(
                "grasps",
                [g.translation().tolist() for g in grasps],
                f"the robots cannot reach their grasp points together: {error}",
            ) from None
    X_SG, v_SG, w_SG, _ = body_path.sample(times)
    per_robot = [
        _robot_references(name, X_SB, X_GQ, elbow, times, X_SG, v_SG, w_SG, False)
        for name, X_SB, X_GQ, elbow in zip(names, bases, grasps, elbows)
    ]
    p_B, yaw_B, v_B, theta, theta_dot = (np.array(x) for x in zip(*per_robot))
    strokes = mango.cylinder_strokes(theta[..., :2])
    stroke_rates = mango.moment_arms(theta[..., :2]) * theta_dot[..., :2]
    _check_strokes(strokes, names, times)
    return CooperativePlan(
        times=times,
        X_SG=X_SG,
        robot_names=names,
        bases=tuple(bases),
        grasps=tuple(grasps),
        elbows=elbows,
        p_B=p_B,
        yaw_B=yaw_B,
        v_B=v_B,
        theta=theta,
        theta_dot=theta_dot,
        strokes=strokes,
        stroke_rates=stroke_rates,
    )


def _check_strokes(strokes: np.ndarray, names, times) -> None:
    # IK's joint ranges already follow from the strokes; this guards the references themselves.
    tol = 1e-9
    bad = (strokes < -tol) | (strokes > mango.STROKE + tol)
    if np.any(bad):
        i, k, j = np.unravel_index(int(np.argmax(bad)), bad.shape)
        raise bad_value(
            f"stroke reference q{j + 1} of robot {names[i]} at t = {times[k]:.4g} s",
            f"{strokes[i, k, j] * 1e3:.4g} mm",
            f"cylinder strokes run 0–{mango.STROKE * 1e3:g} mm",
        )
