"""``hitchtrack compare --study tradeoff --quick``: it runs, its fronts and knees hold, its JSON
round-trips, and the preview controller's bandwidth trades steering rate as measured."""

from __future__ import annotations

import json
import os

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.tradeoff import (
    FAMILIES,
    QUICK_EVALUATION_PATHS,
    ROBOT_ONLY,
    TradeoffStudy,
    pareto_front,
    run_tradeoff_study,
)
from hitchtrack.params import MOUNTS

pytestmark = pytest.mark.slow

#: Measured 2026-12-21 on the validation path (ζ = 0.9, RTK noise, seed 0): from ω = 0.5 to
#: 2 the steering rate RMS grows 5.0–5.6× per mount and the worst transition 1.8–2.8× (the
#: stiffer feedback follows the GNSS noise). The bounds leave a margin below both.
RATE_GROWTH = 3.0
WORST_GROWTH = 1.3


@pytest.fixture(scope="module")
def study() -> TradeoffStudy:
    return run_tradeoff_study(quick=True)


def test_the_quick_study_covers_its_grid(study):
    configurations = sum(len(family.configurations(True)) for family in FAMILIES)
    conditions = 1 + len(QUICK_EVALUATION_PATHS) + 1
    assert len(study.points) == configurations
    assert len(study.runs) == configurations * conditions * len(MOUNTS)
    assert {run.condition for run in study.runs} == {"validation", *QUICK_EVALUATION_PATHS,
                                                     "field-weeder"}
    for point in study.points:
        runs = [run for run in study.runs
                if run.family == point.family and run.label == point.label]
        assert point.runs == len(runs) and point.completed <= point.runs
        done = [run for run in runs if run.status == "completed"]
        assert point.worst_transition == max(run.worst_transition for run in done)
        assert point.worst_case == next(f"{run.condition} {run.mount}" for run in done
                                        if run.worst_transition == point.worst_transition)
        if point.family == "side-shift":
            assert point.shift_travel > 0.0 and 0.0 < point.shift_stroke_p95 <= max(
                value for name, value in point.parameters if name == "stroke") + 1e-9
        else:
            assert point.shift_travel == 0.0 and point.shift_stroke_p95 == 0.0


def test_every_front_is_non_empty_its_knee_on_it_and_undominated(study):
    fronts = study.fronts()
    families = {front.family for front in fronts}
    assert families == {*ROBOT_ONLY, "side-shift", "robot only"}
    for front in fronts:
        assert front.points and front.knee in front.points
        members = ROBOT_ONLY if front.family == "robot only" else (front.family,)
        candidates = [point for point in study.points
                      if point.family in members and point.eligible]
        assert len(candidates) == front.candidates
        assert [candidates[i] for i in pareto_front(candidates, front.objectives)] == sorted(
            front.points, key=candidates.index)
        values = [getattr(point, front.objectives[0]) for point in front.points]
        assert values == sorted(values)


def test_the_json_round_trips(study):
    data = json.loads(json.dumps(study.to_json()))
    again = TradeoffStudy.from_json(data)
    assert again.to_json() == data
    assert [front.knee.label for front in again.fronts()] == [
        front.knee.label for front in study.fronts()]
    with pytest.raises(ValueError, match="not a tradeoff study"):
        TradeoffStudy.from_json({**data, "study": "robustness"})


def test_a_higher_preview_bandwidth_steers_harder_and_follows_the_noise(study):
    def validation(label, mount):
        (run,) = [run for run in study.runs if run.family == "preview" and run.label == label
                  and run.condition == "validation" and run.mount == mount]
        return run

    for mount in MOUNTS:
        soft, stiff = validation("ω 0.5 ζ 0.9", mount), validation("ω 2 ζ 0.9", mount)
        middle = validation("ω 1 ζ 0.9", mount)
        assert soft.steering_rate_rms < middle.steering_rate_rms < stiff.steering_rate_rms
        assert stiff.steering_rate_rms > RATE_GROWTH * soft.steering_rate_rms, mount
        assert stiff.worst_transition > WORST_GROWTH * soft.worst_transition, mount


def test_the_command_writes_its_files(tmp_path, capsys):
    out = str(tmp_path)
    assert main(["compare", "--study", "tradeoff", "--quick", "--out", out, "--quiet"]) == 0
    printed = capsys.readouterr().out
    for name in ("study_tradeoff_table.txt", "study_tradeoff.json", "study_tradeoff.png",
                 "study_tradeoff_checkpoint.jsonl"):
        assert os.path.getsize(os.path.join(out, name)) > 0, name
    document = json.load(open(os.path.join(out, "study_tradeoff.json"), encoding="utf-8"))
    assert document["study"] == "tradeoff" and document["quick"] is True
    table = open(os.path.join(out, "study_tradeoff_table.txt"), encoding="utf-8").read()
    assert table.strip() in printed
    for front in document["fronts"]:
        assert f"knee {front['knee_family']} {front['knee']}:" in table
    assert main(["compare", "--study", "tradeoff", "--quick", "--out", out, "--terrain",
                 "wet-soil"]) != 0
    assert "--terrain does not apply to --study tradeoff" in capsys.readouterr().err
