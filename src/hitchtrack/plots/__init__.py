"""Figures (the only hitchtrack package that imports matplotlib)."""

from hitchtrack.plots.bound import plot_bound
from hitchtrack.plots.compare import FigureHandle, colour_of, plot_comparison, plot_run
from hitchtrack.plots.evaluate import plot_evaluation
from hitchtrack.plots.faults import plot_fault_study
from hitchtrack.plots.identify import plot_identification
from hitchtrack.plots.limit import plot_limit_study
from hitchtrack.plots.paths import plot_path_set
from hitchtrack.plots.robustness import plot_robustness_study
from hitchtrack.plots.side_shift import plot_side_shift_study
from hitchtrack.plots.tradeoff import plot_tradeoff_study
from hitchtrack.plots.tuning import plot_tuning

__all__ = [
    "FigureHandle",
    "colour_of",
    "plot_bound",
    "plot_comparison",
    "plot_evaluation",
    "plot_fault_study",
    "plot_identification",
    "plot_limit_study",
    "plot_path_set",
    "plot_robustness_study",
    "plot_run",
    "plot_side_shift_study",
    "plot_tradeoff_study",
    "plot_tuning",
]
