"""ManGo's cylinder linkages as plain Python: joint angles → strokes and moment arms."""

from __future__ import annotations

import math

import numpy as np

from workbench.errors import bad_value


class LinkageGeometry:
    """Hinged-triangle linkages between N joints and their cylinders (dissertation (19)–(22);
    `workbench.systems.linkage` for the formulas): q = √(k² + p² + 2kp·cos θ) − D and
    dq/dθ = −k·p·sin θ / h. `CylinderLinkage` is the LeafSystem over it.

    Args:
        mounts: (N, 3) rows (k, p, D) [m], one per joint (`linkage.mango_mounts`).
    """

    def __init__(self, mounts):
        mounts = np.asarray(mounts, dtype=float)
        if mounts.ndim != 2 or mounts.shape[1] != 3 or mounts.shape[0] < 1:
            raise bad_value("mounts", mounts.shape, "an (N, 3) array of rows (k, p, D) [m]")
        if not np.all(np.isfinite(mounts) & (mounts > 0.0)):
            raise bad_value("mounts", mounts.tolist(), "finite and > 0 m (k, p, D)")
        self._n = mounts.shape[0]
        self._mounts = [tuple(row) for row in mounts.tolist()]

    @property
    def num_joints(self) -> int:
        return self._n

    def lengths_and_arms(self, theta: list) -> list[tuple[float, float]]:
        """(h [m], dq/dθ [m/rad]) per joint at angles `theta` (a list)."""
        out = []
        for angle, (k, p, _) in zip(theta, self._mounts):
            h = math.sqrt(k * k + p * p + 2.0 * k * p * math.cos(angle))
            out.append((h, -k * p * math.sin(angle) / h))
        return out

    def strokes(self, theta: list) -> list:
        """q [m] per joint."""
        return [h - m[2] for (h, _), m in zip(self.lengths_and_arms(theta), self._mounts)]

    def strokes_and_arms(self, theta: list) -> tuple[list, list]:
        """(q [m], dq/dθ [m/rad]) per joint at angles `theta` (a list)."""
        lengths = self.lengths_and_arms(theta)
        return ([h - m[2] for (h, _), m in zip(lengths, self._mounts)], [arm for _, arm in lengths])


__all__ = ["LinkageGeometry"]
