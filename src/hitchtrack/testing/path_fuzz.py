"""Fuzzing the path readers: valid seed files, mutations of them, and the outcome of a read.

Used by the property tests (``tests/unit/test_path_fuzz.py``) and by
``benchmarks/fuzz_paths.py``, which reads 10⁴ mutated files per format and counts the
outcomes. A read has one of three outcomes (:func:`read_outcome`): ``"path"`` (a path was
built), ``"error"`` (a :class:`~hitchtrack.paths.PathError` whose message names the file: the
clear error the readers promise), or ``"crash"`` (any other exception, or a PathError that
does not say which file).

Examples
--------
>>> import random
>>> rng = random.Random(3)
>>> seed = seed_file("kml", rng)
>>> seed.startswith(b"<?xml")
True
>>> len(mutate(seed, "kml", rng)) > 0
True
"""

from __future__ import annotations

import json
import math
import random
import re
from collections.abc import Callable

import numpy as np

from hitchtrack.paths import Arc, Path, PathError, Straight

__all__ = ["FUZZ_FORMATS", "MUTATIONS", "mutate", "read_outcome", "seed_file"]

#: The formats fuzzed, with the extension of their files.
FUZZ_FORMATS = {"csv": ".csv", "geojson": ".geojson", "kml": ".kml"}

#: Values that replace a number: non-finite, out of range, huge, not numbers at all.
_NASTY_NUMBERS = [
    "NaN", "nan", "inf", "-Infinity", "1e309", "-1e309", "1e308", "1e20", "-1e20", "123456.789",
    "91", "-90.0000001", "181", "-180.5", "0", "-0", "", " ", "abc", "true", "null", '"3.5"',
    "[]", "{}", "1" * 400, "0x1F", "1_000", "1e-320", "1,5", "--3", ".", "e5",
]
#: Chunks inserted at random places.
_JUNK = [
    "\x00", "\ufeff", "\r", "\n\n", ",", ";", "{", "}", "[", "]", "<", ">", "&amp;", "&x;",
    "]]>", "<!--", "-->", '"', "'", "\\", "\u2028", "é", "\U0001f600", "#", "<![CDATA[",
    "<!DOCTYPE kml [<!ENTITY a 'b'>]>", "<?xml version='1.0' encoding='latin-1'?>",
    '{"type": "Point", "coordinates": [1, 2]}', "<Point><coordinates>1,2</coordinates></Point>",
    "lat,lon\n", "x,y\n", "NaN", "1e999",
]
_TYPES = ["Point", "Polygon", "MultiPoint", "GeometryCollection", "Feature", "FeatureCollection",
          "LineString", "MultiLineString", "", "linestring"]
_NUMBER = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")


# -- seed files --------------------------------------------------------------------------------

def _seed_path(rng: random.Random) -> Path:
    segments: list[Straight | Arc] = [Straight(rng.uniform(3.0, 20.0))]
    for _ in range(rng.randint(0, 3)):
        radius = rng.choice([-1.0, 1.0]) * rng.uniform(4.0, 30.0)
        segments.append(Arc(radius, rng.uniform(0.2, 1.5)))
        segments.append(Straight(rng.uniform(2.0, 15.0)))
    return Path.from_segments(segments, start=(rng.uniform(-50, 50), rng.uniform(-50, 50)),
                              start_heading=rng.uniform(-math.pi, math.pi))


def _seed_points(rng: random.Random) -> np.ndarray:
    samples = _seed_path(rng).sample(rng.uniform(0.5, 3.0))
    return np.column_stack((samples.x, samples.y))


def _geodetic(points: np.ndarray, rng: random.Random) -> tuple[list[float], list[float]]:
    from hitchtrack.geodesy import LocalFrame

    frame = LocalFrame(rng.uniform(-70.0, 70.0), rng.uniform(-179.0, 179.0))
    lat, lon = frame.to_geodetic(points[:, 0], points[:, 1])
    return np.atleast_1d(lat).tolist(), np.atleast_1d(lon).tolist()


