"""The simulation studies (horizon, speed, offsets) on tiny grids through the CLI."""

from __future__ import annotations

import json
import math

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.simulation_studies import (
    HorizonStudy,
    read_horizon_study,
    run_offsets_study,
)
from hitchtrack.io.paths import write_path_csv
from hitchtrack.paths import Arc, Path, Straight

pytestmark = pytest.mark.slow

ROW_KEYS = {"study", "controller", "path", "implement_forward", "implement_left", "speed",
            "horizon_length", "seed", "status", "median", "iqr", "rmse", "max",
            "transition_max"}


def gentle() -> Path:
    return Path.from_segments([Straight(10), Arc(radius=8, angle=0.6), Straight(10)])


def tight() -> Path:
    return Path.from_segments([Straight(10), Arc(radius=3, angle=0.6), Straight(10)])


@pytest.fixture
def path_file(tmp_path):
    file = tmp_path / "gentle.csv"
    write_path_csv(gentle(), file)
    return str(file)


def _run(tmp_path, study, path_file, *extra):
    out = tmp_path / "out"
    json_file = tmp_path / f"{study}.json"
    arguments = ["compare", "--study", study, "--quick", "--horizons", "1:3:1", "--offsets",
                 "-2:2:2", "--out", str(out), "--json", str(json_file), "--training-paths",
                 path_file, "--workers", "1", "--quiet", *extra]
    assert main(arguments) == 0
    assert (out / f"study_{study}_table.txt").exists()
    assert (out / f"study_{study}.png").stat().st_size > 0
    return json.loads(json_file.read_text(encoding="utf-8")), out


def test_horizon_study(tmp_path, path_file):
    data, out = _run(tmp_path, "horizon", path_file, "--mounts", "FL", "RR", "--speeds", "1")
    assert data["study"] == "horizon"
    assert len(data["runs"]) == 2 * 3  # mounts × horizons × 1 path
    assert ROW_KEYS <= set(data["runs"][0])
    search = data["searches"][0]
    assert set(search["rmse_by_horizon"]) == {"1.0", "2.0", "3.0"}
    assert search["optimal_horizon"] in (1.0, 2.0, 3.0)
    assert {"near_optimal", "near_optimal_width", "at_edge"} <= set(search)
    study = HorizonStudy.from_json(data)
    assert study.optimal_horizon("FL", 1.0) == search["optimal_horizon"]
    caches = list(out.glob("study_horizon_cache_*.json"))
    assert len(caches) == 1
    assert read_horizon_study(caches[0]).searches == study.searches


def test_speed_study_reuses_horizon_study(tmp_path, path_file):
    _run(tmp_path, "horizon", path_file, "--mounts", "FL", "RR", "--speeds", "1")
    data, _ = _run(tmp_path, "speed", path_file, "--mounts", "FL", "RR", "--speeds", "1",
                   "--paths", path_file)
    assert data["study"] == "speed"
    assert {row["controller"] for row in data["runs"]} == {
        "predictive", "backstepping", "lateral-servoing"}
    assert len(data["runs"]) == 3 * 2  # controllers × mounts × 1 speed × 1 path
    assert ROW_KEYS <= set(data["runs"][0])
    groups = {(row["controller"], row["group"]) for row in data["aggregates"]}
    assert ("predictive", "front") in groups and ("predictive", "rear") in groups
    predictive = [row for row in data["runs"] if row["controller"] == "predictive"]
    optima = {(s["implement_forward"], s["speed"]): s["optimal_horizon"]
              for s in data["optimal_horizons"]}
    for row in predictive:
        assert row["horizon_length"] == optima[(row["implement_forward"], row["speed"])]


def test_offsets_study_cli(tmp_path, path_file):
    data, _ = _run(tmp_path, "offsets", path_file, "--paths", path_file, "--no-baselines",
                   "--horizons", "2:3:1")
    assert data["study"] == "offsets"
    assert len(data["cells"]) == 9
    assert {(c["implement_forward"], c["implement_left"]) for c in data["cells"]} == {
        (s, y) for s in (-2.0, 0.0, 2.0) for y in (-2.0, 0.0, 2.0)}
    assert ROW_KEYS <= set(data["runs"][0])


