"""PUMA 560 forward and closed-form inverse kinematics (dissertation Table 1, eqs (1)–(6)).

Standard Denavit–Hartenberg, A_i = Rz(θi)·Tz(di)·Tx(ai)·Rx(αi), with the table of Fu, Gonzalez
& Lee (1987) in metres. The θ column of Table 1 is the pictured pose, not an offset: the joint
variable is θi itself. `POSE_DRAWN` = (90, 0, 90, 0, 0, 0)° is that pose, wrist-singular
(θ5 = 0) and nearly stretched; the elbow is exactly stretched at θ3 = atan2(d4, a3) ≈ 92.69°,
not 90°, because a3 ≠ 0. θ = 0 is the "L" pose (upper arm horizontal, forearm up).

Frames: 0 is the base (z0 up along joint 1, origin on the joint-2 axis), F = 6 the flange
(z6 = approach vector a, origin d6 beyond the wrist centre W = origin of frames 4 and 5).
`forward_kinematics(q)` returns X_0F. The printed closed forms use s23, c23: these are
sin/cos(θ2 + θ3), as the matrix product confirms (tests/test_puma_kinematics.py).

Inverse kinematics returns up to 8 branches, labelled after Fu, Gonzalez & Lee §3.4:

- shoulder "left" / "right": u = px·c1 + py·s1 (the wrist centre's reach along x1, in the arm
  plane) is > 0 / < 0. "right" is FGL's RIGHT arm: a positive θ2 alone lifts the wrist
  (∂pz/∂θ2 = −u). Seen from above, looking from the base towards the wrist, the shoulder
  offset d2 then sits to the right of that line. θ = 0 is a left arm (as Corke notes for Lee's
  table: "righty for Paul, lefty for Lee").
- elbow "up" / "down": in the vertical arm plane the elbow lies above / below the straight
  line from the shoulder (joint-2 axis) to the wrist centre. The "L" pose is elbow down.
- wrist "noflip" / "flip": θ5 ∈ [0, π] / θ5 ∈ [−π, 0]; the flip twin of (θ4, θ5, θ6) is
  (θ4 + π, −θ5, θ6 + π), the same flange pose (W = +1 / −1 in eq. (4)).

Branch index in `inverse_kinematics_batch`: b = 4·i_shoulder + 2·i_elbow + i_wrist with
i_shoulder = 0 left / 1 right, i_elbow = 0 up / 1 down, i_wrist = 0 noflip / 1 flip
(`BRANCH_LABELS[b]` gives the labels).

Well-conditioned replacements of the printed half-angle forms (which turn 0/0, e.g. eq. (1) at
py = −d2):

- eq. (1) → θ1 = atan2(py, px) − atan2(d2, u), u = ±√(px² + py² − d2²), from
  (px, py) = Rz(θ1)·(u, d2) for the wrist centre.
- eqs. (2)–(3) → law of cosines in the arm plane: a3·c3 + d4·s3 = K =
  (ρ² − a2² − a3² − d4²)/(2·a2), ρ² = u² + pz², so θ3 = β + atan2(±√(L² − K²), K) with
  L = √(a3² + d4²), β = atan2(d4, a3); then θ2 = atan2(−pz, u) − atan2(Fy, a2 + Fx) with the
  forearm (Fx, Fy) = (a3·c3 + d4·s3, a3·s3 − d4·c3) in frame 2.
- eqs. (4)–(6) are used as printed (they are atan2 forms). At the wrist singularity
  (|sin θ5| < `WRIST_SINGULAR_TOL`) eq. (4) is 0/0: θ4 is set to a reference (0, or the
  previous θ4 in `closest_solution`; + π for the flip branch) and eq. (6) then yields the θ6
  that completes the pose, since it needs only θ4, not θ5.

Square-root arguments that are slightly negative from round-off at the workspace boundary are
clamped to zero; poses beyond `REACH_TOL` outside it raise `UnreachablePoseError`. Every
solution is verified by forward kinematics (`VERIFY_TOL`).

Joint limits (`JOINT_LIMITS`): Corke's Robotics Toolbox for MATLAB, models/mdl_puma560.m
(from Wang & Chen, IEEE Trans. RA 7(4), 1991): [−160, 160], [−45, 225], [−225, 45],
[−110, 170], [−100, 100], [−266, 266]° in Paul's convention (α1 = +90°, …). The same physical
arm in this table (Lee's convention) has θ = q_Paul + (0, 180, 180, 0, 0, 0)° with the base
frame turned by 180° about z0 (every joint axis keeps its sense; the flange frames differ by
180° about the approach vector). The mapped ranges, with joint 2 shifted by −360° so that the
drawn pose lies inside, are [−160, 160], [−225, 45], [−45, 225], [−110, 170], [−100, 100],
[−266, 266]°. The test checks this mapping against Corke's DH table.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np

from workbench.errors import UnreachablePoseError, bad_value


@dataclasses.dataclass(frozen=True)
class DhRow:
    """One row of Table 1 (standard DH), lengths in metres, angles in radians."""

    a: float
    alpha: float
    d: float
    theta_drawn: float  # the pictured pose (Fig. 1.4), not an offset


_DEG = np.pi / 180.0

DH_TABLE: tuple[DhRow, ...] = (
    DhRow(a=0.0, alpha=-90 * _DEG, d=0.0, theta_drawn=90 * _DEG),
    DhRow(a=0.4318, alpha=0.0, d=0.14909, theta_drawn=0.0),
    DhRow(a=-0.02032, alpha=90 * _DEG, d=0.0, theta_drawn=90 * _DEG),
    DhRow(a=0.0, alpha=-90 * _DEG, d=0.43307, theta_drawn=0.0),
    DhRow(a=0.0, alpha=90 * _DEG, d=0.0, theta_drawn=0.0),
    DhRow(a=0.0, alpha=0.0, d=0.05625, theta_drawn=0.0),
)
"""Table 1 (Fu, Gonzalez & Lee PUMA 560), converted from mm and degrees."""

POSE_DRAWN = np.array([row.theta_drawn for row in DH_TABLE])
"""θ = (90, 0, 90, 0, 0, 0)°: the pictured pose, nearly stretched and wrist-singular."""

_A2 = DH_TABLE[1].a
_A3 = DH_TABLE[2].a
_D2 = DH_TABLE[1].d
_D4 = DH_TABLE[3].d
_D6 = DH_TABLE[5].d
_L = float(np.hypot(_A3, _D4))  # elbow-to-wrist-centre distance
_BETA = float(np.arctan2(_D4, _A3))  # θ3 at which the elbow is stretched

REACH_MIN = abs(_L - _A2)
"""Smallest shoulder-to-wrist-centre distance in the arm plane [m] (elbow folded)."""
REACH_MAX = _L + _A2
"""Largest shoulder-to-wrist-centre distance in the arm plane [m] (elbow stretched)."""
THETA3_STRETCHED = _BETA
"""θ3 [rad] at which the elbow is stretched (elbow singularity), ≈ 92.69°."""

JOINT_LIMITS = (
    np.array(
        [[-160, 160], [-225, 45], [-45, 225], [-110, 170], [-100, 100], [-266, 266]], dtype=float
    )
    * _DEG
)
"""(6, 2) joint ranges [rad] in this table's convention (see the module docstring)."""

