"""Kinematic "linear-tangent" sideslip observer (paper: "sliding observer"; ``docs/observer.md``).

The observer runs a copy (ŷ, ψ̂) of the Frenet errors of the rear-axle centre O through the
extended kinematic model (theory notes §0)::

    ẏ  = v sin(ψ̃ + β_R)
    ψ̃̇ = v cos β_R (tan(δ + β_F) − tan β_R) / L − c v cos(ψ̃ + β_R) / (1 − c y)

Each tick it chooses the sideslip angles (β_R, β_F) that make the model, linearised in β around
β = 0 at the observer state, drive the copy toward the measurement with the continuous-time
gains G = diag(g_y, g_ψ) [1/s]::

    A + B β = G (x̂ − x_m),   x = (y, ψ̃)

then evolves the copy with the raw β (explicit Euler over the tick) and low-pass filters β for
the control laws. The filters are the group's first-order "Butterworth" recursions, ported from
per-sample weights at 10 Hz to time constants so the observer behaves the same at any rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._compiled import compiled
from hitchtrack._validation import require_range
from hitchtrack.laws._numeric import kernel
from hitchtrack.params import ALPO, VehicleParams
from hitchtrack.types import Observation

__all__ = [
    "OBSERVER_PRESETS",
    "STATE_SIZE",
    "FirstOrderFilter",
    "SideslipObserver",
    "SideslipObserverParams",
    "observer_constants",
    "observer_update",
]

#: |det B| · L / v² = |cos ψ̂| (1 + tan² δ) below which B is treated as singular and the
#: previous raw estimates are held (ψ̂ within ≈ 1e-3 rad of ±π/2). Dimensionless.
SINGULAR_FLOOR = 1e-3

#: Smallest |ρ| = |1 − c ŷ| used as a denominator (O near the centre of curvature). Dimensionless.
RHO_FLOOR = 1e-6

#: Margin kept between |δ + β_F| and π/2 in the model's tan(δ + β_F) [rad].
TAN_MARGIN = 1e-3

#: Slack on the warm-up comparisons, so that accumulated tick periods (0.1 + 0.1 + …) do not
#: move a warm-up boundary by one tick [s].
TIME_SLACK = 1e-9


@dataclass(frozen=True)
class SideslipObserverParams:
    """Gains, filters and guards of :class:`SideslipObserver`.

    Parameters
    ----------
    lateral_gain : float
        g_y, convergence rate imposed on ŷ − y_m [1/s], < 0. Default −4 (research group's code).
    heading_gain : float
        g_ψ, convergence rate imposed on ψ̂ − ψ̃_m [1/s], < 0. Default −2 (research group's code).
    rear_filter_time_constant : float
        τ of the first-order filter on β_R [s], > 0. Default 1.0 s, so that the estimate
        settles well within the heading loop's 5–7.5 m (the paper: the observer "is designed to
        converge significantly faster than the control loop"). The group's per-sample weight
        0.96 at 10 Hz is τ = −0.1 s / ln 0.96 = 2.45 s (preset ``"group-10hz"``).
    front_filter_time_constant : float
        τ of the first-order filter on β_F [s], > 0. Default 1.0 s (see above); the group's
        weight 0.98 at 10 Hz is 4.95 s = −0.1 s / ln 0.98.
    min_speed : float
        Below this |v| [m/s] the observer is reinitialised every tick (B is singular at v = 0),
        ≥ 0. Default 0.2 m/s.
    warmup_estimate : float
        After a (re)initialisation the raw estimates are held at 0 for this long [s], ≥ 0.
        Default 0.5 s.
    warmup_state : float
        After a (re)initialisation the observer state is copied from the measurement for this
        long [s], ≥ 0. Default 1.0 s.
    max_angle : float
        Clamp of the raw estimates |β_R|, |β_F| [rad], in (0, π/4]. Default 0.698 rad (40°).
    reset_below_abscissa : float or None
        If given, the observer is also reinitialised while the abscissa s of O
        (``Observation.arc_length``) is below this value [m], ≥ 0; ``None`` (default) disables
        it. The group's code used 5 m.
    reset_above_heading_error : float or None
        If given, the observer is also reinitialised while the measured |ψ̃| exceeds this value
        [rad], in (0, π/2). ``None`` disables it. Default 1.0 rad (hitchtrack's guard, not in
        the group's code): near |ψ̃| = π/2 the lateral row of B vanishes, the estimates
        saturate at ``max_angle`` and the observer never finds the measurement again.
    rate_filter_time_constant : float or None
        If given, the measured rates (ẏ_m, ψ̃̇_m), finite differences of the measurements
        low-pass filtered with this time constant [s] (> 0), are added to the inversion's
        target: A + B β = (ẏ_m, ψ̃̇_m) + G (x̂ − x_m). Then the copy follows a *moving*
        measurement without lag and the estimate is free of the transient bias
        ≈ ψ̃̇ / |g_ψ| of the plain law. Default 0.3 s (hitchtrack's choice: in a steady 10 m
        arc at 1.5 m/s the estimate is then within 2e-5 rad of the plant's slip instead of
        3e-3 rad, ``docs/observer.md``). ``None`` is the group's code, which computes these
        filtered rates (weight 0.9 at 10 Hz, i.e. 0.95 s) but multiplies them by 0.

    Notes
    -----
    The wheelbase L comes from the observer's ``vehicle``.
    """

    lateral_gain: float = -4.0
    heading_gain: float = -2.0
    rear_filter_time_constant: float = 1.0
    front_filter_time_constant: float = 1.0
    min_speed: float = 0.2
    warmup_estimate: float = 0.5
    warmup_state: float = 1.0
    max_angle: float = 0.698
    reset_below_abscissa: float | None = None
    reset_above_heading_error: float | None = 1.0
    rate_filter_time_constant: float | None = 0.3

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "lateral_gain", self.lateral_gain, low=-1000.0, high=0.0,
                      high_inclusive=False, unit="1/s")
        require_range(owner, "heading_gain", self.heading_gain, low=-1000.0, high=0.0,
                      high_inclusive=False, unit="1/s")
        require_range(owner, "rear_filter_time_constant", self.rear_filter_time_constant,
                      low=0.0, high=1e4, low_inclusive=False, unit="s")
        require_range(owner, "front_filter_time_constant", self.front_filter_time_constant,
                      low=0.0, high=1e4, low_inclusive=False, unit="s")
        require_range(owner, "min_speed", self.min_speed, low=0.0, high=30.0, unit="m/s")
        require_range(owner, "warmup_estimate", self.warmup_estimate, low=0.0, high=1e4,
                      unit="s")
        require_range(owner, "warmup_state", self.warmup_state, low=0.0, high=1e4, unit="s")
        require_range(owner, "max_angle", self.max_angle, low=0.0, high=math.pi / 4,
                      low_inclusive=False, unit="rad")
        if self.reset_below_abscissa is not None:
            require_range(owner, "reset_below_abscissa", self.reset_below_abscissa, low=0.0,
                          high=1e6, unit="m")
        if self.reset_above_heading_error is not None:
            require_range(owner, "reset_above_heading_error", self.reset_above_heading_error,
                          low=0.0, high=0.5 * math.pi, low_inclusive=False,
                          high_inclusive=False, unit="rad")
        if self.rate_filter_time_constant is not None:
            require_range(owner, "rate_filter_time_constant", self.rate_filter_time_constant,
                          low=0.0, high=1e4, low_inclusive=False, unit="s")

    @staticmethod
    def weight(time_constant: float, dt: float) -> float:
        """Per-sample weight w = exp(−dt/τ) of a filter of time constant τ at period dt [s]."""
        return math.exp(-dt / time_constant)


#: Named observer settings. ``"default"``: hitchtrack's (1 s filters, measured rates fed
#: forward). ``"group-10hz"``: the research group's code — its filter weights at 10 Hz as time
#: constants (2.45 s on β_R, 4.95 s on β_F) and no rate feed-forward (``docs/observer.md``).
OBSERVER_PRESETS: dict[str, SideslipObserverParams] = {
    "default": SideslipObserverParams(),
    "group-10hz": SideslipObserverParams(rear_filter_time_constant=2.45,
                                         front_filter_time_constant=4.95,
                                         rate_filter_time_constant=None),
}


@kernel
def _guarded_rho(curvature: float, lateral: float) -> float:
    """ρ = 1 − c ŷ, kept at least :data:`RHO_FLOOR` away from 0 (sign kept)."""
    rho = 1.0 - curvature * lateral
    if abs(rho) < RHO_FLOOR:
        return -RHO_FLOOR if rho < 0.0 else RHO_FLOOR
    return rho


@kernel
def first_order_filter_step(output: float, previous: float, has_previous: bool, sample: float,
                            dt: float, time_constant: float) -> float:
    """One sample of :class:`FirstOrderFilter`: the new output (the first sample passes through)."""
    if not has_previous:
        return sample
    w = math.exp(-dt / time_constant)
    return w * output + 0.5 * (1.0 - w) * (sample + previous)


class FirstOrderFilter:
    """The group's first-order "Butterworth": ``y_k = w y_{k−1} + (1 − w)/2 (x_k + x_{k−1})``.

    It is the bilinear (Tustin-like) discretisation of a first-order low pass with unit DC
    gain. The weight is ``w = exp(−dt/τ)`` at each call's period, so the time constant, not the
    per-sample weight, is the parameter.

    Parameters
    ----------
    time_constant : float
        τ [s], > 0.
    """

    def __init__(self, time_constant: float) -> None:
        require_range(type(self).__name__, "time_constant", time_constant, low=0.0,
                      low_inclusive=False, unit="s")
        self.time_constant = float(time_constant)
        self._input: float | None = None
        self._output = 0.0

    def reset(self) -> None:
        """Forget the past: the next sample initialises the filter."""
        self._input = None
        self._output = 0.0

    @property
    def output(self) -> float:
        """Last output (0 before the first sample)."""
        return self._output

    def update(self, sample: float, dt: float) -> float:
        """Feed ``sample`` taken ``dt`` [s] after the previous one; return the filtered value."""
        self._output = first_order_filter_step(
            self._output, 0.0 if self._input is None else self._input, self._input is not None,
            float(sample), dt, self.time_constant)
        self._input = float(sample)
        return self._output


# Layout of the observer's state vector (see observer_update).
_INITIALISED = 0
_LATERAL = 1
_HEADING = 2
_RAW_REAR = 3
_RAW_FRONT = 4
_FILTERED_REAR = 5
_FILTERED_FRONT = 6
_ELAPSED = 7
_SINGULAR = 8
_REAR_HAS_INPUT = 9
_REAR_INPUT = 10
_FRONT_HAS_INPUT = 11
_FRONT_INPUT = 12
_RATE_LATERAL_HAS_INPUT = 13
_RATE_LATERAL_INPUT = 14
_RATE_LATERAL = 15
_RATE_HEADING_HAS_INPUT = 16
_RATE_HEADING_INPUT = 17
_RATE_HEADING = 18
_HAS_PREVIOUS = 19
_PREVIOUS_LATERAL = 20
_PREVIOUS_HEADING = 21
#: Length of the state vector of :func:`observer_update` (floats; flags are 0/1).
STATE_SIZE = 22


def observer_constants(params: SideslipObserverParams, wheelbase: float) -> tuple[float, ...]:
    """The numbers :func:`observer_update` needs, as a flat tuple (``None`` options encoded).

    Order: g_y [1/s], g_ψ [1/s], τ_R [s], τ_F [s], min speed [m/s], estimate warm-up [s],
    state warm-up [s], max angle [rad], reset-below abscissa [m] (−inf for none),
    reset-above heading error [rad] (+inf for none), rate-filter τ [s] (0 for none),
    wheelbase L [m].
    """
    abscissa = params.reset_below_abscissa
    heading = params.reset_above_heading_error
    rate = params.rate_filter_time_constant
    return (float(params.lateral_gain), float(params.heading_gain),
            float(params.rear_filter_time_constant), float(params.front_filter_time_constant),
            float(params.min_speed), float(params.warmup_estimate), float(params.warmup_state),
            float(params.max_angle), -math.inf if abscissa is None else float(abscissa),
            math.inf if heading is None else float(heading), 0.0 if rate is None else float(rate),
            float(wheelbase))


@kernel
def _reinitialise(state: Any, lateral: float, heading: float) -> None:
    for index in range(STATE_SIZE):
        state[index] = 0.0
    state[_INITIALISED] = 1.0
    state[_LATERAL] = lateral
    state[_HEADING] = heading


@kernel
def _update_rates(state: Any, lateral: float, heading: float, dt: float,
                  rate_constant: float) -> None:
    """Filtered finite-difference rates (ẏ_m [m/s], ψ̃̇_m [rad/s]) of the measurement."""
    if rate_constant <= 0.0:
        return
    had_previous = state[_HAS_PREVIOUS] != 0.0
    previous_lateral = state[_PREVIOUS_LATERAL]
    previous_heading = state[_PREVIOUS_HEADING]
    state[_HAS_PREVIOUS] = 1.0
    state[_PREVIOUS_LATERAL] = lateral
    state[_PREVIOUS_HEADING] = heading
    if not had_previous:
        return
    raw_lateral = (lateral - previous_lateral) / dt
    raw_heading = wrap_angle(heading - previous_heading) / dt
    state[_RATE_LATERAL] = first_order_filter_step(
        state[_RATE_LATERAL], state[_RATE_LATERAL_INPUT], state[_RATE_LATERAL_HAS_INPUT] != 0.0,
        raw_lateral, dt, rate_constant)
    state[_RATE_LATERAL_INPUT] = raw_lateral
    state[_RATE_LATERAL_HAS_INPUT] = 1.0
    state[_RATE_HEADING] = first_order_filter_step(
        state[_RATE_HEADING], state[_RATE_HEADING_INPUT], state[_RATE_HEADING_HAS_INPUT] != 0.0,
        raw_heading, dt, rate_constant)
    state[_RATE_HEADING_INPUT] = raw_heading
    state[_RATE_HEADING_HAS_INPUT] = 1.0


@kernel
def _invert(state: Any, constants: Any, lateral: float, heading: float, curvature: float,
            speed: float, steering: float) -> tuple[bool, float, float]:
    """Raw (β_R, β_F) of the linear-tangent inversion; first item False when B is singular."""
    wheelbase = constants[11]
    y_hat = state[_LATERAL]
    psi_hat = state[_HEADING]
    rho = _guarded_rho(curvature, y_hat)
    cos_psi = math.cos(psi_hat)
    sin_psi = math.sin(psi_hat)
    tan_delta = math.tan(steering)
    a_lateral = speed * sin_psi
    a_heading = speed * tan_delta / wheelbase - speed * curvature * cos_psi / rho
    # B = [[b11, 0], [b21, b22]] (δ_R = 0): lower triangular, det B = b11 b22.
    b11 = speed * cos_psi
    b21 = speed * curvature * sin_psi / rho - speed / wheelbase
    b22 = speed * (1.0 + tan_delta * tan_delta) / wheelbase
    if abs(cos_psi) * (1.0 + tan_delta * tan_delta) < SINGULAR_FLOOR:
        return False, 0.0, 0.0
    target_lateral = state[_RATE_LATERAL] + constants[0] * (y_hat - lateral)
    target_heading = state[_RATE_HEADING] + constants[1] * wrap_angle(psi_hat - heading)
    beta_rear = (target_lateral - a_lateral) / b11
    beta_front = (target_heading - a_heading - b21 * beta_rear) / b22
    if not (math.isfinite(beta_rear) and math.isfinite(beta_front)):
        return False, 0.0, 0.0
    return True, beta_rear, beta_front


@kernel
def _evolve(state: Any, wheelbase: float, curvature: float, speed: float, steering: float,
            dt: float) -> None:
    """One explicit Euler step of the extended kinematic model with the raw β."""
    beta_rear = state[_RAW_REAR]
    y_hat = state[_LATERAL]
    psi_hat = state[_HEADING]
    rho = _guarded_rho(curvature, y_hat)
    limit = 0.5 * math.pi - TAN_MARGIN
    front_angle = min(max(steering + state[_RAW_FRONT], -limit), limit)
    heading_rate = (
        math.cos(beta_rear) * (math.tan(front_angle) - math.tan(beta_rear)) / wheelbase
        - curvature * math.cos(psi_hat + beta_rear) / rho
    )
    psi_new = wrap_angle(psi_hat + speed * dt * heading_rate)
    y_new = y_hat + speed * dt * math.sin(psi_new + beta_rear)
    if math.isfinite(psi_new) and math.isfinite(y_new):
        state[_HEADING] = psi_new
        state[_LATERAL] = y_new


@kernel
def observer_update(state: Any, constants: Any, lateral: float, heading: float,
                    curvature: float, speed: float, steering: float, arc_length: float,
                    dt: float) -> tuple[float, float]:
    """Advance the sideslip observer by one tick; return the filtered (β̄_R, β̄_F) [rad].

    The whole algorithm of :class:`SideslipObserver` (``docs/observer.md``) on a state vector
    of :data:`STATE_SIZE` floats (all zero = not initialised), updated in place, with
    ``constants`` from :func:`observer_constants`. ``heading`` must be wrapped to (−π, π];
    ``arc_length`` is s of O [m] (NaN when unknown). The scalar observer and the batch engine
    both run this function.
    """
    # 0. (Re)initialisation.
    if (state[_INITIALISED] == 0.0 or abs(speed) < constants[4]
            or arc_length < constants[8] or abs(heading) > constants[9]):
        _reinitialise(state, lateral, heading)
    else:
        state[_ELAPSED] += dt
    _update_rates(state, lateral, heading, dt, constants[10])
    # 1. Linear-tangent inversion, warm-up, clamp, filters.
    state[_SINGULAR] = 0.0
    if state[_ELAPSED] < constants[5] - TIME_SLACK:
        beta_rear = 0.0
        beta_front = 0.0
    else:
        solved, beta_rear, beta_front = _invert(state, constants, lateral, heading, curvature,
                                                speed, steering)
        if not solved:
            state[_SINGULAR] = 1.0
            beta_rear = state[_RAW_REAR]
            beta_front = state[_RAW_FRONT]
    limit = constants[7]
    raw_rear = min(max(beta_rear, -limit), limit)
    raw_front = min(max(beta_front, -limit), limit)
    state[_RAW_REAR] = raw_rear
    state[_RAW_FRONT] = raw_front
    state[_FILTERED_REAR] = first_order_filter_step(
        state[_FILTERED_REAR], state[_REAR_INPUT], state[_REAR_HAS_INPUT] != 0.0, raw_rear, dt,
        constants[2])
    state[_REAR_INPUT] = raw_rear
    state[_REAR_HAS_INPUT] = 1.0
    state[_FILTERED_FRONT] = first_order_filter_step(
        state[_FILTERED_FRONT], state[_FRONT_INPUT], state[_FRONT_HAS_INPUT] != 0.0, raw_front,
        dt, constants[3])
    state[_FRONT_INPUT] = raw_front
    state[_FRONT_HAS_INPUT] = 1.0
    # 2. Evolve the observer with the raw estimates; copy the measurement during warm-up.
    _evolve(state, constants[11], curvature, speed, steering, dt)
    if state[_ELAPSED] < constants[6] - TIME_SLACK:
        state[_LATERAL] = lateral
        state[_HEADING] = heading
    return state[_FILTERED_REAR], state[_FILTERED_FRONT]



# The scalar observer runs the compiled kernel (about 1.5 µs a tick instead of 10).
_compiled_update = compiled(observer_update)


class SideslipObserver:
    """Estimate β_R and β_F from the measured Frenet errors (kinematic linear-tangent observer).

    It implements the :class:`~hitchtrack.observers.SideslipEstimator` contract; the plant's
    true sideslip passed to :meth:`update` is ignored. The equations, guards and defaults are in
    ``docs/observer.md``; the algorithm is :func:`observer_update`.

    Parameters
    ----------
    params : SideslipObserverParams, optional
        Gains, filter time constants and guards; defaults of the research group's code.
    vehicle : VehicleParams
        The robot; its wheelbase L is used.

    Attributes
    ----------
    raw_rear, raw_front : float
        Last raw (unfiltered, clamped) β_R, β_F [rad].
    filtered_rear, filtered_front : float
        Last filtered β̄_R, β̄_F [rad], the values returned to the controllers.
    lateral_estimate, heading_estimate : float
        Observer state ŷ [m] and ψ̂ [rad] after the last update.
    elapsed : float
        Time since the last (re)initialisation at the last update [s].
    initialised : bool
        False until the first update and after :meth:`reset`.
    singular : bool
        Whether the last update found B singular and held the previous raw estimates.
    measured_rates : tuple of float
        Filtered measured rates (ẏ_m [m/s], ψ̃̇_m [rad/s]) fed forward (0 without).

    Examples
    --------
    >>> from hitchtrack.observers import SideslipObserver
    >>> from hitchtrack.types import Observation
    >>> observer = SideslipObserver()
    >>> obs = Observation(lateral_error=0.0, heading_error=0.0, curvature=0.0, speed=1.0,
    ...                   steering=0.0)
    >>> observer.update(obs, 0.1, (0.0, 0.0))
    (0.0, 0.0)
    """

    name = "observer"

    def __init__(
        self, params: SideslipObserverParams | None = None, *, vehicle: VehicleParams = ALPO
    ) -> None:
        if params is not None and not isinstance(params, SideslipObserverParams):
            raise TypeError(f"params must be a SideslipObserverParams, got {params!r}")
        if not isinstance(vehicle, VehicleParams):
            raise TypeError(f"vehicle must be a VehicleParams, got {vehicle!r}")
        self.params = params if params is not None else SideslipObserverParams()
        self.vehicle = vehicle
        self.constants = observer_constants(self.params, vehicle.wheelbase)
        self._constants = np.array(self.constants, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next update reinitialises the observer from its measurement."""
        self._state = np.zeros(STATE_SIZE)

    initialised = property(lambda self: self._state[_INITIALISED] != 0.0,
                           doc="Whether the observer has been (re)initialised.")
    lateral_estimate = property(lambda self: float(self._state[_LATERAL]),
                                lambda self, value: self._set(_LATERAL, value), doc="ŷ [m].")
    heading_estimate = property(lambda self: float(self._state[_HEADING]),
                                lambda self, value: self._set(_HEADING, value), doc="ψ̂ [rad].")
    raw_rear = property(lambda self: float(self._state[_RAW_REAR]), doc="Raw β_R [rad].")
    raw_front = property(lambda self: float(self._state[_RAW_FRONT]), doc="Raw β_F [rad].")
    filtered_rear = property(lambda self: float(self._state[_FILTERED_REAR]), doc="β̄_R [rad].")
    filtered_front = property(lambda self: float(self._state[_FILTERED_FRONT]), doc="β̄_F [rad].")
    elapsed = property(lambda self: float(self._state[_ELAPSED]),
                       doc="Time since the last (re)initialisation [s].")
    singular = property(lambda self: self._state[_SINGULAR] != 0.0,
                        doc="Whether the last update found B singular.")
    measured_rates = property(lambda self: (float(self._state[_RATE_LATERAL]),
                                            float(self._state[_RATE_HEADING])),
                              doc="Filtered measured rates (ẏ_m [m/s], ψ̃̇_m [rad/s]).")

    def _set(self, index: int, value: float) -> None:
        self._state[index] = float(value)

    def update(
        self, observation: Observation, dt: float, true_sideslip: tuple[float, float]
    ) -> tuple[float, float]:
        """Advance the observer by one tick and return the filtered (β̄_R, β̄_F) [rad].

        Parameters
        ----------
        observation : Observation
            Measured y [m], ψ̃ [rad], c [1/m], v [m/s], δ [rad] and, if the abscissa reset is
            enabled, s (``arc_length``) [m]. Its sideslip fields are ignored.
        dt : float
            Tick period [s], > 0 (the time since the previous update).
        true_sideslip : tuple of float
            The plant's (β_R, β_F) in simulations; ignored.

        Returns
        -------
        tuple of float
            (β̄_R, β̄_F) [rad], always finite.

        Raises
        ------
        ValueError
            If the observation holds a non-finite value or ``dt`` is not a finite number > 0.
        """
        observation.validate()
        require_range(type(self).__name__, "dt", dt, low=0.0, low_inclusive=False, unit="s")
        arc_length = observation.arc_length
        return self.update_measured(
            float(observation.lateral_error), float(observation.heading_error),
            float(observation.curvature), float(observation.speed), float(observation.steering),
            math.nan if arc_length is None else float(arc_length), float(dt))

    def update_measured(self, lateral_error: float, heading_error: float, curvature: float,
                        speed: float, steering: float, arc_length: float, dt: float
                        ) -> tuple[float, float]:
        """:meth:`update` from plain floats, unchecked (the tracker's hot path).

        Parameters
        ----------
        lateral_error, heading_error : float
            Measured y [m] and ψ̃ [rad], finite.
        curvature : float
            c(s) [1/m], finite.
        speed, steering : float
            v [m/s] and δ [rad], finite.
        arc_length : float
            s of O [m], NaN when unknown.
        dt : float
            Tick period [s], finite and > 0.

        Returns
        -------
        tuple of float
            (β̄_R, β̄_F) [rad].
        """
        return _compiled_update(self._state, self._constants, lateral_error,
                                wrap_angle(heading_error), curvature, speed, steering,
                                arc_length, dt)
