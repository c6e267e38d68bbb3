"""The studies and the paper's data: comparisons, the paper's sections, faults, the limit, tuning.

The top layer of :mod:`hitchtrack.experiments`. Its functions return results; the tables, JSON
files, figures and reports are written by :mod:`hitchtrack.reports`.
"""
