"""Checkpoint lines that are valid JSON but not a run's outcome; what a resumed run says."""

from __future__ import annotations

import json
import logging
import math

import pytest

from hitchtrack.experiments.running import sweep as sweep_module
from hitchtrack.experiments.running.parallel import CheckpointWarning, run_tasks
from hitchtrack.experiments.running.runs import RunOutcome
from hitchtrack.experiments.running.sweep import SweepGrid, build_specs, run_specs
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight


def _specs():
    path = Path.from_segments([Straight(10), Arc(radius=8, angle=0.6), Straight(10)])
    return build_specs(SweepGrid(controller="predictive", paths={"tiny": path},
                                 implements=(mount("FL"),), speeds=(1.0,),
                                 horizons=(1.0, 2.0, 3.0)))


def _outcome(spec) -> dict:
    return RunOutcome("completed", 0.01 * spec.horizon_length, 0.02, 0.03, 0.1, (0.05, 0.06),
                      100, 0.09, 20.0, "scalar").to_dict()


@pytest.fixture
def counted(monkeypatch):
    calls: list[str] = []

    def rows(specs, engine, threads):
        calls.extend(spec.key() for spec in specs)
        return [_outcome(spec) for spec in specs]

    monkeypatch.setattr(sweep_module, "_outcome_rows", rows)
    return calls


def _edit(file, line: int, change) -> None:
    lines = file.read_text(encoding="utf-8").splitlines()
    entry = json.loads(lines[line - 1])
    change(entry["result"])
    lines[line - 1] = json.dumps(entry)
    file.write_text("\n".join(lines) + "\n", encoding="utf-8")


@pytest.mark.parametrize(("change", "reason"), [
    (lambda row: row.pop("transition_max"), r"the outcome lacks transition_max"),
    (lambda row: row.update(median=-0.5), r"median = -0.5 is not a finite number >= 0"),
    (lambda row: row.update(max=math.nan), r"max is NaN although the run has 100 samples"),
    (lambda row: row.update(status="won"), r"status 'won' is not one of"),
    (lambda row: row.update(samples=1.5), r"samples = 1.5 is not an integer >= 0"),
    (lambda row: row.update(median=0.5), r"max = 0.1 is below median = 0.5"),
    (lambda row: row.update(colour="red"), r"the outcome has unknown colour"),
])
def test_a_bad_line_is_skipped_with_its_line_number_and_run_again(tmp_path, counted, change,
                                                                  reason) -> None:
    specs = _specs()
    checkpoint = tmp_path / "runs.checkpoint.jsonl"
    first = run_specs(specs, checkpoint=checkpoint)
    assert len(counted) == 3
    _edit(checkpoint, 2, change)
    with pytest.warns(CheckpointWarning, match=rf"{checkpoint}: line 2 skipped, its run is "
                                               rf"done again: {reason}"):
        again = run_specs(specs, checkpoint=checkpoint)
    assert counted[3:] == [specs[1].key()]  # only the bad line's run, once
    assert again == first


def test_a_valid_checkpoint_is_taken_without_a_warning(tmp_path, counted, recwarn) -> None:
    specs = _specs()
    checkpoint = tmp_path / "runs.checkpoint.jsonl"
    run_specs(specs, checkpoint=checkpoint)
    run_specs(specs, checkpoint=checkpoint)
    assert len(counted) == 3
    assert not [w for w in recwarn if issubclass(w.category, CheckpointWarning)]


def test_unsimulated_outcomes_pass_the_check() -> None:
    RunOutcome.check_dict(RunOutcome.unsimulated("h5", 2, "batch").to_dict())
    with pytest.raises(ValueError, match="must be a JSON object"):
        RunOutcome.check_dict([1, 2])


def _double(value: int) -> int:
    return 2 * value


def test_a_resumed_run_says_how_many_tasks_came_from_the_checkpoint(tmp_path, caplog,
                                                                    capsys) -> None:
    checkpoint = tmp_path / "tasks.jsonl"
    assert run_tasks(_double, [1, 2], checkpoint=checkpoint) == [2, 4]
    with caplog.at_level(logging.INFO, logger="hitchtrack.experiments.running.parallel"):
        assert run_tasks(_double, [1, 2, 3, 4, 5], checkpoint=checkpoint, progress=True,
                         desc="runs") == [2, 4, 6, 8, 10]
    message = f"{checkpoint}: resuming, 2 of 5 runs taken from the checkpoint"
    assert [record.getMessage() for record in caplog.records] == [message]
    assert message in capsys.readouterr().err
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="hitchtrack.experiments.running.parallel"):
        run_tasks(_double, [6], checkpoint=checkpoint)
    assert caplog.records == []  # nothing taken, nothing said
