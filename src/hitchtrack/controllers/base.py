"""The controller contract: ``reset()`` and ``step(observation) -> Command``.

Every controller in hitchtrack is a thin stateful wrapper around pure laws
(:mod:`hitchtrack.laws`). It is built from a frozen parameter dataclass, the implement point and
the vehicle, and it exposes ``preview_distance``: how far ahead of the rear-axle centre the
caller must read the path curvature for :attr:`hitchtrack.types.Observation.curvature_ahead`.
:func:`hitchtrack.testing.check_controller` checks the contract on any implementation.
"""

from __future__ import annotations

from typing import Protocol, TypeVar, runtime_checkable

from hitchtrack.laws.commands import clip_steering, heading_rate_for
from hitchtrack.params import ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.paths.projection import pose_of
from hitchtrack.types import Command, Observation

__all__ = ["YAW_RATE_SOURCES", "Controller", "clip_steering", "observed_gamma",
           "previewed_curvature"]

ParamsT = TypeVar("ParamsT")

#: Where a controller takes γ = ψ̃̇/v from: ``"steering"`` evaluates eq. defalphagamma with the
#: measured steering angle and the sideslip estimates; ``"gyro"`` uses the measured yaw rate,
#: γ = (ψ̇ − c v cos ψ̃ / α) / v (the paper's ω̄ / v).
YAW_RATE_SOURCES = ("steering", "gyro")



@runtime_checkable
class Controller(Protocol):
    """Structural type of every hitchtrack controller."""

    #: Distance ahead of O's matched point where ``Observation.curvature_ahead`` is read [m]
    #: (negative: behind).
    preview_distance: float
    #: The implement point the controller steers.
    implement: ImplementPoint
    #: The robot it steers (wheelbase, steering range).
    vehicle: VehicleParams

    def reset(self) -> None:
        """Forget all internal state, so that the next run starts as the first one did."""
        ...

    def step(self, observation: Observation) -> Command:
        """Return the steering command for one tick."""
        ...


def checked_params(params: object, expected: type[ParamsT]) -> ParamsT:
    """``params``, or ``expected()`` when it is ``None``; ``TypeError`` for another type."""
    if params is None:
        return expected()
    if not isinstance(params, expected):
        raise TypeError(f"expected {expected.__name__}, got {type(params).__name__}")
    return params


def previewed_curvature(observation: Observation, preview_distance: float, owner: str) -> float:
    """``observation.curvature_ahead``, required when ``preview_distance`` ≠ 0 [1/m].

    With a zero preview distance the curvature ahead is the current one, and ``None`` is read
    as ``observation.curvature``.

    Parameters
    ----------
    observation : Observation
        The tick's measurement.
    preview_distance : float
        The controller's ``preview_distance`` [m].
    owner : str
        The controller's name, for the message.

    Raises
    ------
    ValueError
        When ``preview_distance`` ≠ 0 and ``observation.curvature_ahead`` is ``None``: falling
        back to the current curvature would make the law predict nothing.
    """
    ahead = observation.curvature_ahead
    if ahead is not None:
        return float(ahead)
    if preview_distance == 0.0:
        return observation.curvature
    raise ValueError(
        f"{owner} has preview_distance = {preview_distance:g} m: Observation.curvature_ahead "
        f"must be the path curvature {preview_distance:g} m "
        f"{'ahead of' if preview_distance > 0.0 else 'behind'} the rear-axle centre's matched "
        "point [1/m], got None"
    )


def observed_gamma(
    observation: Observation, curvature: float, *, wheelbase: float, source: str = "steering"
) -> float:
    """γ = ψ̃̇ / v for ``observation``, evaluated with the path curvature ``curvature`` [1/m].

    Parameters
    ----------
    observation : Observation
        Current measurement (y, ψ̃, δ, β, speed, yaw rate).
    curvature : float
        The curvature to use in γ's path term: the current c(s_R) for the feedback part, or
        c(s_R + s_h) for the predictive law's e''_I at the horizon end [1/m].
    wheelbase : float
        L [m].
    source : {"steering", "gyro"}
        See :data:`YAW_RATE_SOURCES`. ``"gyro"`` needs ``observation.yaw_rate`` and falls back
        to the steering model below 0.1 m/s.

    Returns
    -------
    float
        γ [1/m] (:func:`hitchtrack.laws.commands.heading_rate_for`).
    """
    yaw_rate = observation.yaw_rate
    return heading_rate_for(
        source == "gyro" and yaw_rate is not None, 0.0 if yaw_rate is None else yaw_rate,
        observation.speed, observation.steering, observation.sideslip_rear,
        observation.sideslip_front, wheelbase, curvature, observation.heading_error,
        observation.lateral_error)


def matched_abscissa(observation: Observation) -> float:
    """``observation.arc_length``: the abscissa s of O's matched point [m].

    Raises
    ------
    ValueError
        When the observation has no ``arc_length`` (path-aware controllers need it).
    """
    if observation.arc_length is None:
        raise ValueError(
            "this controller reads the path itself and needs Observation.arc_length, the "
            "abscissa of the rear-axle centre's matched point"
        )
    return float(observation.arc_length)


def rear_axle_pose(path: Path, observation: Observation) -> tuple[float, float, float]:
    """World pose (x [m], y [m], heading [rad]) of O rebuilt from its Frenet observation.

    O sits at ``path.position(s, y)`` with heading ``path.heading_at(s) + ψ̃``, s being
    ``observation.arc_length``.

    Raises
    ------
    ValueError
        When the observation has no ``arc_length`` (path-aware controllers need it).
    """
    return pose_of(path.geometry, matched_abscissa(observation),
                   float(observation.lateral_error), float(observation.heading_error))
