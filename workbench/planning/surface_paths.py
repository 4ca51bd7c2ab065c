"""Knot-point tool paths on a work surface, and their joint-space programme (chapter 1).

The dissertation plans in two stages (1.2.2): knot points on the surface, joined by straight
segments or smoothed by a spline, with the tool axis along the surface normal at every point;
then the closed-form IK (1)–(6) turns the Cartesian path into the joint-space programme that
the drives track. Here:

* the *tip* is the deepest point of the tool sphere; its path runs through knots immersed
  `depth` (h) below the surface, so on straight segments between knots on the convex sphere
  the chord cuts deeper: mid-chord the immersion is h + x1, x1 = (R − h)(1 − cos(φ/2)) =
  2(R − h)·sin²(φ/4) the chord's sag — the force error k·x1 of formula (7);
* the tool axis z_T points into the surface along the normal at the tip's foot point;
* the roll about the tool axis keeps a fixed reference direction (the arc plane's normal, or the
  horizontal perpendicular of a zSurface section), so the wrist turns smoothly;
* the time law: approach along the first knot's normal, dwell, traverse with a quintic blend of
  arc length, hold; IK per sample on one branch, each sample the solution nearest the last;
* the joint programme is a Drake `PiecewisePolynomial` (C² cubic spline through the samples)
  for a `TrajectorySource` giving the PD's desired state [φ*, φ̇*].
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from workbench.contact.surfaces import SphereSurface, ZSurface
from workbench.errors import UnreachablePoseError, WorkbenchInputError, bad_value
from workbench.fields import check_fields, quantity
from workbench.kinematics import puma
from workbench.planning.time_laws import quintic_blend

SURFACES = ("sphere", "zsurface")
INTERPOLATIONS = ("segments", "spline")

MIN_KNOT_SPACING = 1e-4
"""The shortest distance between neighbouring knots [m], a third of a percent of the tool's
radius: closer, the knots are one point to the tool. At a spacing of 0 (an arc_angle of 1e-300)
the arc-length parametrisation divides by zero and Drake's spline aborts the process."""

MAX_PATH_SAMPLES = 100_000
"""The most IK samples of a joint programme (path duration / sample_period): ≈ 0.5 ms each,
so planning takes under a minute; 1000 s of path at the default 10 ms."""

_TIME_LIMIT = 3600.0  # [s]: one phase of the path at most an hour


