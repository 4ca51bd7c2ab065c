"""Knot count vs force error on the sphere: formula (7) and the metrics of a simulated traverse.

Dissertation §1.2.1, formula (7) (restated as (15) in the conclusions): between adjacent knots
A1, A2 on an arc of radius R with central angle φ, the chord A1A2 lies farthest from the arc
mid-chord, by x1 = 2R·sin²(φ/4); a tool that follows the chord under position control is that
much deeper there, so a linear tissue law N = c·Δz (law (9)) errs by e_f = c·x1. Splitting the
arc into n equal parts gives x1 = 2R·sin²(φ/(4n)), and the error shrinks by
m = sin²(φ/(4n)) / sin²(φ/4), ≈ 1/n² for small φ (the text: "n² times smaller").

Notes on the text's symbols, which this module keeps apart:

* 2R·sin²(φ/4) = R·(1 − cos(φ/2)) exactly: the sag formula is exact for a circle of radius R.
  Knots immersed h below a sphere of radius R lie on a circle of radius R − h, so the exact
  sag of the tool's chord is (R − h)·(1 − cos(φ_seg/2)) (`knot_sag`); the text's
  2R·sin²(φ/(4n)) with the surface's R (`text_sag`) is larger by R/(R − h).
* In N = 2 + Σ_{i=1..n} 2^{i−1} the n is the number of bisection rounds (N = 2^n + 1 points,
  2^n segments), not the number of segments of x1 and m; `bisection_point_count` follows it.

The run metrics locate the knots in time (the planner's quintic time law of arc length), take
the force *at* a knot as the mean of its one-sided limits (the Kelvin–Voigt damping term k·Δż
jumps there by 2k·v·sin(φ_seg/2) as the chord's slope flips), and average along the path by arc
length rather than by time, so the slow ends of the traverse do not weigh more.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from workbench.errors import bad_value
from workbench.planning.time_laws import quintic_blend


def _check_segments(segments) -> None:
    if isinstance(segments, bool) or not isinstance(segments, (int, np.integer)) or segments < 1:
        raise bad_value("segments", segments, "an integer ≥ 1 (the number of arc parts n)")


def _check_angle(arc_angle: float) -> None:
    if not 0.0 < arc_angle <= 2.0 * math.pi:
        raise bad_value("arc_angle", arc_angle, "a central angle in (0, 2π] rad")


def chord_sag(radius: float, angle: float) -> float:
    """Largest distance between an arc of `radius` and angle `angle` and its chord:
    R·(1 − cos(φ/2)) = 2R·sin²(φ/4) [m] (the x1 of (7))."""
    _check_angle(angle)
    return 2.0 * radius * math.sin(angle / 4.0) ** 2


def text_sag(surface_radius: float, arc_angle: float, segments: int) -> float:
    """x1 = 2R·sin²(φ/(4n)) of (7) with the surface's radius R [m]."""
    _check_segments(segments)
    return chord_sag(surface_radius, arc_angle / segments)


def knot_sag(surface_radius: float, depth: float, arc_angle: float, segments: int) -> float:
    """Exact extra immersion mid-chord of a straight segment between knots immersed `depth`
    (h) on the arc split into n parts: (R − h)·(1 − cos(φ/(2n))) [m]."""
    _check_segments(segments)
    if not 0.0 <= depth < surface_radius:
        raise bad_value("depth", depth, f"a depth in [0, R = {surface_radius}) m")
    return chord_sag(surface_radius - depth, arc_angle / segments)


def chord_mean_sag(radius: float, angle: float) -> float:
    """Arc-length mean, along the chord, of its distance from the circle of `radius` measured
    radially (ρ − |p|), for a chord of central angle `angle` [m]; ≈ 2/3 of the sag.

    With a = ρ·sin(φ/2), d = ρ·cos(φ/2): ρ − (1/2a)∫_{−a}^{a} √(d² + s²) ds
    = ρ/2 − d²/(2a)·ln((a + ρ)/d).
    """
    _check_angle(angle)
    if angle >= math.pi:
        raise bad_value("angle", angle, "a chord angle < π rad (the chord misses the centre)")
    a, d = radius * math.sin(angle / 2.0), radius * math.cos(angle / 2.0)
    return radius / 2.0 - d * d / (2.0 * a) * math.log((a + radius) / d)


