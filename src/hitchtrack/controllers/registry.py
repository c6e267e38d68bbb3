"""Controller names, how to build each, and one factory (used by the studies and the CLI).

The parameters of each controller (the paper's simulation and field sets, the tuned presets)
live in :mod:`hitchtrack.controllers.parameter_sets`; :func:`make_controller` uses its
:func:`~hitchtrack.controllers.parameter_sets.paper_params` unless given parameters, and
:func:`paper_params` stays importable from here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from hitchtrack.controllers import Controller
from hitchtrack.controllers.kernel import ControllerKernel, KernelController
from hitchtrack.controllers.parameter_sets import paper_params
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.robots import Robot

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_LABELS",
    "ControllerSpec",
    "batch_controllers",
    "kernel_of",
    "make_controller",
    "make_controller_for",
    "paper_params",
    "register",
    "unregister",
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
    kernel : str or ControllerKernel, optional
        ``"module:NAME"`` of its :class:`~hitchtrack.controllers.kernel.ControllerKernel`
        (or the kernel itself): the controller then also runs on the batch engine.
    """

    target: str
    needs_path: bool
    label: str
    kernel: str | ControllerKernel | None = None

    def controller_class(self) -> Any:
        """The controller class (imports its module)."""
        module, _, name = self.target.partition(":")
        return getattr(importlib.import_module(module), name)

    def controller_kernel(self) -> ControllerKernel | None:
        """The compiled-engine kernel (:class:`ControllerKernel`), or None (scalar engine only)."""
        if self.kernel is None or isinstance(self.kernel, ControllerKernel):
            return self.kernel
        module, _, name = self.kernel.partition(":")
        return getattr(importlib.import_module(module), name)


#: name → how to build it. Names are what the CLI and the JSON rows use.
CONTROLLERS: dict[str, ControllerSpec] = {
    "lateral-servoing": ControllerSpec(
        "hitchtrack.controllers.lateral_servo:LateralServoing", False, "Lateral servoing",
        "hitchtrack.controllers.lateral_servo:LATERAL_SERVOING_KERNEL"),
    "backstepping": ControllerSpec(
        "hitchtrack.controllers.offset_point:Backstepping", False, "Backstepping",
        "hitchtrack.controllers.offset_point:BACKSTEPPING_KERNEL"),
    "mpc": ControllerSpec("hitchtrack.controllers.mpc:MPC", True, "MPC"),
    "predictive": ControllerSpec(
        "hitchtrack.controllers.offset_point:Predictive", False, "Predictive",
        "hitchtrack.controllers.offset_point:PREDICTIVE_KERNEL"),
    "pure-pursuit": ControllerSpec(
        "hitchtrack.controllers.geometric:PurePursuit", True, "Pure pursuit"),
    "stanley": ControllerSpec("hitchtrack.controllers.geometric:Stanley", True, "Stanley",
                              "hitchtrack.controllers.geometric:STANLEY_KERNEL"),
    "preview": ControllerSpec("hitchtrack.controllers.preview:Preview", True, "Preview",
                              "hitchtrack.controllers.preview:PREVIEW_KERNEL"),
    # The same controller estimating the steering lag and dead time online.
    "preview-adaptive": ControllerSpec("hitchtrack.controllers.preview:Preview", True,
                                       "Preview (adaptive)",
                                       "hitchtrack.controllers.preview:PREVIEW_KERNEL"),
}

#: Display names used in tables and figures.
CONTROLLER_LABELS: dict[str, str] = {name: spec.label for name, spec in CONTROLLERS.items()}


def register(name: str, kernel: ControllerKernel, *, label: str | None = None) -> None:
    """Register a kernel controller under ``name`` (like Gymnasium's ``register``).

    It then runs everywhere a registry name is accepted: :func:`make_controller` builds a
    :class:`~hitchtrack.controllers.kernel.KernelController` of it (scalar engine, tracker),
    the batch engine compiles its loop around ``kernel.tick``.

    Raises
    ------
    ValueError
        When ``name`` is taken.
    """
    if name in CONTROLLERS:
        raise ValueError(f"controller {name!r} is already registered")
    if not isinstance(kernel, ControllerKernel):
        raise TypeError(f"kernel must be a ControllerKernel, got {kernel!r}")
    CONTROLLERS[name] = ControllerSpec("hitchtrack.controllers.kernel:KernelController",
                                       kernel.needs_path, label or name, kernel)
    CONTROLLER_LABELS[name] = label or name


def make_controller_for(name: str, implement: ImplementPoint, model: Robot, *,
                        params: Any = None, path: Path | None = None) -> Controller:
    """Controller ``name`` built for what it believes the robot is (``model``).

    The model's geometry (:attr:`Robot.vehicle`) and, for the controllers that model it, its
    steering lag (:func:`~hitchtrack.controllers.parameter_sets.with_model_lag`) go into the
    controller; ``params`` default to :func:`paper_params`. What ``hitchtrack drive --model``
    steers with.
    """
    from hitchtrack.controllers.parameter_sets import with_model_lag

    chosen = paper_params(name, implement) if params is None else params
    return make_controller(name, implement, vehicle=model.vehicle,
                           params=with_model_lag(chosen, model.actuator), path=path)


def unregister(name: str) -> None:
    """Remove a controller that :func:`register` added (the built-in ones stay).

    Raises
    ------
    ValueError
        When ``name`` is not a controller :func:`register` added.
    """
    spec = CONTROLLERS.get(name)
    if spec is None or spec.target != "hitchtrack.controllers.kernel:KernelController":
        raise ValueError(f"{name!r} is not a controller added by register()")
    del CONTROLLERS[name]
    del CONTROLLER_LABELS[name]


def batch_controllers() -> tuple[str, ...]:
    """Names of the registered controllers that run on the batch engine (have a kernel)."""
    return tuple(name for name, spec in CONTROLLERS.items() if spec.kernel is not None)


def kernel_of(params: object) -> ControllerKernel | None:
    """The registered kernel whose parameters type ``params`` is an instance of, or None."""
    for spec in CONTROLLERS.values():
        kernel = spec.controller_kernel()
        if kernel is not None and type(params) is kernel.params:
            return kernel
    return None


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
    if controller_class is KernelController:
        kernel = spec.controller_kernel()
        assert kernel is not None  # register() gave it
        return KernelController(kernel, chosen, implement=implement, vehicle=vehicle,
                                path=path)
    if spec.needs_path:
        if path is None:
            raise ValueError(f"controller {name!r} reads the path itself: pass path=...")
        return controller_class(chosen, implement=implement, vehicle=vehicle, path=path)
    return controller_class(chosen, implement=implement, vehicle=vehicle)
