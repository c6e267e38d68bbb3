"""hitchtrack.io.paths: CSV round trip, tolerant parsing and error messages."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from conftest import DISCRETE
from hitchtrack.io import read_path_csv, write_path_csv
from hitchtrack.paths import Arc, Path, PathError, Straight

#: Agreement of a path read back (interpolated at 0.1 m) with the exact one [m]; the cubic
#: interpolation rings by a few 1e-5 m at the curvature jumps.
ROUND_TRIP = 1e-4


@pytest.fixture
def line_arc_line() -> Path:
    return Path.from_segments([Straight(10.0), Arc(5.0, math.pi / 2), Straight(5.0)],
                              start=(100.0, 200.0), start_heading=0.5)


def test_round_trip_through_a_file(tmp_path, line_arc_line: Path) -> None:
    file = tmp_path / "path.csv"
    write_path_csv(line_arc_line, file, spacing=0.1)
    lines = file.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "x,y"
    assert len(lines) == 1 + math.ceil(line_arc_line.length / 0.1) + 1
    back = read_path_csv(file, smoothing=0.0)
    assert back.length == pytest.approx(line_arc_line.length, abs=ROUND_TRIP)
    s = np.linspace(0.0, back.length, 500)
    s_exact, d_exact = line_arc_line.project_many(back.position(s), s_hint=s)
    np.testing.assert_allclose(d_exact, 0.0, atol=ROUND_TRIP)
    np.testing.assert_allclose(s_exact, s, atol=ROUND_TRIP)


def test_round_trip_with_default_smoothing_stays_close(line_arc_line: Path) -> None:
    buffer = io.StringIO()
    write_path_csv(line_arc_line, buffer)
    buffer.seek(0)
    back = read_path_csv(buffer)
    samples = back.sample(0.1)
    _, d = line_arc_line.project_many(np.column_stack((samples.x, samples.y)), s_hint=samples.s)
    assert np.abs(d).max() < 10.0 * DISCRETE  # the 0.5 m smoothing rounds the arc's corners
    assert back.transitions == pytest.approx(line_arc_line.transitions, abs=0.1)


def test_header_whitespace_case_extra_columns_and_comments() -> None:
    text = (
        "# recorded by the robot\n"
        "\n"
        " t , X , Y , speed \n"
        "0, 0.0, 0.0, 1\n"
        "1, 1.0, 0.0, 1\n"
        "  # a comment between rows\n"
        "2, 2.0 ,0.0, 1\n"
        "3, 3.0, 0.0 , 1\n"
        "\n"
    )
    path = read_path_csv(io.StringIO(text), smoothing=0.0)
    assert path.length == pytest.approx(3.0, abs=1e-9)
    np.testing.assert_allclose(path.position(1.5), [1.5, 0.0], atol=1e-9)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", r"empty; expected a header line .*'x,y'"),
        ("# only a comment\n", r"empty; expected a header line"),
        ("0.0,0.0\n1.0,0.0\n", r"line 1: expected a header line .*'x,y'.*found '0\.0,0\.0'"),
        ("a,b\n0,0\n1,0\n", r"line 1: expected .*found 'a,b' \(missing column\(s\) 'x', 'y'\)"),
        ("x,x,y\n0,0,0\n", r"names column 'x' more than once"),
        ("x,y\n0,0\n1,zero\n", r"line 3: y = 'zero' is not a number"),
        ("x,y\n0,0\n\n1\n", r"line 4: expected 2 cells .* found 1"),
        ("x,y\n0,0\n1,0,5\n", r"line 3: expected 2 cells"),
        ("x,y\n0,0\nnan,1\n2,0\n", r"NaN or infinite values: line 3 = \(nan, 1\.0\)"),
        ("x,y\n0,0\n1,0\n# gap\n1,0\n2,0\n", r"line 3 and line 5 are both \(1\.0, 0\.0\)"),
        ("x,y\n0,0\n", r"at least 2 points"),
    ],
)
def test_bad_files(text: str, message: str) -> None:
    with pytest.raises(PathError, match=message):
        read_path_csv(io.StringIO(text))


def test_errors_name_the_file(tmp_path) -> None:
    file = tmp_path / "field.csv"
    file.write_text("x,y\n0,0\n1,oops\n", encoding="utf-8")
    with pytest.raises(PathError, match=r"field\.csv: line 3: y = 'oops'"):
        read_path_csv(file)


def test_fit_errors_name_the_file() -> None:
    angles = np.linspace(0.0, math.pi, 40)
    rows = "".join(f"{3 * math.sin(a)!r},{3 - 3 * math.cos(a)!r}\n" for a in angles)
    stream = io.StringIO("x,y\n" + rows)
    stream.name = "turn.csv"
    with pytest.raises(PathError, match=r"turn\.csv: .*sharper than max_curvature = 0\.1"):
        read_path_csv(stream, max_curvature=0.1)
