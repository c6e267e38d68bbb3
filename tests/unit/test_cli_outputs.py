"""What the commands write and say: real file names, destinations checked first, one mode and
symlink rule, honest summaries, one default controller and one steering rate limit."""

from __future__ import annotations

import importlib
import json
import os
import stat

import pytest

import hitchtrack.cli as cli
from hitchtrack.cli import main
from hitchtrack.cli_options import PATH_FORMS, build_parser

# A cheap command with all three kinds of output.
PATHS = ["paths", "--set", "validation"]


def _fail_if_called(*_args, **_kwargs):
    raise AssertionError("the computation ran before the output destinations were checked")


@pytest.fixture
def umask_027():
    previous = os.umask(0o027)
    try:
        yield 0o640
    finally:
        os.umask(previous)


# ---- figure names --------------------------------------------------------------------------


def test_a_figure_name_without_extension_prints_the_file_written(tmp_path, capsys):
    target = tmp_path / "adir"
    assert main([*PATHS, "--plot", str(target)]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "adir.png").is_file() and not target.exists()
    assert f"wrote {target}.png" in out


def test_an_unknown_figure_format_is_an_error_before_computing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("hitchtrack.io.paths.format_path_table", _fail_if_called)
    assert main([*PATHS, "--plot", str(tmp_path / "run.xyz")]) == 2
    assert "unknown figure format '.xyz'" in capsys.readouterr().err


# ---- empty names ---------------------------------------------------------------------------


def test_an_empty_simulate_path_is_an_error():
    with pytest.raises(SystemExit) as stop:
        main(["simulate", "--controller", "predictive", "--mount", "RR", "--path", ""])
    assert stop.value.code == 2


@pytest.mark.parametrize("arguments", [
    [*PATHS, "--json", ""],
    [*PATHS, "--plot", ""],
    [*PATHS, "--geojson", ""],
    ["sweep", "--controller", "backstepping", "--mount", "FL", "--paths", "validation",
     "--csv", ""],
    ["compare", "--out", ""],
])
def test_an_empty_output_name_is_an_error(arguments, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("hitchtrack.experiments.running.sweep.run_sweep",
                        _fail_if_called)
    monkeypatch.setattr(importlib.import_module("hitchtrack.experiments.studies.compare"),
                        "compare",
                        _fail_if_called)
    assert main(arguments) == 2
    assert "an empty name is not a" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


# ---- destinations checked before computing --------------------------------------------------


def test_a_json_that_is_a_folder_fails_before_computing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(importlib.import_module("hitchtrack.experiments.studies.compare"),
                        "compare",
                        _fail_if_called)
    folder = tmp_path / "results"
    folder.mkdir()
    assert main(["compare", "--out", str(tmp_path / "out"), "--json", str(folder)]) == 2
    err = capsys.readouterr().err
    assert f"--json: '{folder}' is a folder, not a file" in err
    assert ".tmp-" not in err


def test_an_out_that_is_a_file_fails_before_computing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(importlib.import_module("hitchtrack.experiments.studies.compare"),
                        "compare",
                        _fail_if_called)
    taken = tmp_path / "taken"
    taken.write_text("x", encoding="utf-8")
    assert main(["compare", "--out", str(taken)]) == 2
    assert f"--out: '{taken}' is a file, not a folder" in capsys.readouterr().err
    assert main(["compare", "--out", str(taken / "below")]) == 2
    assert "is not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("command", [
    ["compare"], ["compare", "--study", "speed"], ["tune"], ["reproduce", "--out", "OUT"],
    ["sweep", "--controller", "backstepping"],
])
@pytest.mark.parametrize("workers", ["0", "-5", "two"])
def test_workers_must_be_at_least_one(command, workers, tmp_path, capsys):
    arguments = [item.replace("OUT", str(tmp_path)) for item in command]
    with pytest.raises(SystemExit) as stop:
        main([*arguments, "--workers", workers])
    assert stop.value.code == 2
    assert "expected a whole number >= 1" in capsys.readouterr().err


