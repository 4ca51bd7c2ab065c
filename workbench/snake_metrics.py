"""Metrics of chapter 3's runs (3.3, claims C7–C9): acceleration jumps and where they come
from, continuity of positions and velocities, peak drive torques, clearance.

Acceleration jumps (C8). Every joint point J_k (J_0 the base, J_n the tip) moves along the
one C¹ path with p̈_k = t_k s̈_k + κ_k n_k ṡ_k² (`workbench.kinematics.snake`). When J_k crosses
a junction of two pieces, κ_k steps by Δκ = κ⁺ − κ⁻. For the tip s̈_n is prescribed, so

    Δp̈_n = Δκ ṡ_n² n_n,   |Δp̈_n| = |Δκ| ṡ_n²   (ṡ²/r for a segment → arc of radius r).

Behind the tip, J_k's chord constraint to J_{k+1}, d = p_{k+1} − p_k, gives
d·t_k s̈_k = |ḋ|² + d·p̈_{k+1} − κ_k ṡ_k² d·n_k, so s̈_k jumps too, by −Δκ ṡ_k² tan θ_k, where
θ_k is the angle of the link ahead from the tangent (tan θ_k = d·n_k / d·t_k), and

    |Δp̈_k| = |Δκ| ṡ_k² / cos θ_k   (θ_k = 0 when the link ahead lies along a segment).

Through the chord constraints every joint angle behind J_k jumps at the same instant; the
drive torque jumps by M(q)·Δq̈ (the velocity terms and gravity are continuous). `exact_jumps`
finds each crossing (bisection of the FTL arc length against the break, then of the tip's
quintic time law, which quintic Hermite interpolation of its sampled s, ṡ, s̈ reproduces
exactly) and evaluates the rates on both sides of it. `find_jumps` detects jumps in any sampled
signal, independently of the geometry.

Units: torques N·m, with kgf·m and kgf·cm beside them (1 kgf = 9.80665 N; the dissertation
states its bounds in kgf).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from workbench.clearance import centerline_clearance
from workbench.kinematics.snake import follow_the_leader, follow_the_leader_rates
from workbench.planning.tangent_arc import Arc, TangentArcPath

KGF = 9.80665
"""1 kgf [N]."""


# --- torques --------------------------------------------------------------------------------


def peak_efforts(t: np.ndarray, effort: np.ndarray, joint_names: Sequence[str]) -> dict:
    """Largest |effort| per joint and when: revolute joints in N·m, kgf·m and kgf·cm,
    carriage axes (names starting "carriage") in N. effort (N, k), one column per name."""
    effort = np.asarray(effort, float)
    out = {}
    for j, name in enumerate(joint_names):
        i = int(np.argmax(np.abs(effort[:, j])))
        peak = float(abs(effort[i, j]))
        if name.startswith("carriage"):
            out[name] = {"N": peak, "time_s": float(t[i])}
        else:
            out[name] = {
                "N_m": peak,
                "kgf_m": peak / KGF,
                "kgf_cm": 100 * peak / KGF,
                "time_s": float(t[i]),
            }
    return out


def horizontal_static_torques(link_lengths, link_masses, gravity: float) -> np.ndarray:
    """The moment each revolute joint φ_j holds with the arm straight and horizontal, at rest
    [N·m]: τ_j = g Σ_{k≥j} m_k (Σ_{j≤i<k} l_i + l_k/2). For n equal links at the base,
    m g l Σ_k (k − ½) = m g l n²/2 (17 × 1 m × 1.5 kg: 2126 N·m = 217 kgf·m)."""
    lengths = np.asarray(link_lengths, float)
    masses = np.asarray(link_masses, float)
    n = lengths.size
    torques = np.empty(n)
    for j in range(n):
        reach = np.cumsum(lengths[j:]) - lengths[j:] / 2  # link k's centre from joint j
        torques[j] = gravity * np.sum(masses[j:] * reach)
    return torques


def inverse_dynamics_torques(plant, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """τ = M(q)q̈ + C(q, q̇)q̇ − τ_g(q) along samples (T, nq) of a finalised continuous
    MultibodyPlant (its gravity field included, via its force elements): the generalized
    forces the motion needs, i.e. what a computed-torque drive applies on an exact model."""
    from pydrake.multibody.tree import MultibodyForces

    context = plant.CreateDefaultContext()
    forces = MultibodyForces(plant)
    tau = np.empty((len(q), plant.num_velocities()))
    for i in range(len(q)):
        plant.SetPositions(context, q[i])
        plant.SetVelocities(context, v[i])
        plant.CalcForceElementsContribution(context, forces)
        tau[i] = plant.CalcInverseDynamics(context, a[i], forces)
    return tau


# --- continuity ------------------------------------------------------------------------------


def step_continuity(t: np.ndarray, x: np.ndarray, rate: np.ndarray) -> dict:
    """Largest sample-to-sample step of each column of x (N, k) against what a continuous
    signal with derivative `rate` (N, k) allows: |Δx| ≤ max|ẋ|·Δt (mean value theorem).

    A ratio ≤ 1 (up to the rate's own sampling) says x is continuous at this resolution; a
    jump of x shows as a ratio far above 1 that does not shrink as Δt does.
    """
    x = np.asarray(x, float).reshape(len(t), -1)
    rate = np.asarray(rate, float).reshape(len(t), -1)
    dt = float(np.max(np.diff(t)))
    step = np.abs(np.diff(x, axis=0)).max(axis=0)
    expected = np.abs(rate).max(axis=0) * dt
    ratio = np.where(
        expected > 0, step / np.where(expected > 0, expected, 1.0), np.where(step > 0, np.inf, 0.0)
    )
    return {
        "sample_period_s": dt,
        "largest_step": step,
        "expected_step": expected,
        "ratio": ratio,
        "worst_ratio": float(ratio.max()),
    }


# --- jumps in sampled signals ---------------------------------------------------------------


def find_jumps(t: np.ndarray, x: np.ndarray, threshold: float) -> list[dict]:
    """Jumps of a sampled piecewise-smooth signal x (N,) or (N, k), per column.

    The step over interval i, d_i = x_{i+1} − x_i, is compared with its neighbours':
    e_i = d_i − (d_{i−1} + d_{i+1})/2 is O(Δt³·x‴) on a smooth stretch and ≈ J for a jump J
    inside interval i (its neighbours then read −J/2). A jump is a local maximum of |e_i|
    above `threshold`; its size is re-measured by `sampled_jump` at the interval's midpoint.

    Returns dicts {column, interval (i: between samples i and i+1), time_s (midpoint), size}.
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float).reshape(len(t), -1)
    d = np.diff(x, axis=0)
    events = []
    for j in range(x.shape[1]):
        e = np.zeros(len(d))
        e[1:-1] = d[1:-1, j] - (d[:-2, j] + d[2:, j]) / 2
        magnitude = np.abs(e)
        for i in np.nonzero(magnitude > threshold)[0]:
            if (
                magnitude[i] < magnitude[max(i - 1, 0)]
                or magnitude[i] < magnitude[min(i + 1, len(e) - 1)]
            ):
                continue
            t_mid = (t[i] + t[i + 1]) / 2
            events.append(
                {
                    "column": j,
                    "interval": int(i),
                    "time_s": float(t_mid),
                    "size": sampled_jump(t, x[:, j], int(i), t_mid),
                }
            )
    return sorted(events, key=lambda ev: (ev["time_s"], ev["column"]))


