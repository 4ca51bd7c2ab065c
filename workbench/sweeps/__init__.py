"""Parameter sweeps: declare a space, run a per-case function on workers, get one table.

See `workbench.sweeps.engine` for the outputs, `workbench.sweeps.space` for the spaces and
`workbench.sweeps.cache` for the cache of finished cases.
"""

from workbench.sweeps.cache import CaseCache
from workbench.sweeps.engine import DEFAULT_MAX_TASKS_PER_CHILD, make_executor, run_sweep
from workbench.sweeps.executors import DaskExecutor, ProcessExecutor, SerialExecutor
from workbench.sweeps.results import CaseDiverged, CaseRecord, CaseResult, SweepResult
from workbench.sweeps.space import (
    Case,
    CaseList,
    Choice,
    Grid,
    IntUniform,
    LogUniform,
    ParameterSpace,
    Product,
    RandomSamples,
    Uniform,
)

__all__ = [
    "DEFAULT_MAX_TASKS_PER_CHILD",
    "Case",
    "CaseDiverged",
    "CaseList",
    "CaseRecord",
    "CaseCache",
    "CaseResult",
    "Choice",
    "DaskExecutor",
    "Grid",
    "IntUniform",
    "LogUniform",
    "ParameterSpace",
    "ProcessExecutor",
    "Product",
    "RandomSamples",
    "SerialExecutor",
    "SweepResult",
    "Uniform",
    "make_executor",
    "run_sweep",
]
