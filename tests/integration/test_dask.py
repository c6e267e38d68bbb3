"""run_tasks on a Dask cluster: the same outcomes, in the same order, as in this process."""

from __future__ import annotations

import json

import pytest

from hitchtrack.experiments.running.parallel import run_tasks
from hitchtrack.experiments.running.runs import RunSpec, simulate_many, simulate_spec
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight

pytestmark = pytest.mark.slow

distributed = pytest.importorskip("distributed", reason="needs the dist extra")

PATH = Path.from_segments([Straight(10), Arc(radius=10, angle=0.5), Straight(10)])
SPECS = [RunSpec(path=PATH, path_name="short", controller=controller, implement=mount(name),
                 speed=speed)
         for controller in ("predictive", "backstepping")
         for name in ("FL", "RR")
         for speed in (1.0, 1.5)]


@pytest.fixture(scope="module")
def cluster(request):
    local = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                     dashboard_address=None, host="127.0.0.1")
    request.addfinalizer(local.close)
    return local


@pytest.fixture(scope="module")
def client(cluster, request):
    connection = distributed.Client(cluster.scheduler_address, set_as_default=False)
    request.addfinalizer(connection.close)
    return connection


@pytest.fixture(scope="module")
def expected():
    return [_as_text(outcome) for outcome in run_tasks(simulate_spec, SPECS)]


def _as_text(outcome) -> str:
    # Exact comparison of every float, NaN included.
    return json.dumps(outcome.to_dict())


@pytest.mark.parametrize("chunk_size", [None, 1, 3])
def test_a_scheduler_address_gives_the_outcomes_of_this_process(cluster, expected,
                                                                chunk_size):
    outcomes = run_tasks(simulate_spec, SPECS, key=RunSpec.key, chunk_size=chunk_size,
                         scheduler=cluster.scheduler_address)
    assert [_as_text(outcome) for outcome in outcomes] == expected


def test_a_client_and_a_chunk_function_give_the_same_outcomes(client):
    # simulate_many runs these closed-form controllers on the batch engine.
    here = [_as_text(outcome) for outcome in simulate_many(SPECS)]
    outcomes = run_tasks(None, SPECS, key=RunSpec.key, chunk_function=simulate_many,
                         chunk_size=3, scheduler=client)
    assert [_as_text(outcome) for outcome in outcomes] == here
    assert client.status == "running"  # a client given by the caller stays open


def test_a_checkpointed_run_on_the_cluster_resumes(cluster, expected, tmp_path):
    checkpoint = tmp_path / "dask.jsonl"
    half = len(SPECS) // 2
    first = run_tasks(_outcome_row, SPECS[:half], key=RunSpec.key, chunk_size=2,
                      scheduler=cluster.scheduler_address, checkpoint=checkpoint)
    assert len(checkpoint.read_text().splitlines()) == half
    rows = run_tasks(_outcome_row, SPECS, key=RunSpec.key, chunk_size=2,
                     scheduler=cluster.scheduler_address, checkpoint=checkpoint)
    assert rows[:half] == first
    assert [json.dumps(row) for row in rows] == expected
    keys = [json.loads(line)["key"] for line in checkpoint.read_text().splitlines()]
    assert sorted(keys) == sorted(spec.key() for spec in SPECS)


def test_an_error_on_the_cluster_keeps_its_type(cluster):
    with pytest.raises(ZeroDivisionError) as caught:
        run_tasks(_fail_on_rear, SPECS, key=RunSpec.key, chunk_size=1,
                  scheduler=cluster.scheduler_address)
    remote = str(caught.value.__cause__)  # the worker's traceback
    assert "_run_chunk" in remote
    assert "ZeroDivisionError" in remote


# Shipped by value to the workers (this test module is not importable there).
_outcome_row = lambda spec: simulate_spec(spec).to_dict()  # noqa: E731
_fail_on_rear = lambda spec: 1 / 0 if spec.implement.forward < 0 else 0  # noqa: E731
