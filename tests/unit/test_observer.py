"""The linear-tangent sideslip observer, its filters, the registry and the contract checker."""

from __future__ import annotations

import math

import pytest

from conftest import EXACT
from hitchtrack.observers import (
    OBSERVER_PRESETS,
    SIDESLIP_SOURCES,
    FirstOrderFilter,
    NoSideslip,
    OracleSideslip,
    SideslipEstimator,
    SideslipObserver,
    SideslipObserverParams,
    make_sideslip,
)
from hitchtrack.params import ALPO, VehicleParams
from hitchtrack.testing import check_sideslip_estimator
from hitchtrack.types import Observation

#: The research group's filters (tests that reproduce their algorithm's numbers use them).
GROUP = OBSERVER_PRESETS["group-10hz"]

#: |β̄ − β| for a stationary circle after 60 s [rad]: the observer's linearisation bias
#: (measured 6e-5 at β = (0.04, −0.03), 3.3e-4 at (0.1, 0.08)).
STATIONARY_TOL = 5e-4
#: Equilibria reached at 10 Hz and 100 Hz agree to [rad] (measured 2e-9).
EQUILIBRIUM_RATE_TOL = 1e-7
#: |β̄(10 Hz) − β̄(100 Hz)| on the stationary-circle transient [rad] (measured 7.2e-4, just after
#: the warm-up, where one 10 Hz sample weighs 0.1 s).
TRANSIENT_RATE_TOL = 1.5e-3
#: |w(0.1 s) − w_group| of the ported filter weights (0.96, 0.98) [1].
WEIGHT_TOL = 5e-4


def circle_observation(beta_rear: float, beta_front: float, *, curvature: float = 0.1,
                       speed: float = 1.0, wheelbase: float = ALPO.wheelbase) -> Observation:
    """Measurement of a robot in steady turning on a circle with constant sideslip.

    O on the path (y = 0), crabbing (ψ̃ = −β_R) so that its velocity is tangent, and the
    steering that keeps ψ̃ constant in the extended kinematic model.
    """
    steering = math.atan(math.tan(beta_rear) + curvature * wheelbase / math.cos(beta_rear))
    return Observation(lateral_error=0.0, heading_error=-beta_rear, curvature=curvature,
                       speed=speed, steering=steering - beta_front)


def run(observer, observations, dt):
    return [observer.update(observation, dt, (0.0, 0.0)) for observation in observations]


# --- parameters and filters ----------------------------------------------------------------

def test_default_parameters_are_the_groups():
    params = SideslipObserverParams()
    assert (params.lateral_gain, params.heading_gain) == (-4.0, -2.0)
    assert params.min_speed == 0.2
    assert (params.warmup_estimate, params.warmup_state) == (0.5, 1.0)
    assert params.max_angle == pytest.approx(math.radians(40.0), abs=1e-3)
    assert params.reset_below_abscissa is None


@pytest.mark.parametrize("time_constant, group_weight", [(2.45, 0.96), (4.95, 0.98)])
def test_filter_time_constants_reproduce_the_per_sample_weights_at_10_hz(time_constant,
                                                                         group_weight):
    assert SideslipObserverParams.weight(time_constant, 0.1) == pytest.approx(
        group_weight, abs=WEIGHT_TOL)
    # and the group's preset holds those time constants
    params = OBSERVER_PRESETS["group-10hz"]
    assert time_constant in (params.rear_filter_time_constant,
                             params.front_filter_time_constant)


def test_default_filters_settle_faster_than_the_heading_loop():
    # The heading loop settles over 3/k_ψ = 5–7.5 m, i.e. 5–7.5 s at 1 m/s; the estimate's
    # filters (95 % in 3τ) must be done well within that.
    params = SideslipObserverParams()
    assert 3.0 * max(params.rear_filter_time_constant, params.front_filter_time_constant) <= 3.0
    assert OBSERVER_PRESETS["default"] == params


@pytest.mark.parametrize(
    "field, value",
    [("lateral_gain", 4.0), ("lateral_gain", 0.0), ("heading_gain", 2.0),
     ("rear_filter_time_constant", 0.0), ("front_filter_time_constant", -1.0),
     ("min_speed", -0.1), ("warmup_estimate", -0.5), ("warmup_state", math.nan),
     ("max_angle", 0.0), ("max_angle", 1.0), ("reset_below_abscissa", -1.0),
     ("reset_above_heading_error", 0.0), ("reset_above_heading_error", 2.0)],
)
def test_invalid_parameters_raise(field, value):
    with pytest.raises(ValueError, match=field):
        SideslipObserverParams(**{field: value})


def test_observer_rejects_wrong_argument_types():
    with pytest.raises(TypeError):
        SideslipObserver({"lateral_gain": -4.0})
    with pytest.raises(TypeError):
        SideslipObserver(vehicle=2.0)