PAUL_TO_TABLE_OFFSET = np.array([0.0, 180.0, 180.0, 0.0, 0.0, 0.0]) * _DEG
"""θ (this table) = q (Paul/Corke convention) + this, modulo 2π, base turned 180° about z0."""

BRANCH_LABELS: tuple[tuple[str, str, str], ...] = tuple(
    (shoulder, elbow, wrist)
    for shoulder in ("left", "right")
    for elbow in ("up", "down")
    for wrist in ("noflip", "flip")
)
"""(shoulder, elbow, wrist) label of each branch index of `inverse_kinematics_batch`."""

REACH_TOL = 1e-9
"""[m] Poses this far outside the workspace boundary are clamped onto it, not rejected."""
WRIST_SINGULAR_TOL = 1e-10
"""|sin θ5| below this is treated as the wrist singularity (θ4 set to a reference)."""
VERIFY_TOL = 1e-8
"""Largest allowed |FK(q) − X_0F| entry (m for position, unitless for rotation)."""
_DUPLICATE_TOL = 1e-7  # [rad] branches closer than this are one solution (at singularities)
_ORTHONORMAL_TOL = 1e-8


@dataclasses.dataclass(frozen=True, eq=False)
class IkSolution:
    """One inverse-kinematics solution with its branch labels (module docstring)."""

    q: np.ndarray  # (6,) [rad], each in (−π, π] or mapped into JOINT_LIMITS
    shoulder: Literal["left", "right"]
    elbow: Literal["up", "down"]
    wrist: Literal["noflip", "flip"]
    branch: int  # index into BRANCH_LABELS


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """A_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α) as a (4, 4) array (standard DH)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into (−π, π]."""
    return np.pi - np.remainder(np.pi - angle, 2.0 * np.pi)


