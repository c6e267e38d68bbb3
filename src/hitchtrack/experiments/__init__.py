"""Studies built on the simulator: metrics, controller registry, comparisons."""

from hitchtrack.controllers.parameter_sets import (
    PARAMETER_SETS,
    paper_params,
    parameter_set_params,
)
from hitchtrack.controllers.registry import CONTROLLER_LABELS, CONTROLLERS, make_controller
from hitchtrack.experiments.compare import MOUNT_NAMES, Comparison, RunRecord, compare, run_case
from hitchtrack.experiments.metrics import (
    TRANSITION_WINDOW,
    ErrorSummary,
    error_statistics,
    segment_medians,
    summarize,
    transition_labels,
    transition_maxima,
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
