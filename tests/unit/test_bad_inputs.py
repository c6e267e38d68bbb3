"""Bad input as a new user would try it: every case ends in a clear error or a sane answer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitchtrack.controllers import PurePursuit, Stanley
from hitchtrack.params import mount
from hitchtrack.paths import Arc, Path, Straight
from hitchtrack.types import Observation


@pytest.fixture(scope="module")
def bend() -> Path:
    return Path.from_segments([Straight(10.0), Arc(10.0, 1.0), Straight(10.0)])


def _observation(**changes: object) -> Observation:
    values: dict[str, object] = dict(lateral_error=0.0, heading_error=0.0, curvature=0.0,
                                     speed=1.0, steering=0.0, arc_length=5.0)
    values.update(changes)
    return Observation(**values)  # type: ignore[arg-type]


# -- Path queries ------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_path_queries_reject_non_finite_abscissae(bend, bad):
    for method in (bend.position, bend.heading_at, bend.curvature_at, bend.segment_at):
        with pytest.raises(ValueError, match="s must be finite"):
            method(bad)
    for method in (bend.position, bend.heading_at, bend.curvature_at):
        with pytest.raises(ValueError, match=r"index \(1,\)"):
            method(np.array([1.0, bad]))
    with pytest.raises(ValueError, match="d must be finite"):
        bend.position(1.0, bad)


@pytest.mark.parametrize("point", [(math.nan, 0.0), (0.0, math.inf), (1e200, 0.0),
                                   (0.0, -1e300)])
def test_project_rejects_non_finite_and_absurd_points(bend, point):
    with pytest.raises(ValueError, match=r"Path\.project"):
        bend.project(point)
    with pytest.raises(ValueError, match=r"Path\.project"):
        bend.project(point, s_hint=1.0)
    with pytest.raises(ValueError, match="row 1"):
        bend.project_many([(0.0, 0.0), point])


@pytest.mark.parametrize("hint", [math.nan, 1e300, -1e300])
def test_project_rejects_absurd_hints(bend, hint):
    with pytest.raises(ValueError, match="s_hint"):
        bend.project((1.0, 0.0), s_hint=hint)


def test_project_of_large_but_sane_points_still_works(bend):
    far = bend.project((1e6, 0.0))
    assert far.s > bend.length
    assert math.isfinite(far.d)
    assert bend.project((5.0, 0.2), s_hint=5.0, window=1e300).s == pytest.approx(5.0)


# -- Path-aware controllers --------------------------------------------------------------------

@pytest.mark.parametrize("arc_length", [2.5e15, 1e18, 1e300, -1e300])
def test_pure_pursuit_ends_for_huge_abscissae(bend, arc_length):
    controller = PurePursuit(implement=mount("FL"), path=bend)
    command = controller.step(_observation(arc_length=arc_length))  # used to loop forever
    assert math.isfinite(command.steering)


@pytest.mark.parametrize("changes", [dict(lateral_error=1e200), dict(arc_length=1e300),
                                     dict(lateral_error=-1.7e308)])
def test_stanley_raises_value_error_for_huge_inputs(bend, changes):
    controller = Stanley(implement=mount("FL"), path=bend)
    with pytest.raises(ValueError, match=r"Path\.project"):
        controller.step(_observation(**changes))


def test_mpc_raises_value_error_for_huge_inputs(bend):
    pytest.importorskip("casadi")
    from hitchtrack.controllers.registry import make_controller

    controller = make_controller("mpc", mount("FL"), path=bend)
    with pytest.raises(ValueError, match=r"Path\.project"):
        controller.step(_observation(lateral_error=1e200))


# -- Path fits ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def recorded() -> np.ndarray:
    from hitchtrack.paths import validation_path

    samples = validation_path().sample(0.5)
    return np.column_stack((samples.x, samples.y))


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 10.0])
def test_a_scaled_path_fits_like_the_original(recorded, scale):
    # The same points in another unit, with the smoothing scaled alike: the same spline (the
    # pieces, 0.05 m long whatever the unit, make the only difference).
    reference = Path.from_points(recorded, smoothing=2.0)
    scaled = Path.from_points(recorded * scale, smoothing=2.0 * scale)
    assert scaled.length / scale == pytest.approx(reference.length, rel=1e-7)
    assert scaled.max_abs_curvature * scale == pytest.approx(reference.max_abs_curvature,
                                                             rel=1e-3)


@pytest.mark.parametrize(("scale", "smoothing"), [(1e-6, 0.5), (1e-3, 50.0), (1.0, 1e6),
                                                  (1e4, 0.5), (1e200, 0.5)])
def test_path_fits_raise_only_path_errors(recorded, scale, smoothing):
    from hitchtrack.paths import PathError

    try:
        path = Path.from_points(recorded * scale, smoothing=smoothing)
    except PathError as error:
        assert "km" in str(error) or "s =" in str(error)
    else:
        assert math.isfinite(path.length) and math.isfinite(path.max_abs_curvature)


def test_a_smooth_path_in_kilometres_has_no_false_cusp(recorded):
    first = recorded[:60]  # 30 m of the validation path, in millimetres: 30 km
    path = Path.from_points(first * 1000.0, smoothing=0.5)  # used to report a cusp
    assert path.length == pytest.approx(Path.from_points(first, smoothing=0.5e-3).length * 1e3,
                                        rel=1e-6)


def test_a_huge_smoothing_gives_the_best_quadratic(recorded):
    wide = Path.from_points(recorded, smoothing=1e6)  # used to raise LinAlgError
    widest = Path.from_points(recorded, smoothing=1e12)
    assert wide.length == pytest.approx(widest.length, rel=1e-12)


def test_absurd_coordinates_raise_a_path_error_naming_the_units(recorded):
    from hitchtrack.paths import PathError

    with pytest.raises(PathError, match="check the units"):
        Path.from_points(recorded * 1e200)


# -- CSV files ---------------------------------------------------------------------------------

_CSV = "x,y\n" + "".join(f"{0.5 * k},{0.01 * k * k}\n" for k in range(40))


def test_a_csv_with_a_byte_order_mark_is_read(tmp_path):
    from hitchtrack.io.paths import read_path_csv

    plain = tmp_path / "plain.csv"
    plain.write_text(_CSV, encoding="utf-8")
    marked = tmp_path / "excel.csv"
    marked.write_bytes(b"\xef\xbb\xbf" + _CSV.encode("utf-8"))
    assert read_path_csv(marked).length == read_path_csv(plain).length


def test_a_non_utf8_csv_names_the_file_and_line(tmp_path):
    from hitchtrack.io.paths import read_path_csv
    from hitchtrack.paths import PathError

    latin = tmp_path / "latin.csv"
    latin.write_bytes(("# relevé GPS\n" + _CSV).encode("latin-1"))
    with pytest.raises(PathError, match=r"latin\.csv: line 1: the file is not UTF-8"):
        read_path_csv(latin)
    later = tmp_path / "later.csv"
    later.write_bytes(_CSV.encode() + "# fin du relevé\n".encode("cp1252"))
    with pytest.raises(PathError, match=r"later\.csv: line 42"):
        read_path_csv(later)


def test_a_csv_in_absurd_units_names_the_file(tmp_path):
    from hitchtrack.io.paths import read_path_csv
    from hitchtrack.paths import PathError

    huge = tmp_path / "huge.csv"
    huge.write_text("x,y\n" + "".join(f"{k}e200,{k * k}e199\n" for k in range(1, 30)))
    with pytest.raises(PathError, match=r"huge\.csv: .*check the units"):
        read_path_csv(huge)


# -- Slow runs ---------------------------------------------------------------------------------

@pytest.mark.parametrize("speed", [0.01, 1e-6, 0.099])
def test_a_scenario_refuses_crawling_speeds(bend, speed):
    from hitchtrack.simulation import MIN_SPEED, Scenario

    assert MIN_SPEED == 0.1
    with pytest.raises(ValueError, match=r"speed = .* below the minimum 0\.1 m/s"):
        Scenario(path=bend, implement=mount("FL"), speed=speed)
    Scenario(path=bend, implement=mount("FL"), speed=MIN_SPEED)


def test_simulate_refuses_a_run_of_unbounded_work(bend):
    from hitchtrack.controllers import Backstepping
    from hitchtrack.simulation import Scenario, simulate

    scenario = Scenario(path=bend, implement=mount("FL"), speed=0.1, time_limit=1e6)
    with pytest.raises(ValueError, match=r"integration sub-steps.*time_limit"):
        simulate(scenario, Backstepping(implement=mount("FL")))


def test_simulate_shows_progress_when_asked(bend, capsys):
    from hitchtrack.controllers import Backstepping
    from hitchtrack.simulation import Scenario, simulate

    scenario = Scenario(path=bend, implement=mount("FL"), speed=2.0)
    quiet = simulate(scenario, Backstepping(implement=mount("FL")))
    assert capsys.readouterr().err == ""
    shown = simulate(scenario, Backstepping(implement=mount("FL")), progress=True)
    assert "implement on path" in capsys.readouterr().err
    np.testing.assert_array_equal(shown.trace.implement_error, quiet.trace.implement_error)


def test_cli_simulate_at_a_crawl_fails_at_once(capsys):
    from hitchtrack.cli import main

    assert main(["simulate", "--controller", "backstepping", "--mount", "FL",
                 "--speed", "0.01"]) == 2
    assert "below the minimum 0.1 m/s" in capsys.readouterr().err


def test_cli_simulate_on_a_csv_in_absurd_units_exits_with_a_message(tmp_path, capsys):
    from hitchtrack.cli import main

    huge = tmp_path / "huge.csv"
    huge.write_text("x,y\n" + "".join(f"{k}e200,{k * k}e199\n" for k in range(1, 30)))
    assert main(["simulate", "--controller", "backstepping", "--mount", "FL",
                 "--path", str(huge)]) == 2
    assert "huge.csv" in capsys.readouterr().err


# -- Figures -----------------------------------------------------------------------------------

def test_a_panel_of_several_mounts_names_each_implement():
    import dataclasses

    from hitchtrack.experiments.studies.compare import Comparison, run_case
    from hitchtrack.plots import plot_comparison

    path = Path.from_segments([Straight(6.0), Arc(8.0, 0.6), Straight(6.0)])
    records, results = [], []
    for name in ("FL", "RR"):
        record, result = run_case(path, "backstepping", mount(name), speed=2.0)
        records.append(dataclasses.replace(record, extra={"group": "backstepping",
                                                          "column": name}))
        results.append(result)
    handle = plot_comparison(Comparison(path, tuple(records), tuple(results)))
    title = handle.axes["path:backstepping"].get_title()
    assert "FL 2, 0.5" in title and "RR -2, -0.5" in title
