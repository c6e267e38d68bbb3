"""Results written down: text tables, JSON files, sweep CSV files and the reproduce report.

Above :mod:`hitchtrack.experiments` (whose functions return the results) and
:mod:`hitchtrack.plots` (figures, imported only where a figure is written); the command line
calls it.
"""
