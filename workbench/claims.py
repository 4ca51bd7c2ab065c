"""The dissertation's claims C1–C9 (digest, "at a glance") and how a study reports one."""

from __future__ import annotations

from dataclasses import dataclass, field

#: id → (the dissertation's statement, where it is made).
CLAIMS: dict[str, tuple[str, str]] = {
    "C1": (
        "position control on the sphere, h = 2 mm: steady, nearly constant contact force",
        "1.2.5",
    ),
    "C2": (
        "7 knots, h = 5 mm, f_d = 20 N: force error ≈ 3×f_d under position control, "
        "≤ 5 % under position–force control",
        "1.2.9, 1.3",
    ),
    "C3": ("force error vs knot count follows m = sin²(φ/4n)/sin²(φ/4)", "(7), (15)"),
    "C4": (
        "critically damped force loop (k_vf = 2√k_pf) gives the fastest non-oscillating "
        "force response",
        "(13)",
    ),
    "C5": (
        "two ManGo robots move the 0.6 kg box corner to corner with set orientation; grasp "
        "forces ~1.6 N peak along Ox, mirrored",
        "2.3",
    ),
    "C6": (
        "ManGo covers the 500 × 500 mm square within 95°/130° joint travel and 150 mm "
        "cylinder stroke",
        "2.1",
    ),
    "C7": (
        "the tunnel planner keeps every link clear of the walls, for any tunnel within the limits",
        "3.2.3",
    ),
    "C8": (
        "joint positions/velocities continuous; accelerations jump at segment/arc transitions",
        "3.3",
    ),
    "C9": (
        "torque bounds: < 60 kgf·m (17 × 1 m × 1.5 kg), ≤ 45 kgf·cm (7 × 0.1 m × 0.15 kg)",
        "3.3",
    ),
}


@dataclass
class ClaimResult:
    """What a study measured for one claim."""

    claim: str
    ours: str
    """Our measured result, with numbers."""
    holds: bool | None
    """True / False, or None when the comparison is not a yes-or-no."""
    links: list[str] = field(default_factory=list)
    """Report-relative paths of the plots and summaries behind it."""
    note: str = ""
    """Why it differs from the dissertation, if it does."""