def _fk(q: np.ndarray) -> np.ndarray:
    """Closed-form A1·…·A6 for q of shape (..., 6), written out elementwise to vectorise.

    R03 has columns x3 = (c1·c23, s1·c23, −s23), y3 = (−s1, c1, 0), z3 = (c1·s23, s1·s23, c23)
    and R36 = Rz(θ4)·Ry(θ5)·Rz(θ6), because Rx(−90°)·Rz(θ5)·Rx(90°) = Ry(θ5).
    """
    c, s = np.cos(q), np.sin(q)
    c1, c2, c3, c4, c5, c6 = (c[..., i] for i in range(6))
    s1, s2, s3, s4, s5, s6 = (s[..., i] for i in range(6))
    c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
    X = np.zeros(q.shape[:-1] + (4, 4))
    c5c6, c5s6 = c5 * c6, c5 * s6
    columns = (
        (c4 * c5c6 - s4 * s6, s4 * c5c6 + c4 * s6, -s5 * c6),  # n in frame 3
        (-c4 * c5s6 - s4 * c6, -s4 * c5s6 + c4 * c6, s5 * s6),  # s in frame 3
        (c4 * s5, s4 * s5, c5),  # a in frame 3
    )
    for j, (v0, v1, v2) in enumerate(columns):
        t = c23 * v0 + s23 * v2
        X[..., 0, j] = c1 * t - s1 * v1
        X[..., 1, j] = s1 * t + c1 * v1
        X[..., 2, j] = c23 * v2 - s23 * v0
    u = _A2 * c2 + _A3 * c23 + _D4 * s23  # wrist-centre reach along x1
    v = _A2 * s2 + _A3 * s23 - _D4 * c23  # wrist-centre coordinate along y1 = −z0
    X[..., :3, 3] = X[..., :3, 2] * _D6
    X[..., 0, 3] += c1 * u - s1 * _D2
    X[..., 1, 3] += s1 * u + c1 * _D2
    X[..., 2, 3] -= v
    X[..., 3, 3] = 1.0
    return X


def _as_joints(q, parameter: str, batch: bool) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    ok_shape = (q.ndim == 2 and q.shape[1] == 6) if batch else q.shape == (6,)
    if not ok_shape or not np.all(np.isfinite(q)):
        allowed = "an (N, 6) array" if batch else "6 finite joint angles"
        raise bad_value(parameter, q.tolist() if q.size <= 12 else q.shape, f"need {allowed} [rad]")
    return q


