"""Path files as a new user meets them: large files, tiny units, paths read back from files.

The readers' fast paths (numpy instead of a Python object per point) must read exactly what
the line-by-line parsers read and name the same lines in their errors.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hitchtrack.experiments.analyses.metrics import segment_medians, transition_labels
from hitchtrack.io import read_path, read_path_csv, summarize_paths, write_path_csv
from hitchtrack.io._path_input import MIN_PATH_LENGTH
from hitchtrack.io.geojson import read_path_geojson
from hitchtrack.io.kml import read_path_kml
from hitchtrack.paths import Arc, Clothoid, Path, PathError, Straight

#: Points read by two parsers of the same numbers are the same floats.
SAME = 0.0


def _xy_rows(count: int) -> list[tuple[float, float]]:
    s = np.linspace(0.0, 30.0, count)
    return list(zip(s.tolist(), (0.5 * np.sin(s / 5.0)).tolist(), strict=True))


def _lonlat_rows(count: int) -> list[tuple[float, float]]:
    return [(3.0 + x * 1e-5, 45.0 + y * 1e-5) for x, y in _xy_rows(count)]


# -- CSV: the numpy reader and the line parser agree -----------------------------------------

def test_csv_plain_file_reads_as_the_same_file_with_a_comment(tmp_path) -> None:
    rows = _xy_rows(200)
    plain = tmp_path / "plain.csv"
    plain.write_text("x,y,speed\n" + "".join(f"{x!r},{y!r},1\n" for x, y in rows))
    commented = tmp_path / "commented.csv"
    commented.write_text("# from the robot\nx,y,speed\n"
                         + "".join(f"{x!r},{y!r},1\n" for x, y in rows))
    a = read_path_csv(plain, smoothing=0.0).sample(0.5)
    b = read_path_csv(commented, smoothing=0.0).sample(0.5)
    np.testing.assert_allclose(a.x, b.x, atol=SAME)
    np.testing.assert_allclose(a.y, b.y, atol=SAME)


def test_csv_plain_file_errors_name_the_right_line(tmp_path) -> None:
    rows = _xy_rows(50)
    rows[10] = rows[9]  # the point of line 11 (the header is line 1) repeated on line 12
    file = tmp_path / "repeat.csv"
    file.write_text("x,y\r\n" + "".join(f"{x!r},{y!r}\r\n" for x, y in rows))
    with pytest.raises(PathError, match=r"line 11 and line 12 are both"):
        read_path_csv(file)


@pytest.mark.parametrize(("body", "message"), [
    ("0,0\n1,0,5\n", r"line 3: expected 2 cells"),
    ("0,0\n1,east\n", r"line 3: y = 'east' is not a number"),
    ("0,0\n\n1,\n", r"line 4: y = '' is not a number"),
    ("0,0\n1_0,1\n2,2\n", None),  # Python's float() reads 1_0; so does the reader
])
def test_csv_files_the_numpy_reader_refuses_get_the_line_parser(tmp_path, body, message) -> None:
    file = tmp_path / "f.csv"
    file.write_text("x,y\n" + body)
    if message is None:
        assert read_path_csv(file, smoothing=0.0).length > 0.0
    else:
        with pytest.raises(PathError, match=message):
            read_path_csv(file)


# -- GeoJSON: the array conversion and the per-position check agree --------------------------

def _geojson(positions: list) -> str:
    return json.dumps({"type": "Feature", "properties": {"name": "a"},
                       "geometry": {"type": "LineString", "coordinates": positions}})


def test_geojson_mixed_altitudes_read_as_without_them(tmp_path) -> None:
    rows = _lonlat_rows(100)
    plain = tmp_path / "plain.geojson"
    plain.write_text(_geojson([[lon, lat] for lon, lat in rows]))
    mixed = tmp_path / "mixed.geojson"
    mixed.write_text(_geojson([[lon, lat, 100.0] if i % 2 else [lon, lat]
                               for i, (lon, lat) in enumerate(rows)]))
    a = read_path_geojson(plain, smoothing=0.0).sample(0.5)
    b = read_path_geojson(mixed, smoothing=0.0).sample(0.5)
    np.testing.assert_allclose(a.x, b.x, atol=SAME)
    np.testing.assert_allclose(a.y, b.y, atol=SAME)


@pytest.mark.parametrize(("bad", "message"), [
    (True, r"position 7: latitude True is not a number"),
    ("45.0", r"position 7: latitude '45.0' is not a number"),
    (10**400, r"position 7 = \(lat inf"),
])
def test_geojson_positions_numpy_would_take_are_refused(tmp_path, bad, message) -> None:
    positions: list = [[lon, lat] for lon, lat in _lonlat_rows(20)]
    positions[6] = [positions[6][0], bad]
    file = tmp_path / "bad.geojson"
    file.write_text(_geojson(positions))
    with pytest.raises(PathError, match=message):
        read_path_geojson(file)


# -- KML: line numbers counted once through the coordinates ----------------------------------

def test_kml_errors_name_the_line_of_the_tuple_far_into_the_coordinates(tmp_path) -> None:
    rows = _lonlat_rows(3000)
    tuples = [f"{lon!r},{lat!r}" for lon, lat in rows]
    tuples[2500] = "3.0,north"
    # Three tuples a line from line 3 on: tuple 2500 (0-based) is on line 3 + 2500 // 3.
    lines = [" ".join(tuples[i:i + 3]) for i in range(0, len(tuples), 3)]
    text = ("<?xml version='1.0'?>\n<kml><Placemark><name>a</name>\n<LineString><coordinates>"
            + "\n".join(lines) + "</coordinates></LineString></Placemark></kml>\n")
    file = tmp_path / "far.kml"
    file.write_text(text)
    with pytest.raises(PathError, match=rf"line {3 + 2500 // 3}: placemark 1 \('a'\): "
                                        r"latitude 'north' is not a number"):
        read_path_kml(file)
    tuples[2500] = tuples[2499]
    file.write_text(text.replace("3.0,north", tuples[2499]))
    with pytest.raises(PathError, match=rf"line {3 + 2500 // 3} and line {3 + 2500 // 3} "
                                        r"are both"):
        read_path(file)


def test_kml_reads_the_points_the_geojson_reader_reads(tmp_path) -> None:
    rows = _lonlat_rows(500)
    kml = tmp_path / "a.kml"
    kml.write_text("<kml><Placemark><LineString><coordinates>\n"
                   + "\n".join(f"{lon!r},{lat!r},0" for lon, lat in rows)
                   + "\n</coordinates></LineString></Placemark></kml>")
    geo = tmp_path / "a.geojson"
    geo.write_text(_geojson([[lon, lat] for lon, lat in rows]))
    a = read_path(kml, smoothing=0.0).sample(0.5)
    b = read_path(geo, smoothing=0.0).sample(0.5)
    assert math.isclose(a.s[-1], b.s[-1], abs_tol=SAME)
    np.testing.assert_allclose(a.x, b.x, atol=SAME)


# -- a path in the wrong unit ------------------------------------------------------------------

def test_a_path_scaled_to_micrometres_is_too_short_at_once(tmp_path) -> None:
    path = Path.from_segments([Straight(20.0), Arc(radius=8.0, angle=1.57), Straight(20.0)])
    samples = path.sample(0.25)
    file = tmp_path / "scaled.csv"
    rows = zip((samples.x * 1e-7).tolist(), (samples.y * 1e-7).tolist(), strict=True)
    file.write_text("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in rows))
    with pytest.raises(PathError) as error:
        read_path(file)
    message = str(error.value)
    assert message.startswith(f"{file}: path too short: the points run 5.26e-06 m, less than "
                              f"the {MIN_PATH_LENGTH:g} m")
    assert f"from line 2 to line {samples.s.size + 1}" in message


def test_a_path_just_longer_than_the_minimum_is_read(tmp_path) -> None:
    file = tmp_path / "short.csv"
    file.write_text(f"x,y\n0,0\n{MIN_PATH_LENGTH * 1.01!r},0\n")
    assert read_path(file).length == pytest.approx(MIN_PATH_LENGTH * 1.01, rel=1e-12)


# -- a path read back from a file: its transitions, segments and radius ------------------------

#: Smallest radius of an arc read from a file against the arc's, relative (measured: 0.14 %
#: smoothed with the default 0.5 m, 0.03 % interpolated).
FILE_RADIUS_RTOL = 5e-3
#: Transitions found in a file against the path's [m] (measured: 0.04 m at 0.5 m spacing).
FILE_TRANSITION_ABS = 0.1


def _line_arc_line() -> Path:
    return Path.from_segments([Straight(20.0), Arc(radius=8.0, angle=1.57), Straight(20.0)])


@pytest.mark.parametrize("spacing", [0.1, 0.25, 0.5])
@pytest.mark.parametrize("smoothing", [0.0, 0.5])
def test_a_file_of_a_known_path_reports_its_transitions_and_radius(tmp_path, spacing,
                                                                   smoothing) -> None:
    exact = _line_arc_line()
    file = tmp_path / "turn.csv"
    write_path_csv(exact, file, spacing=spacing)
    path = read_path(file, smoothing=smoothing)
    assert path.transitions == pytest.approx(exact.transitions, abs=FILE_TRANSITION_ABS)
    assert [span.name for span in path.segments] == ["S1", "S2", "S3"]
    assert transition_labels(path) == transition_labels(exact) == ["S1→S2", "S2→S3"]
    assert path.smallest_radius == pytest.approx(8.0, rel=FILE_RADIUS_RTOL)
    (summary,) = summarize_paths({"turn": path})
    assert summary.min_radius == pytest.approx(8.0, rel=FILE_RADIUS_RTOL)
    assert [item.label for item in summary.transitions] == ["S1→S2", "S2→S3"]
    # The overshoot of the fit is still there (what max_abs_curvature reports) …
    assert 1.0 / path.max_abs_curvature < 8.0 * (1.0 - 2.0 * FILE_RADIUS_RTOL)
    # … and one row per stretch in the per-segment statistics.
    s = np.linspace(0.0, path.length, 200)
    medians, _ = segment_medians(s, np.full(s.size, 0.01), path)
    assert list(medians) == ["S1", "S2", "S3"]


def test_a_short_arc_read_from_a_file_keeps_a_safe_radius(tmp_path) -> None:
    exact = Path.from_segments([Straight(20.0), Arc(radius=3.0, angle=1.5), Straight(20.0)])
    file = tmp_path / "short.csv"
    write_path_csv(exact, file, spacing=0.25)
    path = read_path(file)
    assert 1.0 / path.max_abs_curvature <= path.smallest_radius <= 3.0


def test_a_sampled_path_without_steps_keeps_its_largest_curvature() -> None:
    exact = Path.from_segments([Straight(10.0), Clothoid(10.0, 0.0, 0.2), Arc(5.0, 1.0),
                                Clothoid(10.0, 0.2, 0.0), Straight(10.0)])
    samples = exact.sample(0.25)
    path = Path.from_points(np.column_stack((samples.x, samples.y)),
                            split_at_transitions=True)
    assert path.transitions == ()
    assert path.smallest_radius == 1.0 / path.max_abs_curvature
    assert path.smallest_radius == pytest.approx(5.0, rel=FILE_RADIUS_RTOL)


def test_from_points_keeps_one_segment_unless_asked() -> None:
    samples = _line_arc_line().sample(0.25)
    points = np.column_stack((samples.x, samples.y))
    assert [span.name for span in Path.from_points(points).segments] == ["S1"]
    named = Path.from_points(points, name="row", split_at_transitions=True)
    assert [span.name for span in named.segments] == ["row.1", "row.2", "row.3"]
    with pytest.raises(PathError, match="split_at_transitions must be True or False"):
        Path.from_points(points, split_at_transitions="yes")
