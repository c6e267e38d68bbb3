"""The baseline shift controller, as the open tools do it: P + I on the implement's error.

AgOpenGPS's Tool Steer closes a proportional–integral loop on the implement's cross-track
error (from a second antenna on the implement), with a minimum-output dead zone and a
limited hydraulic speed, and lets the robot steer on its own. Here, each control period T::

    e_b = dz(e, b)                                       (dz: continuous dead zone, b ≥ 0)
    I  ← I + e_b T            (not while the last command was clipped: anti-windup)
    q_c = clip(−(k_p e_b + k_i I), q_c,prev ± r T, ±stroke)

with e the implement's measured distance to the path, + left (so a shift to the right,
q_c < 0, answers an implement left of the path). The robot's controller steers its own point
(its centre or the fixed implement point); the two loops do not know of each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.controllers.kernel import Packed
from hitchtrack.controllers.side_shift.kernel import (
    CONTROL_PERIOD,
    FIRST_PARAM,
    HINT,
    STROKE,
    ShiftControllerKernel,
    clipped_command,
    held_command,
    implement_match,
    pack_row,
    status_of,
)
from hitchtrack.models.side_shift import SideShiftParams
from hitchtrack.params import ImplementPoint, VehicleParams

__all__ = ["TOOL_STEER_KERNEL", "ToolSteerParams", "tool_steer_pack", "tool_steer_tick"]


@dataclass(frozen=True)
class ToolSteerParams:
    """Gains of the P + I shift loop.

    Parameters
    ----------
    proportional_gain : float
        k_p, shift per metre of implement error [m/m], in [0, 5].
    integral_gain : float
        k_i [1/s], in [0, 20].
    deadband : float
        b, the error below which the loop does not act [m], in [0, 0.1].
    rate_limit : float or None
        r, largest change of the command per second [m/s], > 0 and ≤ 5; ``None`` for the
        frame's own rate limit.
    control_period : float
        T, the period of the tick [s], in (0, 10].
    """

    proportional_gain: float = 0.5
    integral_gain: float = 1.0
    deadband: float = 0.005
    rate_limit: float | None = None
    control_period: float = 0.1

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "proportional_gain", self.proportional_gain, low=0.0, high=5.0)
        require_range(owner, "integral_gain", self.integral_gain, low=0.0, high=20.0,
                      unit="1/s")
        require_range(owner, "deadband", self.deadband, low=0.0, high=0.1, unit="m")
        if self.rate_limit is not None:
            require_range(owner, "rate_limit", self.rate_limit, low=0.0, high=5.0,
                          low_inclusive=False, unit="m/s")
        require_range(owner, "control_period", self.control_period, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")


(_PROPORTIONAL, _INTEGRAL, _DEADBAND, _RATE_LIMIT) = range(FIRST_PARAM, FIRST_PARAM + 4)
#: State entries after the match hint: the error integral [m·s], the last command [m] and
#: whether it was clipped (1.0) or not.
(_SUM, _LAST, _CLIPPED) = range(HINT + 1, HINT + 4)


def tool_steer_pack(params: ToolSteerParams, implement: ImplementPoint,
                    vehicle: VehicleParams, shift: SideShiftParams, path: object = None
                    ) -> Packed:
    """The row: :data:`~hitchtrack.controllers.side_shift.kernel.ROW_HEAD`, k_p, k_i, b, r."""
    rate = shift.max_rate if params.rate_limit is None else params.rate_limit
    return Packed(pack_row(implement, vehicle, shift, params.control_period,
                           params.proportional_gain, params.integral_gain, params.deadband,
                           rate))


def tool_steer_init_state() -> np.ndarray:
    """No match yet, no integral, the frame centred."""
    state = np.zeros(4)
    state[HINT] = math.nan
    return state


def tool_steer_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                    info: np.ndarray, observation: Any) -> tuple[float, bool, int]:
    """One tick of the P + I loop (module docstring); ``info``: error [m], σ_I [m], I [m·s]."""
    stroke = row[STROKE]
    _, measured, _, _, _ = implement_match(geometry, row, state, observation)
    if not math.isfinite(measured):
        return held_command(state[_LAST], stroke)
    band = row[_DEADBAND]
    error = measured
    if error > band:
        error = error - band
    elif error < -band:
        error = error + band
    else:
        error = 0.0
    period = row[CONTROL_PERIOD]
    if state[_CLIPPED] == 0.0:
        state[_SUM] += error * period
    wanted = -(row[_PROPORTIONAL] * error + row[_INTEGRAL] * state[_SUM])
    if not math.isfinite(wanted):
        return held_command(state[_LAST], stroke)
    step = row[_RATE_LIMIT] * period
    last = state[_LAST]
    command = wanted
    if command > last + step:
        command = last + step
    elif command < last - step:
        command = last - step
    command, clipped = clipped_command(command, stroke)
    saturated = clipped or command != wanted
    state[_LAST] = command
    state[_CLIPPED] = 1.0 if saturated else 0.0
    info[0] = measured
    info[1] = state[HINT]
    info[2] = state[_SUM]
    return command, saturated, status_of(saturated)


#: The baseline on the engines.
TOOL_STEER_KERNEL = ShiftControllerKernel(ToolSteerParams, tool_steer_tick, tool_steer_pack,
                                          tool_steer_init_state,
                                          info=("implement_error", "implement_s", "integral"),
                                          label="Tool steer (P + I)")
