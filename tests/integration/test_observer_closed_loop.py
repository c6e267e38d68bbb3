"""The sideslip observer in closed loop: kinematic plant with imposed slip, dynamic plant.

Measured numbers and how to reproduce them: ``docs/observer.md``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitchtrack._angles import wrap_angle
from hitchtrack.controllers import PREDICTIVE_PRESETS, Backstepping, Predictive
from hitchtrack.models import KinematicBicycle
from hitchtrack.observers import (
    OBSERVER_PRESETS,
    NoSideslip,
    OracleSideslip,
    SideslipObserver,
)
from hitchtrack.params import ImplementPoint, TerrainParams, mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation import MATCH_WINDOW, Scenario, rk4_step, simulate
from hitchtrack.types import Observation

#: The research group's filters (the kinematic-loop checks reproduce their algorithm).
GROUP = OBSERVER_PRESETS["group-10hz"]

#: |β̄ − β| after 30 s on the kinematic circle [rad]. Measured: 1.0e-4 (β_R) and 7e-5 (β_F) at
#: 10 Hz and 100 Hz (within 2e-3 from 15 s, within 5e-4 from 21 s); the residual, 6e-5 at the
#: end, is the observer's own linearisation bias (docs/observer.md).
KINEMATIC_TOL = 5e-4
#: Largest |β̄(10 Hz) − β̄(100 Hz)| over a whole kinematic run [rad]. Measured: 9e-4 (β_R) and
#: 1.5e-3 (β_F), at the first estimates after the warm-up (a 10 Hz sample weighs 0.1 s).
RATE_TOL = 2.5e-3
#: The same, after 10 s [rad]. Measured: 1.7e-4 and 3.5e-4.
RATE_TOL_SETTLED = 1e-3
#: |β̄| on a straight line without slip once the robot has converged (after 30 s) [rad].
#: Measured: 3e-5 (β̄_R) and 1.7e-4 (β̄_F), at 10 Hz and 100 Hz.
STRAIGHT_TOL = 5e-4
#: |β̄| during the approach from 0.5 m off the line [rad]. Measured: 2.5e-3 (β̄_R) and 8.7e-3
#: (β̄_F); the raw estimates reach 0.015 and 0.066 rad: the observer takes ẏ, ψ̃̇ ≈ 0, so it
#: reads manoeuvres as slip (docs/observer.md).
STRAIGHT_TRANSIENT = 0.02
#: |y| [m] and |ψ̃ + β_R| [rad] once the rear axle tracks the circle with the observer (after
#: 60 s). Measured: 5.0e-4 m (k_y y ≈ tan β_R − tan β̄_R, the bias above) and 1e-6 rad.
TRACKING_TOL = 2e-3
#: max |β̄ − β_true| of the dynamic plant in the steady part of the arc [rad]. Measured: at most
#: 1.2e-4 (β_R) and 2.3e-4 (β_F) for FL/backstepping, 4e-5 and 1.4e-4 for RR/predictive;
#: 1e-3 over all mounts and both laws. The window starts 30 m (20 s ≈ 8 τ_R, 4 τ_F) into the
#: arc, so the filters' start-up transient has decayed below e⁻⁴ · 0.02 ≈ 4e-4 rad; the bound is
#: 10 % of the ≈ 0.02 rad true sideslip.
DYNAMIC_TOL = 2e-3
#: Mean |implement error| in the steady part of the arc with the observer, as a fraction of the
#: error without sideslip compensation. Measured: 0.028 (FL/backstepping), 0.023
#: (RR/predictive).
IMPROVEMENT = 0.25
#: Absolute bound on that mean error with the observer [m]. Measured: 3.1 mm and 2.8 mm.
DYNAMIC_ERROR = 0.01

#: Plant step of the hand-written kinematic loop [s].
PLANT_DT = 0.01


def kinematic_loop(
    path: Path,
    *,
    sideslip_rear: float,
    sideslip_front: float,
    period: float,
    duration: float,
    speed: float = 1.0,
    lateral_start: float = 0.0,
    estimator=None,
) -> dict[str, np.ndarray]:
    """Rear-axle path tracking (backstepping on I = O) of a kinematic plant with imposed slip.

    ``Scenario`` builds its kinematic plant without sideslip, hence this small loop:
    sensor-free measurement → observer → controller → RK4 plant, like ``simulate``.
    """
    plant = KinematicBicycle(speed=speed, sideslip_rear=sideslip_rear,
                             sideslip_front=sideslip_front)
    controller = Backstepping(implement=ImplementPoint(0.0, 0.0))
    estimator = estimator if estimator is not None else SideslipObserver(GROUP)
    estimator.reset()
    heading = float(path.heading_at(0.0))
    start = path.position(0.0, lateral_start)
    x = plant.initial_state(float(start[0]), float(start[1]), heading,
                            math.atan(plant.vehicle.wheelbase * float(path.curvature_at(0.0))))
    ratio = round(period / PLANT_DT)
    hint = 0.0
    command = x[3]
    log: dict[str, list[float]] = {name: [] for name in (
        "time", "rear", "front", "raw_rear", "raw_front", "lateral", "heading")}
    for step in range(round(duration / PLANT_DT)):
        t = step * PLANT_DT
        if step % ratio == 0:
            rear_x, rear_y, psi = plant.rear_axle_pose(x)
            match = path.project((rear_x, rear_y), s_hint=hint, window=MATCH_WINDOW)
            hint = match.s
            raw = Observation(
                lateral_error=float(match.d),
                heading_error=wrap_angle(psi - float(path.heading_at(match.s))),
                curvature=float(path.curvature_at(match.s)),
                speed=speed,
                steering=plant.steering(x),
                arc_length=float(match.s),
            )
            rear, front = estimator.update(raw, period, plant.sideslip(x))
            command = controller.step(Observation(
                lateral_error=raw.lateral_error, heading_error=raw.heading_error,
                curvature=raw.curvature, speed=speed, steering=raw.steering,
                sideslip_rear=rear, sideslip_front=front,
            )).steering
            for name, value in (
                ("time", t), ("rear", rear), ("front", front),
                ("raw_rear", getattr(estimator, "raw_rear", rear)),
                ("raw_front", getattr(estimator, "raw_front", front)),
                ("lateral", raw.lateral_error), ("heading", raw.heading_error),
            ):
                log[name].append(value)
        x = rk4_step(plant.derivative, t, x, command, PLANT_DT)
    return {name: np.asarray(values) for name, values in log.items()}


@pytest.fixture(scope="module")
def circle() -> Path:
    """Radius 10 m (c = 0.1 1/m), two full turns (the theory notes' check)."""
    return Path.from_segments([Arc(10.0, 4.0 * math.pi, name="C1")])


@pytest.fixture(scope="module")
def circle_runs(circle):
    return {
        period: kinematic_loop(circle, sideslip_rear=0.04, sideslip_front=-0.03, period=period,
                               duration=70.0)
        for period in (0.1, 0.01)
    }


@pytest.mark.parametrize("period", [0.1, 0.01])
def test_observer_recovers_imposed_sideslip_on_a_circle(circle_runs, period):
    run = circle_runs[period]
    settled = run["time"] >= 30.0
    assert np.max(np.abs(run["rear"][settled] - 0.04)) < KINEMATIC_TOL
    assert np.max(np.abs(run["front"][settled] + 0.03)) < KINEMATIC_TOL


@pytest.mark.parametrize("period", [0.1, 0.01])
def test_rear_axle_tracks_the_circle_with_the_observer(circle_runs, period):
    run = circle_runs[period]
    settled = run["time"] >= 60.0
    # y → 0 and the robot crabs: ψ̃ → −β_R, so that O's velocity is along the path.
    assert np.max(np.abs(run["lateral"][settled])) < TRACKING_TOL
    assert np.max(np.abs(run["heading"][settled] + 0.04)) < TRACKING_TOL


def test_10_hz_and_100_hz_ticks_give_the_same_estimates(circle_runs):
    slow = circle_runs[0.1]
    fast = circle_runs[0.01]
    # Compare at the 10 Hz instants (every tenth 100 Hz tick).
    assert np.allclose(slow["time"], fast["time"][::10])
    for name in ("rear", "front"):
        gap = np.abs(slow[name] - fast[name][::10])
        assert np.max(gap) < RATE_TOL, name
        assert np.max(gap[slow["time"] >= 10.0]) < RATE_TOL_SETTLED, name


@pytest.mark.parametrize("period", [0.1, 0.01])
def test_no_slip_on_a_straight_line_gives_zero_estimates(period):
    straight = Path.from_segments([Straight(100.0, name="L1")])
    run = kinematic_loop(straight, sideslip_rear=0.0, sideslip_front=0.0, period=period,
                         duration=60.0, lateral_start=0.5)
    settled = run["time"] >= 30.0
    assert np.max(np.abs(run["rear"][settled])) < STRAIGHT_TOL
    assert np.max(np.abs(run["front"][settled])) < STRAIGHT_TOL
    assert np.max(np.abs(run["rear"])) < STRAIGHT_TRANSIENT
    assert np.max(np.abs(run["front"])) < STRAIGHT_TRANSIENT


# --- dynamic plant --------------------------------------------------------------------------

#: Start and end of the steady window of the arc, as abscissae of O and of I [m]: the arc runs
#: from 10 m to 10 + 20π ≈ 72.8 m; the window starts 30 m in and stops before the predictive
#: law's 3 m preview (plus the 2 m lever arm) sees the exit.
STEADY = (40.0, 65.0)


@pytest.fixture(scope="module")
def left_arc() -> Path:
    return Path.from_segments([Straight(10.0, name="L1"), Arc(10.0, 2.0 * math.pi, name="C1"),
                               Straight(10.0, name="L2")])


def _controller(kind: str, implement: ImplementPoint):
    if kind == "backstepping":
        return Backstepping(implement=implement)
    return Predictive(PREDICTIVE_PRESETS["simulation"], implement=implement)


@pytest.fixture(scope="module", params=[("backstepping", "FL"), ("predictive", "RR")],
                ids=lambda p: f"{p[0]}-{p[1]}")
def dynamic_runs(request, left_arc):
    kind, mount_name = request.param
    implement = mount(mount_name)
    scenario = Scenario(path=left_arc, implement=implement, speed=1.5,
                        terrain=TerrainParams(5000.0, 5000.0))
    return {
        estimator.name: simulate(scenario, _controller(kind, implement), sideslip=estimator)
        for estimator in (NoSideslip(), SideslipObserver(), OracleSideslip())
    }


def _steady_mean_error(result) -> float:
    trace = result.trace
    window = (trace.implement_s > STEADY[0]) & (trace.implement_s < STEADY[1])
    return float(np.mean(np.abs(trace.implement_error[window])))


def test_observer_estimates_the_dynamic_plants_sideslip(dynamic_runs):
    result = dynamic_runs["observer"]
    assert result.status == "completed"
    trace, control = result.trace, result.control
    # The plant's truth at each controller tick (the plant trace is sampled every dt).
    index = np.searchsorted(trace.time, control.time - 1e-9)
    window = (control.rear_s > STEADY[0]) & (control.rear_s < STEADY[1])
    assert np.count_nonzero(window) > 100
    true_rear = trace.sideslip_rear[index][window]
    true_front = trace.sideslip_front[index][window]
    # The ground does slip: both angles are ≈ −0.02 rad in this left turn.
    assert np.all(true_rear < -0.01) and np.all(true_front < -0.01)
    assert np.max(np.abs(control.sideslip_rear[window] - true_rear)) < DYNAMIC_TOL
    assert np.max(np.abs(control.sideslip_front[window] - true_front)) < DYNAMIC_TOL


def test_observer_reduces_the_steady_implement_error_in_the_arc(dynamic_runs):
    for result in dynamic_runs.values():
        assert result.status == "completed"
    without = _steady_mean_error(dynamic_runs["none"])
    observed = _steady_mean_error(dynamic_runs["observer"])
    assert observed < IMPROVEMENT * without
    assert observed < DYNAMIC_ERROR
