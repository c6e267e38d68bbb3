"""Grid searches (hitchtrack.experiments.running.grid_search), the equal tuning of every method
(…equal_tuning) and the tuned presets it ships (…parameter_sets)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from hitchtrack.controllers import (
    BACKSTEPPING_PRESETS,
    BacksteppingParams,
    PredictiveParams,
    PurePursuitParams,
    StanleyParams,
)
from hitchtrack.controllers.mpc import MPCParams
from hitchtrack.controllers.parameter_sets import (
    load_tuned_presets,
    parameter_set_params,
    params_from_json,
    params_to_json,
    tuned_params,
)
from hitchtrack.controllers.registry import CONTROLLERS, make_controller, paper_params
from hitchtrack.experiments.running.grid_search import (
    axis_value,
    expand_grid,
    extend_grid,
    grid_search,
    horizon_grid_search,
)
from hitchtrack.experiments.running.runs import RunOutcome
from hitchtrack.experiments.studies.equal_tuning import TUNED_CONTROLLERS, TUNING_GRIDS
from hitchtrack.params import ImplementPoint, mount, terrain
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.simulation import PoseSensor, Scenario, simulate

#: A short training path: straight, left arc, straight (about 26 m, 3 s to simulate per grid).
SHORT = {"short": Path.from_segments([Straight(8.0, name="L1"),
                                      Arc(radius=8.0, angle=math.pi / 4, name="C1"),
                                      Straight(12.0, name="L2")])}


def test_expand_grid_is_the_cartesian_product_in_order():
    base = BACKSTEPPING_PRESETS["expe3"]
    candidates = expand_grid(base, {"position_gain": (0.1, 0.2), "heading_gain": (0.5, 1.0, 2.0)})
    assert len(candidates) == 6
    assert [(c.position_gain, c.heading_gain) for c in candidates[:3]] == [
        (0.1, 0.5), (0.1, 1.0), (0.1, 2.0)]
    assert all(c.yaw_rate_source == base.yaw_rate_source for c in candidates)


@pytest.mark.parametrize("grid, message", [
    ({}, "at least one parameter axis"),
    ({"position_gain": ()}, "non-empty sequence"),
    ({"position_gain": "0.3"}, "non-empty sequence"),
    ({"convergence_rate": (0.1,)}, "has no parameter 'convergence_rate'"),
    ({"position_gain": (-1.0,)}, "position_gain must be > 0"),
])
def test_expand_grid_rejects_bad_grids(grid, message):
    with pytest.raises(ValueError, match=message):
        expand_grid(BACKSTEPPING_PRESETS["expe3"], grid)


def test_expand_grid_sets_tuple_components():
    base = MPCParams()
    candidates = expand_grid(base, {"input_weights[0]": (0.5, 2.0), "input_weights[1]": (3.0,)})
    assert [c.input_weights for c in candidates] == [(0.5, 3.0), (2.0, 3.0)]
    assert [axis_value(c, "input_weights[0]") for c in candidates] == [0.5, 2.0]
    with pytest.raises(ValueError, match="no component 2"):
        expand_grid(base, {"input_weights[2]": (1.0,)})
    with pytest.raises(ValueError, match="no component"):
        expand_grid(base, {"horizon_time[0]": (1.0,)})


def test_extend_grid_continues_the_spacing_beyond_an_edge_winner():
    grid = {"position_gain": (0.2, 0.4, 0.8), "heading_gain": (0.5, 1.0)}
    best = BacksteppingParams(position_gain=0.8, heading_gain=0.5)
    wider = extend_grid(grid, best, ("position_gain", "heading_gain"))
    assert wider["position_gain"] == (0.2, 0.4, 0.8, 1.6)  # geometric, upwards
    assert wider["heading_gain"] == (0.5, 1.0, 0.25)  # geometric, downwards
    # An axis with 0 grows arithmetically; the dataclass range stops a step (gain <= 10).
    time_grid = {"lookahead_time": (0.0, 0.5, 1.0)}
    assert extend_grid(time_grid, PurePursuitParams(lookahead_time=1.0),
                       ("lookahead_time",)) == {"lookahead_time": (0.0, 0.5, 1.0, 1.5)}
    capped = {"position_gain": (5.0, 10.0)}
    assert extend_grid(capped, BacksteppingParams(position_gain=10.0), ("position_gain",)) is None
    # A geometric step the dataclass rejects falls back to an arithmetic one (2.667 s is not a
    # multiple of the 0.1 s MPC step; 2.5 s is).
    horizon = {"horizon_time": (1.5, 2.0)}
    assert extend_grid(horizon, MPCParams(horizon_time=2.0), ("horizon_time",)) == {
        "horizon_time": (1.5, 2.0, 2.5)}
    # Winners inside the grid, and boolean axes, are left alone.
    assert extend_grid(grid, BacksteppingParams(position_gain=0.4, heading_gain=0.7),
                       ("position_gain",)) is None
    assert extend_grid({"curvature_feedforward": (False, True)}, StanleyParams(),
                       ("curvature_feedforward",)) is None


def test_expand_grid_needs_a_dataclass_instance():
    with pytest.raises(TypeError):
        expand_grid(BacksteppingParams, {"position_gain": (0.1,)})


def _pooled_rmse(controller, implement, params, paths):
    total, count = 0.0, 0
    for path in paths.values():
        scenario = Scenario(path=path, implement=implement)
        result = simulate(scenario, make_controller(controller, implement, params=params,
                                                    path=path))
        s = result.trace.implement_s
        errors = result.trace.implement_error[(s >= 0.0) & (s <= path.length)]
        total += float(np.sum(errors**2))
        count += errors.size
    return math.sqrt(total / count)


def test_grid_search_scores_every_candidate_and_picks_the_lowest(tmp_path):
    implement = mount("FL")
    grid = {"heading_gain": (0.3, 1.0, 2.0)}
    checkpoint = tmp_path / "tune.jsonl"
    search = grid_search("backstepping", implement, grid, paths=SHORT, checkpoint=checkpoint)
    assert search.axes == ("heading_gain",)
    assert list(search.values("heading_gain")) == [0.3, 1.0, 2.0]
    # Each score is the RMSE of an independent simulation of that candidate.
    for candidate, score in zip(search.candidates, search.rmse):
        assert score == pytest.approx(_pooled_rmse("backstepping", implement, candidate, SHORT),
                                      rel=1e-12)
    assert search.best_rmse == min(search.rmse)
    assert search.best == search.candidates[int(np.argmin(search.rmse))]
    assert search.failures == 0
    # Resuming from the checkpoint reruns nothing and gives the same scores.
    lines = checkpoint.read_text().splitlines()
    again = grid_search("backstepping", implement, grid, paths=SHORT, checkpoint=checkpoint)
    assert checkpoint.read_text().splitlines() == lines
    np.testing.assert_array_equal(again.rmse, search.rmse)


def test_grid_search_marks_a_winner_on_the_edge_of_its_grid():
    # A heading gain far too small cannot win, so the winner of (tiny, small, large) sits at
    # one end of the grid or in the middle; at_edge says which.
    search = grid_search("backstepping", mount("FL"), {"heading_gain": (0.05, 0.6, 1.2)},
                         paths=SHORT)
    best = search.best.heading_gain
    assert best != 0.05
    assert search.at_edge() == (("heading_gain",) if best == 1.2 else ())


def test_grid_search_counts_failed_candidates_as_infinite(monkeypatch):
    import hitchtrack.experiments.running.grid_search as grid_search_module

    real = grid_search_module.run_specs

    def fail_small_gains(specs, **options):
        outcomes = real(specs, **options)
        return [dataclasses.replace(outcome, status="diverged")
                if spec.params.heading_gain < 0.5 else outcome
                for spec, outcome in zip(specs, outcomes)]

    monkeypatch.setattr(grid_search_module, "run_specs", fail_small_gains)
    search = grid_search("backstepping", mount("FL"), {"heading_gain": (0.3, 1.0)}, paths=SHORT)
    assert math.isinf(search.rmse[0]) and math.isfinite(search.rmse[1])
    assert search.failures == 1
    assert search.best.heading_gain == 1.0


@pytest.mark.parametrize("kwargs, message", [
    ({"controller": "nope"}, "unknown controller"),
    ({"sideslip": "magic"}, "unknown sideslip source"),
    ({"speed": 0.0}, "speed must be"),
    ({"paths": {}}, "at least one training path"),
    ({"engine": "gpu"}, "engine must be one of"),
    ({"scenario_options": {"plant": "kinematic"}}, "does not support the scenario options"),
    ({"scenario_options": {"terrain": "moon"}}, "unknown terrain"),
    ({"scenario_options": {"terrain": dataclasses.replace(terrain("wet-soil"), slope=0.1)}},
     "must be one of the presets"),
    ({"scenario_options": {"sensor": PoseSensor(), "gnss_noise": (0.0, 0.0)}}, "not both"),
])
def test_grid_search_rejects_bad_arguments(kwargs, message):
    arguments = {"controller": "backstepping", "paths": SHORT, **kwargs}
    controller = arguments.pop("controller")
    with pytest.raises(ValueError, match=message):
        grid_search(controller, mount("FL"), {"heading_gain": (1.0,)}, **arguments)


@pytest.mark.parametrize("controller, grid", [
    ("backstepping", {"position_gain": (0.3, 0.8), "heading_gain": (0.6, 1.5)}),
    ("predictive", {"horizon_length": (1.0, 3.0), "heading_gain": (0.6, 1.5)}),
    ("lateral-servoing", {"proportional_gain": (0.25, 0.5)}),
])
def test_grid_search_scores_the_same_on_the_batch_and_the_scalar_engine(controller, grid):
    options = {"terrain": terrain("damp-grass"), "gnss_noise": (0.02, 0.0035), "seed": 3}
    searches = {engine: grid_search(controller, mount("RL"), grid, paths=SHORT,
                                    sideslip="observer", scenario_options=options,
                                    engine=engine)
                for engine in ("batch", "scalar")}
    np.testing.assert_allclose(searches["batch"].rmse, searches["scalar"].rmse, rtol=0,
                               atol=1e-6)
    for name in SHORT:
        np.testing.assert_allclose(searches["batch"].per_path_rmse[name],
                                   searches["scalar"].per_path_rmse[name], rtol=0, atol=1e-6)
    assert searches["batch"].best == searches["scalar"].best


def test_grid_search_passes_scenario_options_to_every_run(monkeypatch):
    import hitchtrack.experiments.running.grid_search as grid_search_module

    seen = []

    def record(specs, **options):
        seen.extend(specs)
        seen.append(options)
        return [RunOutcome("completed", 0.0, 0.0, 0.1, 0.2, (0.0,), 10, 0.1,
                           1.0, "batch")] * len(specs)

    monkeypatch.setattr(grid_search_module, "run_specs", record)
    search = grid_search("stanley", mount("FL"), {"gain": (1.0, 1.0, 2.0)}, paths=SHORT,
                         scenario_options={"terrain": terrain("dry-grass"), "tool": "weeder",
                                           "sensor": PoseSensor(0.02, 0.0035), "seed": 7},
                         engine="scalar", scheduler="tcp://somewhere:8786", workers=3)
    *specs, options = seen
    # The value listed twice is simulated once.
    assert [spec.params.gain for spec in specs] == [1.0, 2.0]
    assert {(spec.terrain, spec.tool, spec.gnss_noise, spec.seed) for spec in specs} == {
        ("dry-grass", "weeder", (0.02, 0.0035), 7)}
    assert options["engine"] == "scalar" and options["workers"] == 3
    assert options["scheduler"] == "tcp://somewhere:8786"
    np.testing.assert_allclose(search.rmse, [0.1, 0.1, 0.1])


def test_horizon_grid_search_is_the_predictive_grid_along_s_h():
    result = horizon_grid_search(mount("FL"), horizons=[0.5, 3.0], paths=SHORT)
    search = grid_search("predictive", mount("FL"), {"horizon_length": (0.5, 3.0)},
                         paths=SHORT)
    np.testing.assert_array_equal(result.rmse, search.rmse)
    assert result.best == search.best.horizon_length
    assert result.params == search.best


@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_params_json_round_trip(controller):
    params = paper_params(controller, mount("FL"))
    data = json.loads(json.dumps(params_to_json(params)))
    assert params_from_json(controller, data) == params


def test_params_from_json_rejects_unknown_keys_and_bad_values():
    with pytest.raises(ValueError, match="unknown StanleyParams key"):
        params_from_json("stanley", {"gain": 1.0, "gian": 2.0})
    with pytest.raises(ValueError, match="gain must be > 0"):
        params_from_json("stanley", {"gain": -1.0})
    restored = params_from_json("mpc", {"input_weights": [0.015, 10.0]})
    assert isinstance(restored, MPCParams) and restored.input_weights == (0.015, 10.0)


def test_tuning_grids_are_valid_for_their_controllers():
    for controller, grid in TUNING_GRIDS.items():
        candidates = expand_grid(paper_params(controller, mount("FL")), grid)
        assert len(candidates) == math.prod(len(values) for values in grid.values())


def test_shipped_presets_cover_every_mount_and_controller():
    document = load_tuned_presets()
    assert document["conditions"]["terrain"] == "damp-grass"
    assert document["conditions"]["sideslip"] == "observer"
    for name in ("FL", "FR", "RL", "RR"):
        implement = mount(name)
        for controller in TUNED_CONTROLLERS:
            if controller == "mpc" and not implement.is_front:
                with pytest.raises(ValueError, match="diverges with a rear mount"):
                    tuned_params(controller, implement)
                continue
            params = tuned_params(controller, implement)
            assert params == parameter_set_params(controller, implement, "tuned")
            entry = document["presets"][name][controller]
            assert math.isfinite(entry["rmse"]) and entry["rmse"] > 0.0
            # The winner is a candidate of its (possibly widened) grid, which contains the
            # published starting grid.
            for axis, values in entry["grid"].items():
                assert axis_value(params, axis) in [tuple(v) if isinstance(v, list) else v
                                                    for v in values], (name, controller, axis)
                assert set(document["grids"][controller][axis]) <= set(values)


def test_tuned_params_needs_a_named_mount():
    with pytest.raises(ValueError, match="no tuned parameters"):
        tuned_params("predictive", ImplementPoint(1.0, 0.2))


def test_tuned_params_are_the_shipped_winners():
    # The presets file is the tuning command's output: what tuned_params returns must be its
    # winners, field by field, in the controller's own parameter type.
    document = load_tuned_presets()
    expected_types = {"predictive": PredictiveParams, "stanley": StanleyParams}
    for name in ("FL", "RR"):
        for controller, kind in expected_types.items():
            params = tuned_params(controller, mount(name))
            assert type(params) is kind
            shipped = document["presets"][name][controller]["params"]
            assert params == params_from_json(controller, shipped), (name, controller)
            assert params != paper_params(controller, mount(name)), (name, controller)


def _neighbours(values, winner):
    ordered = list(values)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in ordered):
        ordered = sorted(ordered)
    at = ordered.index(winner)
    return tuple(ordered[max(0, at - 1):at + 2])


@pytest.mark.slow
@pytest.mark.parametrize("mount_name, controller", [
    ("FL", "predictive"), ("FL", "backstepping"), ("FL", "stanley"), ("RR", "predictive"),
])
def test_shipped_presets_are_what_the_tuning_finds(mount_name, controller):
    """The shipped winner scores what the file says and beats its grid neighbours.

    Fails when the simulator or a law changed without ``hitchtrack tune --write-presets``.
    """
    from hitchtrack.experiments.studies.equal_tuning import TUNING_CONDITIONS
    from hitchtrack.params import terrain

    entry = load_tuned_presets()["presets"][mount_name][controller]
    winner = tuned_params(controller, mount(mount_name))
    options = {"terrain": terrain(TUNING_CONDITIONS["terrain"])}
    for axis, values in entry["grid"].items():
        value = axis_value(winner, axis)
        search = grid_search(controller, mount(mount_name), {axis: _neighbours(values, value)},
                             base_params=winner, sideslip=TUNING_CONDITIONS["sideslip"],
                             speed=TUNING_CONDITIONS["speed"], scenario_options=options,
                             workers=1)
        scores = dict(zip(search.values(axis).tolist(), search.rmse.tolist()))
        assert scores[value] == pytest.approx(entry["rmse"], rel=1e-6), axis
        assert scores[value] == min(scores.values()), (axis, scores)


def test_tune_controllers_widens_edge_grids(tmp_path):
    from hitchtrack.experiments.studies.equal_tuning import tune_controllers
    from hitchtrack.reports.results import format_tuning_table

    grids = {"backstepping": {"heading_gain": (0.05, 0.1)}}
    run = tune_controllers(mounts=("FL", "RR"), controllers=("backstepping",),
                           grids=grids, paths=SHORT, closed_form_extensions=2,
                           terrain_name="wet-soil", sideslip="none",
                           checkpoint=tmp_path / "c.jsonl")
    labels = [(s.implement.label(), s.controller) for s in run.searches]
    assert labels == [("FL", "backstepping"), ("RR", "backstepping")]
    assert run.skipped == {}
    for search in run.searches:
        # 0.1 wins against 0.05, so the grid grew twice (0.2, 0.4), and no further.
        assert search.grid()["heading_gain"] == (0.05, 0.1, 0.2, 0.4)
    document = json.loads(json.dumps(run.to_json()))
    assert document["conditions"] == {"terrain": "wet-soil", "sideslip": "none", "speed": 1.0,
                                      "paths": ["short"]}
    entry = document["presets"]["FL"]["backstepping"]
    assert entry["grid"]["heading_gain"] == [0.05, 0.1, 0.2, 0.4]
    # The starting grids recorded are the ones searched, not the defaults.
    assert document["grids"]["backstepping"] == {"heading_gain": [0.05, 0.1]}
    assert entry["candidates"] == 4
    assert "heading_gain" in format_tuning_table(run)
    # Still on the edge after the two widenings allowed: reported as the cap.
    assert entry["extensions"] == 2
    assert entry["edge_reasons"] == {"heading_gain": "cap: high edge 0.4 after 2 widenings "
                                                     "(limit 2)"}
    assert "heading_gain (cap)" in format_tuning_table(run)
    # The presets file it writes is read back by tuned_params.
    file = tmp_path / "presets.json"
    file.write_text(json.dumps(document))
    restored = tuned_params("backstepping", mount("FL"), file=file)
    assert restored == run.searches[0].best
    with pytest.raises(ValueError, match="no tuned parameters"):
        tuned_params("predictive", mount("FL"), file=file)


@pytest.mark.mpc
def test_tune_controllers_tunes_the_mpc_in_front_and_skips_it_at_the_rear(tmp_path):
    pytest.importorskip("casadi")
    from hitchtrack.experiments.studies.equal_tuning import tune_controllers
    from hitchtrack.reports.results import format_tuning_table

    run = tune_controllers(mounts=("FL", "RR"), controllers=("mpc",),
                           grids={"mpc": {"horizon_time": (1.0,)}}, paths=SHORT,
                           max_extensions=0, terrain_name="wet-soil", sideslip="none")
    assert [(s.implement.label(), s.controller) for s in run.searches] == [("FL", "mpc")]
    assert "diverges with a rear mount" in run.skipped["RR/mpc"]
    assert run.to_json()["skipped"] == run.skipped
    assert "not tuned: RR/mpc" in format_tuning_table(run)


def _synthetic_search(optimum):
    """A stand-in for grid_search: RMSE = |log(value / optimum)| along the single axis."""
    from hitchtrack.experiments.running.grid_search import GridSearch

    def search(controller, implement, grid, **options):
        candidates = expand_grid(paper_params(controller, implement), grid)
        (axis,) = grid
        rmse = np.asarray([abs(math.log(axis_value(c, axis) / optimum)) for c in candidates])
        return GridSearch(controller=controller, implement=implement, axes=(axis,),
                          candidates=tuple(candidates), rmse=rmse, per_path_rmse={})

    return search


def test_tune_controllers_widens_closed_form_grids_until_no_winner_is_on_an_edge(monkeypatch):
    import hitchtrack.experiments.studies.equal_tuning as equal_tuning

    monkeypatch.setattr(equal_tuning, "grid_search", _synthetic_search(optimum=0.7))
    grids = {"backstepping": {"heading_gain": (0.05, 0.1)},
             "pure-pursuit": {"lookahead_distance": (0.05, 0.1)}}
    run = equal_tuning.tune_controllers(mounts=("FL",),
                                        controllers=("backstepping", "pure-pursuit"),
                                        grids=grids, paths=SHORT)
    backstepping, pursuit = run.searches
    # Ratio 2 beyond the edge: 0.2, 0.4, 0.8 (wins, on the edge), 1.6 (0.8 now inside): stop.
    assert backstepping.grid()["heading_gain"] == (0.05, 0.1, 0.2, 0.4, 0.8, 1.6)
    assert backstepping.best.heading_gain == 0.8 and backstepping.at_edge() == ()
    assert run.extensions["FL/backstepping"] == 4
    assert "FL/backstepping" not in run.edge_notes
    # Pure pursuit has no batch kernel: it keeps the cap of MAX_EXTENSIONS widenings.
    assert run.extensions["FL/pure-pursuit"] == equal_tuning.MAX_EXTENSIONS == 2
    assert pursuit.grid()["lookahead_distance"] == (0.05, 0.1, 0.2, 0.4)
    assert run.edge_notes["FL/pure-pursuit"]["lookahead_distance"].startswith(
        "cap: high edge 0.4")
    document = run.to_json()
    assert document["closed_form_extensions"] == equal_tuning.CLOSED_FORM_EXTENSIONS
    assert document["presets"]["FL"]["backstepping"]["edge_reasons"] == {}


def test_tune_controllers_reports_a_winner_on_a_bound_of_its_range(monkeypatch):
    import hitchtrack.experiments.studies.equal_tuning as equal_tuning
    from hitchtrack.reports.results import format_tuning_table

    monkeypatch.setattr(equal_tuning, "grid_search", _synthetic_search(optimum=50.0))
    run = equal_tuning.tune_controllers(mounts=("RR",), controllers=("backstepping",),
                                        grids={"backstepping": {"position_gain": (2.5, 5.0)}},
                                        paths=SHORT)
    (search,) = run.searches
    # 10 is accepted, 20 and 15 are not (position_gain <= 10): the widening stops there.
    assert search.grid()["position_gain"] == (2.5, 5.0, 10.0)
    note = run.edge_notes["RR/backstepping"]["position_gain"]
    assert note.startswith("bound: high edge 10: BacksteppingParams rejects the next value 20")
    assert "<= 10" in note
    table = format_tuning_table(run)
    assert "position_gain (bound)" in table and "on an edge: RR/backstepping" in table
    entry = run.to_json()["presets"]["RR"]["backstepping"]
    assert entry["edge_reasons"]["position_gain"] == note and entry["extensions"] == 1


def test_tune_command_parses_engine_scheduler_and_extension_flags():
    from hitchtrack.cli import build_parser

    options = build_parser().parse_args(["tune", "--engine", "batch", "--scheduler",
                                         "tcp://host:8786", "--closed-form-extensions", "3",
                                         "--max-extensions", "1"])
    assert (options.engine, options.scheduler) == ("batch", "tcp://host:8786")
    assert (options.closed_form_extensions, options.max_extensions) == (3, 1)
    defaults = build_parser().parse_args(["tune"])
    assert defaults.engine == "auto" and defaults.scheduler is None
    with pytest.raises(SystemExit):
        build_parser().parse_args(["tune", "--engine", "gpu"])


def test_tune_controllers_rejects_bad_arguments():
    from hitchtrack.experiments.studies.equal_tuning import tune_controllers

    with pytest.raises(ValueError, match="no tuning grid"):
        tune_controllers(controllers=("backstepping",), grids={}, paths=SHORT)
    with pytest.raises(ValueError, match="unknown controller"):
        tune_controllers(controllers=("nope",), paths=SHORT)
    with pytest.raises(ValueError, match="unknown mount"):
        tune_controllers(mounts=("XX",), paths=SHORT)
    with pytest.raises(ValueError, match="max_extensions"):
        tune_controllers(max_extensions=-1, paths=SHORT)
    with pytest.raises(ValueError, match="closed_form_extensions"):
        tune_controllers(closed_form_extensions=1.5, paths=SHORT)


def test_plot_tuning_draws_one_panel_per_controller(tmp_path):
    from hitchtrack.experiments.studies.equal_tuning import tune_controllers
    from hitchtrack.plots import plot_tuning

    run = tune_controllers(mounts=("FL",), controllers=("backstepping", "stanley"),
                           grids={"backstepping": {"heading_gain": (0.6, 1.0)},
                                  "stanley": {"gain": (1.0, 2.0)}},
                           paths=SHORT, max_extensions=0, sideslip="none")
    handle = plot_tuning(run)
    assert set(handle.axes) == {"backstepping", "stanley"}
    assert len(handle.axes["stanley"].lines) == 1
    handle.save(str(tmp_path / "tune.png"))
    assert (tmp_path / "tune.png").stat().st_size > 5_000


@pytest.mark.slow
def test_tune_command_writes_table_presets_and_figure(tmp_path, capsys):
    from hitchtrack.cli import main

    target = tmp_path / "mine.json"
    assert main(["tune", "--controllers", "backstepping", "--mounts", "FL",
                 "--closed-form-extensions", "0", "--engine", "batch", "--out", str(tmp_path),
                 "--write-presets", str(target), "--quiet", "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "backstepping" in printed and "125 runs" in printed
    document = json.loads(target.read_text())
    assert document == json.loads((tmp_path / "tuned_presets.json").read_text())
    assert document["presets"]["FL"]["backstepping"]["candidates"] == 25
    assert (tmp_path / "tune.png").stat().st_size > 5_000
    assert (tmp_path / "tune_checkpoint.jsonl").read_text().count("\n") == 125
    assert tuned_params("backstepping", mount("FL"), file=target) is not None


def test_every_registered_controller_has_its_parameter_sets():
    from hitchtrack.controllers.parameter_sets import PARAMETERISED_CONTROLLERS, field_params

    assert set(PARAMETERISED_CONTROLLERS) == set(CONTROLLERS)
    for name in CONTROLLERS:
        for implement in (mount("FL"), mount("RR")):
            assert dataclasses.is_dataclass(paper_params(name, implement))
            assert type(field_params(name, implement)) is type(paper_params(name, implement))
    with pytest.raises(ValueError, match="unknown controller"):
        parameter_set_params("nope", mount("FL"), "field")
    with pytest.raises(ValueError, match="parameter_set must be"):
        parameter_set_params("predictive", mount("FL"), "best")
