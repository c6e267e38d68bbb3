"""Path files from the field: GeoJSON, KML, lat/lon CSV, the dispatcher, write_path_geojson."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from conftest import DISCRETE, EXACT
from hitchtrack.cli import main
from hitchtrack.geodesy import LocalFrame
from hitchtrack.io import (
    read_path,
    read_path_csv,
    read_path_geojson,
    read_path_kml,
    read_paths,
    resolve_paths,
    write_path_csv,
    write_path_geojson,
)
from hitchtrack.io.paths import resolve_path
from hitchtrack.paths import Arc, Path, PathError, Straight

#: WGS84 semi-major axis [m] and first eccentricity squared.
WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3
#: A ~100 m line's length in the tangent plane against the ellipsoid's arc: they differ by
#: well under a millimetre (the plane drops d²/2R ≈ 1 mm below the surface at 100 m).
PLANE = 1e-3
#: Agreement of a path written and read back (0.1 m samples, cubic interpolation) [m].
ROUND_TRIP = 1e-4


def _named(text: str, name: str) -> io.StringIO:
    stream = io.StringIO(text)
    stream.name = name
    return stream


def _prime_vertical(latitude: float) -> float:
    return WGS84_A / math.sqrt(1.0 - WGS84_E2 * math.sin(math.radians(latitude)) ** 2)


def _meridian(latitude: float) -> float:
    return WGS84_A * (1.0 - WGS84_E2) / (
        1.0 - WGS84_E2 * math.sin(math.radians(latitude)) ** 2) ** 1.5


def _geojson_line(coordinates: list[list[float]], **properties: object) -> str:
    return json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": properties,
         "geometry": {"type": "LineString", "coordinates": coordinates}}]})


def _kml_line(coordinates: list[list[float]], name: str = "row") -> str:
    tuples = "\n".join(",".join(repr(v) for v in position) for position in coordinates)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<kml xmlns="http://www.opengis.net/kml/2.2"><Document><Folder>\n'
            f"<Placemark><name>{name}</name><LineString><coordinates>\n{tuples}\n"
            "</coordinates></LineString></Placemark></Folder></Document></kml>\n")


# -- closed-form geometry ----------------------------------------------------------------------

@pytest.mark.parametrize("latitude", [0.0, 45.0, 60.5, -33.0])
def test_a_geojson_line_due_east_has_the_parallels_length(latitude: float) -> None:
    step = 0.0012  # degrees of longitude, about 134 m at the equator
    path = read_path_geojson(_named(_geojson_line([[2.0, latitude], [2.0 + step, latitude]]),
                                    "east.geojson"))
    expected = _prime_vertical(latitude) * math.cos(math.radians(latitude)) * math.radians(step)
    assert path.length == pytest.approx(expected, abs=PLANE)
    assert float(path.heading_at(0.0)) == pytest.approx(0.0, abs=1e-5)
    assert path.frame == LocalFrame(latitude, 2.0)
    np.testing.assert_allclose(path.position(0.0), [0.0, 0.0], atol=EXACT)


def test_a_kml_line_due_north_has_the_meridians_length() -> None:
    step = 0.001
    path = read_path_kml(_named(_kml_line([[3.0, 45.0, 120.0], [3.0, 45.0 + step, 121.0]]),
                                "north.kml"))
    expected = _meridian(45.0 + step / 2.0) * math.radians(step)
    assert path.length == pytest.approx(expected, abs=PLANE)
    assert float(path.heading_at(0.0)) == pytest.approx(math.pi / 2.0, abs=1e-6)


def _field_points() -> np.ndarray:
    exact = Path.from_segments([Straight(30.0), Arc(12.0, math.pi / 2), Straight(20.0)],
                               start=(5.0, -3.0), start_heading=0.3)
    samples = exact.sample(1.0)
    return np.column_stack((samples.x, samples.y))


def test_kml_and_geojson_of_the_same_line_give_the_same_path() -> None:
    frame = LocalFrame(48.8, 2.3)
    lat, lon = frame.to_geodetic(*_field_points().T)
    coordinates = [[a, b] for a, b in zip(lon.tolist(), lat.tolist(), strict=True)]
    from_json = read_path(_named(_geojson_line(coordinates), "f.geojson"))
    from_kml = read_path(_named(_kml_line(coordinates), "f.kml"))
    assert from_json.frame == from_kml.frame
    assert from_json.length == pytest.approx(from_kml.length, abs=EXACT)
    s = np.linspace(0.0, from_json.length, 200)
    np.testing.assert_allclose(from_json.position(s), from_kml.position(s), atol=EXACT)


@pytest.mark.parametrize("header", ["lat,lon", "lon,lat", "Latitude , Longitude",
                                    "longitude,latitude,altitude", "lng,lat"])
def test_a_lat_lon_csv_gives_the_path_of_its_x_y_csv(header: str) -> None:
    frame = LocalFrame(-12.0, 130.0)
    points = _field_points()
    lat, lon = frame.to_geodetic(*points.T)
    names = [name.strip().lower() for name in header.split(",")]
    columns = {"lat": lat, "latitude": lat, "lon": lon, "lng": lon, "longitude": lon,
               "altitude": np.full(lat.size, 7.0)}
    rows = "".join(",".join(repr(float(columns[name][i])) for name in names) + "\n"
                   for i in range(lat.size))
    geodetic = read_path_csv(_named(header + "\n" + rows, "geo.csv"), frame=frame)
    metric = read_path_csv(_named("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in points.tolist()),
                                  "xy.csv"))
    assert geodetic.frame == frame and metric.frame is None
    s = np.linspace(0.0, metric.length, 100)
    np.testing.assert_allclose(geodetic.position(s), metric.position(s), atol=1e-6)


def test_the_origin_is_the_first_point_unless_a_frame_is_passed() -> None:
    text = "lat,lon\n45.0,3.0\n45.0,3.001\n45.0002,3.002\n"
    own = read_path(_named(text, "a.csv"))
    assert own.frame == LocalFrame(45.0, 3.0)
    np.testing.assert_allclose(own.position(0.0), [0.0, 0.0], atol=EXACT)
    shared = LocalFrame(45.0, 2.999)
    moved = read_path(_named(text, "a.csv"), frame=shared)
    assert moved.frame is shared
    assert float(moved.position(0.0)[0]) == pytest.approx(
        _prime_vertical(45.0) * math.cos(math.radians(45.0)) * math.radians(0.001), abs=PLANE)


def test_resolve_paths_shares_the_first_files_frame(tmp_path) -> None:
    first = tmp_path / "first.csv"
    first.write_text("lat,lon\n45.0,3.0\n45.0,3.001\n", encoding="utf-8")
    second = tmp_path / "second.geojson"
    second.write_text(_geojson_line([[3.0, 45.001], [3.001, 45.001]]), encoding="utf-8")
    paths = resolve_paths([str(first), "validation", str(second), "ab:45.002,3;45.002,3.001"])
    assert list(paths) == ["first", "validation", "second", "ab"]
    assert paths["first"].frame == paths["second"].frame == paths["ab"].frame == LocalFrame(
        45.0, 3.0)
    assert paths["validation"].frame is None
    north = float(paths["second"].position(0.0)[1])
    assert north == pytest.approx(_meridian(45.0005) * math.radians(0.001), abs=PLANE)


# -- GeoJSON structure -------------------------------------------------------------------------

_ROW_A = [[3.0, 45.0], [3.001, 45.0]]
_ROW_B = [[3.001, 45.00005], [3.0, 45.00005]]


def test_multilinestring_parts_and_join() -> None:
    text = json.dumps({"type": "Feature", "properties": {"name": "rows"},
                       "geometry": {"type": "MultiLineString", "coordinates": [_ROW_A, _ROW_B]}})
    parts = read_paths(_named(text, "field.geojson"))
    assert list(parts) == ["field-rows.1", "field-rows.2"]
    assert parts["field-rows.2"].position(0.0)[1] == pytest.approx(
        _meridian(45.0) * math.radians(0.00005), abs=PLANE)
    joined = read_paths(_named(text, "field.geojson"), multi="join", allow_crossings=True)
    assert list(joined) == ["field"]
    assert joined["field"].length > parts["field-rows.1"].length + parts["field-rows.2"].length
    with pytest.raises(PathError, match=r"field\.geojson: holds 2 lines .*multi='join'"):
        read_path(_named(text, "field.geojson"))
    chained = json.dumps({"type": "MultiLineString",
                          "coordinates": [_ROW_A, [_ROW_A[-1], [3.002, 45.0001]]]})
    path = read_path(_named(chained, "gap.geojson"), multi="join", smoothing=0.0)
    assert path.length == pytest.approx(
        read_path(_named(json.dumps({"type": "LineString", "coordinates": [*_ROW_A, [
            3.002, 45.0001]]}), "one.geojson"), smoothing=0.0).length, abs=EXACT)


def test_features_are_named_by_their_name_property_else_their_index() -> None:
    text = json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "north"},
         "geometry": {"type": "LineString", "coordinates": _ROW_A}},
        {"type": "Feature", "properties": None,
         "geometry": {"type": "LineString", "coordinates": _ROW_B}}]})
    assert list(read_paths(_named(text, "f.json"))) == ["f-north", "f-2"]


def test_write_path_geojson_round_trip_keeps_the_frame(tmp_path) -> None:
    frame = LocalFrame(50.1, -1.5, 30.0)
    exact = Path.from_segments([Straight(10.0), Arc(5.0, math.pi / 2), Straight(5.0)],
                               start=(100.0, 200.0), start_heading=0.5).with_frame(frame)
    file = tmp_path / "out.geojson"
    write_path_geojson(exact, file)
    back = read_path(file, smoothing=0.0)
    assert back.frame == frame
    assert back.length == pytest.approx(exact.length, abs=ROUND_TRIP)
    s = np.linspace(0.0, back.length, 300)
    s_exact, d_exact = exact.project_many(back.position(s), s_hint=s)
    np.testing.assert_allclose(d_exact, 0.0, atol=ROUND_TRIP)
    np.testing.assert_allclose(s_exact, s, atol=ROUND_TRIP)
    document = json.loads(file.read_text(encoding="utf-8"))
    lon, lat = document["features"][0]["geometry"]["coordinates"][0]
    expected_lat, expected_lon = frame.to_geodetic(100.0, 200.0)
    assert (lat, lon) == pytest.approx((expected_lat, expected_lon), abs=1e-12)


def test_write_path_geojson_needs_a_frame() -> None:
    plain = Path.from_segments([Straight(10.0)])
    with pytest.raises(PathError, match=r"path 'path' has no geodetic frame.*frame=LocalFrame"):
        write_path_geojson(plain, io.StringIO())
    buffer = io.StringIO()
    write_path_geojson({"a": plain, "b": plain}, buffer, frame=LocalFrame(10.0, 20.0))
    back = read_paths(_named(buffer.getvalue(), "two.geojson"), smoothing=0.0)
    assert list(back) == ["two-a", "two-b"]
    assert back["two-a"].frame == LocalFrame(10.0, 20.0)
    np.testing.assert_allclose(back["two-b"].position(10.0), [10.0, 0.0], atol=1e-6)


# -- KML structure -----------------------------------------------------------------------------

def test_kml_multigeometry_names_and_namespaces() -> None:
    text = ("<kml xmlns='http://www.opengis.net/kml/2.2' xmlns:gx='http://www.google.com/kml/"
            "ext/2.2'><Document><Placemark><name>A</name><MultiGeometry>"
            "<LineString><coordinates>3,45 3.001,45</coordinates></LineString>"
            "<LineString><coordinates>3.001,45 3.002,45.0001</coordinates></LineString>"
            "</MultiGeometry></Placemark><Placemark><LineString><coordinates>3,45.001 "
            "3.001,45.001</coordinates></LineString></Placemark></Document></kml>")
    assert list(read_paths(_named(text, "m.kml"))) == ["m-A.1", "m-A.2", "m-2"]
    assert list(read_paths(_named(text, "m.kml"), multi="join")) == ["m-A", "m-2"]


# -- errors ------------------------------------------------------------------------------------

def _line(*coordinates: object) -> str:
    return json.dumps({"type": "LineString", "coordinates": list(coordinates)})


BAD_GEOJSON = [
    ("", r"bad\.geojson: the file is empty"),
    ('{"type": "LineString", "coordinates": [[3, 45], [3, 4', r"bad\.geojson: line 1, column "
     r"\d+: not valid JSON"),
    ("[" * 50_000 + "]" * 50_000, r"bad\.geojson: (the JSON is nested too deeply|line 1)"),
    ("[1, 2]", r"expected a GeoJSON object .* found a JSON list"),
    ('{"type": "FeatureCollection", "features": []}', r"FeatureCollection is empty"),
    ('{"type": "FeatureCollection", "features": [3]}', r"feature 1: expected a Feature"),
    ('{"type": "Feature", "geometry": null}', r"feature 1 has no geometry"),
    ('{"type": "Feature", "geometry": {"type": "Point", "coordinates": [3, 45]}}',
     r"feature 1: geometry type 'Point' is not a line"),
    ('{"type": "Polygon", "coordinates": []}', r"geometry type 'Polygon' is not a line"),
    (_line([3, 45]), r"at least 2 points"),
    (_line([3, 45], [3, 45]), r"zero total length"),
    (_line([3, 45], [3.001, 45], [3.001, 45], [3.002, 45]),
     r"position 2 and position 3 are both"),
    (_line([3, 45], ["3.001", 45]), r"position 2: longitude '3\.001' is not a number"),
    (_line([3, 45], [3.001, True]), r"position 2: latitude True is not a number"),
    (_line([3, 45], [3.001]), r"position 2: expected \[longitude, latitude\]"),
    (_line([3, 45], 7), r"position 2: expected"),
    ('{"type": "LineString", "coordinates": [[3, 45], [NaN, 45]]}',
     r"NaN or infinite coordinates: position 2"),
    ('{"type": "LineString", "coordinates": [[3, 45], [1e999, 45]]}', r"NaN or infinite"),
    (_line([3, 45], [3, 10 ** 400]), r"NaN or infinite"),
    (_line([45, 3], [45.001, 95]), r"position 2: latitude 95\.0 is outside .*swapped"),
    (_line([652000.0, 6862000.0], [652100.0, 6862000.0]),
     r"position 1: latitude 6862000\.0 is outside .*projected coordinates"),
    (_line([0, 0], [10, 30]), r"span .* km, more than a field .*mis-projected"),
    (_line([3, 45], [3.001, 45], [3.0005, 45.0001], [3.0005, 44.9999]),
     r"crosses itself: the segment position 1–position 2 crosses the segment position "
     r"3–position 4"),
    (_line([3, 45], [3.002, 45], [3.001, 45]), r"doubles back on itself \(self-overlapping\) "
     r"at position 2 \(a turn of 180\.00°\)"),
    (_line([3, 45], [3.002, 45], [3.002, 45.001], [3.001, 45.001], [3.001, 44.9]),
     r"crosses itself"),
    ('{"type": "LineString", "coordinates": [[3, 45], [3.001, 45]], "crs": {"type": "name", '
     '"properties": {"name": "urn:ogc:def:crs:EPSG::2154"}}}', r"not WGS84 .*reproject"),
    ('{"type": "FeatureCollection", "hitchtrack:frame": {"latitude": 95, "longitude": 3}, '
     '"features": [{"type": "Feature", "geometry": ' + _line([3, 45], [3.001, 45]) + "}]}",
     r"'hitchtrack:frame': LocalFrame\.latitude"),
]


@pytest.mark.parametrize(("text", "message"), BAD_GEOJSON)
def test_bad_geojson_files_raise_clear_errors(text: str, message: str) -> None:
    with pytest.raises(PathError, match=message) as raised:
        read_path(_named(text, "bad.geojson"))
    assert str(raised.value).startswith("bad.geojson: ") or "bad.geojson" in str(raised.value)


def _kml(body: str) -> str:
    return f"<?xml version='1.0'?>\n<kml>\n<Document>\n{body}\n</Document>\n</kml>\n"


def _placemark(coordinates: str) -> str:
    return f"<Placemark>\n<LineString>\n<coordinates>\n{coordinates}\n</coordinates>\n" \
           "</LineString>\n</Placemark>"


BILLION_LAUGHS = ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
                  + "".join(f' <!ENTITY lol{k} "{("&lol" + str(k - 1) + ";") * 10}">\n'
                            if k > 1 else ' <!ENTITY lol1 "&lol;&lol;&lol;&lol;&lol;">\n'
                            for k in range(1, 10))
                  + "]>\n<kml>&lol9;</kml>\n")
EXTERNAL = ('<?xml version="1.0"?>\n<!DOCTYPE kml [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
            "<kml>&x;</kml>")

BAD_KML = [
    ("", r"bad\.kml: the file is empty"),
    ("<kml><Document>", r"bad\.kml: line 1, column \d+: not well-formed XML"),
    ("just text", r"line 1, column 1: not well-formed XML"),
    (BILLION_LAUGHS, r"bad\.kml: line 2: the file has a document type declaration"),
    (EXTERNAL, r"document type declaration"),
    ("<a>" * 200 + "</a>" * 200, r"line 1: elements are nested more than 100 deep"),
    ("PK\x03\x04zipped", r"KMZ \(zip\) file"),
    (_kml(""), r"no <LineString> with <coordinates> found"),
    (_kml("<Placemark>\n<Point><coordinates>3,45</coordinates></Point>\n</Placemark>"),
     r"bad\.kml: line 5: placemark 1: a <Point> is not a line"),
    (_kml(_placemark("3,45")), r"at least 2 points"),
    (_kml(_placemark("3,45\n3.001,45\n3.002,abc")),
     r"line 9: placemark 1: latitude 'abc' is not a number"),
    (_kml(_placemark("3,45\n3.001;45")), r"line 8: .*expected a tuple 'longitude,latitude"),
    (_kml(_placemark("3,45\n3.001,45,1,2")), r"line 8: .*expected a tuple"),
    (_kml(_placemark("3,45\n3.001,nan")), r"NaN or infinite coordinates: line 8"),
    (_kml(_placemark("3,45\n3.001,45\n3.001,45\n3.002,45")),
     r"line 8 and line 9 are both"),
    (_kml(_placemark("45,3\n45.001,120")), r"line 8: latitude 120\.0 is outside"),
    (_kml(_placemark("3,45\n3.002,45\n3.001,45")), r"doubles back on itself .* at line 8"),
    (_kml(_placemark("10,20\n30,40")), r"more than a field"),
]


@pytest.mark.parametrize(("text", "message"), BAD_KML)
def test_bad_kml_files_raise_clear_errors(text: str, message: str) -> None:
    with pytest.raises(PathError, match=message):
        read_path(_named(text, "bad.kml"))


BAD_CSV = [
    ("lat,lon\n45,3\n", r"bad\.csv: needs at least 2 points"),
    ("lat\n45\n", r"line 1: expected .* \(missing a longitude \('lon'\) column\)"),
    ("x,y,lat,lon\n0,0,45,3\n", r"line 1: .*both metric .* keep one pair"),
    ("lat,latitude,lon\n1,2,3\n", r"names the lat/latitude column more than once"),
    ("lat,lon\n45,3\n45,east\n", r"line 3: lon = 'east' is not a number"),
    ("lat,lon\n45,3\n45,inf\n", r"NaN or infinite coordinates: line 3"),
    ("lat,lon\n45,3\n45.001,3\n3.002,45\n", r"more than a field"),
    ("lon,lat\n45,3\n45.0001,93\n", r"line 3: latitude 93\.0 is outside .*swapped"),
    ("lat,lon\n0,0\n12,15\n", r"span .* km"),
    ("lat,lon\n45,3\n45,3.001\n45,3.001\n", r"line 3 and line 4 are both"),
    ("x,y\n0,0\n10,0\n5,5\n5,-5\n", r"bad\.csv: the path crosses itself: the segment line 2–"
     r"line 3 crosses the segment line 4–line 5 at \(5, 0\) m"),
    ("x,y\n0,0\n10,0\n20,0\n15,0\n", r"doubles back on itself .* at line 4"),
    ("x,y\n0,0\n10,0\n10,5\n5,5\n5,0\n2,0\n", r"runs over itself \(self-overlapping\): the "
     r"segment line 2–line 3 and the segment line 6–line 7 share 3 m"),
]


@pytest.mark.parametrize(("text", "message"), BAD_CSV)
def test_bad_lat_lon_csv_files_raise_clear_errors(text: str, message: str) -> None:
    with pytest.raises(PathError, match=message):
        read_path(_named(text, "bad.csv"))


def test_a_frame_far_from_the_field_is_refused() -> None:
    with pytest.raises(PathError, match=r"line 3 is 111\.\d km from the frame origin"):
        read_path_csv(_named("lat,lon\n45,3\n45,3.001\n", "far.csv"), frame=LocalFrame(44.0, 3.0))


def test_crossings_may_be_allowed_but_overlaps_never() -> None:
    loop = "x,y\n0,0\n10,0\n10,10\n5,10\n5,-5\n"
    with pytest.raises(PathError, match="crosses itself"):
        read_path(_named(loop, "loop.csv"))
    assert read_path(_named(loop, "loop.csv"), allow_crossings=True).length > 30.0
    closed = "x,y\n0,0\n10,0\n10,10\n0,10\n0,0\n"
    assert read_path(_named(closed, "ring.csv")).length > 40.0
    with pytest.raises(PathError, match="runs over itself"):
        read_path(_named("x,y\n0,0\n10,0\n10,5\n5,5\n5,0\n2,0\n", "back.csv"),
                  allow_crossings=True)


def test_the_dispatcher_sniffs_unknown_extensions_and_reads_missing_files_clearly(
        tmp_path) -> None:
    for name, text in (("a.dat", _geojson_line(_ROW_A)), ("b.xml", _kml_line(_ROW_A)),
                       ("c", "lat,lon\n45,3\n45,3.001\n")):
        file = tmp_path / name
        file.write_text(text, encoding="utf-8")
        assert read_path(file).length == pytest.approx(78.8, abs=0.1)
    with pytest.raises(PathError, match=r"nowhere\.kml: cannot read the file"):
        read_path(tmp_path / "nowhere.kml")
    with pytest.raises(PathError, match=r"cannot read the file"):
        read_path(tmp_path)
    with pytest.raises(PathError, match="format must be one of"):
        read_path(tmp_path / "a.dat", format="shp")  # type: ignore[arg-type]


def test_metric_csv_still_round_trips(tmp_path) -> None:
    exact = Path.from_segments([Straight(10.0), Arc(5.0, 1.0)])
    file = tmp_path / "m.csv"
    write_path_csv(exact, file)
    back = read_path(file, smoothing=0.0)
    assert back.frame is None
    assert back.length == pytest.approx(exact.length, abs=ROUND_TRIP)


# -- command line ------------------------------------------------------------------------------

def test_cli_reads_every_format_and_writes_geojson(tmp_path, capsys) -> None:
    kml = tmp_path / "north.kml"
    kml.write_text(_kml_line([[3.0, 45.0], [3.0, 45.0005], [3.0001, 45.001]]), encoding="utf-8")
    out = tmp_path / "all.geojson"
    assert main(["paths", "--set", str(kml), "ab:45,3.001;45.001,3.001;rows=2;spacing=6",
                 "training", "--geojson", str(out), "--origin", "45", "3"]) == 0
    table = capsys.readouterr().out
    assert "north" in table and "ab-2" in table and "T1-left-12" in table
    back = read_paths(out)
    assert back["all-ab-2"].frame == LocalFrame(45.0, 3.0)
    np.testing.assert_allclose(back["all-ab-1"].position(0.0), resolve_path(
        "ab:45,3.001;45.001,3.001", frame=LocalFrame(45.0, 3.0)).position(0.0), atol=1e-6)
    assert main(["paths", "--set", "training", "--geojson", str(out)]) == 2
    assert "give --origin LAT LON" in capsys.readouterr().err


def test_cli_simulate_takes_a_spec_and_refuses_a_file_of_many_lines(tmp_path, capsys) -> None:
    arguments = ["simulate", "--controller", "backstepping", "--mount", "FL", "--quiet"]
    assert main([*arguments, "--path", "aplus-xy:0,0;90;length=15"]) == 0
    assert "completed" in capsys.readouterr().out
    many = tmp_path / "many.geojson"
    write_path_geojson({"a": Path.from_segments([Straight(5.0)]),
                        "b": Path.from_segments([Straight(5.0)], start=(0.0, 3.0))},
                       many, frame=LocalFrame(0.0, 0.0))
    assert main([*arguments, "--path", str(many)]) == 2
    assert "gives 2 paths ('many-a', 'many-b')" in capsys.readouterr().err
    bad = tmp_path / "bad.kml"
    bad.write_text(_kml(_placemark("3,45\n3.001,x")), encoding="utf-8")
    assert main([*arguments, "--path", str(bad)]) == 2
    assert "bad.kml: line 8: placemark 1: latitude 'x' is not a number" in \
        capsys.readouterr().err


def test_a_lat_lon_path_runs_as_its_metric_twin(tmp_path) -> None:
    """The frame changes nothing for the simulation: same implement errors to 1 mm."""
    frame = LocalFrame(45.0, 3.0)
    points = _field_points()
    lat, lon = frame.to_geodetic(*points.T)
    geo = tmp_path / "geo.csv"
    rows = zip(lat.tolist(), lon.tolist(), strict=True)
    geo.write_text("lat,lon\n" + "".join(f"{a!r},{b!r}\n" for a, b in rows), encoding="utf-8")
    metric = tmp_path / "metric.csv"
    metric.write_text("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in points.tolist()),
                      encoding="utf-8")
    a, b = read_path(geo, frame=frame), read_path(metric)
    s = np.linspace(0.0, a.length, 50)
    np.testing.assert_allclose(a.curvature_at(s), b.curvature_at(s), atol=DISCRETE)
