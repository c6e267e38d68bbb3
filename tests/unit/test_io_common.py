"""The helpers the io readers and writers share: joined parts, fitted lines, text files."""

from __future__ import annotations

import io
import json
import os

import numpy as np
import pytest

from hitchtrack.geodesy import LocalFrame
from hitchtrack.io import read_path_geojson, read_paths, read_paths_geojson, read_paths_kml
from hitchtrack.io._files import atomic_text_file, decode_utf8, write_text
from hitchtrack.io._geo_common import (
    MULTI_LINE_MODES,
    GeoLine,
    PointLabels,
    check_multi,
    fit_lines,
    join_parts,
)
from hitchtrack.io._path_input import SHOWN_NAMES, listed_names
from hitchtrack.io.logs import LogError
from hitchtrack.paths import PathError

#: Agreement of a converted point with the frame's own conversion [m] (same arithmetic).
SAME_CONVERSION = 1e-9


def _named(text: str, name: str) -> io.StringIO:
    stream = io.StringIO(text)
    stream.name = name
    return stream


def _line(where: str, points: list[tuple[float, float]], name: str = "a") -> GeoLine:
    return GeoLine(name, where, np.array([lon for lon, _ in points]),
                   np.array([lat for _, lat in points]),
                   PointLabels.counting("position", len(points)))


def _multiline(parts: list[list[list[float]]]) -> str:
    return json.dumps({"type": "Feature", "properties": {"name": "rows"},
                       "geometry": {"type": "MultiLineString", "coordinates": parts}})


# -- join_parts ------------------------------------------------------------------------------

def test_join_parts_takes_a_shared_joint_once_and_qualifies_labels() -> None:
    first = _line("feature 1, part 1", [(3.0, 45.0), (3.001, 45.0)])
    second = _line("feature 1, part 2", [(3.001, 45.0), (3.002, 45.0)])
    joined = join_parts([first, second], "rows", "feature 1", qualify_labels=True)
    assert (joined.name, joined.where) == ("rows", "feature 1")
    assert joined.longitude.tolist() == [3.0, 3.001, 3.002]
    assert joined.latitude.tolist() == [45.0, 45.0, 45.0]
    assert joined.labels == ["part 1, position 1", "part 1, position 2", "part 2, position 2"]


def test_join_parts_keeps_every_point_of_parts_with_a_gap() -> None:
    first = _line("placemark 1, LineString 1", [(3.0, 45.0), (3.001, 45.0)])
    second = _line("placemark 1, LineString 2", [(3.0015, 45.0), (3.002, 45.0)])
    joined = join_parts([first, second], "A", "placemark 1", qualify_labels=False)
    assert joined.longitude.tolist() == [3.0, 3.001, 3.0015, 3.002]
    assert joined.labels == ["position 1", "position 2", "position 1", "position 2"]


_GAPPED_ROWS = _multiline([[[3.0, 45.0], [3.001, 45.0]], [[3.001, 45.0], [3.002, 95.0]]])
_GAPPED_KML = ("<kml><Placemark><name>A</name><MultiGeometry>\n"
               "<LineString><coordinates>3.0,45.0 3.001,45.0</coordinates></LineString>\n"
               "<LineString><coordinates>3.001,45.0\n3.002,95.0</coordinates></LineString>\n"
               "</MultiGeometry></Placemark></kml>\n")


@pytest.mark.parametrize(("reader", "text", "name", "multi", "place"), [
    (read_paths_geojson, _GAPPED_ROWS, "f.geojson", "join", "feature 1: part 2, position 2"),
    (read_paths_geojson, _GAPPED_ROWS, "f.geojson", "parts", "feature 1, part 2: position 2"),
    (read_paths_kml, _GAPPED_KML, "m.kml", "join", "placemark 1 ('A'): line 4"),
])
def test_errors_in_parts_name_the_part_and_position(reader, text, name, multi, place) -> None:
    with pytest.raises(PathError) as error:
        reader(_named(text, name), multi=multi)
    assert str(error.value).startswith(
        f"{name}: {place}: latitude 95.0 is outside [-90, 90] degrees")


# -- fit_lines -------------------------------------------------------------------------------

def test_fit_lines_converts_every_line_into_the_frame_of_the_first_point() -> None:
    lines = [_line("feature 1", [(3.0, 45.0), (3.001, 45.0)], "one"),
             _line("feature 2", [(3.0, 45.001), (3.001, 45.0012)], "two")]
    paths = fit_lines(lines, source="f", frame=None, smoothing=0.0, max_curvature=None,
                      allow_crossings=False, rename_hint="rename")
    assert list(paths) == ["one", "two"]
    expected = LocalFrame(45.0, 3.0)
    assert paths["one"].frame == expected and paths["two"].frame == expected
    east, north = expected.to_local(45.001, 3.0)
    start = np.asarray(paths["two"].position(0.0), dtype=float).reshape(2)
    assert np.hypot(start[0] - float(east), start[1] - float(north)) < SAME_CONVERSION