# ---- one rule for every output file ---------------------------------------------------------


def test_every_output_gets_the_umask_mode(tmp_path, umask_027):
    files = [tmp_path / "p.json", tmp_path / "p.png", tmp_path / "p.geojson"]
    assert main([*PATHS, "--json", str(files[0]), "--plot", str(files[1]), "--geojson",
                 str(files[2]), "--origin", "45", "3"]) == 0
    for file in files:
        assert stat.S_IMODE(file.stat().st_mode) == umask_027, file
    from hitchtrack.io.outputs import write_text_atomic
    from hitchtrack.reports.sweeps import write_rows_csv

    write_rows_csv([{"a": 1}], tmp_path / "rows.csv")
    write_text_atomic("table\n", tmp_path / "table.txt")
    for name in ("rows.csv", "table.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == umask_027, name


def test_a_symlink_in_the_output_folder_is_replaced_never_written_through(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    names = ("p.json", "p.png", "p.geojson")
    for name in names:
        (outside / name).write_text("keep", encoding="utf-8")
        (out / name).symlink_to(outside / name)
    assert main([*PATHS, "--json", str(out / "p.json"), "--plot", str(out / "p.png"),
                 "--geojson", str(out / "p.geojson"), "--origin", "45", "3"]) == 0
    from hitchtrack.io.outputs import write_text_atomic

    (outside / "t.txt").write_text("keep", encoding="utf-8")
    (out / "t.txt").symlink_to(outside / "t.txt")
    write_text_atomic("table\n", out / "t.txt")
    for name in (*names, "t.txt"):
        assert not (out / name).is_symlink() and (out / name).stat().st_size > 0, name
        assert (outside / name).read_text(encoding="utf-8") == "keep", name


# ---- what simulate says ---------------------------------------------------------------------


def test_a_diverged_run_shows_no_statistics(capsys):
    assert main(["simulate", "--controller", "backstepping", "--mount", "FL", "--speed", "10",
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "diverged at t = " in out and "no statistics" in out
    assert "median" not in out and "RMSE" not in out


def test_simulate_from_python_and_from_the_command_line_run_the_same_controller(tmp_path):
    from hitchtrack.experiments.analyses.horizon_fit import fitted_horizon
    from hitchtrack.experiments.studies.compare import run_case
    from hitchtrack.params import mount
    from hitchtrack.paths import validation_path

    file = tmp_path / "run.json"
    assert main(["simulate", "--controller", "predictive", "--mount", "RR", "--speed", "1.5",
                 "--quiet", "--json", str(file)]) == 0
    (row,) = json.loads(file.read_text(encoding="utf-8"))["runs"]
    record, _ = run_case(validation_path(), "predictive", mount("RR"), speed=1.5)
    python_row = record.to_json_row()
    assert python_row["params"]["horizon_length"] == round(fitted_horizon(1.5, -2.0), 2)
    assert row["params"] == python_row["params"]
    for key in ("median", "iqr", "rmse", "max", "status"):
        assert row[key] == python_row[key], key


# ---- one help text and one constant --------------------------------------------------------


def _subparsers() -> dict:
    parser = build_parser()
    (action,) = [a for a in parser._actions if a.dest == "command"]
    return action.choices


def test_every_path_option_lists_the_same_accepted_forms():
    with_paths = {}
    for name, sub in _subparsers().items():
        for action in sub._actions:
            if action.dest in ("path", "items", "paths", "training_paths"):
                with_paths.setdefault(name, []).append(action)
    assert set(with_paths) == {"compare", "simulate", "paths", "sweep", "check", "bound",
                               "evaluate", "drive", "robot-sim"}
    for name, actions in with_paths.items():
        for action in actions:
            assert PATH_FORMS in action.help, (name, action.dest)
    assert "ab:LAT,LON;LAT,LON" in PATH_FORMS


def test_check_and_bound_assume_the_robot_s_one_steering_rate_limit():
    from hitchtrack.experiments.analyses.feasibility import DEFAULT_MAX_STEERING_RATE, check_path
    from hitchtrack.params import ALPO_ACTUATOR

    assert DEFAULT_MAX_STEERING_RATE == ALPO_ACTUATOR.max_rate
    assert check_path.__kwdefaults__["max_steering_rate"] == ALPO_ACTUATOR.max_rate
    options = build_parser().parse_args(["check", "--path", "validation", "--mount", "RR"])
    assert options.max_steering_rate == ALPO_ACTUATOR.max_rate
    assert f"{ALPO_ACTUATOR.max_rate:g} rad/s" in _subparsers()["bound"].format_help()


def test_compare_and_reproduce_share_one_quick_grid():
    from hitchtrack.experiments.studies import simulation_studies
    from hitchtrack.reports import reproduce

    assert reproduce.QUICK_GRID is simulation_studies.QUICK_GRID
    assert simulation_studies.study_grid(quick=True) == simulation_studies.QUICK_GRID
    assert simulation_studies.study_grid(horizon_step=0.5).horizons == (
        0.5, 1.0, 1.5, 2.0, 2.5, 3.0)


# ---- bugs keep their traceback, bad input is one line --------------------------------------


@pytest.mark.parametrize("error", [TypeError("bug"), AttributeError("bug"), KeyError("bug"),
                                   ImportError("cannot import name 'x'")])
def test_a_programming_error_raises_with_its_traceback(error, monkeypatch):
    def broken(*_args, **_kwargs):
        raise error

    monkeypatch.setattr(cli, "_paths_from", broken)
    with pytest.raises(type(error)):
        main(PATHS)


def _missing_extra():
    try:
        import hitchtrack_no_such_module  # noqa: F401
    except ModuleNotFoundError as missing:
        raise ImportError("this needs the 'mpc' extra") from missing


@pytest.mark.parametrize(("error", "message"), [
    (ValueError("bad value"), "bad value"),
    (FileNotFoundError("no such file"), "no such file"),
    (None, "this needs the 'mpc' extra"),
])
def test_bad_input_is_one_line_and_exit_status_2(error, message, monkeypatch, capsys):
    def broken(*_args, **_kwargs):
        if error is None:
            _missing_extra()
        raise error

    monkeypatch.setattr(cli, "_paths_from", broken)
    assert main(PATHS) == 2
    assert capsys.readouterr().err == f"hitchtrack: error: {message}\n"


# ---- evaluate's frame ----------------------------------------------------------------------


def test_the_evaluation_frame_is_the_path_s_else_the_origin():
    from hitchtrack.experiments.analyses.evaluate import evaluation_frame
    from hitchtrack.geodesy import LocalFrame

    own = LocalFrame(45.0, 3.0)
    assert evaluation_frame(own, None) is own
    assert evaluation_frame(None, None) is None
    assert evaluation_frame(own, (45.0, 3.0)) is own
    given = evaluation_frame(None, (44.0, 2.0))
    assert (given.latitude, given.longitude) == (44.0, 2.0)
    with pytest.raises(ValueError, match="differs from the geodetic origin of the path x"):
        evaluation_frame(own, (44.0, 2.0), path_label="x")


def test_check_without_the_drive_prints_no_error_it_did_not_measure(capsys):
    assert main(["check", "--path", "validation", "--mount", "RR", "--no-drive"]) == 0
    out = capsys.readouterr().out
    assert "preview drive not run" in out
    assert "nan" not in out


def test_evaluate_refuses_a_figure_file_with_no_figure(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "log.csv"), "--path", "validation", "--mount", "RR",
                 "--plot", str(tmp_path / "e.png"), "--no-figure"]) == 2
    assert "--plot writes the figure that --no-figure skips" in capsys.readouterr().err
