"""Shift-controller names, their kernels, and a runner for Python callers (tests, tools).

Names are what the CLI and the JSON rows use; each is combinable with any robot controller of
:mod:`hitchtrack.controllers.registry`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hitchtrack.controllers.base import checked_params
from hitchtrack.controllers.side_shift.coordinated import (
    COORDINATED_KERNEL,
    CoordinatedShiftParams,
    nominal_implement,
)
from hitchtrack.controllers.side_shift.kernel import (
    SHIFT_OBSERVATION_FIELDS,
    ShiftControllerKernel,
)
from hitchtrack.controllers.side_shift.tool_steer import TOOL_STEER_KERNEL
from hitchtrack.models.side_shift import SideShiftParams
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams, _preset
from hitchtrack.paths import Path
from hitchtrack.types import COMMAND_STATUSES

__all__ = ["SHIFT_CONTROLLERS", "SHIFT_CONTROLLER_LABELS", "ShiftController", "shift_kernel",
           "shift_kernel_of", "shift_name_of", "steered_implement"]

#: name → kernel.
SHIFT_CONTROLLERS: dict[str, ShiftControllerKernel] = {
    "tool-steer": TOOL_STEER_KERNEL,
    "coordinated": COORDINATED_KERNEL,
}

#: Display names used in tables and figures.
SHIFT_CONTROLLER_LABELS: dict[str, str] = {name: kernel.label
                                           for name, kernel in SHIFT_CONTROLLERS.items()}


def shift_kernel(name: str) -> ShiftControllerKernel:
    """The kernel of the shift controller ``name`` (``ValueError`` listing the choices)."""
    return _preset(SHIFT_CONTROLLERS, name, "shift controller")


def shift_kernel_of(params: object) -> ShiftControllerKernel:
    """The kernel whose parameters type ``params`` is (``TypeError`` for another object)."""
    for kernel in SHIFT_CONTROLLERS.values():
        if type(params) is kernel.params:
            return kernel
    raise TypeError(f"no shift controller takes {type(params).__name__}; known: "
                    f"{[kernel.params.__name__ for kernel in SHIFT_CONTROLLERS.values()]}")


def shift_name_of(params: object) -> str:
    """The registry name of the shift controller whose parameters ``params`` are."""
    kernel = shift_kernel_of(params)
    return next(name for name, item in SHIFT_CONTROLLERS.items() if item is kernel)


def steered_implement(name: str | None, implement: ImplementPoint, params: Any = None
                      ) -> ImplementPoint:
    """The point the robot's controller is built for beside the shift controller ``name``.

    The implement's centred point, or for ``"coordinated"`` its nominal point
    (:func:`~hitchtrack.controllers.side_shift.coordinated.nominal_implement`).
    """
    if name == "coordinated":
        return nominal_implement(implement, checked_params(params, CoordinatedShiftParams))
    return implement


class ShiftController:
    """A shift controller's compiled tick with its row, memory and path, for Python callers.

    Parameters
    ----------
    name : str
        A key of :data:`SHIFT_CONTROLLERS`.
    implement : ImplementPoint
        The implement's fixed point (I_s, I_y0), the frame centred.
    shift : SideShiftParams
        The frame.
    path : Path
        The implement's reference path.
    params : dataclass, optional
        The controller's parameters (its defaults when omitted).
    vehicle : VehicleParams
        The robot.
    """

    def __init__(self, name: str, *, implement: ImplementPoint, shift: SideShiftParams,
                 path: Path, params: Any = None, vehicle: VehicleParams = ALPO) -> None:
        self.kernel = shift_kernel(name)
        self.params: Any = checked_params(params, self.kernel.params)
        self.packed = self.kernel.pack(self.params, implement, vehicle, shift, path)
        self.geometry = tuple(path.geometry)
        self.state = self.kernel.init_state()
        self.info = np.zeros(max(1, len(self.kernel.info)))
        self._tick = self.kernel.compiled_tick

    def reset(self) -> None:
        """Start afresh (the tick's memory back to ``init_state()``)."""
        self.state[:] = self.kernel.init_state()

    def step(self, observation: tuple[float, ...]) -> tuple[float, bool, str, dict[str, float]]:
        """One tick: (shift command [m], saturated, status, info) for the observation tuple.

        ``observation`` holds :data:`~hitchtrack.controllers.side_shift.kernel.
        SHIFT_OBSERVATION_FIELDS`, in order.
        """
        if len(observation) != len(SHIFT_OBSERVATION_FIELDS):
            raise ValueError(f"the observation needs {len(SHIFT_OBSERVATION_FIELDS)} entries "
                             f"{SHIFT_OBSERVATION_FIELDS}, got {len(observation)}")
        values = tuple(float(value) for value in observation)
        command, saturated, status = self._tick(self.packed.row, self.packed.table, self.state,
                                                self.geometry, self.info, values)
        info = dict(zip(self.kernel.info, self.info.tolist()))
        return float(command), bool(saturated), COMMAND_STATUSES[status], info