def sampled_jump(t: np.ndarray, x: np.ndarray, interval: int, t_event: float) -> float:
    """Size of a jump of x (N,) at t_event inside [t_i, t_{i+1}], i = `interval`: the line
    through samples i+1, i+2 minus the line through i−1, i, both at t_event (exact for a
    signal linear on each side; falls back to the plain step at the ends)."""
    i = interval
    if i < 1 or i + 2 >= len(t):
        return float(x[i + 1] - x[i])

    def line(a, b):
        slope = (x[b] - x[a]) / (t[b] - t[a])
        return x[a] + slope * (t_event - t[a])

    return float(line(i + 1, i + 2) - line(i - 1, i))


# --- jumps from the exact geometry ----------------------------------------------------------


def _piece_name(path: TangentArcPath, index: int) -> str:
    piece = path.pieces[index]
    if isinstance(piece, Arc):
        sense = "left" if piece.sense > 0 else "right"
        return f"arc {index} (r = {piece.radius:.4g} m, {sense})"
    return f"segment {index}"


def path_transitions(path: TangentArcPath) -> list[dict]:
    """The junctions of `path` where the curvature steps: arc length, the pieces either side
    (by index) and κ⁻, κ⁺ [1/m]."""
    out = []
    for j in range(1, len(path.pieces)):
        before, after = path.pieces[j - 1], path.pieces[j]
        k_before = before.sense / before.radius if isinstance(before, Arc) else 0.0
        k_after = after.sense / after.radius if isinstance(after, Arc) else 0.0
        if k_before == k_after:
            continue
        out.append(
            {
                "break_s": float(after.s0),
                "piece_before": j - 1,
                "piece_after": j,
                "kappa_before": float(k_before),
                "kappa_after": float(k_after),
                "transition": f"{_piece_name(path, j - 1)} → {_piece_name(path, j)}",
            }
        )
    return out


