"""Studies built on the simulator, in three layers (each imports only the ones below it).

* :mod:`hitchtrack.experiments.analyses`: one run or one path (error statistics, effort, the
  tracking bound, feasibility, recorded logs, identification, the horizon fit);
* :mod:`hitchtrack.experiments.running`: many runs (run specs, parallel execution, sweeps, grid
  searches);
* :mod:`hitchtrack.experiments.studies`: the studies and the paper's data.

The controller registry and the parameter sets they run are in :mod:`hitchtrack.controllers`
(:mod:`~hitchtrack.controllers.registry`, :mod:`~hitchtrack.controllers.parameter_sets`).
"""