def test_filter_starts_at_its_first_sample_and_has_unit_gain():
    first_order = FirstOrderFilter(2.45)
    assert first_order.update(0.3, 0.1) == 0.3
    for _ in range(2000):
        value = first_order.update(0.3, 0.1)
    assert value == pytest.approx(0.3, abs=EXACT)
    first_order.reset()
    assert first_order.update(-1.0, 0.1) == -1.0


@pytest.mark.parametrize("dt", [0.1, 0.01, 0.001])
def test_filter_step_response_depends_on_the_time_constant_not_the_rate(dt):
    tau = 2.45
    first_order = FirstOrderFilter(tau)
    first_order.update(0.0, dt)
    for _ in range(round(tau / dt)):
        value = first_order.update(1.0, dt)
    # Bilinear discretisation: 1 − e^{−1} up to the half-sample delay of the step.
    assert value == pytest.approx(1.0 - math.exp(-1.0), abs=0.6 * dt / tau)


# --- estimates -------------------------------------------------------------------------------

@pytest.mark.parametrize("dt", [0.1, 0.01])
@pytest.mark.parametrize("beta", [(0.04, -0.03), (0.1, 0.08), (-0.2, 0.15)])
def test_stationary_circle_converges_to_the_imposed_sideslip(beta, dt):
    observer = SideslipObserver()
    observation = circle_observation(*beta)
    rear, front = run(observer, [observation] * round(60.0 / dt), dt)[-1]
    assert rear == pytest.approx(beta[0], abs=STATIONARY_TOL)
    assert front == pytest.approx(beta[1], abs=STATIONARY_TOL)
    assert (observer.raw_rear, observer.raw_front) == pytest.approx((rear, front), abs=1e-6)


def test_10_hz_and_100_hz_ticks_agree_on_a_stationary_circle():
    observation = circle_observation(0.04, -0.03)
    slow = run(SideslipObserver(GROUP), [observation] * 600, 0.1)
    # Tick k at 10 Hz and tick 10 k at 100 Hz are both 0.1 k s after the first tick.
    fast = run(SideslipObserver(GROUP), [observation] * 6000, 0.01)[::10]
    gaps = [max(abs(a[0] - b[0]), abs(a[1] - b[1])) for a, b in zip(slow, fast)]
    assert max(gaps) < TRANSIENT_RATE_TOL
    assert gaps[-1] < EQUILIBRIUM_RATE_TOL


def test_zero_slip_straight_line_gives_exactly_zero():
    observer = SideslipObserver()
    for lateral in (0.0, 0.3, -1.2):
        observation = Observation(lateral_error=lateral, heading_error=0.0, curvature=0.0,
                                  speed=1.5, steering=0.0)
        observer.reset()
        assert set(run(observer, [observation] * 200, 0.1)) == {(0.0, 0.0)}


def test_true_sideslip_is_ignored():
    observation = circle_observation(0.04, -0.03)
    a, b = SideslipObserver(), SideslipObserver()
    for _ in range(50):
        assert a.update(observation, 0.1, (0.0, 0.0)) == b.update(observation, 0.1, (0.3, -0.2))


def test_reset_makes_runs_identical():
    observer = SideslipObserver()
    observations = [circle_observation(0.01 * k, -0.005 * k) for k in range(1, 40)]
    first = run(observer, observations, 0.1)
    observer.reset()
    assert run(observer, observations, 0.1) == first


# --- warm-up and reinitialisation ------------------------------------------------------------

def ramp(count: int, speed: float = 1.0) -> list[Observation]:
    """A measurement that moves: y grows, ψ̃ oscillates (so the observer state differs)."""
    return [Observation(lateral_error=0.02 * k, heading_error=0.05 * math.sin(0.3 * k),
                        curvature=0.05, speed=speed, steering=0.1) for k in range(count)]


@pytest.mark.parametrize("dt", [0.1, 0.01])
def test_warmup_periods_are_respected_at_any_rate(dt):
    params = SideslipObserverParams()
    observer = SideslipObserver(params)
    estimate_ticks = round(params.warmup_estimate / dt)
    state_ticks = round(params.warmup_state / dt)
    for tick, observation in enumerate(ramp(3 * state_ticks)):
        observer.update(observation, dt, (0.0, 0.0))
        assert observer.elapsed == pytest.approx(tick * dt, abs=1e-9)
        raw_zero = (observer.raw_rear, observer.raw_front) == (0.0, 0.0)
        assert raw_zero == (tick < estimate_ticks), tick
        copied = (observer.lateral_estimate == observation.lateral_error
                  and observer.heading_estimate == observation.heading_error)
        assert copied == (tick < state_ticks), tick