def reduction_factor(arc_angle: float, segments: int, reference_segments: int = 1) -> float:
    """m of (7): sin²(φ/(4n)) / sin²(φ/(4n₀)), the error with n parts relative to n₀ parts
    (n₀ = 1: the two-knot chord of the text)."""
    _check_segments(segments)
    _check_segments(reference_segments)
    _check_angle(arc_angle)
    ratio = math.sin(arc_angle / (4 * segments)) / math.sin(arc_angle / (4 * reference_segments))
    return ratio**2


def small_angle_reduction(segments: int, reference_segments: int = 1) -> float:
    """(n₀/n)²: (7) for small φ."""
    _check_segments(segments)
    _check_segments(reference_segments)
    return (reference_segments / segments) ** 2


def bisection_point_count(levels: int) -> int:
    """N = 2 + Σ_{i=1..levels} 2^{i−1} = 2^levels + 1 knots after `levels` bisections."""
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or levels < 0:
        raise bad_value("levels", levels, "an integer ≥ 0 (bisection rounds)")
    return 2 + sum(2 ** (i - 1) for i in range(1, levels + 1))


# --- metrics of a simulated traverse ------------------------------------------------------


def knot_passage_times(knots: np.ndarray, traverse_window: tuple[float, float]) -> np.ndarray:
    """Programmed times at which the tip passes each knot (K,) [s].

    The planner runs the polyline by arc-length fraction s = quintic((t − t₀)/T)
    (`workbench.planning.surface_paths`); the knots sit at their cumulative chord fractions.
    """
    knots = np.asarray(knots, dtype=float)
    if knots.ndim != 2 or len(knots) < 2:
        raise bad_value("knots", knots.shape, "a (K ≥ 2, 3) array of knot points")
    t0, t1 = traverse_window
    seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    fractions = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    u = (
        [0.0]
        + [
            brentq(lambda x, f=f: quintic_blend(x) - f, 0.0, 1.0, xtol=1e-12)
            for f in fractions[1:-1]
        ]
        + [1.0]
    )
    return t0 + (t1 - t0) * np.asarray(u)


def one_sided_limits(
    t: np.ndarray, y: np.ndarray, t_at: float, *, gap: float, width: float, degree: int = 2
) -> tuple[float, float]:
    """Limits of y at t_at from the left and right: a polynomial of `degree` fitted to the
    samples in [t_at − gap − width, t_at − gap] (and mirrored on the right), evaluated at t_at.

    The gap skips the few milliseconds in which the arm rounds the corner.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    out = []
    for lo, hi in ((t_at - gap - width, t_at - gap), (t_at + gap, t_at + gap + width)):
        mask = (t >= lo) & (t <= hi)
        if mask.sum() < degree + 2:
            raise bad_value(
                "width",
                width,
                f"a window holding ≥ {degree + 2} samples near "
                f"t = {t_at:.4f} s (it holds {int(mask.sum())})",
            )
        coef = np.polyfit(t[mask] - t_at, y[mask], degree)
        out.append(float(coef[-1]))
    return out[0], out[1]


def knot_value(t: np.ndarray, y: np.ndarray, t_at: float, *, gap: float, width: float) -> float:
    """y at a knot: the mean of its one-sided limits (`one_sided_limits`).

    Where y = c·Δz + k·Δż on a corner of the path, the two limits differ by the jump of k·Δż
    and their mean is c·Δz at the knot; as the slopes on the two sides are opposite, the mean
    barely moves if t_at is off by the drives' lag of a few milliseconds.
    """
    left, right = one_sided_limits(t, y, t_at, gap=gap, width=width)
    return 0.5 * (left + right)


def path_mean(
    t: np.ndarray, y: np.ndarray, speed: np.ndarray, window: tuple[float, float]
) -> float:
    """Arc-length mean of y over the window: ∫ y·|v| dt / ∫ |v| dt."""
    t, y, speed = (np.asarray(a, dtype=float) for a in (t, y, speed))
    mask = (t >= window[0]) & (t <= window[1])
    if mask.sum() < 2:
        raise bad_value("window", window, "a window holding ≥ 2 samples")
    w = np.abs(speed[mask])
    total = np.trapezoid(w, t[mask])
    if not total > 0.0:
        raise bad_value("speed", "0", "a path that moves in the window")
    return float(np.trapezoid(y[mask] * w, t[mask]) / total)


def relative_deviation(simulated: float, predicted: float) -> float:
    """simulated / predicted − 1."""
    if predicted == 0.0:
        raise bad_value("predicted", predicted, "a non-zero prediction")
    return simulated / predicted - 1.0
