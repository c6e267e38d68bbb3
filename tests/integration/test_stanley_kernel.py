"""Stanley on the batch engine: the same runs as on the scalar engine, to 1e-9 m.

The scalar engine runs :class:`~hitchtrack.controllers.geometric.Stanley` (the kernel's tick
called from Python, the pose of O rebuilt from the Frenet observation), the batch engine the
same tick compiled into its loop (the pose of O as observed): on a U-turn, the four mounts, a
plant that is not the model, with and without the observer and RTK-like noise, every metric
agrees within EXACT.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import EXACT
from hitchtrack.controllers.geometric import STANLEY_KERNEL, StanleyParams
from hitchtrack.controllers.registry import kernel_of
from hitchtrack.experiments.running.runs import BATCH_CONTROLLERS, RunSpec, simulate_many
from hitchtrack.params import MOUNTS
from hitchtrack.paths import evaluation_paths
from hitchtrack.robots import sample_robots

pytestmark = pytest.mark.slow


def test_stanley_is_a_batch_controller():
    assert "stanley" in BATCH_CONTROLLERS
    assert kernel_of(StanleyParams()) is STANLEY_KERNEL


def test_stanley_scalar_and_batch_runs_agree_to_1e_9_m():
    path = evaluation_paths()["E10-u-turn-5"]
    robot = sample_robots(1, 7)[0]
    specs = [RunSpec(path, "u-turn", "stanley", implement, sideslip=sideslip, terrain="wet-soil",
                     gnss_noise=noise, seed=seed, robot=robot,
                     params=StanleyParams(curvature_feedforward=bool(seed % 2)))
             for implement in MOUNTS.values()
             for seed, (sideslip, noise) in enumerate((("none", None),
                                                       ("observer", (0.02, 0.0035))))]
    scalar = simulate_many(specs, engine="scalar")
    batch = simulate_many(specs, engine="batch", threads=1)
    assert {run.engine for run in batch} == {"batch"}
    for one, other in zip(scalar, batch):
        assert one.status == other.status == "completed"
        assert one.samples == other.samples
        for name in ("median", "iqr", "rmse", "max"):
            assert abs(getattr(one, name) - getattr(other, name)) <= EXACT, name
        np.testing.assert_allclose(other.transition_max, one.transition_max, rtol=0, atol=EXACT)
    # The runs differ from each other: the comparison is not of a trivial constant.
    assert len({round(run.max, 6) for run in scalar}) == len(specs)
