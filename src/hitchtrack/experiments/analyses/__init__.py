"""Analyses of one run or one path: error statistics, the tracking bound, feasibility, logs.

The lowest layer of :mod:`hitchtrack.experiments`: its modules import nothing from
:mod:`hitchtrack.experiments.running` or :mod:`hitchtrack.experiments.studies`.
"""