def _as_poses(X, parameter: str, batch: bool) -> np.ndarray:
    if hasattr(X, "GetAsMatrix4"):  # accept a pydrake RigidTransform
        X = X.GetAsMatrix4()
    X = np.asarray(X, dtype=float)
    ok_shape = (X.ndim == 3 and X.shape[1:] == (4, 4)) if batch else X.shape == (4, 4)
    if not ok_shape or not np.all(np.isfinite(X)):
        shape = "(N, 4, 4)" if batch else "(4, 4)"
        raise bad_value(parameter, X.shape, f"need a finite {shape} homogeneous transform")
    Xb = X.reshape(-1, 4, 4)
    n, s, a = Xb[:, :3, 0], Xb[:, :3, 1], Xb[:, :3, 2]
    # n, s orthonormal and a = n × s  ⇔  a rotation matrix (det +1); elementwise for speed.
    error = np.abs(np.einsum("ij,ij->i", n, n) - 1.0)
    error = np.maximum(error, np.abs(np.einsum("ij,ij->i", s, s) - 1.0))
    error = np.maximum(error, np.abs(np.einsum("ij,ij->i", n, s)))
    error = np.maximum(error, np.abs(np.cross(n, s) - a).max(axis=1))
    bad = ~(error <= _ORTHONORMAL_TOL) | np.any(Xb[:, 3, :] != [0.0, 0.0, 0.0, 1.0], axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise bad_value(
            parameter if not batch else f"{parameter}[{i}]",
            Xb[i].round(6).tolist(),
            "need a rigid transform: orthonormal rotation with det +1 and last row [0, 0, 0, 1]",
        )
    return X


def forward_kinematics(q) -> np.ndarray:
    """X_0F, the flange frame 6 in base frame 0, for joint angles θ1…θ6 [rad] (Table 1)."""
    return _fk(_as_joints(q, "q", batch=False))


def forward_kinematics_batch(Q) -> np.ndarray:
    """X_0F for each row of Q (N, 6) [rad]; returns (N, 4, 4), vectorised over N."""
    return _fk(_as_joints(Q, "Q", batch=True))


_SIGMA_SHOULDER = np.array([1.0, 1.0, -1.0, -1.0])  # arm index 2·i_shoulder + i_elbow
_SIGMA_ELBOW = np.array([1.0, -1.0, 1.0, -1.0])
_CHUNK = 2048  # poses per vectorised block: keeps the temporaries in cache


def _ik_branches(X: np.ndarray, theta4_ref: np.ndarray):
    """All 8 branches for X (N, 4, 4): q (N, 8, 6), reachable (N,), r (N,), rho (N,).

    The 4 arm solutions (shoulder × elbow) are columns of (N, 4) arrays. Cosines and sines
    follow from the same rotations as the angles, so only the six outputs need atan2.
    """
    a_x, a_y, a_z = X[:, 0, 2], X[:, 1, 2], X[:, 2, 2]
    px, py, pz = (X[:, i, 3] - _D6 * X[:, i, 2] for i in range(3))  # wrist centre p_0W
    r2 = px * px + py * py
    r = np.sqrt(r2)  # distance from the joint-1 axis
    u_abs = np.sqrt(np.maximum((r - _D2) * (r + _D2), 0.0))  # clamp round-off at r = d2
    rho = np.sqrt(u_abs * u_abs + pz * pz)  # shoulder to wrist centre, in the arm plane
    reachable = (r >= _D2 - REACH_TOL) & (rho >= REACH_MIN - REACH_TOL)
    reachable &= rho <= REACH_MAX + REACH_TOL

    # θ1 (replaces eq. (1)): (px, py) = Rz(θ1)·(u, d2), u = ±√(r² − d2²).
    u = u_abs[:, None] * _SIGMA_SHOULDER
    inv_r2 = (1.0 / np.maximum(r2, _D2 * _D2))[:, None]
    c1 = (px[:, None] * u + (py * _D2)[:, None]) * inv_r2
    s1 = (py[:, None] * u - (px * _D2)[:, None]) * inv_r2
    theta1 = np.arctan2(s1, c1)

    # θ3 (replaces eqs. (2)–(3)): a3·c3 + d4·s3 = L·cos(θ3 − β) = K, law of cosines.
    K = (rho * rho - _A2 * _A2 - _L * _L) / (2.0 * _A2)
    root = np.sqrt(np.maximum((_L - K) * (_L + K), 0.0))  # clamp round-off at the boundary
    h = np.hypot(K, root)
    cos_t, sin_abs = (K / h)[:, None], (root / h)[:, None]
    # Elbow up ⇔ sign(u)·Fy > 0, Fy = L·sin(θ3 − β) the forearm's component along y2.
    sin_t = sin_abs * (_SIGMA_SHOULDER * _SIGMA_ELBOW)
    c3 = np.cos(_BETA) * cos_t - np.sin(_BETA) * sin_t
    s3 = np.sin(_BETA) * cos_t + np.cos(_BETA) * sin_t
    theta3 = np.arctan2(s3, c3)

    # θ2: (u, −pz) = Rz(θ2)·(a2 + Fx, Fy) in the arm plane.
    gx, gy = _A2 + _L * cos_t, _L * sin_t
    w = -pz[:, None]
    c2n, s2n = u * gx + w * gy, w * gx - u * gy
    theta2 = np.arctan2(s2n, c2n)
    norm = np.hypot(c2n, s2n)
    norm[norm == 0.0] = 1.0  # only for unreachable poses (ρ = 0); they are discarded
    c2, s2 = c2n / norm, s2n / norm
    c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3

    # Wrist, eqs. (4)–(6): tool axes in frame 3 (components along x3, y3; z3 for a only).
    def along_x3(vx, vy, vz):
        return c23 * (c1 * vx[:, None] + s1 * vy[:, None]) - s23 * vz[:, None]

    def along_y3(vx, vy):
        return c1 * vy[:, None] - s1 * vx[:, None]

    ax3, ay3 = along_x3(a_x, a_y, a_z), along_y3(a_x, a_y)
    az3 = s23 * (c1 * a_x[:, None] + s1 * a_y[:, None]) + c23 * a_z[:, None]
    n_cols, s_cols = (X[:, 0, 0], X[:, 1, 0], X[:, 2, 0]), (X[:, 0, 1], X[:, 1, 1], X[:, 2, 1])
    nx3, ny3 = along_x3(*n_cols), along_y3(*n_cols[:2])
    sx3, sy3 = along_x3(*s_cols), along_y3(*s_cols[:2])
    sin5 = np.hypot(ax3, ay3)
    singular = sin5 < WRIST_SINGULAR_TOL
    ref = _wrap(theta4_ref)[:, None]
    theta4 = np.where(singular, ref, np.arctan2(ay3, ax3))  # eq. (4), W = +1
    safe = np.where(singular, 1.0, sin5)
    c4 = np.where(singular, np.cos(ref), ax3 / safe)
    s4 = np.where(singular, np.sin(ref), ay3 / safe)
    theta5 = np.arctan2(c4 * ax3 + s4 * ay3, az3)  # eq. (5)
    theta6 = np.arctan2(c4 * ny3 - s4 * nx3, c4 * sy3 - s4 * sx3)  # eq. (6)

    q = np.empty((X.shape[0], 4, 2, 6))
    for j, theta in enumerate((theta1, theta2, theta3, theta4, theta5, theta6)):
        q[:, :, 0, j] = theta
    q[:, :, 1, :3] = q[:, :, 0, :3]
    q[:, :, 1, 3] = np.where(theta4 > 0.0, theta4 - np.pi, theta4 + np.pi)  # W = −1 twin
    q[:, :, 1, 4] = np.where(theta5 >= np.pi, theta5, -theta5)  # keep θ5 = π in (−π, π]
    q[:, :, 1, 5] = np.where(theta6 > 0.0, theta6 - np.pi, theta6 + np.pi)
    return q.reshape(-1, 8, 6), reachable, r, rho


def _map_into_limits(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The representative q + 2πk of each angle inside JOINT_LIMITS (preferring k = 0)."""
    lower, upper = JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]
    mapped = np.full_like(q, np.nan)
    for k in (1, -1, 0):  # later wins: k = 0 is preferred
        candidate = q + 2.0 * np.pi * k
        inside = (candidate >= lower) & (candidate <= upper)
        mapped = np.where(inside, candidate, mapped)
    return mapped, ~np.isnan(mapped).any(axis=-1)


def within_limits(q, *, wrap: bool = True) -> bool | np.ndarray:
    """True where every joint of q (..., 6) [rad] lies in JOINT_LIMITS.

    With `wrap` (default) an angle counts as inside when any q + 2πk is, as for IK output in
    (−π, π]; `wrap=False` checks the values as given (e.g. an unwrapped trajectory).
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (6,):
        raise bad_value("q", q.shape, "need joint angles of shape (..., 6) [rad]")
    if wrap:
        _, inside = _map_into_limits(q)
    else:
        inside = np.all((q >= JOINT_LIMITS[:, 0]) & (q <= JOINT_LIMITS[:, 1]), axis=-1)
    return bool(inside) if inside.ndim == 0 else inside


def _verify(X: np.ndarray, q: np.ndarray, *, flip_by_identity: bool = False) -> np.ndarray:
    """(N, 8) True where FK(q) reproduces X within VERIFY_TOL.

    With `flip_by_identity` only the noflip branches are run through FK: each flip twin
    (θ4 + π, −θ5, θ6 + π) gives the same R36 by the exact identity Rz(π)·Ry(−θ5)·Rz(π) = Ry(θ5).
    """
    checked = q[:, 0::2] if flip_by_identity else q
    residual = np.abs(_fk(checked)[..., :3, :] - X[:, None, :3, :]).max(axis=(-2, -1))
    ok = residual <= VERIFY_TOL
    return np.repeat(ok, 2, axis=1) if flip_by_identity else ok


def inverse_kinematics_batch(
    X, *, respect_limits: bool = False, theta4_singular: float = 0.0, verify: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """All 8 IK branches for each pose of X (N, 4, 4), vectorised over N.

    Returns Q (N, 8, 6) [rad] and valid (N, 8). Branch b is `BRANCH_LABELS[b]`
    (b = 4·shoulder + 2·elbow + wrist, see the module docstring). Invalid branches (pose out of
    reach, FK check failed, or outside JOINT_LIMITS when `respect_limits`) are NaN. Angles lie
    in (−π, π], or are the in-limit representative modulo 2π when `respect_limits`.
    `theta4_singular` is θ4 at the wrist singularity (θ5 = 0 or π). `verify=False` skips the
    forward-kinematics check (about 2× faster). The check runs FK on the 4 noflip branches; a
    flip twin is valid with its noflip branch (exact identity, see `_verify`).
    """
    X = _as_poses(X, "X", batch=True)
    Q = np.empty((X.shape[0], 8, 6))
    valid = np.empty((X.shape[0], 8), dtype=bool)
    for start in range(0, X.shape[0], _CHUNK):
        block = slice(start, start + _CHUNK)
        Xb = X[block]
        ref = np.full(Xb.shape[0], float(theta4_singular))
        with np.errstate(invalid="ignore", divide="ignore"):
            Qb, reachable, _, _ = _ik_branches(Xb, ref)
            valid[block] = reachable[:, None]
            if verify:
                valid[block] &= _verify(Xb, Qb, flip_by_identity=True)
            if respect_limits:
                Qb, inside = _map_into_limits(Qb)
                valid[block] &= inside
        Q[block] = Qb
    Q[~valid] = np.nan
    return Q, valid


def _pose_text(X: np.ndarray) -> str:
    p, p_W = X[:3, 3], X[:3, 3] - _D6 * X[:3, 2]
    return (
        f"pose X_0F with flange at p_0F = ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g}) m "
        f"(wrist centre p_0W = ({p_W[0]:.6g}, {p_W[1]:.6g}, {p_W[2]:.6g}) m)"
    )


def _why_out_of_reach(r: float, rho: float) -> str:
    if r < _D2 - REACH_TOL:
        return (
            f"the wrist centre is {r:.6g} m from the joint-1 axis, closer than the "
            f"shoulder offset d2 = {_D2} m"
        )
    if not REACH_MIN - REACH_TOL <= rho <= REACH_MAX + REACH_TOL:
        return (
            f"the wrist centre is {rho:.6g} m from the shoulder in the arm plane, outside "
            f"the reach range [{REACH_MIN:.6g}, {REACH_MAX:.6g}] m"
        )
    return f"no branch passed the forward-kinematics check (tolerance {VERIFY_TOL})"


def _why_outside_limits(Q: np.ndarray) -> str:
    lower, upper = JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]
    outside = np.zeros_like(Q, dtype=bool)
    for j in range(6):
        _, inside = _map_into_limits(np.where(np.arange(6) == j, Q, 0.0))
        outside[:, j] = ~inside
    parts = [
        f"θ{j + 1} ∉ [{lower[j] / _DEG:.0f}°, {upper[j] / _DEG:.0f}°] in {int(outside[:, j].sum())}"
        for j in range(6)
        if outside[:, j].any()
    ]
    return f"all {len(Q)} solutions violate JOINT_LIMITS ({'; '.join(parts)})"


def inverse_kinematics_labelled(
    X_0F, *, respect_limits: bool = False, theta4_singular: float = 0.0
) -> list[IkSolution]:
    """Every real IK solution of X_0F (up to 8) with its labels, in branch order.

    Each is verified by FK; solutions that coincide (at singularities) are merged, the first
    branch's labels kept. Raises UnreachablePoseError when the wrist centre is out of reach,
    or when `respect_limits` and no solution lies inside JOINT_LIMITS.
    """
    X = _as_poses(X_0F, "X_0F", batch=False)[None]
    with np.errstate(invalid="ignore", divide="ignore"):
        Q, reachable, r, rho = _ik_branches(X, np.array([float(theta4_singular)]))
        keep = reachable[0] & _verify(X, Q)[0]
    if not keep.any():
        raise UnreachablePoseError(
            f"{_pose_text(X[0])} is unreachable: {_why_out_of_reach(r[0], rho[0])}"
        )
    Q = Q[0]
    if respect_limits:
        Q_in, inside = _map_into_limits(Q)
        if not (inside & keep).any():
            raise UnreachablePoseError(
                f"{_pose_text(X[0])} is unreachable: {_why_outside_limits(Q[keep])}"
            )
        Q, keep = Q_in, keep & inside
    solutions: list[IkSolution] = []
    for b in np.flatnonzero(keep):
        if any(np.abs(_wrap(Q[b] - s.q)).max() < _DUPLICATE_TOL for s in solutions):
            continue
        q = Q[b].copy()
        q.setflags(write=False)
        shoulder, elbow, wrist = BRANCH_LABELS[b]
        solutions.append(
            IkSolution(q=q, shoulder=shoulder, elbow=elbow, wrist=wrist, branch=int(b))
        )
    return solutions


def inverse_kinematics(
    X_0F, *, respect_limits: bool = False, theta4_singular: float = 0.0
) -> np.ndarray:
    """Every real IK solution of X_0F as a (k, 6) array [rad], k ≤ 8, in branch order.

    See `inverse_kinematics_labelled` for the checks and errors.
    """
    solutions = inverse_kinematics_labelled(
        X_0F, respect_limits=respect_limits, theta4_singular=theta4_singular
    )
    return np.array([s.q for s in solutions])


def closest_solution(X_0F, q_ref, *, respect_limits: bool = False) -> np.ndarray:
    """The IK solution nearest q_ref (Euclidean over angle-wrapped differences).

    Each angle is returned as its representative q + 2πk nearest q_ref (inside JOINT_LIMITS
    when `respect_limits`), so a path solved pose by pose stays continuous across ±π. At the
    wrist singularity θ4 is taken from q_ref.
    """
    q_ref = _as_joints(q_ref, "q_ref", batch=False)
    Q = inverse_kinematics(X_0F, respect_limits=respect_limits, theta4_singular=q_ref[3])
    # The distance is a sum over joints, so each joint's representative is chosen on its own.
    nearest = Q + 2.0 * np.pi * np.round((q_ref - Q) / (2.0 * np.pi))
    candidates = nearest[..., None] + 2.0 * np.pi * np.array([-1.0, 0.0, 1.0])  # (k, 6, 3)
    gap = np.abs(candidates - q_ref[None, :, None])
    if respect_limits:
        lower, upper = JOINT_LIMITS[:, 0, None], JOINT_LIMITS[:, 1, None]
        gap = np.where((candidates >= lower) & (candidates <= upper), gap, np.inf)
    pick = np.argmin(gap, axis=-1)  # (k, 6)
    chosen = np.take_along_axis(candidates, pick[..., None], axis=-1)[..., 0]
    distance = np.sqrt((np.take_along_axis(gap, pick[..., None], axis=-1)[..., 0] ** 2).sum(-1))
    return chosen[int(np.argmin(distance))]  # finite: inverse_kinematics kept in-limit ones
