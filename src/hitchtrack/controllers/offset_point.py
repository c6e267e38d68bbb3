"""Backstepping and predictive controllers of the implement point (paper, APPROACH §B.2–B.3).

Both compute the controller's e_I (eq. RelationEcart) from the rear-axle Frenet errors, choose a
desired heading error (stage S1: eq. Step01 for :class:`Backstepping`, eqs.
PredictiveControlLaw3/optimal_psi for :class:`Predictive`) and steer towards it with the same
stage S2 (eq. ControlLawB). The steering angle is clipped to the vehicle's range.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.controllers.base import YAW_RATE_SOURCES, previewed_curvature
from hitchtrack.controllers.kernel import (
    CURVATURE,
    CURVATURE_AHEAD,
    FIRST_PARAM,
    HAS_YAW_RATE,
    HEADING_ERROR,
    IMPLEMENT_FORWARD,
    IMPLEMENT_LEFT,
    LATERAL_ERROR,
    MAX_STEERING,
    SIDESLIP_FRONT,
    SIDESLIP_REAR,
    SPEED,
    STEERING,
    WHEELBASE,
    YAW_RATE,
    ControllerKernel,
    KernelController,
    Packed,
)
from hitchtrack.laws import horizon_sums
from hitchtrack.laws.commands import backstepping_command, predictive_command
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.types import Command, Observation

__all__ = [
    "BACKSTEPPING_KERNEL",
    "BACKSTEPPING_PRESETS",
    "PREDICTIVE_KERNEL",
    "PREDICTIVE_PRESETS",
    "Backstepping",
    "BacksteppingParams",
    "Predictive",
    "PredictiveParams",
    "backstepping_preset_for",
    "predictive_preset_for",
]


def _check_source(owner: str, source: str) -> None:
    if source not in YAW_RATE_SOURCES:
        raise ValueError(
            f"{owner}.yaw_rate_source must be one of {YAW_RATE_SOURCES}, got {source!r}"
        )


@dataclass(frozen=True)
class BacksteppingParams:
    """Gains of the two-stage backstepping law.

    Parameters
    ----------
    position_gain : float
        k_y of eq. Cond01 [1/m], > 0: e_I settles (95 %) over ≈ 3/k_y metres.
    heading_gain : float
        k_ψ (the paper's k_θ) of eq. Cond02 [1/m], > 0: ψ̃ settles over ≈ 3/k_ψ metres.
    yaw_rate_source : {"steering", "gyro"}
        Where γ comes from, see :data:`hitchtrack.controllers.YAW_RATE_SOURCES`.
    """

    position_gain: float = 0.15
    heading_gain: float = 0.6
    yaw_rate_source: str = "steering"

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "position_gain", self.position_gain, low=0.0, high=10.0,
                      low_inclusive=False, unit="1/m")
        require_range(owner, "heading_gain", self.heading_gain, low=0.0, high=10.0,
                      low_inclusive=False, unit="1/m")
        _check_source(owner, self.yaw_rate_source)


#: The paper's backstepping gains. ``"expe3"``: Table "parameters_expe3" (k_y = 0.15,
#: k_θ = 0.6). ``"expe2-rear"``: k_y = 0.2, k_θ = 0.8, the Rear-Right gains of Table
#: "parameters_expe2", which the agricultural scenario applies to every method.
BACKSTEPPING_PRESETS: dict[str, BacksteppingParams] = {
    "expe3": BacksteppingParams(position_gain=0.15, heading_gain=0.6),
    "expe2-rear": BacksteppingParams(position_gain=0.2, heading_gain=0.8),
}


@dataclass(frozen=True)
class PredictiveParams:
    """Parameters of the closed-form predictive law.

    The defaults are the paper's front experimental preset ``PREDICTIVE_PRESETS["expe2-front"]``
    (for a front-mounted implement); :class:`Predictive` built without parameters picks the
    preset of its mount instead (:func:`predictive_preset_for`).

    Parameters
    ----------
    convergence_rate : float
        λ of the convergence profile h [1/m], > 0 (≈ 3/λ metres to converge).
    heading_gain : float
        k_ψ (k_θ) of stage S2 [1/m], > 0.
    horizon_length : float
        s_h, prediction horizon [m], in (0, 50].
    horizon_points : int
        n_h, samples of the horizon, 1 … 1000. The paper does not give it; 10 by default
        (``docs/choices.md``).
    yaw_rate_source : {"steering", "gyro"}
        Where γ comes from, see :data:`hitchtrack.controllers.YAW_RATE_SOURCES`.
    """

    convergence_rate: float = 0.15
    heading_gain: float = 0.4
    horizon_length: float = 0.5
    horizon_points: int = 10
    yaw_rate_source: str = "steering"

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "convergence_rate", self.convergence_rate, low=0.0, high=10.0,
                      low_inclusive=False, unit="1/m")
        require_range(owner, "heading_gain", self.heading_gain, low=0.0, high=10.0,
                      low_inclusive=False, unit="1/m")
        require_range(owner, "horizon_length", self.horizon_length, low=0.0, high=50.0,
                      low_inclusive=False, unit="m")
        if isinstance(self.horizon_points, bool) or not isinstance(self.horizon_points, int):
            raise TypeError(f"{owner}.horizon_points must be an int, got {self.horizon_points!r}")
        require_range(owner, "horizon_points", self.horizon_points, low=1, high=1000)
        _check_source(owner, self.yaw_rate_source)


#: The paper's predictive parameters. ``"expe2-front"``: Table "parameters_expe2" for FL/FR
#: (λ = 0.15, k_θ = 0.4, s_h = 0.5 m), also Table "parameters_expe3"; ``"expe2-rear"``: RL/RR
#: (λ = 0.2, k_θ = 0.8, s_h = 2.0 m); ``"simulation"``: the SIMULATIONS section's gains
#: (λ = 0.15, k_ψ = 0.6) with s_h = 3.0 m, the horizon hitchtrack's grid search on the training
#: paths picks for all four mounts at 1 m/s in the paper's simulator (``docs/choices.md``).
PREDICTIVE_PRESETS: dict[str, PredictiveParams] = {
    "expe2-front": PredictiveParams(convergence_rate=0.15, heading_gain=0.4, horizon_length=0.5),
    "expe2-rear": PredictiveParams(convergence_rate=0.2, heading_gain=0.8, horizon_length=2.0),
    "simulation": PredictiveParams(convergence_rate=0.15, heading_gain=0.6, horizon_length=3.0),
}


def backstepping_preset_for(implement: ImplementPoint) -> str:
    """Name of the :data:`BACKSTEPPING_PRESETS` entry :class:`Backstepping` uses by default.

    The paper's experimental gains by mount, as :func:`hitchtrack.controllers.parameter_sets.
    field_params` reads them: ``"expe3"`` (k_y = 0.15, k_θ = 0.6) when the implement is ahead
    of the rear axle (I_s ≥ 0), ``"expe2-rear"`` (k_y = 0.2, k_θ = 0.8, the gains the
    agricultural scenario gives every method at the rear) otherwise.

    Examples
    --------
    >>> from hitchtrack.params import mount
    >>> backstepping_preset_for(mount("RL")), backstepping_preset_for(mount("FR"))
    ('expe2-rear', 'expe3')
    """
    if not isinstance(implement, ImplementPoint):
        raise TypeError(f"implement must be an ImplementPoint, got {implement!r}")
    return "expe3" if implement.is_front else "expe2-rear"


def predictive_preset_for(implement: ImplementPoint) -> str:
    """Name of the :data:`PREDICTIVE_PRESETS` entry :class:`Predictive` uses by default.

    The paper's experimental presets by mount: ``"expe2-front"`` when the implement is ahead of
    the rear axle (I_s ≥ 0), ``"expe2-rear"`` otherwise.

    Examples
    --------
    >>> from hitchtrack.params import mount
    >>> predictive_preset_for(mount("RR")), predictive_preset_for(mount("FL"))
    ('expe2-rear', 'expe2-front')
    """
    if not isinstance(implement, ImplementPoint):
        raise TypeError(f"implement must be an ImplementPoint, got {implement!r}")
    return "expe2-front" if implement.is_front else "expe2-rear"


class Backstepping(KernelController):
    """Two-stage backstepping on the implement point (eqs. Step01 and ControlLawB).

    Parameters
    ----------
    params : BacksteppingParams or None
        Gains. ``None`` picks the paper's experimental gains of the mount,
        ``BACKSTEPPING_PRESETS[backstepping_preset_for(implement)]``: ``"expe3"`` for
        I_s ≥ 0, ``"expe2-rear"`` for a rear implement; :attr:`preset` then names it.
    implement : ImplementPoint
        The controlled point I.
    vehicle : VehicleParams
        The robot (wheelbase and steering range are used).

    Attributes
    ----------
    preset : str or None
        The name of the preset chosen when ``params`` was ``None``; ``None`` when the
        parameters were given.

    Examples
    --------
    >>> from hitchtrack.controllers import Backstepping
    >>> from hitchtrack.params import mount
    >>> from hitchtrack.types import Observation
    >>> ctrl = Backstepping(implement=mount("FL"))
    >>> obs = Observation(lateral_error=-0.5, heading_error=0.0, curvature=0.0, speed=1.0,
    ...                   steering=0.0)
    >>> ctrl.step(obs).steering
    0.0
    """

    def __init__(
        self,
        params: BacksteppingParams | None = None,
        *,
        implement: ImplementPoint,
        vehicle: VehicleParams = ALPO,
    ) -> None:
        preset: str | None = None
        if params is None:
            preset = backstepping_preset_for(implement)
            params = BACKSTEPPING_PRESETS[preset]
        super().__init__(BACKSTEPPING_KERNEL, params, implement=implement, vehicle=vehicle)
        self.preset = preset

    def reset(self) -> None:
        """Nothing to forget: the law is memoryless."""

    def step(self, observation: Observation) -> Command:
        """Return the steering command for ``observation`` (raises ``ValueError`` on NaN input)."""
        return self._run(observation)


class Predictive(KernelController):
    """The paper's closed-form predictive law.

    Stage S1 by eqs. PredictiveControlLaw3 and optimal_psi, stage S2 by eq. ControlLawB.

    Parameters
    ----------
    params : PredictiveParams or None
        λ, k_ψ, s_h, n_h. ``None`` picks the paper's experimental preset of the mount,
        ``PREDICTIVE_PRESETS[predictive_preset_for(implement)]``: ``"expe2-front"`` for
        I_s ≥ 0, ``"expe2-rear"`` for a rear implement; :attr:`preset` then names it.
    implement : ImplementPoint
        The controlled point I.
    vehicle : VehicleParams
        The robot (wheelbase and steering range are used).

    Attributes
    ----------
    preset : str or None
        The name of the preset chosen when ``params`` was ``None``; ``None`` when the
        parameters were given.

    Notes
    -----
    ``preview_distance`` equals s_h: every observation must carry ``curvature_ahead`` =
    c(s_R + s_h), or :meth:`step` raises ``ValueError``. The horizon sums are computed once,
    at construction.

    Examples
    --------
    >>> from hitchtrack.params import mount
    >>> ctrl = Predictive(implement=mount("RR"))
    >>> ctrl.preset, ctrl.params.horizon_length, ctrl.preview_distance
    ('expe2-rear', 2.0, 2.0)
    """

    def __init__(
        self,
        params: PredictiveParams | None = None,
        *,
        implement: ImplementPoint,
        vehicle: VehicleParams = ALPO,
    ) -> None:
        preset: str | None = None
        if params is None:
            preset = predictive_preset_for(implement)
            params = PREDICTIVE_PRESETS[preset]
        super().__init__(PREDICTIVE_KERNEL, params, implement=implement, vehicle=vehicle)
        self.preset = preset

    def reset(self) -> None:
        """Nothing to forget: the law is memoryless."""

    def step(self, observation: Observation) -> Command:
        """Return the steering command for ``observation``.

        Raises ``ValueError`` on NaN input or when ``observation.curvature_ahead`` is ``None``.
        """
        observation.validate()
        previewed_curvature(observation, self.preview_distance, "Predictive")
        return self._run(observation, validated=True)


# -- The kernels of the engines (hitchtrack.controllers.kernel) -----------------------------

#: Row entries after :data:`~hitchtrack.controllers.kernel.FIRST_PARAM`.
(_USE_GYRO, _SIGMA1, _SIGMA2, _SIGMA3, _SIGMA_E, _HEADING_GAIN) = range(FIRST_PARAM,
                                                                       FIRST_PARAM + 6)
(_POSITION_GAIN, _BACKSTEPPING_HEADING_GAIN) = range(FIRST_PARAM + 1, FIRST_PARAM + 3)


def predictive_pack(params: PredictiveParams, implement: ImplementPoint,
                    vehicle: VehicleParams, path: object = None) -> Packed:
    """The predictive tick's row: geometry, gyro flag, horizon sums (once), k_ψ."""
    sums = horizon_sums(horizon_length=params.horizon_length,
                        horizon_points=params.horizon_points,
                        convergence_rate=params.convergence_rate)
    return Packed(np.array([implement.forward, implement.left, vehicle.wheelbase,
                            vehicle.max_steering, float(params.yaw_rate_source == "gyro"),
                            sums.sigma1, sums.sigma2, sums.sigma3, sums.sigma_e,
                            params.heading_gain]),
                  preview_distance=params.horizon_length)


def predictive_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                    info: np.ndarray, observation: Any) -> tuple[float, bool, int, bool]:
    """One tick of the predictive law (:func:`hitchtrack.laws.commands.predictive_command`)."""
    command, saturated, status, error, desired, h5 = predictive_command(
        observation[LATERAL_ERROR], observation[HEADING_ERROR], observation[CURVATURE],
        observation[CURVATURE_AHEAD], observation[SPEED], observation[STEERING],
        observation[SIDESLIP_REAR], observation[SIDESLIP_FRONT], observation[YAW_RATE],
        row[_USE_GYRO] != 0.0 and observation[HAS_YAW_RATE] != 0.0, row[IMPLEMENT_FORWARD],
        row[IMPLEMENT_LEFT], row[WHEELBASE], row[MAX_STEERING], row[_SIGMA1], row[_SIGMA2],
        row[_SIGMA3], row[_SIGMA_E], row[_HEADING_GAIN])
    info[0] = error
    info[1] = desired
    return command, saturated, status, h5


def backstepping_pack(params: BacksteppingParams, implement: ImplementPoint,
                      vehicle: VehicleParams, path: object = None) -> Packed:
    """The backstepping tick's row: geometry, gyro flag, k_y, k_ψ."""
    return Packed(np.array([implement.forward, implement.left, vehicle.wheelbase,
                            vehicle.max_steering, float(params.yaw_rate_source == "gyro"),
                            params.position_gain, params.heading_gain]))


def backstepping_tick(row: np.ndarray, table: np.ndarray, state: np.ndarray, geometry: Any,
                      info: np.ndarray, observation: Any) -> tuple[float, bool, int, bool]:
    """One tick of backstepping (:func:`hitchtrack.laws.commands.backstepping_command`)."""
    command, saturated, status, error, desired, h5 = backstepping_command(
        observation[LATERAL_ERROR], observation[HEADING_ERROR], observation[CURVATURE],
        observation[SPEED], observation[STEERING], observation[SIDESLIP_REAR],
        observation[SIDESLIP_FRONT], observation[YAW_RATE],
        row[_USE_GYRO] != 0.0 and observation[HAS_YAW_RATE] != 0.0, row[IMPLEMENT_FORWARD],
        row[IMPLEMENT_LEFT], row[WHEELBASE], row[MAX_STEERING], row[_POSITION_GAIN],
        row[_BACKSTEPPING_HEADING_GAIN])
    info[0] = error
    info[1] = desired
    return command, saturated, status, h5


#: The predictive law on the engines.
PREDICTIVE_KERNEL = ControllerKernel(PredictiveParams, predictive_tick, predictive_pack,
                                     info=("implement_error", "desired_heading_error"))
#: Backstepping on the engines.
BACKSTEPPING_KERNEL = ControllerKernel(BacksteppingParams, backstepping_tick,
                                       backstepping_pack,
                                       info=("implement_error", "desired_heading_error"))