def joint_point_name(k: int, n: int) -> str:
    """J_k in words: J_0 the base (on φ1's axis), J_k the joint φ_{k+1}, J_n the tip."""
    if k == 0:
        return "J0 (base, phi1)"
    if k == n:
        return f"J{n} (tip)"
    return f"J{k} (phi{k + 1})"


def _quintic_through(h: np.ndarray, y0: np.ndarray, y1: np.ndarray) -> np.ndarray:
    """Coefficients c0…c5 (m, 6) of the quintic in τ ∈ [0, h] with value, slope and second
    derivative y0 = (s, ṡ, s̈) at τ = 0 and y1 at τ = h (quintic Hermite)."""
    m = len(h)
    c = np.zeros((m, 6))
    c[:, 0], c[:, 1], c[:, 2] = y0[:, 0], y0[:, 1], y0[:, 2] / 2
    for e in range(m):
        H = h[e]
        A = np.array(
            [[H**3, H**4, H**5], [3 * H**2, 4 * H**3, 5 * H**4], [6 * H, 12 * H**2, 20 * H**3]]
        )
        b = np.array(
            [
                y1[e, 0] - c[e, 0] - c[e, 1] * H - c[e, 2] * H**2,
                y1[e, 1] - c[e, 1] - 2 * c[e, 2] * H,
                y1[e, 2] - 2 * c[e, 2],
            ]
        )
        c[e, 3:] = np.linalg.solve(A, b)
    return c


