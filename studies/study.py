"""The study record: what a study is called, what it runs, and which claims it checks."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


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
        typical_seconds: (full, quick) wall time of a `reproduce` run on a 2-core machine,
            measured: what `reproduce` says to expect before it starts.
    """

    name: str
    description: str
    chapter: int
    scenarios: tuple[str, ...]
    run: Callable[..., dict]
    claims: Callable[[dict], list]
    typical_seconds: tuple[float, float] = (0.0, 0.0)

    def folder(self, out: Path) -> Path:
        """Where the study writes under a reports folder."""
        return Path(out) / self.name


__all__ = ["Study"]
