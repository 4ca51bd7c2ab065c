"""The stroke controller's law as plain Python: `StrokeLaw`, its gains as plain lists (the law
and the choice of its gains: workbench/systems/stroke_controller.py)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from workbench.errors import bad_value
from workbench.pneumatic_params import (
    PneumaticDriveParams,
    StrokeControllerGains,
    validate_gains,
)

INTEGRAL_ZONE = 0.002
"""[m] The integrator runs only within this stroke error: a large step is the PD's to make
(integrating its error would only wind up), a static error k_f·F/k_p (1.7 mm per 20 N) is
inside it."""

GAIN_NAMES = ("k_p", "k_d", "k_ff", "k_f", "k_i", "integral_limit", "friction_feedforward")
"""The `StrokeControllerGains` fields the law reads, in the order of its gain lists."""


def check_stroke_reference(desired_stroke, stroke_range) -> None:
    """Raises WorkbenchInputError naming the first reference stroke outside its cylinder's
    [lo, hi] [m]; `desired_stroke` (..., N), `stroke_range` (N, 2)."""
    q = np.asarray(desired_stroke, dtype=float)
    bounds = np.asarray(stroke_range, dtype=float)
    bad = ~np.isfinite(q) | (q < bounds[:, 0]) | (q > bounds[:, 1])
    if np.any(bad):
        index = np.unravel_index(int(np.argmax(bad)), bad.shape)
        j = index[-1]
        raise bad_value(
            f"desired stroke q*[{', '.join(str(int(i)) for i in index)}]",
            float(q[index]),
            f"must lie within cylinder {j}'s stroke [{bounds[j, 0]:g}, {bounds[j, 1]:g}] m",
        )


def _as_list(value, kind, n: int | None, name: str) -> list:
    if isinstance(value, kind):
        if n is None or isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise bad_value("num_cylinders", n, "an integer ≥ 1")
        return [value] * n
    value = list(value)
    if not value or not all(isinstance(v, kind) for v in value):
        raise bad_value(name, value, f"one {kind.__name__} or a non-empty sequence of them")
    return value


class StrokeLaw:
    """The stroke controller of N cylinders (`workbench.systems.stroke_controller` for the law
    and its gains): PD + velocity feedforward + force feedback less the seal-friction
    feedforward + integral with anti-windup, u ∈ [−1, 1].

    Args:
        gains: one `StrokeControllerGains` for all cylinders, or a sequence of N.
        params: the drives (their piston areas and atmosphere give F_p): one
            `PneumaticDriveParams` for all, or a sequence of N; default the catalogue drive.
        num_cylinders: N when both `gains` and `params` are single.
        stroke_range: (lo, hi) [m] for all, or N pairs; default each cylinder's (0, stroke).
        time_step: the integrator's step h [s] (z ← z + h·e per `law`).

    Raises:
        WorkbenchInputError: gains or params that fail validation or do not match in number,
            a bad stroke_range, or a time_step that is not > 0.
    """

    def __init__(
        self,
        gains: StrokeControllerGains | Sequence[StrokeControllerGains] | None = None,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams] | None = None,
        num_cylinders: int | None = 1,
        *,
        stroke_range=None,
        time_step: float = 1e-3,
    ):
        gains = StrokeControllerGains() if gains is None else gains
        params = PneumaticDriveParams() if params is None else params
        sizes = [
            len(list(x))
            for x in (gains, params)
            if not isinstance(x, (StrokeControllerGains, PneumaticDriveParams))
        ]
        n = sizes[0] if sizes else num_cylinders
        gains = _as_list(gains, StrokeControllerGains, n, "gains")
        params = _as_list(params, PneumaticDriveParams, n, "params")
        if len(gains) != len(params):
            raise bad_value("gains", len(gains), f"as many as params ({len(params)})")
        n = len(gains)
        for i, (g, p) in enumerate(zip(gains, params)):
            suffix = f"[{i}]" if n > 1 else ""
            validate_gains(g, prefix=f"stroke_controller{suffix}")
            p.validate(prefix=f"pneumatic{suffix}")
        if stroke_range is None:
            stroke_range = [(0.0, p.cylinder.stroke) for p in params]
        bounds = np.broadcast_to(np.asarray(stroke_range, dtype=float), (n, 2)).copy()
        if not (np.all(np.isfinite(bounds)) and np.all(bounds[:, 0] < bounds[:, 1])):
            raise bad_value(
                "stroke_range",
                np.asarray(stroke_range).tolist(),
                "(lo, hi) [m] with lo < hi, for all or one pair per cylinder",
            )
        if not (isinstance(time_step, (int, float)) and math.isfinite(time_step) and time_step > 0):
            raise bad_value("time_step", time_step, "finite and > 0 s")
        self._n = n
        self._h = float(time_step)
        self._bounds = bounds
        self._lo, self._hi = bounds[:, 0].tolist(), bounds[:, 1].tolist()
        # F_p = p1·A1 − p2·A2 − p_atm·A_rod, per cylinder.
        self._areas = [
            (
                p.cylinder.cap_area,
                p.cylinder.annulus_area,
                p.air.atmospheric_pressure * p.cylinder.rod_area,
            )
            for p in params
        ]
        # Seal friction F_c·tanh(v/v_s) + b·v of each cylinder, for the feedforward.
        self._friction = [
            (
                p.cylinder.coulomb_friction,
                p.cylinder.friction_velocity_scale,
                p.cylinder.viscous_friction,
            )
            for p in params
        ]
        self._gains = self._lists(gains)

    @property
    def num_cylinders(self) -> int:
        return self._n

    @property
    def time_step(self) -> float:
        return self._h

    @property
    def stroke_range(self) -> np.ndarray:
        """(N, 2) [lo, hi] [m]."""
        return self._bounds.copy()

    @property
    def gains(self) -> list[list[float]]:
        """The law's own gains: one list of N per name of `GAIN_NAMES` (copies)."""
        return [list(g) for g in self._gains]

    @staticmethod
    def _lists(gains: list[StrokeControllerGains]) -> list[list[float]]:
        return [[float(getattr(g, name)) for g in gains] for name in GAIN_NAMES]

    def gain_lists(self, gains: StrokeControllerGains | Sequence) -> list[list[float]]:
        """`gains` (one `StrokeControllerGains` for all or N), checked, as the 7 lists of
        `GAIN_NAMES` that `law` takes."""
        gains = _as_list(gains, StrokeControllerGains, self._n, "gains")
        if len(gains) != self._n:
            raise bad_value("gains", len(gains), f"one StrokeControllerGains or {self._n}")
        for g in gains:
            validate_gains(g)
        return self._lists(gains)

    def law(self, desired: list, estimated: list, pressures: list, z: list, gains=None):
        """(u, z_next): the clipped commands and the integrator after one step, as lists.

        `desired` [q*; q̇*] and `estimated` [q; q̇] (2N each), `pressures` [p1; p2] (2N),
        `z` the N integrals; `gains` the 7 lists of `GAIN_NAMES`, default the law's own. A q*
        outside its stroke range raises WorkbenchInputError (`check_stroke_reference`)."""
        n, h = self._n, self._h
        k_p, k_d, k_ff, k_f, k_i, limit, phi = self._gains if gains is None else gains
        command, z_next = [0.0] * n, list(z)
        for i in range(n):
            q_star, q_star_dot = desired[i], desired[n + i]
            if not self._lo[i] <= q_star <= self._hi[i]:  # also catches NaN
                check_stroke_reference(desired[:n], self._bounds)
            a1, a2, atm_rod = self._areas[i]
            force = pressures[i] * a1 - pressures[n + i] * a2 - atm_rod
            f_c, v_s, b = self._friction[i]
            force_ff = phi[i] * (f_c * math.tanh(q_star_dot / v_s) + b * q_star_dot)
            e = q_star - estimated[i]
            u_i = k_i[i] * z[i]
            u = (
                k_p[i] * e
                + k_d[i] * (q_star_dot - estimated[n + i])
                + k_ff[i] * q_star_dot
                - k_f[i] * (force - force_ff)
                + u_i
            )
            command[i] = min(max(u, -1.0), 1.0)
            # Anti-windup: no integration while saturated the way the error pushes; the
            # integral's share of the command stays within ±integral_limit.
            if (
                k_i[i] > 0.0
                and abs(e) < INTEGRAL_ZONE
                and not ((u > 1.0 and e > 0.0) or (u < -1.0 and e < 0.0))
            ):
                bound = limit[i] / k_i[i]
                z_next[i] = min(max(z[i] + h * e, -bound), bound)
        return command, z_next


__all__ = ["GAIN_NAMES", "INTEGRAL_ZONE", "StrokeLaw", "check_stroke_reference"]