def seed_file(format: str, rng: random.Random) -> bytes:
    """A valid path file of a random small path (20–100 points), in a random layout.

    Parameters
    ----------
    format : {"csv", "geojson", "kml"}
        The format.
    rng : random.Random
        The source of randomness.

    Returns
    -------
    bytes
        The file's content (UTF-8).
    """
    points = _seed_points(rng)
    if format == "csv":
        if rng.random() < 0.4:
            header = rng.choice(["x,y", "X, Y", "t,x,y", "x,y,speed"])
            names = [name.strip().lower() for name in header.split(",")]
            rows = [",".join(repr(float(x)) if n == "x" else repr(float(y)) if n == "y" else "1"
                             for n in names) for x, y in points.tolist()]
        else:
            lat, lon = _geodetic(points, rng)
            header = rng.choice(["lat,lon", "lon,lat", "latitude,longitude", "Lng, Lat"])
            names = [name.strip().lower() for name in header.split(",")]
            rows = [",".join(repr(a) if n.startswith("lat") else repr(b) for n in names)
                    for a, b in zip(lat, lon, strict=True)]
        return ("# fuzz seed\n" + header + "\n" + "\n".join(rows) + "\n").encode()
    lat, lon = _geodetic(points, rng)
    coordinates = [[b, a] for a, b in zip(lat, lon, strict=True)]
    if format == "geojson":
        layout = rng.randrange(4)
        geometry: dict[str, object] = {"type": "LineString", "coordinates": coordinates}
        if layout == 3:
            half = len(coordinates) // 2
            geometry = {"type": "MultiLineString",
                        "coordinates": [coordinates[:half + 1], coordinates[half:]]}
        if layout == 0:
            document: dict[str, object] = geometry
        else:
            feature: dict[str, object] = {"type": "Feature", "properties": {"name": "row"},
                                          "geometry": geometry}
            document = feature if layout == 1 else {"type": "FeatureCollection",
                                                    "features": [feature]}
        return json.dumps(document, indent=rng.choice([None, 1])).encode()
    tuples = "\n".join(f"{lo!r},{la!r},0" for lo, la in coordinates)
    namespace = rng.choice([' xmlns="http://www.opengis.net/kml/2.2"', ""])
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<kml{namespace}>\n<Document>\n'
            f"<Placemark>\n<name>row</name>\n<LineString>\n<coordinates>\n{tuples}\n"
            "</coordinates>\n</LineString>\n</Placemark>\n</Document>\n</kml>\n").encode()


# -- mutations ---------------------------------------------------------------------------------

def _truncate(data: bytes, format: str, rng: random.Random) -> bytes:
    return data[:rng.randrange(len(data) + 1)]


def _flip_bytes(data: bytes, format: str, rng: random.Random) -> bytes:
    buffer = bytearray(data)
    for _ in range(rng.randint(1, 5)):
        if buffer:
            buffer[rng.randrange(len(buffer))] = rng.randrange(256)
    return bytes(buffer)


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def _delete_line(data: bytes, format: str, rng: random.Random) -> bytes:
    lines = _lines(data)
    del lines[rng.randrange(len(lines))]
    return b"\n".join(lines)


def _duplicate_line(data: bytes, format: str, rng: random.Random) -> bytes:
    lines = _lines(data)
    index = rng.randrange(len(lines))
    lines[index:index] = [lines[index]] * rng.randint(1, 3)
    return b"\n".join(lines)


def _swap_lines(data: bytes, format: str, rng: random.Random) -> bytes:
    lines = _lines(data)
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines)


def _numbers(data: bytes) -> list[re.Match[bytes]]:
    return list(_NUMBER.finditer(data))


def _replace_number(data: bytes, format: str, rng: random.Random) -> bytes:
    found = _numbers(data)
    if not found:
        return data
    match = rng.choice(found)
    return data[:match.start()] + rng.choice(_NASTY_NUMBERS).encode() + data[match.end():]


def _scale_numbers(data: bytes, format: str, rng: random.Random) -> bytes:
    factor = rng.choice([1e-5, 1e3, 1e5, 1e7, -1.0, 1e300])

    def scaled(match: re.Match[bytes]) -> bytes:
        return repr(float(match.group()) * factor).encode()

    return _NUMBER.sub(scaled, data)


def _swap_coordinates(data: bytes, format: str, rng: random.Random) -> bytes:
    """Swap the two coordinates of every point (lat ↔ lon, x ↔ y, or the header cells)."""
    pair = re.compile(rb"(-?[\d.eE+-]+)(\s*,\s*)(-?[\d.eE+-]+)")
    return pair.sub(lambda m: m.group(3) + m.group(2) + m.group(1), data)


def _insert_junk(data: bytes, format: str, rng: random.Random) -> bytes:
    position = rng.randrange(len(data) + 1)
    junk = rng.choice(_JUNK).encode() if rng.random() < 0.8 else bytes(
        rng.randrange(256) for _ in range(rng.randint(1, 20)))
    return data[:position] + junk + data[position:]


def _wrong_type(data: bytes, format: str, rng: random.Random) -> bytes:
    if format == "kml":
        tag = rng.choice([b"Point", b"Polygon", b"LinearRing", b"MultiGeometry", b"Folder", b"x"])
        return data.replace(b"LineString", tag, rng.choice([1, 2]))
    if format == "csv":
        return data.replace(b"lat", b"lattitude", 1) if rng.random() < 0.5 else data.replace(
            b"\n", b"\n" + rng.choice([b"a,b", b"1;2", b'"x","y"']) + b"\n", 1)
    try:
        document = json.loads(data)
    except (ValueError, RecursionError):
        return data
    choice = rng.randrange(4)
    text = json.dumps(document)
    if choice == 0:
        return re.sub(r'"type": "[A-Za-z]*"', f'"type": "{rng.choice(_TYPES)}"', text,
                      count=1).encode()
    if choice == 1:
        return text.replace('"coordinates"', '"coords"', 1).encode()
    if choice == 2:
        return text.replace('"features": [', '"features": {"a": [', 1).encode()
    return re.sub(r"\[(-?[\d.eE+-]+), ", rng.choice(['["3", ', "[true, ", "[null, ", "[[1], "]),
                  text, count=rng.randint(1, 3)).encode()