@dataclass
class SurfacePathConfig:
    """A knot-point path on the work surface and its time law."""

    surface: str = "sphere"
    """Work surface: "sphere" (surface A) or "zsurface" (surface B)."""
    knots: int = quantity(7, at_least=2, at_most=1000, integer=True)
    """Number of knot points (≥ 2)."""
    depth: float = quantity(0.002, "m", at_least=0.0, at_most=0.05, noun="depth")
    """Immersion h of the tool tip below the surface at the knots [m] (1.2.5: 2 mm)."""
    interpolation: str = "segments"
    """How knots are joined: "segments" (straight lines, as in 1.2.9) or "spline" (cubic)."""
    arc_angle: float = quantity(math.pi / 2, "rad", at_least=1e-3, at_most=math.pi, noun="angle")
    """Sphere: central angle of the arc [rad], centred on the sphere's top (≥ 1 mrad: 0.12 mm
    of arc on the sphere; see also MIN_KNOT_SPACING)."""
    arc_azimuth: float = quantity(
        math.pi / 2, "rad", at_least=-2 * math.pi, at_most=2 * math.pi, noun="angle"
    )
    """Sphere: azimuth of the arc's horizontal diameter u [rad]; 0 = along x, π/2 = along y."""
    arc_tilt: float = quantity(0.0, "rad", above=-math.pi / 2, below=math.pi / 2, noun="angle")
    """Sphere: tilt of the arc's plane about that diameter [rad]; 0 = a vertical plane through
    the top, > 0 moves the arc's apex towards u × z (for the default azimuth: along +x, away
    from the arm)."""
    # The planner names an (x, y) outside the zSurface's domain [-0.7, 0.7] × [0.1, 0.9] m;
    # these bounds keep the numbers finite (NaN was accepted) and within reach of the arm.
    section_start: list[float] = quantity(
        unit="m", at_least=-1.0, at_most=1.0, noun="coordinate", default_factory=lambda: [0.1, 0.2]
    )
    """zSurface: (x, y) of the section's first knot [m]."""
    section_end: list[float] = quantity(
        unit="m", at_least=-1.0, at_most=1.0, noun="coordinate", default_factory=lambda: [0.1, 0.5]
    )
    """zSurface: (x, y) of the section's last knot [m]."""
    approach_height: float = quantity(0.02, "m", at_least=0.0, at_most=0.2, noun="height")
    """Start of the approach: tip this far above the first knot's surface point [m]."""
    # A move of under 10 ms is a jump the drives cannot follow (ten 1 ms plant steps).
    approach_time: float = quantity(0.5, "s", at_least=0.01, at_most=_TIME_LIMIT, noun="time")
    """Duration of the descent onto the first knot [s]."""
    dwell_time: float = quantity(0.25, "s", at_least=0.0, at_most=_TIME_LIMIT, noun="time")
    """Pause at the first knot before the traverse [s]."""
    traverse_time: float = quantity(3.0, "s", at_least=0.01, at_most=_TIME_LIMIT, noun="time")
    """Duration of the traverse from the first to the last knot [s]."""
    hold_time: float = quantity(0.5, "s", at_least=0.0, at_most=_TIME_LIMIT, noun="time")
    """Pause at the last knot [s]."""
    sample_period: float = quantity(0.01, "s", at_least=1e-4, at_most=10.0, noun="period")
    """Spacing of the IK samples of the joint programme [s]."""
    ik_branch: str = "auto"
    """IK branch "shoulder,elbow,wrist" (e.g. "right,up,noflip"), or "auto": the branch at the
    path's start pose (approach_height above the first knot) that is within the joint limits
    with the widest margin."""

    def validate(self) -> None:
        check_fields(self, "path.")
        if self.surface not in SURFACES:
            raise bad_value("path.surface", self.surface, f"one of {', '.join(SURFACES)}")
        if self.interpolation not in INTERPOLATIONS:
            raise bad_value(
                "path.interpolation", self.interpolation, f"one of {', '.join(INTERPOLATIONS)}"
            )
        if self.sample_period > min(self.approach_time, self.traverse_time) / 4:
            raise bad_value(
                "path.sample_period",
                self.sample_period,
                "at most a quarter of path.approach_time and path.traverse_time",
            )
        for name in ("section_start", "section_end"):
            if len(getattr(self, name)) != 2:
                raise bad_value(f"path.{name}", getattr(self, name), "a list [x, y] in metres")
        samples = round(self.duration / self.sample_period) + 1
        if samples > MAX_PATH_SAMPLES:
            raise bad_value(
                "path.sample_period",
                self.sample_period,
                f"a period giving at most {MAX_PATH_SAMPLES:,} IK samples over the path's "
                f"{self.duration:g} s (this one: {samples:,}); a longer period",
            )
        self._check_knot_spacing()

    def _check_knot_spacing(self) -> None:
        gaps = self.knots - 1
        if self.surface == "sphere":
            radius = make_surface("sphere").radius - self.depth
            spacing = 2.0 * radius * math.sin(self.arc_angle / (2 * gaps))
            if spacing < MIN_KNOT_SPACING:
                raise bad_value(
                    "path.arc_angle",
                    self.arc_angle,
                    f"an arc whose {self.knots} knots lie at least {MIN_KNOT_SPACING * 1e3:g} mm "
                    f"apart (these: {spacing * 1e3:.3g} mm); a wider arc or fewer path.knots",
                )
            return
        (x0, y0), (x1, y1) = self.section_start, self.section_end
        spacing = math.hypot(x1 - x0, y1 - y0) / gaps
        if spacing < MIN_KNOT_SPACING:
            raise bad_value(
                "path.section_end",
                self.section_end,
                f"a section from path.section_start = {self.section_start} whose {self.knots} "
                f"knots lie at least {MIN_KNOT_SPACING * 1e3:g} mm apart (these: "
                f"{spacing * 1e3:.3g} mm)",
            )

    @property
    def duration(self) -> float:
        return self.approach_time + self.dwell_time + self.traverse_time + self.hold_time


