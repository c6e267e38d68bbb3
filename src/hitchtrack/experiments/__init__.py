"""Studies built on the simulator, in three layers (each imports only the ones below it).

* :mod:`hitchtrack.experiments.analyses`: one run or one path (error statistics, the tracking
  bound, feasibility, recorded logs, the horizon fit);
* :mod:`hitchtrack.experiments.running`: many runs (run specs, parallel execution, sweeps, grid
  searches);
* :mod:`hitchtrack.experiments.studies`: the studies and the paper's data.

The controller registry and the parameter sets sit at the top of this package, below the three
layers. This package re-exports the names most scripts need.
"""

from hitchtrack.experiments.analyses.metrics import (
    TRANSITION_WINDOW,
    ErrorSummary,
    error_statistics,
    segment_medians,
    summarize,
    transition_labels,
    transition_maxima,
)
from hitchtrack.experiments.parameter_sets import (
    PARAMETER_SETS,
    paper_params,
    parameter_set_params,
)
from hitchtrack.experiments.registry import CONTROLLER_LABELS, CONTROLLERS, make_controller
from hitchtrack.experiments.studies.compare import (
    MOUNT_NAMES,
    Comparison,
    RunRecord,
    compare,
    run_case,
)

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_LABELS",
    "MOUNT_NAMES",
    "PARAMETER_SETS",
    "TRANSITION_WINDOW",
    "Comparison",
    "ErrorSummary",
    "RunRecord",
    "compare",
    "error_statistics",
    "make_controller",
    "paper_params",
    "parameter_set_params",
    "run_case",
    "segment_medians",
    "summarize",
    "transition_labels",
    "transition_maxima",
]
