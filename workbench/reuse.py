"""What a sweep's cases share: results keyed by the exact value of their inputs.

A sweep worker runs up to 20 cases (`workbench.sweeps.executors`), and the cases of most
sweeps change a gain, a contact setting or a disturbance, not what a plan is made from. A
plan costs 0.25–0.5 s to make, a large part of a short case, so the chapters keep the last
few plans by their inputs here and give every case with the same inputs the same plan.

The key is the inputs written out whole (`_canonical`): every field of a dataclass, every
element of an array (numpy's own repr would round them to 8 digits), each float exactly, so
equal keys mean equal inputs. What is kept is made read-only (numpy arrays), so a case cannot
change what the next one gets.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np


class ReprCache:
    """The last `maxsize` results of `make(*inputs)`, by the inputs' exact value."""

    def __init__(self, make: Callable[..., Any], maxsize: int = 8):
        self._make = make
        self._maxsize = maxsize
        self._kept: OrderedDict[str, Any] = OrderedDict()

    def __call__(self, *inputs):
        try:
            key = repr(_canonical(inputs))
        except _Unkeyable:
            return self._make(*inputs)
        if key in self._kept:
            self._kept.move_to_end(key)
            return self._kept[key]
        value = self._make(*inputs)  # raises as make does; nothing is kept then
        _freeze(value)
        self._kept[key] = value
        if len(self._kept) > self._maxsize:
            self._kept.popitem(last=False)
        return value

    def clear(self) -> None:
        self._kept.clear()

    def __len__(self) -> int:
        return len(self._kept)


def _canonical(value):
    """`value` as plain tuples, lists and scalars whose repr holds all of it exactly."""
    if isinstance(value, np.ndarray):
        return ("ndarray", value.dtype.str, value.shape, value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = dataclasses.fields(value)
        return (
            type(value).__qualname__,
            tuple((f.name, _canonical(getattr(value, f.name))) for f in fields),
        )
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, tuple(_canonical(v) for v in value))
    if isinstance(value, dict):
        return ("dict", tuple((repr(k), _canonical(v)) for k, v in value.items()))
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise _Unkeyable(type(value).__qualname__)


class _Unkeyable(Exception):
    """An input whose exact value `_canonical` cannot write out: the result is not kept."""


def _freeze(value) -> None:
    """Makes the numpy arrays of `value` (an array, or a dataclass's fields) read-only."""
    if isinstance(value, np.ndarray):
        value.flags.writeable = False
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for field in dataclasses.fields(value):
            _freeze(getattr(value, field.name))


__all__ = ["ReprCache"]
