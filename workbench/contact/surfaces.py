"""The two analytic work surfaces of chapter 1 (docs/dissertation.md, "Tool and work surfaces").

Surface A is a sphere on a stand, parametrised as in the dissertation's §1.2.1:

    x = xs + R·sin α·cos β,  y = ys + R·sin α·sin β,  z = zs + R·cos α,
    α ∈ [−π/2, π/2],  β ∈ [0, 2π)  (β is taken modulo 2π).

Surface B, the "zSurface", is the height field

    z = z0 + [2·sin²(3(x − x0)) + sin²(7(y − y0))]/30  over  x_min ≤ x ≤ x_max, y_min ≤ y ≤ y_max.

All methods broadcast over numpy arrays; points are arrays whose last axis has length 3.
"""

from dataclasses import dataclass

import numpy as np

from workbench.errors import bad_value

# Slack for round-off when checking parameter ranges (a path planned exactly to a domain edge
# must not fail on the last bit).
_RANGE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class SphereSurface:
    """Surface A: a sphere of radius `radius` [m] centred at `center` [m] (world frame W)."""

    center: tuple = (0.4, 0.0, 0.3)
    radius: float = 0.12

    @property
    def p_WC(self) -> np.ndarray:
        """Centre of the sphere in W [m]."""
        return np.asarray(self.center, dtype=float)

    def point(self, alpha, beta) -> np.ndarray:
        """Surface point p_WS [m] for the dissertation's angles α ∈ [−π/2, π/2], β [rad]."""
        alpha = np.asarray(alpha, dtype=float)
        beta = np.asarray(beta, dtype=float)
        if np.any(np.abs(alpha) > np.pi / 2 + _RANGE_TOLERANCE):
            bad = alpha[np.abs(alpha) > np.pi / 2 + _RANGE_TOLERANCE].flat[0]
            raise bad_value("alpha", float(bad), "must lie in [-pi/2, pi/2] rad")
        sin_alpha = np.sin(alpha)
        offset = np.stack(
            np.broadcast_arrays(sin_alpha * np.cos(beta), sin_alpha * np.sin(beta), np.cos(alpha)),
            axis=-1,
        )
        return self.p_WC + self.radius * offset

    def normal(self, p_WP) -> np.ndarray:
        """Unit outward normal at (the radial projection of) point p_WP [m]."""
        r = np.asarray(p_WP, dtype=float) - self.p_WC
        length = np.linalg.norm(r, axis=-1, keepdims=True)
        if np.any(length == 0.0):
            raise bad_value("p_WP", self.center, "the normal is undefined at the sphere's centre")
        return r / length

    def signed_distance(self, p_WP) -> np.ndarray:
        """Distance of p_WP from the surface [m]; negative inside the sphere."""
        r = np.asarray(p_WP, dtype=float) - self.p_WC
        return np.linalg.norm(r, axis=-1) - self.radius

    def point_and_normal(self, alpha, beta) -> tuple[np.ndarray, np.ndarray]:
        """Surface point and unit outward normal at the angles (α, β) [rad]."""
        p_WS = self.point(alpha, beta)
        return p_WS, self.normal(p_WS)

    def reference_contact(self) -> tuple[np.ndarray, np.ndarray]:
        """Where contact is calibrated: the top of the sphere (α = 0), point and normal."""
        return self.point_and_normal(0.0, 0.0)


@dataclass(frozen=True)
class ZSurface:
    """Surface B: z = z0 + [2 sin²(3(x−x0)) + sin²(7(y−y0))]/30 over a rectangle [m]."""

    x0: float = -0.15
    y0: float = 0.5
    z0: float = 0.36
    x_min: float = -0.7
    x_max: float = 0.7
    y_min: float = 0.1
    y_max: float = 0.9

    def _check_domain(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        for name, value, low, high in (
            ("x", x, self.x_min, self.x_max),
            ("y", y, self.y_min, self.y_max),
        ):
            outside = (value < low - _RANGE_TOLERANCE) | (value > high + _RANGE_TOLERANCE)
            if np.any(outside) or np.any(np.isnan(value)):
                bad = value[outside | np.isnan(value)].flat[0]
                raise bad_value(
                    name, float(bad), f"the zSurface is defined for {low} <= {name} <= {high} m"
                )
        return x, y

    def height(self, x, y) -> np.ndarray:
        """Surface height z(x, y) [m]."""
        x, y = self._check_domain(x, y)
        return (
            self.z0
            + (2.0 * np.sin(3.0 * (x - self.x0)) ** 2 + np.sin(7.0 * (y - self.y0)) ** 2) / 30.0
        )

    def gradient(self, x, y) -> np.ndarray:
        """(∂z/∂x, ∂z/∂y), shape (..., 2); uses d/du sin²(a·u) = a·sin(2a·u)."""
        x, y = self._check_domain(x, y)
        dz_dx = 2.0 * 3.0 * np.sin(6.0 * (x - self.x0)) / 30.0
        dz_dy = 7.0 * np.sin(14.0 * (y - self.y0)) / 30.0
        return np.stack(np.broadcast_arrays(dz_dx, dz_dy), axis=-1)

    def normal(self, x, y) -> np.ndarray:
        """Unit upward normal (−z_x, −z_y, 1)/‖·‖ at (x, y), shape (..., 3)."""
        g = self.gradient(x, y)
        n = np.concatenate([-g, np.ones(g.shape[:-1] + (1,))], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def point(self, x, y) -> np.ndarray:
        """Surface point p_WS = (x, y, z(x, y)) [m], shape (..., 3)."""
        z = self.height(x, y)
        return np.stack(np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), z), -1)

    def point_and_normal(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Surface point and unit upward normal at (x, y) [m]."""
        return self.point(x, y), self.normal(x, y)

    def reference_contact(self) -> tuple[np.ndarray, np.ndarray]:
        """Where contact is calibrated: the domain centre, point and normal."""
        return self.point_and_normal(
            0.5 * (self.x_min + self.x_max), 0.5 * (self.y_min + self.y_max)
        )


Surface = SphereSurface | ZSurface
