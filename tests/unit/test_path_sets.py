"""hitchtrack.paths path sets: the 17 evaluation paths, sets by name, resolve_paths, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hitchtrack.cli import main
from hitchtrack.io import (
    format_path_table,
    path_set_json,
    resolve_paths,
    summarize_paths,
    write_path_csv,
)
from hitchtrack.paths import (
    PATH_SETS,
    Arc,
    Clothoid,
    Path,
    Straight,
    evaluation_paths,
    path_set,
    training_paths,
    validation_path,
)
from hitchtrack.paths.library import (
    EVALUATION_NAMES,
    EVALUATION_SEGMENTS,
    TRAINING_SEGMENTS,
    VALIDATION_SEGMENTS,
    sinusoidal_row,
    with_clothoid_ramps,
)
from hitchtrack.testing import check_path

#: Smallest radius of every evaluation path [m]: H5 then holds for lever arms up to 4.24 m.
MIN_RADIUS = 5.0
#: Shortest straight at the start / end of an evaluation path [m].
LEAD_IN = 15.0
LEAD_OUT = 10.0
#: |curvature| below which a stretch of a sampled path counts as straight [1/m].
STRAIGHT_CURVATURE = 1e-3


@pytest.fixture(scope="module")
def evaluation() -> dict[str, Path]:
    return evaluation_paths()


def test_seventeen_uniquely_named_paths_in_order(evaluation: dict[str, Path]) -> None:
    names = list(evaluation)
    assert len(names) == len(set(names)) == 17
    assert names == list(EVALUATION_NAMES)
    assert [name[:3] for name in names] == [f"E{i:02d}" for i in range(1, 18)]


def test_every_evaluation_path_honours_the_path_contract(evaluation: dict[str, Path]) -> None:
    for path in evaluation.values():
        check_path(path, n_samples=60)


def test_start_at_origin_heading_east_with_radii_of_at_least_5_m(
        evaluation: dict[str, Path]) -> None:
    for name, path in evaluation.items():
        np.testing.assert_allclose(path.position(0.0), (0.0, 0.0), atol=1e-12, err_msg=name)
        assert path.heading_at(0.0) == pytest.approx(0.0, abs=1e-12), name
        assert path.max_abs_curvature <= 1.0 / MIN_RADIUS + 1e-12, name
        # H5 for the largest implement lever arm the set is meant for.
        assert path.max_abs_curvature * math.hypot(3.0, 3.0) < 1.0, name


def test_paths_start_and_end_on_long_enough_straights(evaluation: dict[str, Path]) -> None:
    for name, path in evaluation.items():
        first, last = path.segments[0], path.segments[-1]
        if first.kind == "sampled":  # E15: check the curvature of the fitted straights instead
            for low, high in ((0.0, LEAD_IN), (path.length - LEAD_OUT, path.length)):
                curvature = path.curvature_at(np.linspace(low, high, 2001))
                assert np.max(np.abs(curvature)) < STRAIGHT_CURVATURE, name
            continue
        assert first.kind == "straight" and first.end - first.start >= LEAD_IN, name
        assert last.kind == "straight" and last.end - last.start >= LEAD_OUT, name


def test_segment_paths_name_their_segments_readably(evaluation: dict[str, Path]) -> None:
    for name, segments in EVALUATION_SEGMENTS.items():
        for segment in segments:
            prefix = {Straight: "L", Arc: "C", Clothoid: "K"}[type(segment)]
            assert segment.name is not None and segment.name.startswith(prefix), name
    assert summarize_paths({"v": evaluation["E09-validation"]})[0].transitions[3].label == (
        "C2→C3")


@pytest.mark.parametrize(("name", "transitions"), [
    ("E01-straight", 0),
    ("E02-left-10", 2),
    ("E06-s-bend-10", 3),
    ("E08-tightening-20-7", 3),
    ("E09-validation", 5),
    ("E12-bulb-turn-5", 4),
    ("E13-obstacle-bypass-8", 6),
    ("E14-boustrophedon-5", 4),
    ("E15-sine-row", 0),
    ("E16-circle-15", 2),
    ("E17-validation-clothoid", 10),
])
def test_number_of_transitions(evaluation: dict[str, Path], name: str, transitions: int) -> None:
    assert len(evaluation[name].transitions) == transitions


def test_shapes_match_their_description(evaluation: dict[str, Path]) -> None:
    def end_pose(name: str) -> tuple[np.ndarray, float]:
        path = evaluation[name]
        return path.position(path.length), float(path.heading_at(path.length))

    # U-turns: back west, one row spacing to the left.
    for name, spacing in (("E10-u-turn-5", 10.0), ("E11-flat-u-turn-5", 15.0),
                          ("E12-bulb-turn-5", 3.0)):
        point, heading = end_pose(name)
        assert abs(heading) == pytest.approx(math.pi, abs=1e-9), name
        assert point[1] == pytest.approx(spacing, abs=1e-9), name
    # Bypass, S-bends, circle: back to heading east; the bypass back on the row's line.
    for name in ("E06-s-bend-10", "E13-obstacle-bypass-8", "E16-circle-15", "E15-sine-row"):
        assert end_pose(name)[1] == pytest.approx(0.0, abs=1e-9), name
    assert end_pose("E13-obstacle-bypass-8")[0][1] == pytest.approx(0.0, abs=1e-9)
    bypass = evaluation["E13-obstacle-bypass-8"]
    assert bypass.position(bypass.segments[3].start)[1] == pytest.approx(3.0, abs=1e-9)
    # Boustrophedon: three 40 m rows 10 m apart.
    point, heading = end_pose("E14-boustrophedon-5")
    np.testing.assert_allclose(point, (40.0, 20.0), atol=1e-9)
    # The sine row: radius λ²/(4π²A) at the crests.
    sine = evaluation["E15-sine-row"]
    assert 1.0 / sine.max_abs_curvature == pytest.approx(25.0**2 / (4 * math.pi**2), rel=1e-3)


def test_clothoid_smoothing_keeps_length_and_heading_changes(
        evaluation: dict[str, Path]) -> None:
    sharp, smooth = evaluation["E09-validation"], evaluation["E17-validation-clothoid"]
    assert smooth.length == pytest.approx(sharp.length, abs=1e-9)
    assert smooth.heading_at(smooth.length) == pytest.approx(sharp.heading_at(sharp.length),
                                                             abs=1e-12)
    ramps = [span for span in smooth.segments if span.kind == "clothoid"]
    assert len(ramps) == 5
    assert all(span.end - span.start == pytest.approx(3.0) for span in ramps)
    # Curvature is continuous: no jump across any transition.
    for where in smooth.transitions:
        assert smooth.curvature_at(where - 1e-7) == pytest.approx(
            smooth.curvature_at(where + 1e-7), abs=1e-6)


def test_with_clothoid_ramps_rejects_what_it_cannot_smooth() -> None:
    with pytest.raises(ValueError, match="too short"):
        with_clothoid_ramps([Straight(10.0), Arc(5.0, 0.1), Straight(10.0)], 3.0)
    with pytest.raises(ValueError, match="ramp_length"):
        with_clothoid_ramps(VALIDATION_SEGMENTS, 0.0)
    with pytest.raises(ValueError, match="Straight or an Arc"):
        with_clothoid_ramps([Straight(10.0), Clothoid(3.0, 0.0, 0.1)], 1.0)


def test_sinusoidal_row_checks_its_arguments() -> None:
    with pytest.raises(ValueError, match="amplitude"):
        sinusoidal_row(amplitude=-1.0)
    with pytest.raises(ValueError, match="cycles"):
        sinusoidal_row(cycles=0)


def test_evaluation_and_training_sets_are_disjoint(evaluation: dict[str, Path]) -> None:
    training = set(TRAINING_SEGMENTS.values())
    assert not training & set(EVALUATION_SEGMENTS.values())
    assert not set(training_paths()) & set(evaluation)
    # Not even the same geometry under another name (E15 is the only sampled path).
    training_lengths = [path.length for path in training_paths().values()]
    for name, path in evaluation.items():
        assert all(abs(path.length - other) > 1e-6 for other in training_lengths), name


def test_path_sets_by_name() -> None:
    assert list(PATH_SETS) == ["evaluation", "training", "validation", "field"]
    assert len(path_set("evaluation")) == 17
    assert list(path_set("training")) == list(TRAINING_SEGMENTS)
    assert list(path_set("validation")) == ["validation"]
    assert path_set("validation")["validation"].length == pytest.approx(
        validation_path().length)
    assert list(path_set("field")) == ["field"]
    with pytest.raises(ValueError, match="'evaluation', 'training', 'validation', 'field'"):
        path_set("evalution")


def test_resolve_paths_on_set_names_and_csv_files(tmp_path) -> None:
    csv = tmp_path / "headland.csv"
    write_path_csv(validation_path(), csv, spacing=0.1)
    paths = resolve_paths(["training", str(csv), "field"])
    assert list(paths) == [*TRAINING_SEGMENTS, "headland", "field"]
    assert paths["headland"].segments[0].kind == "sampled"
    assert paths["headland"].length == pytest.approx(validation_path().length, abs=1e-2)


def test_resolve_paths_errors(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"neither a path set .*'evaluation'.*no such file"):
        resolve_paths(["nowhere.csv"])
    with pytest.raises(ValueError, match="not a file"):
        resolve_paths([str(tmp_path)])
    with pytest.raises(ValueError, match="no paths asked for"):
        resolve_paths([])
    with pytest.raises(ValueError, match="not the string"):
        resolve_paths("training")
    with pytest.raises(ValueError, match="two paths are called 'T1-left-12'"):
        resolve_paths(["training", "training"])
    twin = tmp_path / "validation.csv"
    write_path_csv(validation_path(), twin)
    with pytest.raises(ValueError, match=r"'validation'.*from 'validation'"):
        resolve_paths(["validation", str(twin)])
    broken = tmp_path / "broken.csv"
    broken.write_text("east,north\n0,0\n1,0\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"broken\.csv: line 1"):
        resolve_paths([str(broken)])


def test_table_and_json_describe_the_paths() -> None:
    paths = {"straight": Path.from_segments([Straight(12.0, name="L1")]),
             "validation": validation_path()}
    table = format_path_table(paths)
    lines = table.splitlines()
    assert lines[0] == "2 paths, 114.1 m"
    assert lines[3].split() == ["straight", "12.00", "–", "0"]
    assert lines[4].split() == ["validation", "102.12", "8.00", "5"]
    data = path_set_json(paths)
    assert data["paths"][0] == {"name": "straight", "length": 12.0, "min_radius": None,
                                "transitions": []}
    entry = data["paths"][1]
    assert [item["label"] for item in entry["transitions"]] == [
        "L1→C1", "C1→L2", "L2→C2", "C2→C3", "C3→L3"]
    assert entry["transitions"][0]["s"] == pytest.approx(20.0)
    json.dumps(data, allow_nan=False)


@pytest.mark.slow
def test_cli_writes_the_figure_and_the_json(tmp_path, capsys) -> None:
    figure, description = tmp_path / "paths.png", tmp_path / "paths.json"
    status = main(["paths", "--set", "evaluation", "--plot", str(figure),
                   "--json", str(description)])
    assert status == 0
    output = capsys.readouterr().out
    assert "E17-validation-clothoid" in output and "min radius [m]" in output
    assert figure.read_bytes().startswith(b"\x89PNG")
    data = json.loads(description.read_text(encoding="utf-8"))
    assert [entry["name"] for entry in data["paths"]] == list(EVALUATION_NAMES)
    assert set(data["paths"][0]) == {"name", "length", "min_radius", "transitions"}


def test_cli_reports_an_unknown_set(capsys) -> None:
    assert main(["paths", "--set", "evalution"]) == 2
    assert "neither a path set" in capsys.readouterr().err


def test_plot_path_set_has_one_panel_per_path() -> None:
    from hitchtrack.plots import plot_path_set

    handle = plot_path_set(training_paths(), title="training")
    assert list(handle.axes) == list(TRAINING_SEGMENTS)
    assert handle.axes["T1-left-12"].get_title().startswith("T1-left-12\n48.8 m")
    with pytest.raises(ValueError, match="empty"):
        plot_path_set({})


def test_vectorised_heading_stays_in_the_half_open_interval() -> None:
    # The bulb turn ends at an unwrapped heading a rounding error above π; the vectorised
    # heading used to come out as −π there.
    bulb = evaluation_paths()["E12-bulb-turn-5"]
    s = np.linspace(bulb.length - 5.0, bulb.length, 11)
    heading = bulb.heading_at(s)
    assert np.all(heading > -math.pi) and np.all(heading <= math.pi)
    np.testing.assert_allclose(np.abs(heading), math.pi, atol=1e-12)
