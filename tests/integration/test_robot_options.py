"""``--robot FILE`` and ``--model FILE`` on ``hitchtrack sweep`` and ``hitchtrack compare``.

The options parse into the library's robots, bad files are one-line errors, a non-nominal plant
changes the results, the nominal robot's file gives the results of no option to the bit, and a
sweep resumed with another robot does not take the old robot's rows from its checkpoint.
"""

from __future__ import annotations

import json
import math

import pytest

from hitchtrack.cli import main
from hitchtrack.cli_options import build_parser
from hitchtrack.experiments.running.sweep import SweepGrid, build_specs
from hitchtrack.io.paths import write_path_csv
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.robots import NOMINAL_ROBOT, Robot, robot_changes, save_robot

pytestmark = pytest.mark.slow

#: A short path with two curvature transitions (line → arc → line).
SHORT = Path.from_segments([Straight(10.0), Arc(radius=8.0, angle=0.6), Straight(10.0)])
#: A plant far from the nominal one: 1.4 s lag, 0.13 s dead time, 0.5° dead zone.
ODD = Robot(steering_time_constant=1.4, steering_dead_time=0.13,
            steering_deadband=math.radians(0.5))


@pytest.fixture
def files(tmp_path):
    """Robot files (nominal, odd, unknown key), a path file and a missing file's name."""
    nominal = tmp_path / "nominal.toml"
    nominal.write_text("steering_time_constant = 1.0\nwheelbase = 2.0\n", encoding="utf-8")
    odd = save_robot(tmp_path / "odd.json", ODD)
    unknown = tmp_path / "unknown.json"
    unknown.write_text('{"steering_lag": 1.2}', encoding="utf-8")
    path = tmp_path / "short.csv"
    write_path_csv(SHORT, path)
    return {"nominal": str(nominal), "odd": str(odd), "unknown": str(unknown),
            "path": str(path), "missing": str(tmp_path / "absent.json"), "dir": tmp_path}


def test_the_options_parse_on_sweep_and_compare():
    parser = build_parser()
    options = parser.parse_args(["sweep", "--controller", "backstepping", "--robot", "r.toml",
                                 "--model", "m.json"])
    assert (options.robot, options.model) == ("r.toml", "m.json")
    options = parser.parse_args(["compare", "--robot", "r.toml"])
    assert (options.robot, options.model) == ("r.toml", None)
    options = parser.parse_args(["sweep", "--controller", "backstepping"])
    assert (options.robot, options.model) == (None, None)
    with pytest.raises(SystemExit):
        parser.parse_args(["sweep", "--controller", "backstepping", "--robot", " "])


def test_the_grid_carries_the_robots_to_the_specs_and_the_model_lag_to_the_params():
    grid = SweepGrid(controller="preview", paths={"short": SHORT}, implements=(mount("RR"),),
                     robot=ODD, model=Robot(steering_time_constant=1.3))
    spec, = build_specs(grid)
    assert spec.robot == ODD and spec.model.steering_time_constant == 1.3
    assert spec.params.actuator_time_constant == 1.3
    nominal, = build_specs(SweepGrid(controller="preview", paths={"short": SHORT},
                                     implements=(mount("RR"),)))
    assert nominal.params.actuator_time_constant == NOMINAL_ROBOT.steering_time_constant
    # The checkpoint key names the plant and the model.
    assert len({spec.key(), nominal.key(),
                build_specs(SweepGrid(controller="preview", paths={"short": SHORT},
                                      implements=(mount("RR"),), model=ODD))[0].key()}) == 3
    with pytest.raises(TypeError, match="Robot"):
        SweepGrid(controller="preview", paths={"short": SHORT}, implements=(mount("RR"),),
                  robot="odd.json")
    assert robot_changes(ODD) == {"steering_time_constant": 1.4, "steering_dead_time": 0.13,
                                  "steering_deadband": math.radians(0.5)}
    assert robot_changes(NOMINAL_ROBOT) == {}