def test_fit_lines_refuses_two_lines_of_one_name_with_the_format_hint() -> None:
    lines = [_line("feature 1", [(3.0, 45.0), (3.001, 45.0)], "row"),
             _line("feature 2", [(3.0, 45.001), (3.001, 45.001)], "row")]
    with pytest.raises(PathError) as error:
        fit_lines(lines, source="f.geojson", frame=None, smoothing=0.0, max_curvature=None,
                  allow_crossings=False, rename_hint="give them distinct names")
    assert str(error.value) == ("f.geojson: feature 2: a second line is called 'row'; give "
                                "them distinct names")


def test_readers_name_the_duplicate_line_and_say_how_to_rename() -> None:
    feature = {"type": "Feature", "properties": {"name": "row"},
               "geometry": {"type": "LineString", "coordinates": [[3.0, 45.0], [3.001, 45.0]]}}
    geojson = json.dumps({"type": "FeatureCollection", "features": [feature, feature]})
    with pytest.raises(PathError, match=r"^d\.geojson: feature 2: a second line is called "
                                        r"'row'; give the features distinct 'name' properties$"):
        read_paths_geojson(_named(geojson, "d.geojson"))
    placemark = ("<Placemark><name>row</name><LineString><coordinates>3.0,45.0 3.001,45.0"
                 "</coordinates></LineString></Placemark>")
    kml = f"<kml><Document>{placemark}{placemark}</Document></kml>"
    with pytest.raises(PathError, match=r"^d\.kml: placemark 2 \('row'\): a second line is "
                                        r"called 'row'; give the Placemarks distinct <name>s$"):
        read_paths_kml(_named(kml, "d.kml"))


# -- check_multi, listed_names ---------------------------------------------------------------

@pytest.mark.parametrize("multi", MULTI_LINE_MODES)
def test_check_multi_accepts_the_modes(multi: str) -> None:
    check_multi(multi)


def test_every_reader_refuses_an_unknown_multi_mode_alike() -> None:
    message = r"^multi must be one of \('parts', 'join'\), got 'both'$"
    with pytest.raises(PathError, match=message):
        check_multi("both")
    for reader, name in ((read_paths_geojson, "x.geojson"), (read_paths_kml, "x.kml"),
                         (read_paths, "x.csv")):
        with pytest.raises(PathError, match=message):
            reader(_named("", name), multi="both")  # type: ignore[operator]


def test_listed_names_shows_the_first_names_and_marks_the_rest() -> None:
    names = [f"row {index}" for index in range(1, SHOWN_NAMES + 2)]
    assert listed_names(names[:SHOWN_NAMES]) == ", ".join(repr(n) for n in names[:SHOWN_NAMES])
    assert listed_names(names) == ", ".join(repr(n) for n in names[:SHOWN_NAMES]) + " …"
    assert listed_names([]) == ""


def test_a_single_path_reader_lists_the_lines_it_found() -> None:
    features = [{"type": "Feature", "properties": {},
                 "geometry": {"type": "LineString",
                              "coordinates": [[3.0, 45.0 + 1e-3 * k], [3.001, 45.0 + 1e-3 * k]]}}
                for k in range(SHOWN_NAMES + 1)]
    text = json.dumps({"type": "FeatureCollection", "features": features})
    with pytest.raises(PathError, match=r"^six\.geojson: holds 6 lines \('1', '2', '3', '4', "
                                        r"'5' …\), expected one"):
        read_path_geojson(_named(text, "six.geojson"))


# -- text files ------------------------------------------------------------------------------

def test_decode_utf8_names_the_line_and_adds_the_format_hint() -> None:
    data = b"x,y\n1,2\n\xff,3\n"
    with pytest.raises(PathError) as error:
        decode_utf8(data, "bad.csv", "CSV")
    assert str(error.value) == ("bad.csv: line 3: the file is not UTF-8 text (byte b'\\xff' at "
                                "offset 8); save it as UTF-8 (or plain ASCII) CSV")
    with pytest.raises(LogError) as logged:
        decode_utf8(data, "bad.csv", None, error=LogError)
    assert str(logged.value) == ("bad.csv: line 3: the file is not UTF-8 text (byte b'\\xff' at "
                                 "offset 8)")
    assert decode_utf8("\ufeffx,y\n".encode(), "bom.csv", "CSV") == "x,y\n"


def test_write_text_writes_utf8_with_newlines_to_a_file_or_a_stream(tmp_path) -> None:
    target = tmp_path / "out.csv"
    target.write_text("old content that is longer\n", encoding="utf-8")
    write_text(target, "x,y\nℓ,2\n")
    assert target.read_bytes() == "x,y\nℓ,2\n".encode()
    stream = io.StringIO()
    write_text(stream, "a\n")
    assert stream.getvalue() == "a\n"


def test_atomic_text_file_replaces_the_target_only_when_complete(tmp_path) -> None:
    target = tmp_path / "new" / "result.json"
    with atomic_text_file(target, suffix=".json") as stream:
        stream.write("{}\n")
        assert not target.exists()
    assert target.read_text(encoding="utf-8") == "{}\n"
    with pytest.raises(RuntimeError, match="interrupted"), \
            atomic_text_file(target, suffix=".json") as stream:
        stream.write('{"partial": ')
        raise RuntimeError("interrupted")
    assert target.read_text(encoding="utf-8") == "{}\n"
    assert os.listdir(target.parent) == ["result.json"]
