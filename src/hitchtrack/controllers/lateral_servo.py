"""Lateral offset servoing: the rear-axle law of Lenain servoing O to a desired offset y_d."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.controllers.base import previewed_curvature
from hitchtrack.controllers.kernel import (
    CURVATURE,
    CURVATURE_AHEAD,
    FIRST_PARAM,
    HEADING_ERROR,
    IMPLEMENT_FORWARD,
    IMPLEMENT_LEFT,
    LATERAL_ERROR,
    MAX_STEERING,
    SIDESLIP_FRONT,
    SIDESLIP_REAR,
    WHEELBASE,
    ControllerKernel,
    KernelController,
    Packed,
)
from hitchtrack.laws.commands import REFERENCE_HEADING_CODES, lateral_servoing_command
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.types import Command, Observation

__all__ = [
    "LATERAL_SERVOING_KERNEL",
    "LATERAL_SERVOING_PRESETS",
    "REFERENCE_HEADINGS",
    "LateralServoing",
    "LateralServoingParams",
]

#: How ψ̃* (the heading error at which y_d's geometry is evaluated) is chosen:
#: ``"steady"`` ψ̃* = −β_R (the steady state of ẏ = 0 with sliding; 0 without an observer),
#: ``"zero"`` ψ̃* = 0 (pure geometry), ``"measured"`` ψ̃* = the measured ψ̃ (makes the law an
#: implicit regulation of e_I).
REFERENCE_HEADINGS = ("steady", "zero", "measured")
#: Where the curvature of y_d's geometry is read: ``"rear"`` at O's matched point,
#: ``"implement"`` I_s ahead of it (behind it for a rear implement).
CURVATURE_POINTS = ("rear", "implement")


@dataclass(frozen=True)
class LateralServoingParams:
    """Gains and geometric choices of lateral offset servoing.

    Parameters
    ----------
    derivative_gain : float
        k_d (Lenain's K_d) on α tan(ψ̃ + β_R) [1/m], > 0.
    proportional_gain : float
        k_p (K_p) on y − y_d [1/m²], > 0. Critical damping is K_d²/4 (0.1225 for 0.7).
    reference_heading : {"steady", "zero", "measured"}
        ψ̃* of y_d, see :data:`REFERENCE_HEADINGS`.
    curvature_point : {"rear", "implement"}
        Where y_d's curvature is read, see :data:`CURVATURE_POINTS`.
    """

    derivative_gain: float = 0.7
    proportional_gain: float = 0.13
    reference_heading: str = "steady"
    curvature_point: str = "rear"

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "derivative_gain", self.derivative_gain, low=0.0, high=10.0,
                      low_inclusive=False, unit="1/m")
        require_range(owner, "proportional_gain", self.proportional_gain, low=0.0, high=10.0,
                      low_inclusive=False, unit="1/m^2")
        if self.reference_heading not in REFERENCE_HEADINGS:
            raise ValueError(f"{owner}.reference_heading must be one of {REFERENCE_HEADINGS}, "
                             f"got {self.reference_heading!r}")
        if self.curvature_point not in CURVATURE_POINTS:
            raise ValueError(f"{owner}.curvature_point must be one of {CURVATURE_POINTS}, "
                             f"got {self.curvature_point!r}")


#: ``"expe3"``: Table "parameters_expe3" (k_d = 0.7, k_p = 0.13).
LATERAL_SERVOING_PRESETS: dict[str, LateralServoingParams] = {
    "expe3": LateralServoingParams(derivative_gain=0.7, proportional_gain=0.13),
}


class LateralServoing(KernelController):
    """Keep the implement on the path by servoing O to the lateral offset y_d (paper §B.1).

    Parameters
    ----------
    params : LateralServoingParams
        Gains and the ψ̃*, curvature-point choices.
    implement : ImplementPoint
        The implement point whose path-following y_d arranges.
    vehicle : VehicleParams
        The robot (wheelbase, steering range).

    Notes
    -----
    ``preview_distance`` is I_s when ``curvature_point == "implement"``, else 0; when it is not
    0 every observation must carry ``curvature_ahead`` (``ValueError`` otherwise).
    """

    def __init__(
        self,
        params: LateralServoingParams | None = None,
        *,
        implement: ImplementPoint,
        vehicle: VehicleParams = ALPO,
    ) -> None:
        super().__init__(LATERAL_SERVOING_KERNEL, params, implement=implement, vehicle=vehicle)

    def reset(self) -> None:
        """Nothing to forget: the law is memoryless."""

    def desired_offset(self, observation: Observation) -> float:
        """y_d [m] for ``observation``."""
        return float(self.step(observation).info["desired_lateral_error"])

    def step(self, observation: Observation) -> Command:
        """Return the steering command for ``observation`` (raises ``ValueError`` on NaN input)."""
        observation.validate()
        if self.params.curvature_point == "implement":
            previewed_curvature(observation, self.preview_distance, "LateralServoing")
        return self._run(observation, validated=True)


# -- The kernel of the engines (hitchtrack.controllers.kernel) ------------------------------

(_DERIVATIVE_GAIN, _PROPORTIONAL_GAIN, _REFERENCE_CODE,
 _IMPLEMENT_CURVATURE) = range(FIRST_PARAM, FIRST_PARAM + 4)


def lateral_servoing_pack(params: LateralServoingParams, implement: ImplementPoint,
                          vehicle: VehicleParams, path: object = None) -> Packed:
    """The lateral-servoing tick's row: geometry, k_d, k_p, ψ̃* code, curvature point."""
    at_implement = params.curvature_point == "implement"
    return Packed(np.array([implement.forward, implement.left, vehicle.wheelbase,
                            vehicle.max_steering, params.derivative_gain,
                            params.proportional_gain,
                            float(REFERENCE_HEADING_CODES[params.reference_heading]),
                            float(at_implement)]),
                  preview_distance=implement.forward if at_implement else 0.0)


def lateral_servoing_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray,
                          geometry: Any, info: np.ndarray, observation: Any
                          ) -> tuple[float, bool, int, bool]:
    """One tick of lateral servoing (:func:`hitchtrack.laws.commands.lateral_servoing_command`)."""
    curvature = (observation[CURVATURE_AHEAD] if row[_IMPLEMENT_CURVATURE] != 0.0
                 else observation[CURVATURE])
    command, saturated, status, target = lateral_servoing_command(
        observation[LATERAL_ERROR], observation[HEADING_ERROR], observation[CURVATURE],
        curvature, observation[SIDESLIP_REAR], observation[SIDESLIP_FRONT],
        row[IMPLEMENT_FORWARD], row[IMPLEMENT_LEFT], row[WHEELBASE], row[MAX_STEERING],
        int(row[_REFERENCE_CODE]), row[_DERIVATIVE_GAIN], row[_PROPORTIONAL_GAIN])
    info[0] = target
    return command, saturated, status, True


#: Lateral servoing on the engines.
LATERAL_SERVOING_KERNEL = ControllerKernel(LateralServoingParams, lateral_servoing_tick,
                                           lateral_servoing_pack,
                                           info=("desired_lateral_error",))
