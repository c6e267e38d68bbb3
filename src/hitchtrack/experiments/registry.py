"""Controller names, their paper presets, and factories (used by the studies and the CLI)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hitchtrack.controllers import (
    BACKSTEPPING_PRESETS,
    PREDICTIVE_PRESETS,
    Backstepping,
    BacksteppingParams,
    Controller,
    Predictive,
    PredictiveParams,
)
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path

__all__ = ["CONTROLLERS", "CONTROLLER_LABELS", "make_controller", "paper_params"]

#: Display names used in tables and figures.
CONTROLLER_LABELS: dict[str, str] = {
    "backstepping": "Backstepping",
    "predictive": "Predictive",
}


def paper_params(name: str, implement: ImplementPoint) -> Any:
    """The parameters of controller ``name`` for ``implement`` in the paper's simulator.

    * ``"predictive"``: the SIMULATIONS section's gains λ = 0.15, k_ψ = 0.6 with the horizon
      s_h = 3.0 m found by grid search on the training paths for every mount at 1 m/s
      (``PREDICTIVE_PRESETS["simulation"]``, ``docs/choices.md``).
    * ``"backstepping"``: Table "parameters_expe3", k_y = 0.15, k_θ = 0.6 — the same gains, so
      the two controllers differ only by the prediction.

    The implement is accepted so that mount-dependent presets (``"expe2-front"`` /
    ``"expe2-rear"``, the paper's field values) can be chosen by the studies that reproduce the
    experiments.

    Raises
    ------
    ValueError
        For an unknown controller name.
    """
    del implement  # the simulation presets are the same for every mount
    if name == "predictive":
        return PREDICTIVE_PRESETS["simulation"]
    if name == "backstepping":
        return BACKSTEPPING_PRESETS["expe3"]
    raise ValueError(f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}")


def _backstepping(params: Any, implement: ImplementPoint, vehicle: VehicleParams,
                  path: Path | None) -> Controller:
    if not isinstance(params, BacksteppingParams):
        raise TypeError(f"backstepping needs BacksteppingParams, got {type(params).__name__}")
    return Backstepping(params, implement=implement, vehicle=vehicle)


def _predictive(params: Any, implement: ImplementPoint, vehicle: VehicleParams,
                path: Path | None) -> Controller:
    if not isinstance(params, PredictiveParams):
        raise TypeError(f"predictive needs PredictiveParams, got {type(params).__name__}")
    return Predictive(params, implement=implement, vehicle=vehicle)


#: name → factory(params, implement, vehicle, path). Path-aware controllers (pure pursuit,
#: Stanley, MPC) need the path; the Frenet laws ignore it.
Factory = Callable[[Any, ImplementPoint, VehicleParams, "Path | None"], Controller]
CONTROLLERS: dict[str, Factory] = {
    "backstepping": _backstepping,
    "predictive": _predictive,
}


def make_controller(
    name: str,
    implement: ImplementPoint,
    *,
    vehicle: VehicleParams = ALPO,
    params: Any = None,
    path: Path | None = None,
) -> Controller:
    """Build controller ``name`` for ``implement``, with the paper's parameters unless given.

    Parameters
    ----------
    name : str
        A key of :data:`CONTROLLERS`.
    implement : ImplementPoint
        The controlled point.
    vehicle : VehicleParams
        The robot.
    params : optional
        The controller's parameter dataclass; :func:`paper_params` when omitted.
    path : Path, optional
        The reference path, for controllers that read its geometry themselves.

    Returns
    -------
    Controller
        A fresh controller.
    """
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise ValueError(
            f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}"
        ) from None
    chosen = params if params is not None else paper_params(name, implement)
    return factory(chosen, implement, vehicle, path)
