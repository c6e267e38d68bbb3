"""The batch engine reports what the scalar engine reports, run by run.

Every batch controller × the four mounts × three terrains, without a sideslip estimate, with
the observer, with the oracle, with RTK-like GNSS noise and with a soil-engaging tool: the
metrics agree within AGREEMENT and the statuses are equal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitchtrack.experiments.running.runs import (
    BATCH_CONTROLLERS,
    EFFORT_FIELDS,
    RunSpec,
    simulate_many,
)
from hitchtrack.params import MOUNTS, ImplementPoint
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation.batch import TRACE_CHANNELS, simulate_batch

pytestmark = pytest.mark.slow

#: Largest difference allowed between the two engines' metrics [m] (the issue's 1e-6 m).
AGREEMENT = 1e-6

#: A short path with every kind of transition: line → arc, arc → arc reversal, arc → line.
PATH = Path.from_segments([Straight(12.0, name="L1"), Arc(radius=9.0, angle=0.9, name="C1"),
                           Arc(radius=-7.0, angle=0.8, name="C2"), Straight(10.0, name="L2")])
TERRAINS = ("wet-soil", "damp-grass", "damp-grass-slope")
SENSING = (("none", None, "none"), ("observer", None, "none"),
           ("observer", (0.02, 0.0035), "weeder"), ("oracle", (0.01, 0.002), "none"))


def _specs() -> list[RunSpec]:
    specs = []
    for controller in BATCH_CONTROLLERS:
        for mount in MOUNTS.values():
            for terrain in TERRAINS:
                for seed, (sideslip, noise, tool) in enumerate(SENSING):
                    specs.append(RunSpec(PATH, "agreement", controller, mount, speed=1.5,
                                         sideslip=sideslip, terrain=terrain, tool=tool,
                                         gnss_noise=noise, seed=seed))
    return specs


def _assert_same(scalar, batch) -> None:
    assert scalar.status == batch.status
    assert scalar.samples == batch.samples
    for name in ("median", "iqr", "rmse", "max", *EFFORT_FIELDS):
        assert abs(getattr(scalar, name) - getattr(batch, name)) <= AGREEMENT, name
    np.testing.assert_allclose(batch.transition_max, scalar.transition_max, rtol=0,
                               atol=AGREEMENT)
    assert scalar.end_time == pytest.approx(batch.end_time, abs=1e-9)


def test_batch_and_scalar_engines_agree_on_every_batch_case():
    specs = _specs()
    assert len(specs) == len(BATCH_CONTROLLERS) * 4 * len(TERRAINS) * len(SENSING)
    scalar = simulate_many(specs, engine="scalar")
    batch = simulate_many(specs, engine="batch")
    assert {outcome.engine for outcome in batch} == {"batch"}
    for spec, one, other in zip(specs, scalar, batch):
        try:
            _assert_same(one, other)
        except AssertionError as error:  # name the case
            raise AssertionError(f"{spec.controller} {spec.implement.name} {spec.terrain} "
                                 f"{spec.sideslip} {spec.gnss_noise}: {error}") from error


def test_a_run_does_not_depend_on_its_batch():
    specs = _specs()[::7]
    alone = [simulate_many([spec], engine="batch")[0] for spec in specs[:4]]
    together = simulate_many(specs, engine="batch")[:4]
    assert [item.to_dict() for item in alone] == [item.to_dict() for item in together]


def test_statuses_diverged_timeout_and_h5_match():
    diverging = RunSpec(PATH, "agreement", "backstepping", ImplementPoint(-2.0, 0.5),
                        params=None, speed=1.0)
    # A path sharper than the implement's lever arm allows: H5 before any step.
    tight = Path.from_segments([Straight(10.0), Arc(radius=3.0, angle=1.0), Straight(10.0)])
    h5 = RunSpec(tight, "tight", "predictive", ImplementPoint(3.0, 1.0))
    outcomes = [simulate_many([spec], engine=engine)[0]
                for spec in (diverging, h5) for engine in ("scalar", "batch")]
    assert outcomes[0].status == outcomes[1].status
    assert outcomes[2].status == outcomes[3].status == "h5"
    assert math.isnan(outcomes[3].median)


def test_decimated_traces_have_the_requested_spacing():
    spec = _specs()[0]
    run = simulate_batch([spec.scenario()], [spec.params], [spec.sideslip], trace_every=25)[0]
    assert run.trace is not None and set(run.trace) == set(TRACE_CHANNELS)
    times = run.trace["time"]
    np.testing.assert_allclose(np.diff(times), 0.25, atol=1e-9)
    assert times[-1] <= run.end_time


def test_worker_processes_fork_safely_after_the_parallel_kernel_ran_here():
    # GNU OpenMP kills a child forked after the parent used it; the batch engine picks a
    # fork-safe threading layer so that sweeps can mix in-process and process-pool runs.
    import numba

    from hitchtrack.experiments.running.sweep import run_specs

    specs = _specs()[:6]
    here = simulate_many(specs, engine="batch")
    assert numba.threading_layer() != "omp"
    forked = run_specs(specs, workers=2, chunk_size=2)
    assert [item.to_dict() for item in forked] == [item.to_dict() for item in here]