@pytest.mark.parametrize("command", [
    ["sweep", "--controller", "backstepping", "--paths", "validation", "--mount", "FL"],
    ["compare", "--mounts", "FL"],
    ["compare", "--study", "ablation"],
])
def test_bad_robot_files_are_one_line_errors(files, command, capsys):
    quiet = ["--quiet", *(["--no-figure"] if command[0] == "compare" else [])]
    assert main([*command, "--robot", files["missing"], *quiet]) == 2
    assert "absent.json" in capsys.readouterr().err
    assert main([*command, "--model", files["unknown"], *quiet]) == 2
    error = capsys.readouterr().err
    assert "unknown robot key(s) ['steering_lag']" in error and "unknown.json" in error


def test_robots_are_refused_by_the_studies_they_do_not_apply_to(files, capsys):
    assert main(["compare", "--study", "limit", "--robot", files["odd"], "--quiet"]) == 2
    assert "--robot and --model apply to compare and to --study" in capsys.readouterr().err


def _sweep_runs(files, name, *extra):
    out = files["dir"] / f"{name}.json"
    assert main(["sweep", "--controller", "backstepping", "--paths", files["path"], "--mount",
                 "FL", "RR", "--workers", "1", "--quiet", "--json", str(out), *extra]) == 0
    return json.loads(out.read_text(encoding="utf-8"))


def test_sweep_with_a_robot_file(files, capsys):
    plain = _sweep_runs(files, "plain")
    nominal = _sweep_runs(files, "nominal", "--robot", files["nominal"], "--model",
                          files["nominal"])
    odd = _sweep_runs(files, "odd", "--robot", files["odd"])
    assert nominal["runs"] == plain["runs"]  # the nominal file is no option, to the bit
    assert nominal["robot"] == plain["robot"] == nominal["model"]
    assert odd["robot"]["steering_dead_time"] == ODD.steering_dead_time
    assert odd["model"] == plain["model"]
    for before, after in zip(plain["runs"], odd["runs"]):
        assert after["status"] == before["status"] == "completed"
        assert abs(after["rmse"] - before["rmse"]) > 1e-3
    assert "plant steering_time_constant = 1.4" in capsys.readouterr().out


def test_a_sweep_resumed_with_another_robot_runs_again(files, capsys):
    checkpoint = files["dir"] / "runs.checkpoint.jsonl"
    first = _sweep_runs(files, "runs")
    assert len(checkpoint.read_text(encoding="utf-8").splitlines()) == 2
    capsys.readouterr()
    again = _sweep_runs(files, "runs", "--robot", files["odd"])
    assert "resuming" not in capsys.readouterr().err
    assert len(checkpoint.read_text(encoding="utf-8").splitlines()) == 4
    assert all(a["rmse"] != b["rmse"] for a, b in zip(first["runs"], again["runs"]))
    # The same robot again: every run from the checkpoint, the same rows.
    assert _sweep_runs(files, "runs", "--robot", files["odd"])["runs"] == again["runs"]
    assert len(checkpoint.read_text(encoding="utf-8").splitlines()) == 4


def _compare_runs(files, name, *extra):
    out = files["dir"] / f"{name}.json"
    assert main(["compare", "--mounts", "RR", "--quiet", "--no-figure", "--out",
                 str(files["dir"] / name), "--json", str(out), *extra]) == 0
    return json.loads(out.read_text(encoding="utf-8"))["runs"]


def test_compare_with_a_robot_file(files, capsys):
    plain = _compare_runs(files, "plain")
    assert _compare_runs(files, "nominal", "--robot", files["nominal"]) == plain
    odd = _compare_runs(files, "odd", "--robot", files["odd"])
    assert [row["controller"] for row in odd] == [row["controller"] for row in plain]
    for before, after in zip(plain, odd):
        assert abs(after["rmse"] - before["rmse"]) > 1e-3
    assert f", robot {files['odd']}" in capsys.readouterr().out
    # The controller built with the plant's wheelbase instead of the nominal one.
    longer = save_robot(files["dir"] / "longer.json", Robot(wheelbase=2.2))
    believed = _compare_runs(files, "believed", "--model", str(longer))
    assert all(abs(a["rmse"] - b["rmse"]) > 1e-4 for a, b in zip(plain, believed))


