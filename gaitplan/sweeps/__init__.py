"""Design sweeps: a grid of robot designs x speeds x eta, one optimisation each (docs/model.md).

``gaitplan sweep DESIGN.toml`` from the command line; from Python::

    from gaitplan.sweeps import load_design, process_pool, run_sweep

    design = load_design("examples/sweep_gear_thigh.toml")
    out = run_sweep(design, "results/gear_thigh", process_pool)
"""

from gaitplan.sweeps.design import (
    Design,
    ParameterPath,
    Row,
    RowResult,
    SweepContext,
    load_design,
)
from gaitplan.sweeps.executors import dask_executor, process_pool
from gaitplan.sweeps.store import SweepStore
from gaitplan.sweeps.summary import DesignSummary, format_summary, summarize
from gaitplan.sweeps.sweep import SweepOutput, run_sweep

__all__ = [
    "Design",
    "DesignSummary",
    "ParameterPath",
    "Row",
    "RowResult",
    "SweepContext",
    "SweepOutput",
    "SweepStore",
    "dask_executor",
    "format_summary",
    "load_design",
    "process_pool",
    "run_sweep",
    "summarize",
]
