"""Controller names, their parameter presets, and one factory (used by the studies and the CLI)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hitchtrack.controllers import (
    BACKSTEPPING_PRESETS,
    LATERAL_SERVOING_PRESETS,
    PREDICTIVE_PRESETS,
    Controller,
    PurePursuitParams,
    StanleyParams,
)
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_LABELS",
    "PARAMETER_SETS",
    "ControllerSpec",
    "field_params",
    "make_controller",
    "paper_params",
    "parameter_set_params",
]


@dataclass(frozen=True)
class ControllerSpec:
    """How to build one kind of controller.

    Attributes
    ----------
    target : str
        ``"module:Class"`` of the controller (imported on first use, so optional solvers are
        only needed when their controller is built).
    needs_path : bool
        Whether the controller reads the path geometry itself (built with ``path=``).
    label : str
        Display name for tables and figures.
    simulation : callable
        ``implement -> params``: the parameters used in simulation studies.
    field : callable
        ``implement -> params``: the paper's experimental (field) parameters.
    """

    target: str
    needs_path: bool
    label: str
    simulation: Callable[[ImplementPoint], Any]
    field: Callable[[ImplementPoint], Any]

    def controller_class(self) -> type:
        """The controller class (imports its module)."""
        module, _, name = self.target.partition(":")
        return getattr(importlib.import_module(module), name)


def _predictive_field(implement: ImplementPoint) -> Any:
    return PREDICTIVE_PRESETS["expe2-front" if implement.is_front else "expe2-rear"]


def _backstepping_field(implement: ImplementPoint) -> Any:
    # Front: Table "parameters_expe3". Rear: the agricultural scenario uses "the same
    # parameters as listed in Table parameters_expe2 for the Rear-Right case" (k = λ = 0.2,
    # k_θ = 0.8).
    if implement.is_front:
        return BACKSTEPPING_PRESETS["expe3"]
    return BACKSTEPPING_PRESETS["expe2-rear"]


def _mpc_preset(implement: ImplementPoint) -> Any:
    from hitchtrack.controllers.mpc import MPC_PRESETS

    return MPC_PRESETS["expe3"]


#: name → how to build it. Names are what the CLI and the JSON rows use.
CONTROLLERS: dict[str, ControllerSpec] = {
    "lateral-servoing": ControllerSpec(
        "hitchtrack.controllers.lateral_servo:LateralServoing", False, "Lateral servoing",
        simulation=lambda implement: LATERAL_SERVOING_PRESETS["expe3"],
        field=lambda implement: LATERAL_SERVOING_PRESETS["expe3"]),
    "backstepping": ControllerSpec(
        "hitchtrack.controllers.offset_point:Backstepping", False, "Backstepping",
        simulation=lambda implement: BACKSTEPPING_PRESETS["expe3"],
        field=_backstepping_field),
    "mpc": ControllerSpec(
        "hitchtrack.controllers.mpc:MPC", True, "MPC",
        simulation=_mpc_preset, field=_mpc_preset),
    "predictive": ControllerSpec(
        "hitchtrack.controllers.offset_point:Predictive", False, "Predictive",
        simulation=lambda implement: PREDICTIVE_PRESETS["simulation"],
        field=_predictive_field),
    "pure-pursuit": ControllerSpec(
        "hitchtrack.controllers.geometric:PurePursuit", True, "Pure pursuit",
        simulation=lambda implement: PurePursuitParams(),
        field=lambda implement: PurePursuitParams()),
    "stanley": ControllerSpec(
        "hitchtrack.controllers.geometric:Stanley", True, "Stanley",
        simulation=lambda implement: StanleyParams(),
        field=lambda implement: StanleyParams()),
}

#: Display names used in tables and figures.
CONTROLLER_LABELS: dict[str, str] = {name: spec.label for name, spec in CONTROLLERS.items()}

#: Named parameter sets: ``"simulation"`` (the paper's simulation gains with the s_h found by
#: grid search, the default of ``hitchtrack compare``), ``"field"`` (the paper's experimental
#: Tables) and ``"tuned"`` (every method tuned by the same grid search on the training paths,
#: :mod:`hitchtrack.experiments.tuned`).
PARAMETER_SETS = ("simulation", "field", "tuned")


def _spec(name: str) -> ControllerSpec:
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ValueError(
            f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}"
        ) from None


def paper_params(name: str, implement: ImplementPoint) -> Any:
    """Parameters of controller ``name`` for ``implement`` in the paper's simulator.

    * ``"predictive"``: the SIMULATIONS section's gains λ = 0.15, k_ψ = 0.6 with the horizon
      s_h = 3.0 m found by grid search on the training paths for every mount at 1 m/s
      (``PREDICTIVE_PRESETS["simulation"]``, ``docs/choices.md``).
    * ``"backstepping"``: Table "parameters_expe3", k_y = 0.15, k_θ = 0.6 — the same gains, so
      the two controllers differ only by the prediction.
    * the baselines: their paper presets (lateral servoing k_d = 0.7, k_p = 0.13; MPC
      Q = [1, 5, 1], R = [0.15, 1], h = 1 s) or hitchtrack's defaults (pure pursuit, Stanley).

    Raises
    ------
    ValueError
        For an unknown controller name.
    """
    return _spec(name).simulation(implement)


def field_params(name: str, implement: ImplementPoint) -> Any:
    """The paper's experimental parameters of controller ``name`` for ``implement``.

    Predictive: Table "parameters_expe2" (front λ = 0.15, k_θ = 0.4, s_h = 0.5 m; rear
    λ = 0.2, k_θ = 0.8, s_h = 2.0 m). Backstepping: Table "parameters_expe3" in front, the
    Rear-Right gains of Table "parameters_expe2" at the rear (as the agricultural scenario
    says). Lateral servoing and MPC: Table "parameters_expe3".
    """
    return _spec(name).field(implement)


def parameter_set_params(name: str, implement: ImplementPoint, parameter_set: str) -> Any:
    """Parameters of controller ``name`` for ``implement`` from one of :data:`PARAMETER_SETS`.

    ``"simulation"``: :func:`paper_params`; ``"field"``: :func:`field_params`; ``"tuned"``:
    :func:`hitchtrack.experiments.tuned.tuned_params` (named mounts only).

    Raises
    ------
    ValueError
        For an unknown name or parameter set, or a controller and mount without a tuned preset.
    """
    if parameter_set == "simulation":
        return paper_params(name, implement)
    if parameter_set == "field":
        return field_params(name, implement)
    if parameter_set == "tuned":
        from hitchtrack.experiments.tuned import tuned_params

        _spec(name)
        return tuned_params(name, implement)
    raise ValueError(f"parameter_set must be one of {PARAMETER_SETS}, got {parameter_set!r}")


def make_controller(
    name: str,
    implement: ImplementPoint,
    *,
    vehicle: VehicleParams = ALPO,
    params: Any = None,
    path: Path | None = None,
) -> Controller:
    """Build controller ``name`` for ``implement``, with :func:`paper_params` unless given.

    Parameters
    ----------
    name : str
        A key of :data:`CONTROLLERS`.
    implement : ImplementPoint
        The controlled point.
    vehicle : VehicleParams
        The robot.
    params : optional
        The controller's parameter dataclass.
    path : Path, optional
        The reference path; required by controllers that read its geometry themselves.

    Returns
    -------
    Controller
        A fresh controller.

    Raises
    ------
    ValueError
        For an unknown name, or a path-aware controller without ``path``.
    """
    spec = _spec(name)
    chosen = params if params is not None else spec.simulation(implement)
    controller_class = spec.controller_class()
    if spec.needs_path:
        if path is None:
            raise ValueError(f"controller {name!r} reads the path itself: pass path=...")
        return controller_class(chosen, implement=implement, vehicle=vehicle, path=path)
    return controller_class(chosen, implement=implement, vehicle=vehicle)