@dataclass(frozen=True)
class ToolGeometry:
    """Where the tool's sphere sits relative to the flange (frame 6)."""

    sphere_center_offset: float
    """Distance from the flange to the tool sphere's centre along the tool axis [m]."""
    sphere_radius: float


@dataclass
class SurfacePathPlan:
    """A planned path: Cartesian samples, joint samples, and the joint trajectory."""

    times: np.ndarray  # (N,)
    p_WTip: np.ndarray  # (N, 3) programmed tip (deepest point of the tool sphere)
    normals: np.ndarray  # (N, 3) outward surface normal at the tip's foot point
    X_WF: np.ndarray  # (N, 4, 4) programmed flange poses
    q: np.ndarray  # (N, 6) joint programme samples
    knots: np.ndarray  # (K, 3) knot points (at depth)
    branch: str
    phases: dict[str, tuple[float, float]]
    trajectory: PiecewisePolynomial = dataclasses.field(repr=False)

    @property
    def traverse_window(self) -> tuple[float, float]:
        return self.phases["traverse"]


def make_surface(name: str, *, sphere: SphereSurface | None = None) -> SphereSurface | ZSurface:
    """The digest's surface A ("sphere") or B ("zsurface") with the text's parameters."""
    if name == "sphere":
        return sphere or SphereSurface()
    if name == "zsurface":
        return ZSurface()
    raise bad_value("path.surface", name, f"one of {', '.join(SURFACES)}")


def surface_normal_at(surface, p_W: np.ndarray) -> np.ndarray:
    """Outward unit normal at the foot point of p (rows of p if 2-D).

    The foot point is the nearest surface point, so p lies on the normal line through it: on
    the sphere the radial projection; on the zSurface the solution of p = S(x, y) + d·n(x, y)
    (`_zsurface_foot_xy`), not the point straight below p, whose normal is tilted by
    ≈ d·κ·|n_xy| (≈ 6 mrad at the start of a 20 mm approach on the scenario's section).
    """
    p_W = np.atleast_2d(np.asarray(p_W, dtype=float))
    if isinstance(surface, SphereSurface):
        d = p_W - np.asarray(surface.center)
        n = d / np.linalg.norm(d, axis=1, keepdims=True)
    else:
        xy = _zsurface_foot_xy(surface, p_W)
        n = surface.normal(xy[:, 0], xy[:, 1])
    return n


def surface_normal_function(surface):
    """A fast single-point version of `surface_normal_at`: p (3,) → n (3,)."""
    if isinstance(surface, SphereSurface):
        c = np.asarray(surface.center, dtype=float)

        def sphere_normal(p):
            d = np.asarray(p) - c
            return d / math.sqrt(d @ d)

        return sphere_normal

    def zsurface_normal(p):
        x, y = _zsurface_foot_xy_scalar(surface, float(p[0]), float(p[1]), float(p[2]))
        _, gx, gy = _zsurface_height_gradient(surface, x, y)
        norm = math.sqrt(gx * gx + gy * gy + 1.0)
        return np.array([-gx / norm, -gy / norm, 1.0 / norm])

    return zsurface_normal


