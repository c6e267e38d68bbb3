"""Many closed-loop runs: run specs, parallel execution with checkpoints, sweeps, grid searches.

Above :mod:`hitchtrack.experiments.analyses`, below :mod:`hitchtrack.experiments.studies`.
"""
