"""The batch engine's lanes: a block of runs advanced together gives each run's own numbers.

The RK4 across runs (``lanes_rk4``, vectorised) against the one-run ``_rk4`` on the same
states, to the bit; which rows the lanes take; blocks mixing runs the lanes integrate with runs
that take their own step (dead time, a tool, a slope, other sub-steps); more runs than a block.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack._compiled import compiled
from hitchtrack.controllers.registry import paper_params
from hitchtrack.experiments.running.runs import RunSpec, simulate_many
from hitchtrack.experiments.running.sweep import run_specs
from hitchtrack.models.dynamic import DynamicBicycle, plant_lanes_ready, plant_row
from hitchtrack.params import TERRAINS, TOOLS, ImplementPoint, SteeringActuatorParams
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation import Scenario
from hitchtrack.simulation.batch import LANES, simulate_batch
from hitchtrack.simulation.step import lanes_rk4, plant_loop

pytestmark = pytest.mark.slow

PATH = Path.from_segments([Straight(8.0), Arc(radius=7.0, angle=0.8), Straight(6.0)])
OTHER_PATH = Path.from_segments([Straight(6.0), Arc(radius=-9.0, angle=0.6), Straight(5.0)])
IMPLEMENT = ImplementPoint(-1.0, 0.4)


def one_run_rk4(t, x, command, row, table, h, work):  # type: ignore[no-untyped-def]
    raise NotImplementedError("bound to the engines' _rk4 below")


def _runs_rk4(t, states, commands, rows, table, h, substeps, work):  # type: ignore[no-untyped-def]
    for run in range(states.shape[0]):
        for _ in range(substeps):
            one_run_rk4(t, states[run], commands[run], rows[run], table, h, work)


_RUNS_RK4 = compiled(_runs_rk4, namespace=dict(_runs_rk4.__globals__,
                                               one_run_rk4=plant_loop("dynamic")["_rk4"]))


@settings(max_examples=25, deadline=None)
@given(lanes=st.integers(1, 19), seed=st.integers(0, 2**32 - 1), substeps=st.integers(1, 3),
       limited=st.booleans())
def test_rk4_across_runs_is_the_one_run_rk4_to_the_bit(lanes, seed, substeps, limited):
    rng = np.random.default_rng(seed)
    actuator = SteeringActuatorParams(max_rate=0.2 if limited else None,
                                      deadband=0.01 if limited else 0.0)
    row, table = plant_row(DynamicBicycle(speed=1.0, actuator=actuator))
    assert plant_lanes_ready(row)
    rows = np.repeat(row[None, :], lanes, axis=0)
    rows[:, 0] = rng.uniform(0.3, 3.0, lanes)          # each lane its own speed
    states = np.column_stack([rng.uniform(-50, 50, lanes), rng.uniform(-50, 50, lanes),
                              rng.uniform(-7, 7, lanes), rng.uniform(-0.5, 0.5, lanes),
                              rng.uniform(-0.8, 0.8, lanes), rng.uniform(-0.5, 0.5, lanes)])
    commands = rng.uniform(-0.6, 0.6, lanes)
    t = float(rng.uniform(0.0, 20.0))
    by_runs = states.copy()
    _RUNS_RK4(t, by_runs, commands, rows, table, 0.01, substeps, np.zeros((6, 6)))
    across = states.T.copy()
    lanes_rk4("dynamic")(t, across, commands, rows.T.copy(), 0.01, substeps,
                         np.zeros((5, 6, lanes)))
    assert np.array_equal(across.T, by_runs)


def test_the_lanes_take_rows_without_dead_time_slope_or_tool():
    assert plant_lanes_ready(plant_row(DynamicBicycle(speed=1.0))[0])
    delayed = DynamicBicycle(speed=1.0, actuator=SteeringActuatorParams(dead_time=0.1))
    tooled = DynamicBicycle(speed=1.0, tool=TOOLS["weeder"], implement=IMPLEMENT)
    sloped = DynamicBicycle(speed=1.0, terrain=TERRAINS["damp-grass-slope"])
    for plant in (delayed, tooled, sloped):
        assert not plant_lanes_ready(plant_row(plant)[0])


def test_plants_without_a_derivative_across_runs_have_no_lanes_kernel():
    assert lanes_rk4("kinematic") is None
    assert lanes_rk4("dynamic+side-shift") is None
    assert lanes_rk4("dynamic") is not None


def _scenario(**changes) -> Scenario:
    return Scenario(**{"path": PATH, "implement": IMPLEMENT, "speed": 1.2, **changes})


def test_a_block_mixing_lanes_and_runs_of_their_own_gives_each_run_its_numbers():
    params = paper_params("predictive", IMPLEMENT)
    scenarios = [_scenario(seed=seed) for seed in range(7)]
    scenarios[1] = _scenario(actuator=SteeringActuatorParams(dead_time=0.15), seed=1)
    scenarios[3] = _scenario(speed=0.3, seed=3)       # stiffer: more RK4 sub-steps
    scenarios[4] = _scenario(tool=TOOLS["weeder"], seed=4)
    scenarios[5] = _scenario(terrain=TERRAINS["damp-grass-slope"], seed=5)
    assert scenarios[3].substeps(scenarios[3].build_plant()) != scenarios[0].substeps(
        scenarios[0].build_plant())
    together = simulate_batch(scenarios, [params] * 7, ["observer"] * 7)
    for scenario, run in zip(scenarios, together):
        alone = simulate_batch([scenario], [params], ["observer"])[0]
        assert run.status == alone.status
        assert np.array_equal(run.implement_error, alone.implement_error)
        assert np.array_equal(run.implement_s, alone.implement_s)
        assert run.end_time == alone.end_time


def test_more_runs_than_a_block_give_the_numbers_of_fewer():
    specs = [RunSpec(PATH, "lanes", "predictive", ImplementPoint(-1.0, 0.1 * k), speed=1.2,
                     sideslip="observer", seed=k) for k in range(LANES + 3)]
    many = simulate_many(specs, engine="batch", threads=1)
    few = simulate_many(specs[-5:], engine="batch", threads=1)
    assert [item.to_dict() for item in many[-5:]] == [item.to_dict() for item in few]


def test_sweeps_of_two_paths_give_each_run_its_own_numbers():
    specs = [RunSpec(path, name, "predictive", ImplementPoint(-1.0, 0.2 * k), speed=1.5,
                     sideslip="none", seed=k)
             for k in range(3) for name, path in (("a", PATH), ("b", OTHER_PATH))]
    swept = run_specs(specs, workers=1, progress=False)
    one_by_one = [simulate_many([spec], engine="batch")[0] for spec in specs]
    assert [item.to_dict() for item in swept] == [item.to_dict() for item in one_by_one]
