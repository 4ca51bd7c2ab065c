"""Parameter spaces a study sweeps: a grid, a list of explicit cases, or seeded random samples.

Every space is an ordered, finite sequence of `Case`s. A case's `index` is its position in the
declared order and its `id` (default `case_0007`) names its files; both are fixed by the
declaration alone, so the same declaration always yields the same cases, in the same order,
whichever executor later runs them. Parameter values are plain data (numbers, strings, bools,
None, lists/tuples of those, numpy arrays) so they pickle to any worker.

    Grid(k_pf=[0.5, 1.0], f_d=[5.0, 10.0])            # 4 cases, last name varies fastest
    CaseList([{"k_pf": 0.5}, {"k_pf": 2.0}])           # 2 cases, as given
    RandomSamples(100, seed=7, k_pf=LogUniform(0.1, 10), f_d=Uniform(2, 20))
    Grid(k_pf=[0.5, 1.0]) * RandomSamples(10, seed=1, f_d=Uniform(2, 20))   # 20 cases
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from workbench.errors import bad_value

# Columns cases.csv writes around the parameters; a parameter may not take these names.
RESERVED_NAMES = ("index", "id", "status", "error", "wall_time_s", "cached")

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")
_ID_RE = re.compile(r"^[A-Za-z0-9_.-]+$")


@dataclass(frozen=True)
class Case:
    """One point of a space: its declared position, file-safe id and parameters."""

    index: int
    id: str
    params: dict = field(hash=False)


class ParameterSpace:
    """An ordered, finite sequence of parameter dicts; subclasses fill `_param_dicts`."""

    names: tuple[str, ...] = ()

    def _param_dicts(self) -> list[dict]:
        raise NotImplementedError

    def _ids(self) -> list[str] | None:
        """Caller-given ids, or None for the default `case_NNNN`."""
        return None

    def cases(self) -> list[Case]:
        dicts = self._param_dicts()
        ids = self._ids() or default_ids(len(dicts))
        return [Case(i, case_id, d) for i, (case_id, d) in enumerate(zip(ids, dicts))]

    def __len__(self) -> int:
        return len(self._param_dicts())

    def __iter__(self) -> Iterator[Case]:
        return iter(self.cases())

    def __mul__(self, other: ParameterSpace) -> ParameterSpace:
        return Product(self, other)


def default_ids(n: int) -> list[str]:
    """`case_0000` … zero-padded to at least four digits, wide enough for `n` cases."""
    width = max(4, len(str(max(n - 1, 0))))
    return [f"case_{i:0{width}d}" for i in range(n)]


class Grid(ParameterSpace):
    """Cartesian product of named value lists; the last name varies fastest (nested loops).

    Args:
        **values: parameter name → non-empty sequence of values (a 1-D array also works;
            a 2-D array gives one row per value).
    """

    def __init__(self, values: Mapping[str, Sequence] | None = None, /, **more: Sequence):
        if values is not None and not isinstance(values, Mapping):
            raise bad_value("Grid", values, "name → list of values, e.g. Grid(k=[1, 2])")
        merged = dict(values or {})
        for name in more:
            if name in merged:
                raise bad_value(name, more[name], "each grid parameter is named once")
        merged.update(more)
        if not merged:
            raise bad_value("Grid", merged, "at least one named value list")
        self._values: dict[str, list] = {}
        for name, vals in merged.items():
            check_name(name)
            # A str, dict or set has a length but is no ordered list of values (a set's order
            # even changes between interpreters), and a 0-d array has no length at all.
            if (
                isinstance(vals, (str, bytes, Mapping, set, frozenset))
                or not hasattr(vals, "__len__")
                or getattr(vals, "ndim", 1) == 0
            ):
                raise bad_value(name, vals, "a list of values to sweep (wrap one value in [ ])")
            vals = list(vals)
            if not vals:
                raise bad_value(name, vals, "a non-empty list of values")
            for v in vals:
                check_value(name, v)
            self._values[name] = vals
        self.names = tuple(self._values)

    def _param_dicts(self) -> list[dict]:
        combos = itertools.product(*self._values.values())
        return [dict(zip(self.names, c)) for c in combos]

    def __len__(self) -> int:
        return math.prod(len(v) for v in self._values.values())


class CaseList(ParameterSpace):
    """Explicit cases, in the order given; every case names the same parameters.

    Args:
        cases: one dict of parameters per case.
        ids: optional file-safe, unique case ids (letters, digits, `_ . -`).
    """

    def __init__(self, cases: Sequence[Mapping], ids: Sequence[str] | None = None):
        if isinstance(cases, (str, bytes, Mapping)) or not isinstance(cases, Sequence):
            raise bad_value("cases", cases, "a list of dicts, one dict of parameters per case")
        for i, c in enumerate(cases):
            if not isinstance(c, Mapping):
                raise bad_value(f"cases[{i}]", c, "a dict of parameter name → value")
        cases = [dict(c) for c in cases]
        if not cases:
            raise bad_value("cases", cases, "at least one case (a dict of parameters)")
        names = tuple(cases[0])
        if not names:
            raise bad_value("cases[0]", cases[0], "a dict with at least one parameter")
        for name in names:
            check_name(name)
        for i, c in enumerate(cases):
            if tuple(c) != names:
                raise bad_value(
                    f"cases[{i}]", sorted(c), f"the same parameters as cases[0]: {list(names)}"
                )
            for name, v in c.items():
                check_value(name, v)
        if ids is not None:
            ids = [str(x) for x in ids]
            if len(ids) != len(cases):
                raise bad_value("ids", ids, f"one id per case ({len(cases)})")
            for x in ids:
                if not _ID_RE.match(x):
                    raise bad_value("ids", x, "letters, digits and _ . - only (ids name files)")
            if len(set(ids)) != len(ids):
                raise bad_value("ids", ids, "unique ids")
        self._cases, self._given_ids, self.names = cases, ids, names

    def _param_dicts(self) -> list[dict]:
        return [dict(c) for c in self._cases]

    def _ids(self) -> list[str] | None:
        return self._given_ids

    def __len__(self) -> int:
        return len(self._cases)


@dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high)."""

    low: float
    high: float

    def map(self, u: np.ndarray) -> list:
        return [float(x) for x in self.low + (self.high - self.low) * u]


