"""Kinematics of the hyper-redundant planar arm (SnakeMan, chapter 3): FK (31)–(33) and
follow-the-leader (FTL) inverse kinematics along a planned path.

The arm: n links of lengths l_1 … l_n, link 1 hung at the base (x0, y0, z0) on two revolute
joints ψ1 (tilts the arm's plane) and φ1, then φ2 … φn in the plane; Φ_k = Σ_{i≤k} φ_i is link
k's absolute angle in the plane. Joint points are numbered from the base, J_0 (base) … J_n (tip).

FTL (3.2, step 4: every joint moves along the one path): the tip sits at arc length s_tip; each
joint behind it is the path point, nearest behind the previous joint, at *chord* distance equal
to the link between them, |J_k − J_{k−1}| = l_k exactly. The roots are closed forms per path
piece (a line or a circle meets the circle of radius l_k about the previous joint), so joints lie
on the path to round-off. The base is the last joint found, J_0: it moves along the path (on the
straight lead-in while the arm enters), as in the dissertation's UM model where every joint,
the first included, is held on the path by a point–curve contact; a fixed base would need the
path to run through it, which the tunnel planner does not arrange.

`follow_the_leader_rates` adds the joints' velocities and accelerations from the exact path
geometry (the chord constraints differentiated twice), for a tip moving with s(t), ṡ(t), s̈(t).
"""

import math
from dataclasses import dataclass

import numpy as np

from workbench.errors import bad_value
from workbench.planning.tangent_arc import Segment, TangentArcPath


def _check_lengths(link_lengths) -> np.ndarray:
    lengths = np.asarray(link_lengths, dtype=float)
    if lengths.ndim != 1 or lengths.size == 0 or not np.all(np.isfinite(lengths) & (lengths > 0)):
        raise bad_value("link_lengths", link_lengths, "must be a nonempty list of lengths > 0 m")
    return lengths


def forward_kinematics_planar(phi, link_lengths, base=(0.0, 0.0)) -> np.ndarray:
    """Joint points J_0 … J_n in the arm's plane, shape phi.shape[:-1] + (n + 1, 2) [m].

    `base` (x, y) may carry leading sample axes matching phi's, e.g. (T, 2) for a moving base.

    J_k = base + Σ_{m≤k} l_m (cos Φ_m, sin Φ_m), Φ_m = Σ_{i≤m} φ_i: the in-plane sums of (31)–(33).
    """
    lengths = _check_lengths(link_lengths)
    phi = np.asarray(phi, dtype=float)
    Phi = np.cumsum(phi, axis=-1)
    steps = lengths[:, None] * np.stack([np.cos(Phi), np.sin(Phi)], axis=-1)
    joints = np.cumsum(steps, axis=-2)
    zero = np.zeros(joints.shape[:-2] + (1, 2))
    return np.asarray(base, float)[..., None, :] + np.concatenate([zero, joints], axis=-2)


