"""The dissertation's claims C1–C9 and how a study reports one: as data, a verdict computed
from checks.

A study's `claims(summary)` returns `ClaimResult`s. Each carries its criterion in words and a
list of `Check`s (case, quantity, measured value, comparison, threshold, unit); the verdict is
never set by hand, it follows from the checks: ✓ when every check passes, ✗ when none does,
~ when some do. Claims that mix results are split into sub-claims ("C5 motion", "C5 forces"),
so one verdict never covers a passing and a failing statement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: Cells of the report's opening table stay under this many characters.
CELL_LIMIT = 120


@dataclass(frozen=True)
class Claim:
    """One (sub-)claim of the dissertation: what it says, in short, and where."""

    statement: str
    where: str


#: (sub-)claim id → the dissertation's statement; the report's rows, in this order.
CLAIMS: dict[str, Claim] = {
    "C1": Claim("position control on the sphere, h = 2 mm: steady, nearly constant force", "1.2.5"),
    "C2": Claim(
        "7 knots, h = 5 mm, f_d = 20 N: error ≈ 3×f_d (position), ≤ 5 % (position–force)",
        "1.2.9, 1.3",
    ),
    "C3": Claim("force error vs knot count follows m = sin²(φ/4n)/sin²(φ/4)", "(7), (15)"),
    "C4": Claim("k_vf = 2√k_pf gives the fastest non-oscillating force response", "(13)"),
    "C5 motion": Claim("two ManGo robots carry the 0.6 kg box corner to corner, set yaw", "2.3"),
    "C5 forces": Claim("grasp forces ~1.6 N peak along Ox, mirror images", "2.3, Fig. 2.14"),
    "C6 travel": Claim("the 500 × 500 mm square within 95°/130° joint travel", "2.1"),
    "C6 strokes": Claim("the square within 150 mm cylinder strokes", "2.1, (21)"),
    "C7": Claim("every link clear of the walls, any tunnel within the limits", "3.2.3"),
    "C8": Claim("q, q̇ continuous; q̈ jumps at segment/arc transitions", "3.3"),
    "C9 lab": Claim("lab arm (7 × 0.1 m × 0.15 kg): torques ≤ 45 kgf·cm", "3.3"),
    "C9 UM": Claim("UM arm (17 × 1 m × 1.5 kg): torques < 60 kgf·m", "3.3"),
}

#: comparison → (how it reads, the test).
_COMPARISONS = {
    "<=": ("≤", lambda x, t: x <= t),
    "<": ("<", lambda x, t: x < t),
    ">=": ("≥", lambda x, t: x >= t),
    ">": (">", lambda x, t: x > t),
    "==": ("=", lambda x, t: x == t),
    "in": ("in", lambda x, t: t[0] <= x <= t[1]),
}


@dataclass(frozen=True)
class Check:
    """One measured quantity against the threshold the claim's criterion sets.

    Attributes:
        case: the run or sweep case it was measured on.
        quantity: what was measured, e.g. "max |f − f_d| / f_d".
        measured: the number (NaN fails every comparison).
        comparison: one of <=, <, >=, >, ==, or "in" with `threshold` a (low, high) pair.
        threshold: the criterion's bound.
        unit: the unit of `measured` and `threshold` ("" for a ratio or a count).
    """

    case: str
    quantity: str
    measured: float
    comparison: str
    threshold: float | tuple[float, float]
    unit: str = ""

    def __post_init__(self):
        if self.comparison not in _COMPARISONS:
            raise ValueError(f"comparison {self.comparison!r}: one of {list(_COMPARISONS)}")
        if (self.comparison == "in") != isinstance(self.threshold, tuple):
            raise ValueError("comparison 'in' takes a (low, high) threshold, the others a number")

    @property
    def passed(self) -> bool:
        measured = float(self.measured)
        if math.isnan(measured):
            return False
        return bool(_COMPARISONS[self.comparison][1](measured, self.threshold))

    @property
    def criterion(self) -> str:
        """The comparison as it reads, e.g. "≤ 0.05" or "in [2.25, 3.75]"."""
        symbol = _COMPARISONS[self.comparison][0]
        if self.comparison == "in":
            low, high = self.threshold
            return f"in [{_number(low)}, {_number(high)}]"
        return f"{symbol} {_number(self.threshold)}"

    def as_row(self) -> dict:
        return {
            "case": self.case,
            "quantity": self.quantity,
            "measured": float(self.measured),
            "comparison": self.comparison,
            "threshold": list(self.threshold)
            if isinstance(self.threshold, tuple)
            else self.threshold,
            "unit": self.unit,
            "passed": self.passed,
        }


@dataclass
class ClaimResult:
    """What a study measured for one (sub-)claim of `CLAIMS`.

    Attributes:
        claim: a key of `CLAIMS`, e.g. "C2" or "C5 forces".
        ours: the headline in one line (under `CELL_LIMIT` characters) for the opening table.
        criterion: how the checks decide the claim, in words.
        checks: the measured quantities against their thresholds; the verdict follows.
        detail: the longer account, per case, for the claim's paragraph.
        links: report-relative paths of the plots and files behind it (the first PNG is shown).
        note: why it differs from the dissertation, or how a reading was chosen.
    """

    claim: str
    ours: str
    criterion: str
    checks: list[Check]
    detail: str = ""
    links: list[str] = field(default_factory=list)
    note: str = ""

    def __post_init__(self):
        if self.claim not in CLAIMS:
            raise ValueError(f"claim {self.claim!r}: one of {list(CLAIMS)}")
        if not self.checks:
            raise ValueError(f"claim {self.claim}: a result needs at least one check")

    @property
    def verdict(self) -> str:
        return verdict(self.checks)


def verdict(checks: list[Check]) -> str:
    """✓ when every check passes, ✗ when none does, ~ when some do."""
    passed = sum(c.passed for c in checks)
    if passed == len(checks):
        return "✓"
    return "✗" if passed == 0 else "~"


def _number(x: float) -> str:
    return f"{x:.4g}"


__all__ = ["CELL_LIMIT", "CLAIMS", "Check", "Claim", "ClaimResult", "verdict"]
