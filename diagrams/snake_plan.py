"""Chapter 3's plan: the tunnel planner's path and the FTL reference the arm follows (3.2–3.3).

    tunnel ─► tangent-and-arc path (34) (+ folding into the mouth) ─► tip law s(t)
        ─► FTL IK with exact rates ─► q*, q̇*, q̈* sampled every reference_period

Why a precomputed reference: FTL with rates is vectorised (≈ 2·10⁴ samples/s for 17 links,
benchmarks/bench_snake.py), so the whole programme costs a fraction of a second up front, and
a C++ TrajectorySource then costs nothing per step, where a Python system solving FTL at each
1 ms step would dominate the run. The cubic Hermite spline (`SnakePlan.trajectory`) matches q*
and q̇* at every sample and its derivative of the q̇* rows matches q̈* there (quadratic between
samples), so the desired acceleration is consistent with the desired velocity; across a piece
junction it spreads the acceleration jump over one sampling period.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from workbench.clearance import centerline_clearance
from workbench.diagrams.snake_scenario import SnakeScenario
from workbench.errors import WorkbenchInputError, bad_value
from workbench.kinematics.snake import FtlMotion, follow_the_leader_rates
from workbench.planning.tangent_arc import TangentArcPath, plan_path
from workbench.planning.time_laws import quintic_blend
from workbench.planning.tunnel import TunnelConfig, load_tunnel, wall_distance
from workbench.snake_model import snake_positions


@dataclass
class SnakePlan:
    """The planned path and the sampled FTL reference of one scenario."""

    tunnel: TunnelConfig
    path: TangentArcPath
    radius: float
    s_start: float
    """The tip's arc length at rest at the start (Σl: the arm on the path behind it) [m]."""
    s_mouth: float
    """Arc length of the tunnel mouth (the first tangent point) [m]."""
    s_end: float
    """The tip's arc length at the end [m]."""
    folded: bool
    """True: the path starts with workbench.planning.folding's folding path; False: a straight
    lead-in of the arm's length."""
    times: np.ndarray
    """Reference sample times (T,) [s]."""
    s_tip: np.ndarray
    """(T, 3): the tip's s, ṡ, s̈ [m, m/s, m/s²]."""
    motion: FtlMotion
    q: np.ndarray
    """(T, n + 3) positions [x0, y0, ψ1, φ1 … φn] [m, rad]."""
    v: np.ndarray
    """(T, n + 3) velocities [m/s, rad/s]."""
    a: np.ndarray
    """(T, n + 3) accelerations [m/s², rad/s²]."""
    link_lengths: np.ndarray
    planned_clearance: float
    """Least centre-line distance of any link to any wall over the samples [m]."""

    @property
    def peak_tip_speed(self) -> float:
        return float(np.abs(self.s_tip[:, 1]).max())

    @property
    def tunnel_width(self) -> float:
        """The corridor's narrowest width [m]: the clearance monitor's range."""
        return wall_distance(*self.walls)

    @property
    def walls(self) -> list[np.ndarray]:
        return [np.asarray(self.tunnel.wall_a, float), np.asarray(self.tunnel.wall_b, float)]

    def trajectory(self) -> PiecewisePolynomial:
        """Cubic Hermite spline of x* = [q*, q̇*] with derivative [q̇*, q̈*]."""
        x = np.hstack([self.q, self.v]).T
        x_dot = np.hstack([self.v, self.a]).T
        return PiecewisePolynomial.CubicHermite(self.times, x, x_dot)


def _tip_law(t: np.ndarray, duration: float, s0: float, s1: float) -> np.ndarray:
    """s, ṡ, s̈ of the quintic rest-to-rest blend (time_laws.quintic_blend) from s0 to s1."""
    u = np.clip(t / duration, 0.0, 1.0)
    ds = s1 - s0
    s = s0 + ds * quintic_blend(u)
    s_dot = ds * 30 * u**2 * (1 - u) ** 2 / duration
    s_ddot = ds * 60 * u * (1 - u) * (1 - 2 * u) / duration**2
    return np.stack([s, s_dot, s_ddot], axis=1)


