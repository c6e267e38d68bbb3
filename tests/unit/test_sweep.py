"""hitchtrack sweep: ranges, specs, output schema, checkpoint resume, CLI on a tiny grid."""

from __future__ import annotations

import csv
import json

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.running import sweep as sweep_module
from hitchtrack.experiments.running.runs import RunOutcome
from hitchtrack.experiments.running.sweep import (
    SWEEP_COLUMNS,
    SweepGrid,
    build_specs,
    default_checkpoint,
    implement_grid,
    parse_range,
    run_specs,
    run_sweep,
)
from hitchtrack.io.paths import write_path_csv
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.reports.sweeps import write_rows_csv


def tiny_path() -> Path:
    return Path.from_segments([Straight(10), Arc(radius=8, angle=0.6), Straight(10)])


def tiny_grid(**changes) -> SweepGrid:
    options = dict(controller="predictive", paths={"tiny": tiny_path()},
                   implements=(mount("FL"),), speeds=(1.0,), horizons=(2.0, 3.0))
    options.update(changes)
    return SweepGrid(**options)


@pytest.mark.parametrize("text, expected", [
    ("1", (1.0,)),
    ("0:1:0.25", (0.0, 0.25, 0.5, 0.75, 1.0)),
    ("-3:3:3", (-3.0, 0.0, 3.0)),
    ("3:1:-1", (3.0, 2.0, 1.0)),
    ("2:2:0.5", (2.0,)),
])
def test_parse_range_values(text, expected):
    assert parse_range(text) == expected


def test_parse_range_is_exact_decimal():
    values = parse_range("0.5:3:0.01")
    assert len(values) == 251
    assert values[0] == 0.5 and values[-1] == 3.0
    assert all(repr(value) == repr(round(value, 2)) for value in values)
    assert 2.99 in values and 0.51 in values
    assert len(parse_range("-3:3:0.25")) == 25


def test_parse_range_integers():
    assert parse_range("0:4:2", integer=True) == (0, 2, 4)
    with pytest.raises(ValueError, match="whole numbers"):
        parse_range("0:1:0.5", integer=True)


@pytest.mark.parametrize("text, message", [
    ("a", "not a number"),
    ("1:2", "start:stop:step"),
    ("1:2:0", "zero"),
    ("1:2:-0.5", "never reaches"),
    ("0:1:0.3", "whole number of steps"),
    ("0:1:1e-7", "more than"),
    ("nan", "finite"),
])
def test_parse_range_errors(text, message):
    with pytest.raises(ValueError, match=message):
        parse_range(text)


def test_build_specs_order_and_params():
    grid = tiny_grid(implements=implement_grid((2.0, -2.0), (0.5,)), speeds=(0.5, 1.0),
                     seeds=(0, 1))
    specs = build_specs(grid)
    assert len(specs) == grid.size == 1 * 2 * 2 * 2 * 2
    assert [s.implement.forward for s in specs[:8]] == [2.0] * 8
    assert {s.horizon_length for s in specs} == {2.0, 3.0}
    assert {s.sideslip for s in specs} == {"observer"}
    assert all(s.params.convergence_rate == 0.15 and s.params.heading_gain == 0.6
               for s in specs)
    assert len({s.key() for s in specs}) == len(specs)


def test_grid_errors():
    with pytest.raises(ValueError, match="predictive law only"):
        tiny_grid(controller="backstepping")
    with pytest.raises(ValueError, match="unknown controller"):
        tiny_grid(controller="nope")
    with pytest.raises(ValueError, match="at least one value of speeds"):
        tiny_grid(speeds=())
    with pytest.raises(ValueError, match="horizons"):
        tiny_grid(horizons=(0.0,))


def test_default_checkpoint():
    assert default_checkpoint(None, "out/runs.csv") == "out/runs.checkpoint.jsonl"
    assert default_checkpoint("a/b.json", "c.csv") == "a/b.checkpoint.jsonl"
    assert default_checkpoint(None, None) is None


def _fake_rows(specs, engine, threads, fake=None):
    return [(fake or _fake_outcome)(spec, engine) for spec in specs]


def _fake_outcome(spec, engine):
    return RunOutcome("completed", 0.01 * spec.horizon_length, 0.02, 0.03, 0.1, (0.05, 0.06),
                      100, 0.09, 20.0, "scalar").to_dict()


