"""Proof by addition: a controller written here — one tick, one registry call — runs everywhere.

The toy law steers against the rear axle's lateral and heading errors; registered from this
file, it runs on the scalar engine, behind the tracker and on the batch engine, and the three
give the same implement error within SAME_RUN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from hitchtrack.controllers.kernel import (
    FIRST_PARAM,
    HEADING_ERROR,
    LATERAL_ERROR,
    MAX_STEERING,
    ControllerKernel,
)
from hitchtrack.controllers.registry import CONTROLLERS, make_controller, register, unregister
from hitchtrack.experiments.running.runs import RunSpec, simulate_many
from hitchtrack.observers import NoSideslip
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.runtime import Tracker
from hitchtrack.simulation import Scenario, simulate, simulate_tracked
from hitchtrack.simulation.batch import simulate_batch

pytestmark = pytest.mark.slow

#: Largest difference allowed between two engines' implement errors [m].
SAME_RUN = 1e-9

PATH = Path.from_segments([Straight(8.0), Arc(radius=12.0, angle=0.6), Straight(8.0)])


@dataclass(frozen=True)
class ToyParams:
    """Gains of the toy law: δ = −k_y y − k_ψ ψ̃, clipped [1/m, 1]."""

    lateral_gain: float = 0.3
    heading_gain: float = 1.0


def toy_tick(row, table, state, geometry, info, observation):
    """δ = −k_y y − k_ψ ψ̃, clipped to the steering range (status 1 when clipped)."""
    steering = (-row[FIRST_PARAM] * observation[LATERAL_ERROR]
                - row[FIRST_PARAM + 1] * observation[HEADING_ERROR])
    limit = row[MAX_STEERING]
    clipped = min(limit, max(-limit, steering))
    info[0] = steering
    return clipped, clipped != steering, 1 if clipped != steering else 0, True


@pytest.fixture(autouse=True)
def toy_registered():
    """The toy is registered for the tests of this module only (the registry is global)."""
    register("toy", ControllerKernel(ToyParams, toy_tick, info=("unclipped",)))
    yield
    unregister("toy")
    assert "toy" not in CONTROLLERS


def _scenario():
    return Scenario(path=PATH, implement=mount("RL"), speed=1.0)


def test_the_registered_toy_runs_on_the_scalar_engine_the_tracker_and_the_batch_engine():
    scenario = _scenario()
    implement = scenario.implement
    direct = simulate(scenario, make_controller("toy", implement, params=ToyParams()))
    assert direct.status == "completed"
    assert direct.controller == "KernelController"
    tracked = simulate_tracked(scenario, Tracker(PATH, make_controller("toy", implement,
                                                                       params=ToyParams()),
                                                 sideslip=NoSideslip()))
    assert tracked.result.status == "completed"
    np.testing.assert_allclose(tracked.result.trace.implement_error,
                               direct.trace.implement_error, rtol=0, atol=SAME_RUN)
    batch = simulate_batch([scenario], [ToyParams()], ["none"])[0]
    s = direct.trace.implement_s
    inside = (s >= 0.0) & (s <= PATH.length)
    assert batch.status == direct.status
    np.testing.assert_allclose(batch.implement_error, direct.trace.implement_error[inside],
                               rtol=0, atol=SAME_RUN)
    # The law really steers through the arc (it servoes O, so I keeps about its offset I_y).
    assert np.ptp(direct.trace.steering) > 0.05
    assert np.max(np.abs(direct.trace.implement_error)) < 1.0


def test_run_specs_of_the_toy_agree_between_engines():
    spec = RunSpec(PATH, "toy-path", "toy", mount("FR"), speed=1.2, params=ToyParams(0.4, 1.2),
                   sideslip="observer", gnss_noise=(0.01, 0.002), seed=4)
    scalar, batch = (simulate_many([spec], engine=engine)[0] for engine in ("scalar", "batch"))
    assert batch.engine == "batch"
    assert scalar.status == batch.status
    for name in ("median", "iqr", "rmse", "max"):
        assert math.isclose(getattr(scalar, name), getattr(batch, name), rel_tol=0,
                            abs_tol=SAME_RUN)


def test_unregister_removes_only_what_register_added():
    with pytest.raises(ValueError, match="not a controller added by register"):
        unregister("predictive")
    with pytest.raises(ValueError, match="already registered"):
        register("toy", ControllerKernel(ToyParams, toy_tick))
