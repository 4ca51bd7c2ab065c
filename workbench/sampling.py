"""Periods that must fall on a discrete step's grid (a log, a controller's sampling)."""

from __future__ import annotations

import math


def whole_steps(period, step: float) -> int | None:
    """The number of `step`s in `period` if it is a whole number ≥ 1 (to 1e-9 of a step),
    else None — also for a period that is not a finite number."""
    if isinstance(period, bool) or not isinstance(period, (int, float)):
        return None
    ratio = period / step
    if not math.isfinite(ratio):
        return None
    k = round(ratio)
    return k if k >= 1 and abs(ratio - k) < 1e-9 else None
