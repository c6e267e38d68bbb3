"""Studies built on the simulator, in three layers (each imports only the ones below it).

* :mod:`hitchtrack.experiments.analyses`: one run or one path (error statistics, the tracking
  bound, feasibility, recorded logs, the horizon fit);
* :mod:`hitchtrack.experiments.running`: many runs (run specs, parallel execution, sweeps, grid
  searches);
* :mod:`hitchtrack.experiments.studies`: the studies and the paper's data.

The controller registry and the parameter sets sit below the three layers; this package
re-exports their names, and nothing from the layers above (importing one of its modules does
not load the studies).
"""

from hitchtrack.experiments.parameter_sets import (
    PARAMETER_SETS,
    paper_params,
    parameter_set_params,
)
from hitchtrack.experiments.registry import CONTROLLER_LABELS, CONTROLLERS, make_controller

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_LABELS",
    "PARAMETER_SETS",
    "make_controller",
    "paper_params",
    "parameter_set_params",
]
