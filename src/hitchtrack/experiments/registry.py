"""Controller names, how to build each, and one factory (used by the studies and the CLI).

The parameters of each controller (the paper's simulation and field sets, the tuned presets)
live in :mod:`hitchtrack.experiments.parameter_sets`; :func:`make_controller` uses its
:func:`~hitchtrack.experiments.parameter_sets.paper_params` unless given parameters, and
:func:`paper_params` stays importable from here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from hitchtrack.controllers import Controller
from hitchtrack.experiments.parameter_sets import paper_params
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_LABELS",
    "ControllerSpec",
    "make_controller",
    "paper_params",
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
    """

    target: str
    needs_path: bool
    label: str

    def controller_class(self) -> type:
        """The controller class (imports its module)."""
        module, _, name = self.target.partition(":")
        return getattr(importlib.import_module(module), name)


#: name → how to build it. Names are what the CLI and the JSON rows use.
CONTROLLERS: dict[str, ControllerSpec] = {
    "lateral-servoing": ControllerSpec(
        "hitchtrack.controllers.lateral_servo:LateralServoing", False, "Lateral servoing"),
    "backstepping": ControllerSpec(
        "hitchtrack.controllers.offset_point:Backstepping", False, "Backstepping"),
    "mpc": ControllerSpec("hitchtrack.controllers.mpc:MPC", True, "MPC"),
    "predictive": ControllerSpec(
        "hitchtrack.controllers.offset_point:Predictive", False, "Predictive"),
    "pure-pursuit": ControllerSpec(
        "hitchtrack.controllers.geometric:PurePursuit", True, "Pure pursuit"),
    "stanley": ControllerSpec("hitchtrack.controllers.geometric:Stanley", True, "Stanley"),
    "preview": ControllerSpec("hitchtrack.controllers.preview:Preview", True, "Preview"),
}

#: Display names used in tables and figures.
CONTROLLER_LABELS: dict[str, str] = {name: spec.label for name, spec in CONTROLLERS.items()}


def _spec(name: str) -> ControllerSpec:
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ValueError(
            f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}"
        ) from None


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
    chosen = params if params is not None else paper_params(name, implement)
    controller_class = spec.controller_class()
    if spec.needs_path:
        if path is None:
            raise ValueError(f"controller {name!r} reads the path itself: pass path=...")
        return controller_class(chosen, implement=implement, vehicle=vehicle, path=path)
    return controller_class(chosen, implement=implement, vehicle=vehicle)
