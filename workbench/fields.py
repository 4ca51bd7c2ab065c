"""Numeric scenario fields with their units and ranges as metadata, checked by one function.

A schema declares a bounded field as

    stroke: float = quantity(0.03, "m", above=0.0, at_most=0.1, noun="travel")
    \"""Travel from the retracted stop [m].\"""

and its `validate(prefix)` calls `check_fields(self, prefix)` first, keeping for itself only
the checks that span several fields. A value outside its range, NaN or infinite becomes one
line naming the key, the value and what is allowed: ``tool.stroke = 0.5: a travel in
(0, 0.1] m``. A list field's bound applies to each entry, named by its index (``drive.b1[5] =
0.0: ...``); `None` passes for an optional field.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from workbench.errors import bad_value

_KEY = "workbench.range"


@dataclasses.dataclass(frozen=True)
class Range:
    """Bounds of a numeric field (None: unbounded on that side) and its unit."""

    unit: str
    above: float | None = None
    at_least: float | None = None
    below: float | None = None
    at_most: float | None = None
    noun: str = "value"
    integer: bool = False

    def admits(self, x: float) -> bool:
        if not math.isfinite(x):
            return False
        return not (
            (self.above is not None and not x > self.above)
            or (self.at_least is not None and not x >= self.at_least)
            or (self.below is not None and not x < self.below)
            or (self.at_most is not None and not x <= self.at_most)
        )

    def describe(self) -> str:
        """'a travel in (0, 0.1] m', 'a finite force > 0 N', 'an integer in [1, 500]'."""
        low = self.above if self.above is not None else self.at_least
        high = self.below if self.below is not None else self.at_most
        unit = f" {self.unit}" if self.unit else ""
        noun = "integer" if self.integer else self.noun
        article = "an" if noun[0] in "aeiou" else "a"
        if low is not None and high is not None:
            left = "(" if self.above is not None else "["
            right = ")" if self.below is not None else "]"
            return f"{article} {noun} in {left}{low:g}, {high:g}{right}{unit}"
        if low is not None:
            sign = ">" if self.above is not None else "≥"
            return f"a finite {noun} {sign} {low:g}{unit}"
        if high is not None:
            sign = "<" if self.below is not None else "≤"
            return f"a finite {noun} {sign} {high:g}{unit}"
        return f"a finite {noun}{unit and ' [' + self.unit + ']'}"


def quantity(
    default: Any = dataclasses.MISSING,
    unit: str = "",
    *,
    above: float | None = None,
    at_least: float | None = None,
    below: float | None = None,
    at_most: float | None = None,
    noun: str = "value",
    integer: bool = False,
    default_factory: Any = dataclasses.MISSING,
) -> Any:
    """A dataclass field whose value (or each entry of its list) must lie in the range."""
    bounds = Range(unit, above, at_least, below, at_most, noun, integer)
    return dataclasses.field(
        default=default, default_factory=default_factory, metadata={_KEY: bounds}
    )


def field_range(schema: type, name: str) -> Range | None:
    """The declared range of `schema.name`, or None."""
    for f in dataclasses.fields(schema):
        if f.name == name:
            return f.metadata.get(_KEY)
    return None


def check_fields(obj: Any, prefix: str = "") -> None:
    """Raises one line for the first field of `obj` outside its declared range.

    Only `obj`'s own fields are checked, not nested configs: each config's `validate`
    checks its own, so a config validated on its own reports the same.
    """
    for f in dataclasses.fields(obj):
        bounds = f.metadata.get(_KEY)
        if bounds is None:
            continue
        value = getattr(obj, f.name)
        if value is None:
            continue
        key = f"{prefix}{f.name}"
        entries = (
            [(f"{key}[{i}]", x) for i, x in enumerate(value)]
            if isinstance(value, (list, tuple))
            else [(key, value)]
        )
        for name, x in entries:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise bad_value(name, x, bounds.describe())
            if (bounds.integer and not isinstance(x, int)) or not bounds.admits(float(x)):
                raise bad_value(name, x, bounds.describe())


__all__ = ["Range", "check_fields", "field_range", "quantity"]
