"""ManGo inverse kinematics for a whole path: 5 s at 1 kHz (5001 points), two robots.

Run from the repository root: `python benchmarks/bench_mango_ik.py`. The path is Appendix 1's
cubic (robot 1, elbow +1, in its base frame) and its mirror image y → −y for robot 2 (the mirror
arm, elbow −1), each with a yaw programme so θ4 is solved too. Timed per path pair: IK with the
stroke-range check (the raising `inverse_kinematics`), then strokes (21)–(22) and moment arms.
The brief's budget is 20 ms for the whole two-robot planner plus IK; the planner is not part of
this file, so the figure here is the IK share of that budget. Prints the figures and writes
them to benchmarks/results/bench_mango_ik.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a plain script from a checkout
    sys.path.insert(0, str(REPO))

from workbench.kinematics import mango  # noqa: E402
from workbench.mango_workspace import appendix1_path  # noqa: E402

BUDGET_MS = 20.0  # the whole planner + IK, two robots, one 5 s path at 1 kHz


def _best_ms(run, repeats: int) -> float:
    """Milliseconds of the fastest of `repeats` runs (the least disturbed by other load)."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return 1e3 * best


def paths(samples: int) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(elbow, p (samples, 3), yaw (samples,)) for the two robots."""
    t = np.linspace(0.0, 5.0, samples)
    xy = appendix1_path(t)
    z = np.full((samples, 1), 0.02)
    yaw = 0.1 * np.sin(t)
    mirror = xy * [1.0, -1.0]
    return [(+1, np.hstack([xy, z]), yaw), (-1, np.hstack([mirror, z]), -yaw)]


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=5001, help="points per robot")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument(
        "--output", type=Path, default=REPO / "benchmarks" / "results" / "bench_mango_ik.json"
    )
    args = parser.parse_args(argv)
    robots = paths(args.samples)

    def ik_only():
        for elbow, p, yaw in robots:
            mango.inverse_kinematics(p, elbow, yaw)

    def ik_unchecked():
        for elbow, p, yaw in robots:
            mango.inverse_kinematics(p, elbow, yaw, limits=None)

    def ik_and_actuators():
        for elbow, p, yaw in robots:
            theta1, theta2, _, _ = mango.inverse_kinematics(p, elbow, yaw)
            theta = np.stack([theta1, theta2], axis=-1)
            mango.cylinder_strokes(theta)
            mango.moment_arms(theta)

    ik_and_actuators()  # warm-up, and proof the path is inside the stroke ranges
    results = {
        "ik_two_robots_ms": _best_ms(ik_only, args.repeats),
        "ik_two_robots_no_limit_check_ms": _best_ms(ik_unchecked, args.repeats),
        "ik_strokes_moment_arms_two_robots_ms": _best_ms(ik_and_actuators, args.repeats),
    }
    results["points_per_s"] = 2 * args.samples / (results["ik_two_robots_ms"] * 1e-3)
    results["budget_ms"] = BUDGET_MS
    results["ik_share_of_budget"] = results["ik_strokes_moment_arms_two_robots_ms"] / BUDGET_MS
    results["setup"] = {
        "samples_per_robot": args.samples,
        "repeats": args.repeats,
        "path": "Appendix 1 cubic, t in [0, 5] s (robot 1, elbow +1) and its mirror y -> -y "
        "(robot 2, elbow -1), yaw = 0.1 sin t",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
    }
    for key, value in results.items():
        if key.endswith("_ms"):
            print(f"{key:40s} {value:9.3f} ms")
    print(f"{'points_per_s':40s} {results['points_per_s']:12,.0f}")
    print(
        f"IK + actuator space uses {results['ik_share_of_budget']:.1%} of the "
        f"{BUDGET_MS:g} ms planner + IK budget"
    )
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.output}")
    return results


if __name__ == "__main__":
    main()