def test_offsets_marks_h5(tmp_path):
    from hitchtrack.plots.sweeps import plot_offsets_study
    from hitchtrack.reports.sweeps import format_offsets_table

    paths = {"tight": tight()}
    study = run_offsets_study(forward=(0.0, 3.0), left=(0.0,), paths=paths,
                              training_paths={"gentle": gentle()}, horizons=(2.0, 3.0),
                              baselines=("backstepping",))
    cells = {(c["controller"], c["implement_forward"]): c for c in study.cells()}
    assert cells[("predictive", 3.0)]["status"] == "h5"
    assert cells[("backstepping", 3.0)]["status"] == "h5"
    assert cells[("predictive", 3.0)]["statuses"] == {"h5": 1}
    assert cells[("predictive", 0.0)]["status"] == "completed"
    rows = study.to_json()["runs"]
    assert [r["status"] for r in rows if r["implement_forward"] == 3.0] == ["h5", "h5"]
    assert "H5" in format_offsets_table(study)
    plot_offsets_study(study).save(str(tmp_path / "offsets.png"))


def test_coarse_to_fine_search_scores_fewer_horizons_and_finds_the_grid_optimum():
    from hitchtrack.experiments.running.sweep import parse_range
    from hitchtrack.experiments.studies.simulation_studies import search_horizons
    from hitchtrack.params import ImplementPoint
    from hitchtrack.paths.library import training_paths

    paths = dict(list(training_paths().items())[:2])
    grid = parse_range("1:3:0.1")
    point = [ImplementPoint(0.0, 0.0)]
    full = search_horizons(point, (1.0,), paths=paths, horizons=grid, wide_horizons=())
    fast = search_horizons(point, (1.0,), paths=paths, horizons=grid, wide_horizons=(),
                           coarse_step=0.5)
    scored = [h for h, rmse in zip(grid, fast.searches[0].rmse) if not math.isnan(rmse)]
    coarse = {1.0, 1.5, 2.0, 2.5, 3.0}
    best = fast.searches[0].optimal_horizon
    score = dict(zip(grid, fast.searches[0].rmse))
    centre = min(coarse, key=lambda h: score[h])
    assert coarse <= set(scored) and len(scored) < len(grid)
    assert all(h in coarse or abs(h - centre) <= 0.5 + 1e-9 for h in scored)
    assert best == full.searches[0].optimal_horizon
    assert fast.searches[0].optimal_rmse == full.searches[0].optimal_rmse


def test_reproduce_form_reuses_the_horizon_study_in_memory_and_keeps_no_cache(tmp_path):
    from hitchtrack.experiments.studies.reproduce import simulation_outcome
    from hitchtrack.experiments.studies.simulation_studies import (
        run_simulation_study,
        study_grid,
    )

    grid = study_grid(quick=True, horizons=(1.0, 2.0), speeds=(1.0,))
    training = {"gentle": gentle()}
    horizon = run_simulation_study("horizon", tmp_path, grid=grid, mounts=("FL",),
                                   training_paths=training, cache=False)
    assert horizon.cache is None and horizon.training_paths == ("gentle",)
    assert horizon.runs == 2  # 1 mount × 1 speed × 2 s_h × 1 path
    speed = run_simulation_study("speed", tmp_path, grid=grid, mounts=("FL",),
                                 training_paths=training, paths={"tight": tight()},
                                 horizons_from=horizon.result, cache=False, baselines=())
    assert speed.runs == 1  # the evaluation run only: s_h* is the horizon study's
    assert speed.result.horizons.searches == horizon.result.searches
    assert not list(tmp_path.glob("study_horizon_cache_*.json"))
    outcome = simulation_outcome(speed)
    assert (outcome.name, outcome.runs) == ("speed", 1)
    assert outcome.data["conditions"]["training_paths"] == ["gentle"]
    assert outcome.data["runs"] == speed.result.to_json()["runs"]