def test_below_min_speed_the_observer_reinitialises():
    observer = SideslipObserver()
    moving = circle_observation(0.04, -0.03)
    run(observer, [moving] * 300, 0.1)
    assert observer.filtered_rear == pytest.approx(0.04, abs=1e-2)
    for speed in (0.19, 0.0, -0.1):
        crawling = Observation(lateral_error=0.4, heading_error=0.1, curvature=0.1, speed=speed,
                               steering=0.2)
        assert observer.update(crawling, 0.1, (0.0, 0.0)) == (0.0, 0.0)
        assert observer.elapsed == 0.0
        assert (observer.lateral_estimate, observer.heading_estimate) == (0.4, 0.1)
    # Moving again: the warm-up counts from the last slow tick (elapsed 0), so the raw
    # estimates restart at the fifth moving tick (elapsed 0.5 s).
    outputs = run(observer, [moving] * 100, 0.1)
    assert outputs[:4] == [(0.0, 0.0)] * 4
    assert outputs[4] != (0.0, 0.0)
    assert observer.raw_rear == pytest.approx(0.04, abs=1e-2)


def test_at_min_speed_the_observer_runs():
    observer = SideslipObserver()
    run(observer, [circle_observation(0.04, -0.03, speed=0.2)] * 20, 0.1)
    assert observer.elapsed == pytest.approx(1.9)
    assert observer.raw_rear != 0.0


def test_optional_abscissa_reset():
    observation = circle_observation(0.04, -0.03)
    near_start = Observation(**{**_fields(observation), "arc_length": 3.0})
    unknown = Observation(**{**_fields(observation), "arc_length": None})
    far = Observation(**{**_fields(observation), "arc_length": 6.0})
    default = SideslipObserver()
    run(default, [near_start] * 10, 0.1)
    assert default.elapsed == pytest.approx(0.9)
    guarded = SideslipObserver(SideslipObserverParams(reset_below_abscissa=5.0))
    run(guarded, [near_start] * 10, 0.1)
    assert guarded.elapsed == 0.0 and guarded.filtered_rear == 0.0
    # Without an abscissa, or beyond the threshold, the observer runs on from that reset.
    run(guarded, [unknown] * 10, 0.1)
    assert guarded.elapsed == pytest.approx(1.0)
    run(guarded, [far] * 10, 0.1)
    assert guarded.elapsed == pytest.approx(2.0)


def test_large_heading_error_reinitialises_unless_disabled():
    skewed = Observation(lateral_error=0.0, heading_error=1.2, curvature=0.0, speed=1.0,
                         steering=0.0)
    guarded = SideslipObserver()
    assert set(run(guarded, [skewed] * 30, 0.1)) == {(0.0, 0.0)}
    assert guarded.elapsed == 0.0
    unguarded = SideslipObserver(SideslipObserverParams(reset_above_heading_error=None))
    run(unguarded, [skewed] * 30, 0.1)
    assert unguarded.elapsed == pytest.approx(2.9)


def _fields(observation: Observation) -> dict:
    return {name: getattr(observation, name) for name in observation.__dataclass_fields__}


# --- singularities and guards ----------------------------------------------------------------

SINGULAR_CASES = [
    # speed just above the reset threshold, large errors
    dict(lateral_error=3.0, heading_error=0.9, curvature=0.4, speed=0.2000001, steering=0.7),
    # heading error at and next to ±π/2 (cos ψ̂ → 0, B singular)
    dict(lateral_error=0.0, heading_error=math.pi / 2, curvature=0.0, speed=1.0, steering=0.0),
    dict(lateral_error=0.5, heading_error=-math.pi / 2 + 1e-9, curvature=0.1, speed=2.0,
         steering=-0.5),
    dict(lateral_error=0.5, heading_error=math.pi, curvature=0.1, speed=2.0, steering=0.3),
    # O on the centre of curvature (ρ = 1 − c ŷ = 0)
    dict(lateral_error=2.5, heading_error=0.2, curvature=0.4, speed=1.0, steering=0.73),
    # steering at the actuator limit with β_F pushing δ + β_F toward π/2
    dict(lateral_error=-4.0, heading_error=-0.8, curvature=-0.45, speed=4.0, steering=-0.73),
]