def test_checkpoint_resume_runs_nothing_twice(tmp_path, monkeypatch):
    calls = []

    def counted(spec, engine):
        calls.append(spec.key())
        return _fake_outcome(spec, engine)

    monkeypatch.setattr(sweep_module, "_outcome_rows",
                        lambda specs, engine, threads: _fake_rows(specs, engine, threads,
                                                                  counted))
    checkpoint = tmp_path / "runs.checkpoint.jsonl"
    specs = build_specs(tiny_grid(horizons=(1.0, 2.0, 3.0, 4.0)))
    first = run_specs(specs[:2], checkpoint=checkpoint)
    with open(checkpoint, "a", encoding="utf-8") as stream:
        stream.write('{"key": "cut by an interrup')  # an interrupted write
    assert len(calls) == 2
    again = run_specs(specs, checkpoint=checkpoint)
    assert len(calls) == 4 and len(set(calls)) == 4
    assert again[:2] == first
    run_specs(specs, checkpoint=checkpoint)
    assert len(calls) == 4


def test_chunks_take_the_runs_path_by_path_and_outcomes_keep_the_spec_order(monkeypatch):
    chunks = []

    def recorded(specs, engine, threads):
        chunks.append([spec.path_name for spec in specs])
        return _fake_rows(specs, engine, threads)

    monkeypatch.setattr(sweep_module, "_outcome_rows", recorded)
    other = Path.from_segments([Straight(6), Arc(radius=-9, angle=0.5), Straight(6)])
    grid = tiny_grid(paths={"a": tiny_path(), "b": other, "c": tiny_path()},
                     horizons=(1.0, 2.0, 3.0, 4.0, 5.0))
    by_path = build_specs(grid)                    # path after path
    specs = [spec for trio in zip(by_path[:5], by_path[5:10], by_path[10:]) for spec in trio]
    assert [spec.path_name for spec in specs[:3]] == ["a", "b", "c"]
    outcomes = run_specs(specs, chunk_size=4, progress=False)
    assert [outcome.median for outcome in outcomes] == pytest.approx(
        [0.01 * spec.horizon_length for spec in specs])
    order = [name for chunk in chunks for name in chunk]
    assert order == sorted(order, key=["a", "b", "c"].index)  # path by path, first seen first
    assert sum(len(chunk) for chunk in chunks) == len(specs)


def test_json_and_csv_schema(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "_outcome_rows", _fake_rows)
    result = run_sweep(tiny_grid())
    rows = result.to_json()["runs"]
    assert len(rows) == 2
    assert tuple(rows[0]) == SWEEP_COLUMNS
    assert rows[0]["horizon_length"] == 2.0 and rows[0]["transition_max"] == [0.05, 0.06]
    file = tmp_path / "runs.csv"
    write_rows_csv(rows, file)
    with open(file, encoding="utf-8") as stream:
        read = list(csv.DictReader(stream))
    assert tuple(read[0]) == SWEEP_COLUMNS
    assert read[0]["transition_max"] == "0.05;0.06"
    assert float(read[1]["horizon_length"]) == 3.0


def test_cli_sweep_tiny_grid_and_resume(tmp_path, monkeypatch, capsys):
    calls = []

    def counted(spec, engine):
        calls.append(spec.key())
        return _fake_outcome(spec, engine)

    monkeypatch.setattr(sweep_module, "_outcome_rows",
                        lambda specs, engine, threads: _fake_rows(specs, engine, threads,
                                                                  counted))
    path_file = tmp_path / "tiny.csv"
    write_path_csv(tiny_path(), path_file)
    out = tmp_path / "runs.json"
    arguments = ["sweep", "--controller", "predictive", "--paths", str(path_file),
                 "--implements", "-2:2:2", "0.5", "--horizons", "2:3:1", "--workers", "1",
                 "--json", str(out), "--csv", str(tmp_path / "runs.csv"), "--quiet"]
    assert main(arguments) == 0
    assert len(calls) == 6
    data = json.loads(out.read_text(encoding="utf-8"))
    assert len(data["runs"]) == 6
    assert {row["implement_forward"] for row in data["runs"]} == {-2.0, 0.0, 2.0}
    assert {row["path"] for row in data["runs"]} == {"tiny"}
    assert (tmp_path / "runs.checkpoint.jsonl").exists()
    assert "hitchtrack sweep: predictive" in capsys.readouterr().out
    assert main(arguments) == 0
    assert len(calls) == 6  # every run came from the checkpoint


def test_cli_sweep_errors(capsys):
    assert main(["sweep", "--controller", "backstepping", "--paths", "validation",
                 "--horizons", "1:2:1"]) == 2
    assert "predictive law only" in capsys.readouterr().err
    assert main(["sweep", "--controller", "predictive", "--paths", "validation",
                 "--speeds", "1:2:0.3"]) == 2
    assert "whole number of steps" in capsys.readouterr().err