def _deep_nesting(data: bytes, format: str, rng: random.Random) -> bytes:
    depth = rng.choice([50, 500, 5_000, 100_000])
    if format == "geojson":
        return b"[" * depth + data + b"]" * depth
    if format == "kml":
        return data.replace(b"<Document>", b"<Folder>" * depth + b"<Document>", 1) \
            + b"</Folder>" * depth
    return b"x,y\n" + b"0,0\n" * min(depth, 20_000)


def _repeat(data: bytes, format: str, rng: random.Random) -> bytes:
    return data * rng.randint(2, 3)


def _empty(data: bytes, format: str, rng: random.Random) -> bytes:
    return rng.choice([b"", b" \n\t", b"\xef\xbb\xbf", b"#\n"])


def _reencode(data: bytes, format: str, rng: random.Random) -> bytes:
    text = data.decode("utf-8", errors="replace") + rng.choice(["", "é", "ß"])
    return text.encode(rng.choice(["utf-16", "latin-1", "cp1252"]), errors="replace")


def _entity_bomb(data: bytes, format: str, rng: random.Random) -> bytes:
    bomb = (b'<?xml version="1.0"?>\n<!DOCTYPE kml [<!ENTITY a "aaaaaaaaaa">'
            + b"".join(b'<!ENTITY a%d "&a%d;&a%d;&a%d;&a%d;&a%d;&a%d;&a%d;&a%d;&a%d;&a%d;">'
                       % ((k,) + (k - 1,) * 10) for k in range(1, 10)).replace(b"&a0;", b"&a;")
            + b"]>\n")
    return bomb + data.split(b"?>", 1)[-1].replace(b"<name>row", b"<name>&a9;", 1)


#: The mutations, by name.
MUTATIONS: dict[str, Callable[[bytes, str, random.Random], bytes]] = {
    "truncate": _truncate, "flip bytes": _flip_bytes, "delete line": _delete_line,
    "duplicate line": _duplicate_line, "swap lines": _swap_lines,
    "replace number": _replace_number, "scale numbers": _scale_numbers,
    "swap coordinates": _swap_coordinates, "insert junk": _insert_junk,
    "wrong type": _wrong_type, "deep nesting": _deep_nesting, "repeat": _repeat,
    "empty": _empty, "re-encode": _reencode, "entity bomb": _entity_bomb,
}
_RARE = {"empty", "deep nesting", "repeat", "entity bomb", "re-encode", "scale numbers"}


def mutate(data: bytes, format: str, rng: random.Random, *, count: int | None = None) -> bytes:
    """Apply 1–3 random mutations (:data:`MUTATIONS`) to a file's content.

    Parameters
    ----------
    data : bytes
        The file's content.
    format : {"csv", "geojson", "kml"}
        Its format (some mutations are format-aware).
    rng : random.Random
        The source of randomness.
    count : int, optional
        The number of mutations (random 1–3 by default).

    Returns
    -------
    bytes
        The mutated content.
    """
    common = [name for name in MUTATIONS if name not in _RARE]
    for _ in range(count if count is not None else rng.randint(1, 3)):
        name = rng.choice(sorted(_RARE)) if rng.random() < 0.15 else rng.choice(common)
        data = MUTATIONS[name](data, format, rng)
    return data


def read_outcome(file: object) -> tuple[str, str]:
    """Read a path file with :func:`hitchtrack.io.read_paths` and say how it went.

    Parameters
    ----------
    file : str, os.PathLike or file object
        The file (a stream should have a ``name``).

    Returns
    -------
    outcome : {"path", "error", "crash"}
        ``"path"``: paths were read; ``"error"``: a PathError naming the file; ``"crash"``:
        anything else.
    detail : str
        The number of paths, or the message (with the exception type for a crash).
    """
    import os

    from hitchtrack.io._path_input import source_name
    from hitchtrack.io.path_files import read_paths

    name = source_name(file)  # type: ignore[arg-type]
    try:
        found = read_paths(file)  # type: ignore[arg-type]
    except PathError as error:
        message = str(error)
        if name in message or os.path.basename(name) in message:
            return "error", message
        return "crash", f"PathError without the file name: {message}"
    except Exception as error:  # the fuzzer's whole point: report, never raise
        return "crash", f"{type(error).__name__}: {error}"
    if not found or not all(isinstance(path, Path) and path.length > 0.0
                            for path in found.values()):
        return "crash", f"read_paths returned {found!r}"
    return "path", f"{len(found)} path(s)"