def forward_kinematics(psi1, phi, link_lengths, base=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Joint points in space by (31)–(33), shape phi.shape[:-1] + (n + 1, 3) [m]:

    px = x0 + sin ψ1·Σ_k l_k cos Φ_k,  py = y0 + Σ_k l_k sin Φ_k,  pz = z0 + cos ψ1·Σ_k l_k cos Φ_k.

    The plane's in-plane axes are u = (sin ψ1, 0, cos ψ1) and v = y; with ψ1 = 0 the planar chain
    (u, v) of `forward_kinematics_planar` lies in the z–y plane.
    """
    planar = forward_kinematics_planar(phi, link_lengths)
    psi1 = np.asarray(psi1, dtype=float)[..., None]
    u, v = planar[..., 0], planar[..., 1]
    spatial = np.stack([np.sin(psi1) * u, v, np.cos(psi1) * u], axis=-1)
    return np.asarray(base, float)[..., None, :] + spatial


@dataclass
class FtlSolution:
    """FTL joints for T time samples of an n-link arm (index 0 = base, n = tip)."""

    arc_lengths: np.ndarray
    """Path arc length of each joint, (T, n + 1) [m]."""
    joint_positions: np.ndarray
    """Joint points J_0 … J_n on the path, (T, n + 1, 2) [m]."""
    phi: np.ndarray
    """Joint angles φ_1 … φ_n, (T, n) [rad]: φ_1 absolute (from the plane's x axis at the base,
    unwrapped over time), φ_2 … φ_n relative, in (−π, π]."""


def previous_joint(
    path: TangentArcPath, s_from: np.ndarray, q: np.ndarray, distance: float
) -> np.ndarray:
    """The largest arc length s < s_from with |p(s) − q| = distance, for each sample (closed
    forms per piece). Returns −inf where the path holds no such point."""
    best = np.full(s_from.shape, -np.inf)
    for piece in path.pieces:
        length = piece.s1 - piece.s0
        slack = 1e-12 * max(length, 1.0)
        if isinstance(piece, Segment):
            h = piece.heading
            w = piece.start - q
            b = w @ h
            disc = b * b - (np.einsum("ij,ij->i", w, w) - distance**2)
            root = np.sqrt(np.maximum(disc, 0.0))
            candidates = np.stack([-b - root, -b + root], axis=-1)
            ok = (disc >= 0)[:, None] & (candidates >= -slack) & (candidates <= length + slack)
            s = piece.s0 + np.clip(candidates, 0.0, length)
        else:
            r = piece.radius
            w = q - piece.center
            rho = np.hypot(w[:, 0], w[:, 1])
            cos_alpha = (r * r + rho * rho - distance**2) / (2 * r * np.maximum(rho, 1e-300))
            alpha = np.arccos(np.clip(cos_alpha, -1.0, 1.0))
            delta = np.arctan2(w[:, 1], w[:, 0])
            theta = np.stack([delta - alpha, delta + alpha], axis=-1)
            u = np.mod(piece.sense * (theta - piece.angle0), 2 * math.pi)
            u = np.where(u > 2 * math.pi - slack / r, 0.0, u)
            ok = (np.abs(cos_alpha) <= 1 + 1e-12)[:, None] & (u <= piece.sweep + slack / r)
            s = piece.s0 + r * np.clip(u, 0.0, piece.sweep)
        ok &= s < s_from[:, None]
        best = np.maximum(best, np.where(ok, s, -np.inf).max(axis=-1))
    return best


def follow_the_leader(path: TangentArcPath, s_tip, link_lengths) -> FtlSolution:
    """FTL inverse kinematics: all joints on `path`, the tip at arc length(s) `s_tip` [m].

    Vectorised over the samples of `s_tip` (scalar or 1-D); any number of links.

    Raises:
        WorkbenchInputError: if the path behind the tip is too short to hold the arm (start the
            tip farther along, or plan with a longer `lead_in`).
    """
    lengths = _check_lengths(link_lengths)
    s_tip = np.atleast_1d(np.asarray(s_tip, dtype=float))
    n = lengths.size
    s = np.empty((s_tip.size, n + 1))
    joints = np.empty((s_tip.size, n + 1, 2))
    s[:, n] = s_tip
    joints[:, n] = path.point(s_tip)
    for k in range(n, 0, -1):  # link k joins J_{k-1} to J_k
        s[:, k - 1] = previous_joint(path, s[:, k], joints[:, k], lengths[k - 1])
        missing = ~np.isfinite(s[:, k - 1])
        if missing.any():
            raise bad_value(
                "s_tip",
                float(s_tip[missing][0]),
                f"the path behind the tip is too short for the arm (total length "
                f"{lengths.sum():.4g} m): start the tip farther along or plan with a longer "
                "lead_in",
            )
        joints[:, k - 1] = path.point(s[:, k - 1])
    links = np.diff(joints, axis=1)
    Phi = np.arctan2(links[..., 1], links[..., 0])
    phi = np.empty_like(Phi)
    phi[:, 0] = np.unwrap(Phi[:, 0])
    phi[:, 1:] = np.angle(np.exp(1j * np.diff(Phi, axis=1)))
    return FtlSolution(arc_lengths=s, joint_positions=joints, phi=phi)


@dataclass
class FtlMotion:
    """FTL joints with their rates for T time samples (index 0 = base, n = tip).

    Everything comes from the exact path geometry (tangent and curvature of the piece each
    joint is on), not from finite differences, so `follow_the_leader_rates` is exact at every
    sample; at a piece junction the curvature of the piece ahead is used (`path.curvature`).
    """

    solution: FtlSolution
    s_dot: np.ndarray
    """ṡ_k of every joint, (T, n + 1) [m/s]."""
    s_ddot: np.ndarray
    """s̈_k of every joint, (T, n + 1) [m/s²]."""
    joint_velocities: np.ndarray
    """ṗ_k = t_k ṡ_k, (T, n + 1, 2) [m/s]."""
    joint_accelerations: np.ndarray
    """p̈_k = t_k s̈_k + κ_k n_k ṡ_k², (T, n + 1, 2) [m/s²]."""
    phi_dot: np.ndarray
    """φ̇_1 … φ̇_n, (T, n) [rad/s]."""
    phi_ddot: np.ndarray
    """φ̈_1 … φ̈_n, (T, n) [rad/s²]."""


def _left_normal(t: np.ndarray) -> np.ndarray:
    return np.stack([-t[..., 1], t[..., 0]], axis=-1)


def follow_the_leader_rates(
    path: TangentArcPath, s_tip, s_tip_dot, s_tip_ddot, link_lengths
) -> FtlMotion:
    """FTL IK with joint velocities and accelerations from the exact geometry.

    Given the tip's s(t), ṡ(t), s̈(t) (scalars or 1-D arrays of T samples), differentiate each
    link's chord constraint |d_k|² = l_k², d_k = p(s_k) − p(s_{k−1}), twice in time, from the
    tip back to the base:

        d·ḋ = 0           ⇒  ṡ_{k−1} = ṡ_k (d·t_k) / (d·t_{k−1})
        |ḋ|² + d·d̈ = 0   ⇒  s̈_{k−1} = (|ḋ|² + d·a_k − κ_{k−1} ṡ_{k−1}² d·n_{k−1}) / (d·t_{k−1})

    with t the unit tangent, n its left normal, κ the signed curvature (0 on a segment, σ/r on
    an arc) and a_k = t_k s̈_k + κ_k n_k ṡ_k² the joint's acceleration. d·t_{k−1} > 0 because
    the chord of a link on an arc of radius r > l/2 leaves the tangent by asin(l/2r) < 90°.
    The link's absolute angle Φ_k = atan2(d_k) then has Φ̇_k = (d × ḋ)/l², Φ̈_k = (d × d̈)/l²
    (since d·ḋ = 0), and φ_k = Φ_k − Φ_{k−1} (φ_1 = Φ_1). Velocities are continuous across a
    junction of pieces (the path is C¹); accelerations jump there, since κ does (3.3, claim C8).
    """
    lengths = _check_lengths(link_lengths)
    s_tip = np.atleast_1d(np.asarray(s_tip, dtype=float))
    rates = [
        np.broadcast_to(np.asarray(x, dtype=float), s_tip.shape) for x in (s_tip_dot, s_tip_ddot)
    ]
    solution = follow_the_leader(path, s_tip, lengths)
    s = solution.arc_lengths
    p = solution.joint_positions
    t = path.tangent(s)
    n_vec = _left_normal(t)
    kappa = path.curvature(s)
    T, n = s.shape[0], lengths.size
    s_dot = np.empty((T, n + 1))
    s_ddot = np.empty((T, n + 1))
    s_dot[:, n], s_ddot[:, n] = rates
    velocity = np.empty((T, n + 1, 2))
    acceleration = np.empty((T, n + 1, 2))

    def joint_rates(k):
        velocity[:, k] = t[:, k] * s_dot[:, k, None]
        acceleration[:, k] = (
            t[:, k] * s_ddot[:, k, None] + (kappa[:, k] * s_dot[:, k] ** 2)[:, None] * n_vec[:, k]
        )

    joint_rates(n)
    for k in range(n, 0, -1):
        d = p[:, k] - p[:, k - 1]
        along = np.einsum("ij,ij->i", d, t[:, k - 1])
        s_dot[:, k - 1] = s_dot[:, k] * np.einsum("ij,ij->i", d, t[:, k]) / along
        d_dot = velocity[:, k] - t[:, k - 1] * s_dot[:, k - 1, None]
        numerator = (
            np.einsum("ij,ij->i", d_dot, d_dot)
            + np.einsum("ij,ij->i", d, acceleration[:, k])
            - kappa[:, k - 1] * s_dot[:, k - 1] ** 2 * np.einsum("ij,ij->i", d, n_vec[:, k - 1])
        )
        s_ddot[:, k - 1] = numerator / along
        joint_rates(k - 1)
    d = np.diff(p, axis=1)
    d_dot = np.diff(velocity, axis=1)
    d_ddot = np.diff(acceleration, axis=1)
    Phi_dot = (d[..., 0] * d_dot[..., 1] - d[..., 1] * d_dot[..., 0]) / lengths**2
    Phi_ddot = (d[..., 0] * d_ddot[..., 1] - d[..., 1] * d_ddot[..., 0]) / lengths**2
    phi_dot = np.concatenate([Phi_dot[:, :1], np.diff(Phi_dot, axis=1)], axis=1)
    phi_ddot = np.concatenate([Phi_ddot[:, :1], np.diff(Phi_ddot, axis=1)], axis=1)
    return FtlMotion(
        solution=solution,
        s_dot=s_dot,
        s_ddot=s_ddot,
        joint_velocities=velocity,
        joint_accelerations=acceleration,
        phi_dot=phi_dot,
        phi_ddot=phi_ddot,
    )
