"""Sideslip sources for the controllers: none (β = 0), oracle (plant truth) and observers."""

from hitchtrack.observers.base import NoSideslip, OracleSideslip, SideslipEstimator

__all__ = ["NoSideslip", "OracleSideslip", "SideslipEstimator"]
