"""The timing harness the Diagram benchmarks share: best-of wall time of a fresh Simulator,
the full/bare figures, one measurement per fresh process (so peak memory is its own), and
where the results go."""

from __future__ import annotations

import multiprocessing
import resource
import time
from collections.abc import Callable
from pathlib import Path

RESULTS = Path(__file__).with_name("results")


def best_wall(make: Callable, duration: float, repeats: int) -> float:
    """Least wall time [s] of `AdvanceTo(duration)` over `repeats` fresh builds.

    `make()` returns a Diagram, or (Diagram, Context) to start from that context; the build
    and Initialize are outside the timed span."""
    from pydrake.systems.analysis import Simulator

    walls = []
    for _ in range(repeats):
        made = make()
        diagram, context = made if isinstance(made, tuple) else (made, None)
        simulator = Simulator(diagram, context) if context is not None else Simulator(diagram)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo(duration)
        walls.append(time.perf_counter() - start)
    return min(walls)


def speed_figures(duration: float, full_wall: float, bare_wall: float) -> dict:
    """Real-time factors of the full and bare Diagrams, their ratio and this process's peak
    resident memory."""
    return {
        "simulated_s": duration,
        "full_wall_s": full_wall,
        "bare_wall_s": bare_wall,
        "full_real_time_factor": duration / full_wall,
        "bare_real_time_factor": duration / bare_wall,
        "full_over_bare": full_wall / bare_wall,
        "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def in_fresh_process(fn: Callable, *args):
    """fn(*args) in a new spawned interpreter (a module-level fn), for a clean peak RSS, on
    the allocator sweep workers get (`workbench.sweeps.allocator`)."""
    from workbench.sweeps.allocator import for_workers

    with for_workers(), multiprocessing.get_context("spawn").Pool(1) as pool:
        return pool.apply(fn, args)


def write_results(filename: str, data: dict) -> Path:
    """Writes `data` to benchmarks/results/`filename` with the studies' JSON writer (numpy
    values as plain numbers) and says where."""
    from workbench.outputs import write_json
    from workbench.sweeps.allocator import worker_environment

    data = {**data, "worker_allocator": worker_environment() or "the system's"}
    RESULTS.mkdir(exist_ok=True)
    out = RESULTS / filename
    write_json(out, data)
    print(f"wrote {out}")
    return out
