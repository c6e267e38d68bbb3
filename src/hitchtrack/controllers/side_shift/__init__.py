"""Side-shift controllers: each commands the frame's position q_c [m] beside a robot controller.

``tool-steer`` is the open tools' P + I loop on the implement's error
(:mod:`~hitchtrack.controllers.side_shift.tool_steer`); ``coordinated`` lets the robot steer a
nominal implement and the shift absorb the rest
(:mod:`~hitchtrack.controllers.side_shift.coordinated`). The protocol is in
:mod:`~hitchtrack.controllers.side_shift.kernel`, the names in
:mod:`~hitchtrack.controllers.side_shift.registry`.
"""

from hitchtrack.controllers.side_shift.coordinated import (
    COORDINATED_KERNEL,
    CoordinatedShiftParams,
    nominal_implement,
)
from hitchtrack.controllers.side_shift.kernel import (
    SHIFT_OBSERVATION_FIELDS,
    ShiftControllerKernel,
)
from hitchtrack.controllers.side_shift.registry import (
    SHIFT_CONTROLLER_LABELS,
    SHIFT_CONTROLLERS,
    ShiftController,
    shift_kernel,
    steered_implement,
)
from hitchtrack.controllers.side_shift.tool_steer import TOOL_STEER_KERNEL, ToolSteerParams

__all__ = [
    "COORDINATED_KERNEL",
    "SHIFT_CONTROLLERS",
    "SHIFT_CONTROLLER_LABELS",
    "SHIFT_OBSERVATION_FIELDS",
    "TOOL_STEER_KERNEL",
    "CoordinatedShiftParams",
    "ShiftController",
    "ShiftControllerKernel",
    "ToolSteerParams",
    "nominal_implement",
    "shift_kernel",
    "steered_implement",
]