# The foot-point iteration (x, y) ← (p − d·n)_xy contracts by ≈ |d|·κ (κ ≤ 3.3 /m on the
# zSurface): a few steps for the millimetres of a path, and no fixed point to converge to
# beyond the focal distance 1/κ ≈ 0.3 m, where the nearest point is no longer unique.
_FOOT_TOLERANCE = 1e-13  # [m]
_FOOT_ITERATIONS = 200


def _zsurface_foot_xy(surface: ZSurface, p_W: np.ndarray) -> np.ndarray:
    """(x, y) of the foot points of the rows of p_W (N, 3) on the zSurface, clipped to its
    domain."""
    low, high = (surface.x_min, surface.y_min), (surface.x_max, surface.y_max)
    xy = np.clip(p_W[:, :2], low, high)
    for _ in range(_FOOT_ITERATIONS):
        S, n = surface.point_and_normal(xy[:, 0], xy[:, 1])
        d = np.einsum("ij,ij->i", p_W - S, n)
        new = np.clip((p_W - d[:, None] * n)[:, :2], low, high)
        change = np.max(np.abs(new - xy))
        xy = new
        if change <= _FOOT_TOLERANCE:
            return xy
    raise WorkbenchInputError(
        f"no foot point on the zSurface for the points {np.round(p_W[:3], 4).tolist()}...: "
        "they lie too far from the surface (more than its ≈ 0.3 m radius of curvature)"
    )


def _zsurface_height_gradient(surface: ZSurface, x: float, y: float):
    """z(x, y), ∂z/∂x, ∂z/∂y of `ZSurface` in scalar math (≈ 15× faster than numpy)."""
    u, v = x - surface.x0, y - surface.y0
    z = surface.z0 + (2.0 * math.sin(3.0 * u) ** 2 + math.sin(7.0 * v) ** 2) / 30.0
    return z, 6.0 * math.sin(6.0 * u) / 30.0, 7.0 * math.sin(14.0 * v) / 30.0


def _zsurface_foot_xy_scalar(surface: ZSurface, px: float, py: float, pz: float):
    """`_zsurface_foot_xy` for one point."""
    x = min(max(px, surface.x_min), surface.x_max)
    y = min(max(py, surface.y_min), surface.y_max)
    for _ in range(_FOOT_ITERATIONS):
        z, gx, gy = _zsurface_height_gradient(surface, x, y)
        norm = math.sqrt(gx * gx + gy * gy + 1.0)
        nx, ny, nz = -gx / norm, -gy / norm, 1.0 / norm
        d = (px - x) * nx + (py - y) * ny + (pz - z) * nz
        x_new = min(max(px - d * nx, surface.x_min), surface.x_max)
        y_new = min(max(py - d * ny, surface.y_min), surface.y_max)
        change = max(abs(x_new - x), abs(y_new - y))
        x, y = x_new, y_new
        if change <= _FOOT_TOLERANCE:
            return x, y
    raise WorkbenchInputError(
        f"no foot point on the zSurface for p = ({px:.4g}, {py:.4g}, {pz:.4g}) m: it lies too "
        "far from the surface (more than its ≈ 0.3 m radius of curvature)"
    )