def test_a_study_with_a_robot_file(files):
    def study(name, *extra):
        out = files["dir"] / f"{name}.json"
        assert main(["compare", "--study", "ablation", "--workers", "1", "--quiet",
                     "--no-figure", "--out", str(files["dir"] / name), "--json", str(out),
                     *extra]) == 0
        return json.loads(out.read_text(encoding="utf-8"))["runs"]

    def errors(rows):
        return [(row["median"], row["iqr"], row["rmse"], row["max"], row["transition_max"])
                for row in rows]

    plain = study("plain")
    assert errors(study("nominal", "--robot", files["nominal"])) == errors(plain)
    odd = study("odd", "--robot", files["odd"])
    assert all(abs(a[2] - b[2]) > 1e-3 for a, b in zip(errors(plain), errors(odd)))


def test_the_scalar_observer_is_built_with_the_model_as_on_the_batch_engine():
    from hitchtrack.controllers.registry import paper_params
    from hitchtrack.experiments.running.runs import RunSpec, simulate_many
    from hitchtrack.experiments.studies.compare import run_case
    from hitchtrack.simulation import robot_options

    longer = Robot(wheelbase=2.2)
    implement = mount("FL")
    params = paper_params("backstepping", implement)
    batch, = simulate_many([RunSpec(SHORT, "short", "backstepping", implement, params=params,
                                    sideslip="observer", model=longer)], engine="batch")
    record, _ = run_case(SHORT, "backstepping", implement, params=params, sideslip="observer",
                         scenario_options=robot_options(None, longer))
    # The engines agree within 1e-6 m (tests/integration/test_batch_agreement.py) only when
    # both observers take the model's wheelbase.
    assert record.summary.rmse == pytest.approx(batch.rmse, abs=1e-6)
    nominal, _ = run_case(SHORT, "backstepping", implement, params=params, sideslip="observer",
                          scenario_options=robot_options(None, NOMINAL_ROBOT))
    assert abs(nominal.summary.rmse - batch.rmse) > 1e-4


def test_the_simulation_studies_take_the_robots_into_their_runs_and_caches(files):
    from hitchtrack.experiments.studies.simulation_studies import SimulationConditions

    odd = SimulationConditions(robot=ODD, model=Robot(steering_time_constant=1.2))
    assert odd.spec("short", SHORT, "predictive", mount("FL"), 1.0, 2.0).robot == ODD
    assert SimulationConditions.from_json(odd.to_json()) == odd
    assert odd.comparable() != SimulationConditions().comparable()
    assert "robot" not in SimulationConditions().to_json()  # nominal caches stay valid

    def study(name, *extra):
        out = files["dir"] / f"{name}.json"
        assert main(["compare", "--study", "horizon", "--quick", "--horizons", "2:3:1",
                     "--speeds", "1", "--mounts", "FL", "--training-paths", files["path"],
                     "--workers", "1", "--quiet", "--no-figure", "--out",
                     str(files["dir"] / name), "--json", str(out), *extra]) == 0
        return json.loads(out.read_text(encoding="utf-8"))["searches"]

    plain = study("plain")[0]["rmse_by_horizon"]
    assert study("nominal", "--robot", files["nominal"])[0]["rmse_by_horizon"] == plain
    odd_rmse = study("odd", "--robot", files["odd"])[0]["rmse_by_horizon"]
    assert odd_rmse.keys() == plain.keys()
    assert all(abs(odd_rmse[key] - plain[key]) > 1e-3 for key in plain)
