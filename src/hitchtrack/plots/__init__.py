"""Figures (the only hitchtrack package that imports matplotlib)."""

from hitchtrack.plots.compare import FigureHandle, colour_of, plot_comparison, plot_run

__all__ = ["FigureHandle", "colour_of", "plot_comparison", "plot_run"]