@dataclass(frozen=True)
class LogUniform:
    """Log-uniform on [low, high), 0 < low: equal probability per decade."""

    low: float
    high: float

    def map(self, u: np.ndarray) -> list:
        lo, hi = math.log(self.low), math.log(self.high)
        return [float(x) for x in np.exp(lo + (hi - lo) * u)]


@dataclass(frozen=True)
class IntUniform:
    """Integers low, low+1, …, high (both included), equally likely."""

    low: int
    high: int

    def map(self, u: np.ndarray) -> list:
        n = self.high - self.low + 1
        return [int(self.low + min(int(x * n), n - 1)) for x in u]


@dataclass(frozen=True)
class Choice:
    """One of the given values, equally likely."""

    values: tuple

    def __init__(self, values: Sequence):
        object.__setattr__(self, "values", tuple(values))

    def map(self, u: np.ndarray) -> list:
        n = len(self.values)
        return [self.values[min(int(x * n), n - 1)] for x in u]


_DISTRIBUTIONS = (Uniform, LogUniform, IntUniform, Choice)


class RandomSamples(ParameterSpace):
    """`n` seeded random samples of named ranges; the same seed gives the same cases.

    Draws one n×d block of uniforms from `numpy.random.default_rng(seed)` (rows = cases,
    columns = parameters in declared order) and maps each column through its distribution,
    so the first k samples of a larger n are the same k cases.

    Args:
        n: number of samples, ≥ 1.
        seed: integer seed (required: a sweep must be repeatable).
        **ranges: name → Uniform | LogUniform | IntUniform | Choice.
    """

    def __init__(self, n: int, *, seed: int, **ranges):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise bad_value("n", n, "an integer number of samples ≥ 1")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise bad_value("seed", seed, "a non-negative integer seed")
        if not ranges:
            raise bad_value("ranges", ranges, "at least one named range, e.g. k=Uniform(0, 1)")
        for name, dist in ranges.items():
            check_name(name)
            _check_distribution(name, dist)
        self._n, self._seed, self._ranges = int(n), int(seed), dict(ranges)
        self.names = tuple(ranges)

    def _param_dicts(self) -> list[dict]:
        u = np.random.default_rng(self._seed).random((self._n, len(self._ranges)))
        columns = [dist.map(u[:, j]) for j, dist in enumerate(self._ranges.values())]
        return [dict(zip(self.names, row)) for row in zip(*columns)]

    def __len__(self) -> int:
        return self._n


def _check_distribution(name: str, dist) -> None:
    if not isinstance(dist, _DISTRIBUTIONS):
        raise bad_value(name, dist, "Uniform, LogUniform, IntUniform or Choice")
    if isinstance(dist, Choice):
        if not dist.values:
            raise bad_value(name, dist, "a Choice of at least one value")
        for v in dist.values:
            check_value(name, v)
        return
    lo, hi = dist.low, dist.high
    numbers = all(
        isinstance(b, (int, float, np.integer, np.floating)) and not isinstance(b, (bool, np.bool_))
        for b in (lo, hi)
    )
    if not (numbers and np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise bad_value(name, dist, "finite bounds with low ≤ high")
    if isinstance(dist, LogUniform) and lo <= 0:
        raise bad_value(name, dist, "LogUniform bounds > 0")
    if isinstance(dist, IntUniform) and not (float(lo).is_integer() and float(hi).is_integer()):
        raise bad_value(name, dist, "integer bounds")


class Product(ParameterSpace):
    """Every case of `outer` combined with every case of `inner` (inner varies fastest)."""

    def __init__(self, outer: ParameterSpace, inner: ParameterSpace):
        for s in (outer, inner):
            if not isinstance(s, ParameterSpace):
                raise bad_value("space", s, "a ParameterSpace (Grid, CaseList, RandomSamples)")
        for name in inner.names:
            if name in outer.names:
                raise bad_value(name, "in both spaces", "each parameter is swept by one space")
        self._outer, self._inner = outer, inner
        self.names = outer.names + inner.names

    def _param_dicts(self) -> list[dict]:
        inner = self._inner._param_dicts()
        return [{**a, **b} for a in self._outer._param_dicts() for b in inner]

    def __len__(self) -> int:
        return len(self._outer) * len(self._inner)


def check_name(name) -> None:
    """A parameter name is an identifier-like string that no cases.csv column uses."""
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise bad_value("parameter name", name, "a string of letters, digits, _ and . (not first)")
    if name in RESERVED_NAMES:
        raise bad_value(
            "parameter name", name, f"a name other than the cases.csv columns {RESERVED_NAMES}"
        )


def check_value(name: str, value) -> None:
    """Parameter values must be plain data: they pickle to workers and print in cases.csv."""
    if not is_plain(value):
        raise bad_value(
            name, value, "a plain value: number, string, bool, None, a list/tuple or ndarray"
        )


def is_plain(value) -> bool:
    if value is None or isinstance(value, (bool, int, float, str, np.bool_, np.number)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "biuf"
    if isinstance(value, (list, tuple)):
        return all(is_plain(v) for v in value)
    return False
