"""The study record: what a study is called, what it runs, and which claims it checks."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from workbench.sweeps.space import ParameterSpace


@dataclass(frozen=True)
class StudyCases:
    """The simulations a study runs, as one `run_sweep(fn, space, fixed=fixed)` call.

    A study declares them (`Study.cases`) apart from running them so that `reproduce` can
    run every study's cases on one pool, longest first, and each study then finds its
    cases in the case cache.

    Attributes:
        fn: the module-level case function `fn(params) -> CaseResult`.
        space: the swept parameters (a ParameterSpace or a list of parameter dicts).
        fixed: parameters every case gets unchanged (e.g. the study's overrides).
    """

    fn: Callable
    space: ParameterSpace | Sequence[Mapping]
    fixed: Mapping | None = None


@dataclass(frozen=True)
class Study:
    """A registered study: runs scenarios, writes CSV, PNG and summary.json into a folder.

    Attributes:
        name: the command-line name (`workbench study NAME`) and the folder it writes.
        description: one line for `workbench list` and the report.
        chapter: the dissertation's chapter (1–3): the order in which `reproduce` runs studies.
        scenarios: the registered scenarios it starts from (none for a study of kinematics).
        run: `(out_dir, *, quick, overrides, progress, executor, workers, dask) -> summary`,
            where summary is what it writes as summary.json. Its `run_sweep` calls take no
            cache argument: they use the case cache the command sets for the process
            (`workbench.sweeps.cache.use`), keyed by the case's params and the package's
            files: a case function must read nothing else that changes its result.
        claims: `summary -> list[ClaimResult]`, the dissertation's claims this study checks.
        cases: `(quick, overrides) -> StudyCases`, the simulations `run` gives the sweep
            engine (checked: bad input raises before any work), or None for a study that
            simulates nothing.
        typical_seconds: (full, quick) wall time of the study run alone on a 2-core
            machine, measured: what `reproduce` says to expect before it starts, and,
            divided among its cases, the cost by which it orders the one pool.
    """

    name: str
    description: str
    chapter: int
    scenarios: tuple[str, ...]
    run: Callable[..., dict]
    claims: Callable[[dict], list]
    typical_seconds: tuple[float, float] = (0.0, 0.0)
    cases: Callable[..., StudyCases] | None = None

    def folder(self, out: Path) -> Path:
        """Where the study writes under a reports folder."""
        return Path(out) / self.name


__all__ = ["Study", "StudyCases"]
