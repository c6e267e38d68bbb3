"""Sideslip sources for the controllers: none (β = 0), oracle (plant truth) and observers."""

from __future__ import annotations

from hitchtrack.observers.base import NoSideslip, OracleSideslip, SideslipEstimator
from hitchtrack.observers.linear_tangent import (
    OBSERVER_PRESETS,
    FirstOrderFilter,
    SideslipObserver,
    SideslipObserverParams,
)
from hitchtrack.params import ALPO, VehicleParams

__all__ = [
    "OBSERVER_PRESETS",
    "SIDESLIP_SOURCES",
    "FirstOrderFilter",
    "NoSideslip",
    "OracleSideslip",
    "SideslipEstimator",
    "SideslipObserver",
    "SideslipObserverParams",
    "make_sideslip",
]

#: Names :func:`make_sideslip` accepts: ``"none"`` (β = 0, :class:`NoSideslip`),
#: ``"observer"`` (:class:`SideslipObserver` with default parameters) and ``"oracle"`` (the
#: plant's true angles, :class:`OracleSideslip`; simulations only).
SIDESLIP_SOURCES = ("none", "observer", "oracle")


def make_sideslip(name: str, *, vehicle: VehicleParams = ALPO) -> SideslipEstimator:
    """Return a fresh sideslip source called ``name``, one of :data:`SIDESLIP_SOURCES`.

    Parameters
    ----------
    name : str
        ``"none"``, ``"observer"`` or ``"oracle"``.
    vehicle : VehicleParams
        The robot (the observer uses its wheelbase).

    Returns
    -------
    SideslipEstimator
        A new, reset estimator whose ``name`` attribute equals ``name``.

    Raises
    ------
    ValueError
        For any other name.
    """
    if name == "none":
        return NoSideslip()
    if name == "observer":
        return SideslipObserver(vehicle=vehicle)
    if name == "oracle":
        return OracleSideslip()
    raise ValueError(f"unknown sideslip source {name!r}; choose one of {SIDESLIP_SOURCES}")