def knot_points(surface, config: SurfacePathConfig) -> tuple[np.ndarray, np.ndarray]:
    """Knots at depth h below the surface and the roll-reference direction of the path.

    Returns (knots (K, 3), reference (3,)).
    """
    k = config.knots
    if isinstance(surface, SphereSurface):
        az, tilt = config.arc_azimuth, config.arc_tilt
        u = np.array([math.cos(az), math.sin(az), 0.0])
        side = np.cross(u, [0.0, 0.0, 1.0])
        apex = math.cos(tilt) * np.array([0.0, 0.0, 1.0]) + math.sin(tilt) * side
        gamma = np.linspace(-config.arc_angle / 2, config.arc_angle / 2, k)
        n = np.cos(gamma)[:, None] * apex + np.sin(gamma)[:, None] * u
        knots = np.asarray(surface.center) + (surface.radius - config.depth) * n
        # The arc plane's normal is perpendicular to every normal on the arc: a steady roll.
        reference = np.cross(u, apex)
        return knots, reference
    start = np.asarray(config.section_start, dtype=float)
    end = np.asarray(config.section_end, dtype=float)
    if np.allclose(start, end):
        raise bad_value("path.section_end", config.section_end, "must differ from section_start")
    # The domain is a rectangle, so a section whose ends lie in it lies in it throughout.
    bounds = ((surface.x_min, surface.x_max), (surface.y_min, surface.y_max))
    for name, xy_end in (("section_start", start), ("section_end", end)):
        for axis, value, (low, high) in zip("xy", xy_end, bounds):
            if not low <= value <= high:
                raise bad_value(
                    f"path.{name}",
                    getattr(config, name),
                    f"an (x, y) in the zSurface's domain [{bounds[0][0]}, {bounds[0][1]}] × "
                    f"[{bounds[1][0]}, {bounds[1][1]}] m ({axis} = {float(value)!r} is not)",
                )
    xy = start + np.linspace(0.0, 1.0, k)[:, None] * (end - start)
    points = np.array([surface.point(x, y) for x, y in xy])
    normals = surface_normal_at(surface, points)
    knots = points - config.depth * normals
    direction = np.append(end - start, 0.0)
    reference = np.cross(direction / np.linalg.norm(direction), [0.0, 0.0, 1.0])
    return knots, reference


def _polyline_at(knots: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Points at arc-length fractions along the polyline through `knots`."""
    seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    s_knots = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    return np.column_stack([np.interp(fraction, s_knots, knots[:, i]) for i in range(3)])


def _spline_at(knots: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Points along a C² cubic through `knots`, parametrised by chord-length fraction."""
    seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    s_knots = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    if len(knots) == 2:
        return _polyline_at(knots, fraction)
    spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        s_knots, knots.T, periodic_end_condition=False
    )
    return np.array([spline.value(s).ravel() for s in fraction])


def tool_frames(p_tip: np.ndarray, normals: np.ndarray, reference: np.ndarray, tool: ToolGeometry):
    """Flange poses X_WF (N, 4, 4) with the tool axis along −normal through the tip."""
    z = -normals
    x = reference - (z @ reference)[:, None] * z
    x_norm = np.linalg.norm(x, axis=1, keepdims=True)
    if np.any(x_norm < 1e-6):
        raise WorkbenchInputError(
            "path: the tool axis is parallel to the roll reference direction somewhere; "
            "choose another arc_azimuth or section direction"
        )
    x /= x_norm
    y = np.cross(z, x)
    p_center = p_tip - tool.sphere_radius * z
    p_flange = p_center - tool.sphere_center_offset * z
    X = np.zeros((len(p_tip), 4, 4))
    X[:, :3, 0], X[:, :3, 1], X[:, :3, 2], X[:, :3, 3] = x, y, z, p_flange
    X[:, 3, 3] = 1.0
    return X