def _poly(c: np.ndarray, tau: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Row-wise polynomial c[:, 0] + c[:, 1] τ + … (or its `derivative`-th derivative)."""
    for _ in range(derivative):
        c = c[:, 1:] * np.arange(1, c.shape[1])
    return np.sum(c * tau[:, None] ** np.arange(c.shape[1]), axis=1)


def exact_jumps(
    path: TangentArcPath,
    link_lengths,
    times: np.ndarray,
    s_tip: np.ndarray,
    arc_lengths: np.ndarray,
    *,
    mass_matrix: Callable[[np.ndarray], np.ndarray] | None = None,
    bisections: int = 60,
) -> list[dict]:
    """Every acceleration jump of the FTL motion: one per (joint point, curvature step of the
    path) that the point crosses, located and sized from the exact geometry.

    Args:
        path: the path every joint follows.
        link_lengths: l_1 … l_n [m].
        times: sample times (T,) [s] of the tip law.
        s_tip: (T, 3) the tip's s, ṡ, s̈ at those times (a piecewise quintic law, e.g. the
            rest-to-rest blend, is reproduced exactly between samples).
        arc_lengths: (T, n + 1) the joints' arc lengths at the samples (FtlSolution).
        mass_matrix: optional q ↦ M(q) of the plant (positions [x0, y0, ψ1, φ1 … φn]); with it
            each event carries the torque jump M·Δq̈ [N·m, N].

    Returns one dict per event in time order: time_s, joint_point, joint_point_name, break_s,
    transition (the pieces), joint_speed_m_per_s ṡ_k, predicted_point_jump_m_per_s2 =
    |Δκ| ṡ_k² / cos θ_k (module docstring), point_jump_m_per_s2 = |Δp̈_k| from the rates
    evaluated on either side of the event, delta_qddot (n + 3,
    plant order: carriage x, y [m/s²], ψ1, φ1 … φn [rad/s²]), largest_joint and its jump, and
    with `mass_matrix` delta_torque and largest_torque_joint / its jump.
    """
    lengths = np.asarray(link_lengths, float)
    n = lengths.size
    times = np.asarray(times, float)
    s_tip = np.asarray(s_tip, float)
    found = []
    for tr in path_transitions(path):
        b = tr["break_s"]
        below = arc_lengths[:-1] < b
        above = arc_lengths[1:] >= b
        for i, k in zip(*np.nonzero(below & above)):
            found.append((int(i), int(k), tr))
    if not found:
        return []
    idx = np.array([f[0] for f in found])
    joint = np.array([f[1] for f in found])
    target = np.array([f[2]["break_s"] for f in found])
    rows = np.arange(len(found))
    # The tip's arc length at which J_k reaches the break (s_k is monotone in s_tip).
    lo, hi = s_tip[idx, 0].copy(), s_tip[idx + 1, 0].copy()
    for _ in range(bisections):
        mid = (lo + hi) / 2
        s_k = follow_the_leader(path, mid, lengths).arc_lengths[rows, joint]
        reached = s_k >= target
        hi = np.where(reached, mid, hi)
        lo = np.where(reached, lo, mid)
    # The instant the tip is there, on the interval's quintic.
    h = times[idx + 1] - times[idx]
    c = _quintic_through(h, s_tip[idx], s_tip[idx + 1])
    t_lo, t_hi = np.zeros_like(h), h.copy()
    for _ in range(bisections):
        t_mid = (t_lo + t_hi) / 2
        ahead = _poly(c, t_mid) >= hi
        t_hi = np.where(ahead, t_mid, t_hi)
        t_lo = np.where(ahead, t_lo, t_mid)
    tau = (t_lo + t_hi) / 2
    s_dot, s_ddot = _poly(c, tau, 1), _poly(c, tau, 2)
    before = follow_the_leader_rates(path, lo, s_dot, s_ddot, lengths)
    after = follow_the_leader_rates(path, hi, s_dot, s_ddot, lengths)

    def plant_qddot(motion):
        zeros = np.zeros((len(rows), 1))
        return np.hstack([motion.joint_accelerations[:, 0], zeros, motion.phi_ddot])

    delta = plant_qddot(after) - plant_qddot(before)
    point_jump = np.linalg.norm(
        after.joint_accelerations[rows, joint] - before.joint_accelerations[rows, joint], axis=1
    )
    speed = after.s_dot[rows, joint]
    # θ_k: the link ahead of J_k against the path's tangent there (0 for the tip).
    cos_theta = np.ones(len(rows))
    inner = joint < n
    if inner.any():
        p = before.solution.joint_positions
        d = p[rows[inner], joint[inner] + 1] - p[rows[inner], joint[inner]]
        tangent = path.tangent(target[inner])
        cos_theta[inner] = np.einsum("ij,ij->i", d, tangent) / np.linalg.norm(d, axis=1)
    names = ["carriage_x", "carriage_y", "psi1"] + [f"phi{j}" for j in range(1, n + 1)]
    events = []
    for e, (i, k, tr) in enumerate(found):
        revolute = np.abs(delta[e, 3:])
        j = int(np.argmax(revolute))
        event = {
            "time_s": float(times[i] + tau[e]),
            "joint_point": k,
            "joint_point_name": joint_point_name(k, n),
            "break_s": tr["break_s"],
            "transition": tr["transition"],
            "kind": _kind(tr),
            "joint_speed_m_per_s": float(speed[e]),
            "predicted_point_jump_m_per_s2": float(
                abs(tr["kappa_after"] - tr["kappa_before"]) * speed[e] ** 2 / cos_theta[e]
            ),
            "link_ahead_angle_rad": float(np.arccos(np.clip(cos_theta[e], -1.0, 1.0))),
            "point_jump_m_per_s2": float(point_jump[e]),
            "delta_qddot": delta[e].tolist(),
            "largest_joint": names[3 + j],
            "largest_joint_jump_rad_per_s2": float(delta[e, 3 + j]),
            "sample_interval": i,
        }
        if mass_matrix is not None:
            q = np.concatenate(
                [before.solution.joint_positions[e, 0], [0.0], before.solution.phi[e]]
            )
            torque = mass_matrix(q) @ delta[e]
            jt = int(np.argmax(np.abs(torque[2:])))
            event["delta_torque"] = torque.tolist()
            event["largest_torque_joint"] = names[2 + jt]
            event["largest_torque_jump_N_m"] = float(torque[2 + jt])
        events.append(event)
    return sorted(events, key=lambda ev: (ev["time_s"], ev["joint_point"]))


def _kind(transition: dict) -> str:
    def word(kappa):
        return "segment" if kappa == 0 else "arc"

    return f"{word(transition['kappa_before'])}→{word(transition['kappa_after'])}"


# --- clearance ------------------------------------------------------------------------------


def link_centerline_clearance(joints: np.ndarray, walls: list[np.ndarray]) -> np.ndarray:
    """(T, n): each link's least centre-line distance to any wall [m] (joints (T, n + 1, 2))."""
    return np.stack(
        [centerline_clearance(joints[:, k : k + 2], walls) for k in range(joints.shape[1] - 1)],
        axis=1,
    )