@pytest.mark.parametrize("dt", [0.1, 0.01])
@pytest.mark.parametrize("guarded", [True, False])
@pytest.mark.parametrize("case", SINGULAR_CASES)
def test_no_nan_near_singular_b(case, guarded, dt):
    params = SideslipObserverParams() if guarded else SideslipObserverParams(
        reset_above_heading_error=None)
    observer = SideslipObserver(params)
    # Approach the singular measurement from a regular one, then stay there.
    for observation in [circle_observation(0.04, -0.03)] * 20 + [Observation(**case)] * 300:
        rear, front = observer.update(observation, dt, (0.0, 0.0))
        assert math.isfinite(rear) and math.isfinite(front)
        for value in (observer.raw_rear, observer.raw_front, observer.lateral_estimate,
                      observer.heading_estimate):
            assert math.isfinite(value)
        assert abs(observer.raw_rear) <= params.max_angle
        assert abs(observer.raw_front) <= params.max_angle


def test_singular_b_holds_the_previous_raw_estimates():
    params = SideslipObserverParams(reset_above_heading_error=None, warmup_state=0.0)
    observer = SideslipObserver(params)
    regular = circle_observation(0.04, -0.03)
    run(observer, [regular] * 50, 0.1)
    held = (observer.raw_rear, observer.raw_front)
    # Put the observer's own heading on the singularity, as the state copy would.
    observer.heading_estimate = math.pi / 2
    observer.update(Observation(**{**_fields(regular), "heading_error": math.pi / 2}), 0.1,
                    (0.0, 0.0))
    assert observer.singular
    assert (observer.raw_rear, observer.raw_front) == held


def test_bad_input_raises():
    observer = SideslipObserver()
    with pytest.raises(ValueError, match="lateral_error"):
        observer.update(Observation(lateral_error=math.nan, heading_error=0.0, curvature=0.0,
                                    speed=1.0, steering=0.0), 0.1, (0.0, 0.0))
    good = circle_observation(0.0, 0.0)
    for dt in (0.0, -0.1, math.inf):
        with pytest.raises(ValueError, match="dt"):
            observer.update(good, dt, (0.0, 0.0))


# --- registry --------------------------------------------------------------------------------

@pytest.mark.parametrize("name", SIDESLIP_SOURCES)
def test_make_sideslip_builds_every_source(name):
    estimator = make_sideslip(name)
    assert isinstance(estimator, SideslipEstimator)
    assert estimator.name == name
    assert make_sideslip(name) is not estimator


def test_make_sideslip_types_and_vehicle():
    assert isinstance(make_sideslip("none"), NoSideslip)
    assert isinstance(make_sideslip("oracle"), OracleSideslip)
    robot = VehicleParams(wheelbase=3.0, cog_to_rear=1.0)
    observer = make_sideslip("observer", vehicle=robot)
    assert isinstance(observer, SideslipObserver) and observer.vehicle is robot


def test_make_sideslip_rejects_unknown_names():
    with pytest.raises(ValueError, match=r"unknown sideslip source 'kalman'.*observer"):
        make_sideslip("kalman")


# --- contract checker ------------------------------------------------------------------------

@pytest.mark.parametrize("estimator", [NoSideslip(), OracleSideslip(), SideslipObserver(),
                                       SideslipObserver(SideslipObserverParams(
                                           reset_above_heading_error=None,
                                           reset_below_abscissa=5.0))],
                         ids=["none", "oracle", "observer", "observer-variant"])
def test_checker_accepts_the_shipped_estimators(estimator):
    check_sideslip_estimator(estimator)
    check_sideslip_estimator(estimator, samples=1000, seed=7)


class Forgetful:
    """Keeps a tick counter that reset() does not clear."""

    name = "forgetful"

    def __init__(self) -> None:
        self.ticks = 0

    def reset(self) -> None:
        pass

    def update(self, observation, dt, true_sideslip):
        self.ticks += 1
        return 1e-4 * self.ticks, 0.0


class NaNAtHighRate:
    """Fine at 10 Hz, NaN at 100 Hz."""

    name = "nan-at-100-hz"

    def reset(self) -> None:
        pass

    def update(self, observation, dt, true_sideslip):
        return (math.nan if dt < 0.05 else 0.0), 0.0


class ReturnsList:
    name = "list"

    def reset(self) -> None:
        pass

    def update(self, observation, dt, true_sideslip):
        return [0.0, 0.0]


class Unnamed(NoSideslip):
    name = 3


class DividesBySpeed(NoSideslip):
    """Blows up when the robot stops."""

    name = "divides"

    def update(self, observation, dt, true_sideslip):
        return 0.01 / observation.speed, 0.0


@pytest.mark.parametrize(
    "broken, message",
    [(Forgetful(), "reset"), (NaNAtHighRate(), "dt = 0.01"), (ReturnsList(), "tuple"),
     (Unnamed(), "name"), (DividesBySpeed(), "raised ZeroDivisionError")],
    ids=["forgetful", "nan-at-100-hz", "list", "unnamed", "divides-by-speed"],
)
def test_checker_rejects_broken_estimators(broken, message):
    with pytest.raises(AssertionError, match=message):
        check_sideslip_estimator(broken)