def PlanSurfacePath(
    surface, config: SurfacePathConfig, tool: ToolGeometry, X_WB: np.ndarray | None = None
) -> SurfacePathPlan:
    """Plans the knot-point path of `config` on `surface` and its joint programme.

    `X_WB` (4×4) is the pose of the arm's base frame 0 (Table 1) in the world, in which the
    surface is given; the IK works in frame 0.

    Raises:
        WorkbenchInputError (UnreachablePoseError): naming the first unreachable knot.
    """
    config.validate()
    knots, reference = knot_points(surface, config)
    knot_normals = surface_normal_at(surface, knots)
    X_BW = np.linalg.inv(np.eye(4) if X_WB is None else np.asarray(X_WB, dtype=float))
    X_knots = X_BW @ tool_frames(knots, knot_normals, reference, tool)
    for i, X in enumerate(X_knots):
        try:
            puma.inverse_kinematics(X, respect_limits=True)
        except UnreachablePoseError as e:
            raise UnreachablePoseError(
                f"path knot {i + 1} of {len(knots)} at {np.round(knots[i], 4).tolist()} m "
                f"is out of reach: {e}"
            ) from None

    c = config
    t1 = c.approach_time
    t2 = t1 + c.dwell_time
    t3 = t2 + c.traverse_time
    t4 = t3 + c.hold_time
    n_samples = int(round(t4 / c.sample_period)) + 1
    times = np.linspace(0.0, t4, n_samples)

    # Approach: the tip descends along the first knot's normal.
    lift = (c.depth + c.approach_height) * (1.0 - quintic_blend(times / t1))
    fraction = quintic_blend((times - t2) / c.traverse_time)
    along = _polyline_at if c.interpolation == "segments" else _spline_at
    p_tip = along(knots, fraction)
    p_tip += lift[:, None] * knot_normals[0]
    normals = surface_normal_at(surface, p_tip)
    X_WF = tool_frames(p_tip, normals, reference, tool)
    X_BF = X_BW @ X_WF

    q0, branch = _initial_solution(X_BF[0], c.ik_branch)
    q = np.empty((n_samples, 6))
    q[0] = q0
    for i in range(1, n_samples):
        try:
            q[i] = puma.closest_solution(X_BF[i], q[i - 1], respect_limits=True)
        except UnreachablePoseError as e:
            raise UnreachablePoseError(
                f"path sample at t = {times[i]:.3f} s, tip {np.round(p_tip[i], 4).tolist()} m, "
                f"is out of reach: {e}"
            ) from None
        step = np.max(np.abs(q[i] - q[i - 1]))
        if step > 0.5:
            raise UnreachablePoseError(
                f"path sample at t = {times[i]:.3f} s: the IK branch jumps by {step:.2f} rad "
                "between samples (a singularity on the path); change the path or ik_branch"
            )
    # The samples are unwrapped (continuous across ±π): check them as they are.
    inside = puma.within_limits(q, wrap=False)
    if not np.all(inside):
        bad = int(np.argmax(~inside))
        raise UnreachablePoseError(
            f"path sample at t = {times[bad]:.3f} s needs joint angles "
            f"{np.round(np.degrees(q[bad]), 1).tolist()} deg outside the joint limits"
        )
    trajectory = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, q.T, np.zeros((6, 1)), np.zeros((6, 1))
    )
    phases = {"approach": (0.0, t1), "dwell": (t1, t2), "traverse": (t2, t3), "hold": (t3, t4)}
    return SurfacePathPlan(
        times=times,
        p_WTip=p_tip,
        normals=normals,
        X_WF=X_WF,
        q=q,
        knots=knots,
        branch=branch,
        phases=phases,
        trajectory=trajectory,
    )


def _initial_solution(X_BF: np.ndarray, preference: str) -> tuple[np.ndarray, str]:
    try:
        solutions = puma.inverse_kinematics_labelled(X_BF, respect_limits=True)
    except UnreachablePoseError as e:
        raise UnreachablePoseError(f"the path's start pose is out of reach: {e}") from None
    labels = {_label(s): s for s in solutions}
    if preference == "auto":
        lo, hi = puma.JOINT_LIMITS[:, 0], puma.JOINT_LIMITS[:, 1]

        def margin(s):
            return np.min(np.minimum(s.q - lo, hi - s.q) / (hi - lo))

        best = max(solutions, key=margin)
        return np.array(best.q), _label(best)
    if preference not in labels:
        raise bad_value(
            "path.ik_branch", preference, f"'auto' or one of {', '.join(sorted(labels))}"
        )
    return np.array(labels[preference].q), preference


def _label(solution) -> str:
    return f"{solution.shoulder},{solution.elbow},{solution.wrist}"