def _load_tunnel(scenario: SnakeScenario) -> TunnelConfig:
    tunnel = load_tunnel(scenario.tunnel.name)
    # The limits hold against this arm's longest link, not the file's design value.
    return dataclasses.replace(tunnel, link_length=float(scenario.arm.lengths().max()))


def _plan_geometry(scenario: SnakeScenario, tunnel: TunnelConfig):
    """(path, s_start, s_mouth, s_end, folded): `_plan_geometry_of`, with the planner's
    "radius" named by the scenario's key."""
    try:
        return _plan_geometry_of(scenario, tunnel)
    except WorkbenchInputError as e:
        if str(e).startswith("radius = "):
            raise WorkbenchInputError(f"path.{e}") from None
        raise


def _plan_geometry_of(scenario: SnakeScenario, tunnel: TunnelConfig):
    """(path, s_start, s_mouth, s_end, folded): the one place that picks the folding path
    (when workbench.planning.folding exists and path.fold) or the straight lead-in."""
    lengths = scenario.arm.lengths()
    settings = scenario.path
    try:
        from workbench.planning import folding
    except ImportError:
        folding = None
    if folding is not None and settings.fold:
        base, heading = folding.default_initial_pose(tunnel, settings.radius, lengths)
        plan = folding.plan_folded_path(
            tunnel, settings.radius, lengths, base, heading, lead_out=settings.lead_out
        )
        return plan.path, float(plan.s_start), float(plan.s_mouth), float(plan.s_end), True
    total = float(lengths.sum())
    path = plan_path(tunnel, settings.radius, lead_in=total, lead_out=settings.lead_out)
    return path, total, total, path.length, False


def PlanSnakePath(scenario: SnakeScenario) -> SnakePlan:
    """The scenario's path and FTL reference (validates; raises WorkbenchInputError on a
    tunnel outside its limits for this arm, a bad radius, …)."""
    scenario.validate()
    tunnel = _load_tunnel(scenario)
    path, s_start, s_mouth, s_end, folded = _plan_geometry(scenario, tunnel)
    motion_settings = scenario.motion
    horizon = max(scenario.sim_duration, motion_settings.traverse_time + motion_settings.hold_time)
    period = motion_settings.reference_period
    count = int(np.ceil(horizon / period - 1e-9)) + 1
    times = np.arange(count) * period
    s_tip = _tip_law(times, motion_settings.traverse_time, s_start, s_end)
    lengths = scenario.arm.lengths()
    motion = follow_the_leader_rates(path, s_tip[:, 0], s_tip[:, 1], s_tip[:, 2], lengths)
    joints = motion.solution.joint_positions
    zeros = np.zeros((count, 1))
    q = snake_positions(joints[:, 0], motion.solution.phi)
    v = np.hstack([motion.joint_velocities[:, 0], zeros, motion.phi_dot])
    a = np.hstack([motion.joint_accelerations[:, 0], zeros, motion.phi_ddot])
    walls = [np.asarray(tunnel.wall_a, float), np.asarray(tunnel.wall_b, float)]
    planned_clearance = float(centerline_clearance(joints, walls).min())
    # The planner keeps the links' centre lines clear; the capsules and fins have thickness.
    thickness = scenario.arm.link_radius + scenario.tunnel.wall_thickness / 2
    if thickness >= planned_clearance:
        raise bad_value(
            "arm.link_radius + tunnel.wall_thickness/2",
            round(thickness, 6),
            f"must stay below the planned centre-line clearance {planned_clearance:.4g} m "
            f"(r = {scenario.path.radius:g} m), or the links start inside the walls",
        )
    return SnakePlan(
        tunnel=tunnel,
        path=path,
        radius=scenario.path.radius,
        s_start=s_start,
        s_mouth=s_mouth,
        s_end=s_end,
        folded=folded,
        times=times,
        s_tip=s_tip,
        motion=motion,
        q=q,
        v=v,
        a=a,
        link_lengths=lengths,
        planned_clearance=planned_clearance,
    )


__all__ = ["PlanSnakePath", "SnakePlan"]