def clearance_summary(
    t: np.ndarray,
    surface: np.ndarray,
    joints: np.ndarray,
    walls: list[np.ndarray],
    inflation: float,
    saturation: float = np.inf,
) -> dict:
    """The least clearance of a run, two ways.

    Args:
        t: sample times (N,) [s].
        surface: (N,) least signed distance link surface ↔ wall surface (Drake's query) [m].
        joints: (N, n + 1, 2) the joint points of the arm at those samples [m].
        walls: the wall polylines (their centre lines).
        inflation: link radius ρ + half the wall thickness w/2 [m]: for the capsule links and
            fins of workbench.snake_model, surface distance = centre-line distance − inflation.
        saturation: the distance at which `surface` is cut off (ClearanceMonitor's
            max_distance); such samples are left out of the two-ways comparison.
    """
    per_link = link_centerline_clearance(joints, walls)
    centre = per_link.min(axis=1)
    i_surface, i_centre = int(np.argmin(surface)), int(np.argmin(centre))
    resolved = surface < saturation - 1e-9
    return {
        "min_surface_clearance_m": float(surface[i_surface]),
        "t_min_surface_clearance_s": float(t[i_surface]),
        "min_centerline_clearance_m": float(centre[i_centre]),
        "t_min_centerline_clearance_s": float(t[i_centre]),
        "link_at_min_centerline": int(np.argmin(per_link[i_centre])) + 1,
        "inflation_m": float(inflation),
        "surface_vs_centerline_max_difference_m": float(
            np.max(np.abs(surface - (centre - inflation))[resolved], initial=0.0)
        ),
    }
