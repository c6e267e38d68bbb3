"""Time Path.project (scalar, the simulator's hot path), Path.project_many and the path readers.

Run ``python benchmarks/bench_paths.py``; prints µs per call (best of several repeats, CPU
time, so that other processes on the machine weigh less). ``project`` includes the Python
call; ``many`` is the compiled kernel alone, the cost the simulators pay per match. ``step
hint`` hints are a simulator step away from the point (±0.02 m, the previous match at
1 m/s), ``hint`` ones up to ±0.3 m.
Then the time and peak memory of reading a generated field path of :data:`FILE_POINTS` points
in each file format (CSV, GeoJSON, KML; latitude/longitude), each read in a fresh process so
that the peak resident memory is its own, printed OK / SLOW against :data:`FILE_TIME_TARGET`
and :data:`FILE_MEMORY_TARGET`. ``--points N`` reads files of N points instead (1.3·10⁶ points
make a 50 MB CSV file); ``--formats`` picks formats; ``--files-only`` skips the projection
timings.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np

from hitchtrack.geodesy import LocalFrame
from hitchtrack.paths import Arc, Clothoid, Path, Straight

REPEATS = 5
CALLS = 20_000
#: Largest distance of a "step hint" from the point's abscissa [m].
STEP_HINT = 0.02
#: Points of the generated path files.
FILE_POINTS = 100_000
#: Reading one file of FILE_POINTS points: at most this long [s] …
FILE_TIME_TARGET = 5.0
#: … and a peak resident memory of at most this [bytes] (interpreter and libraries included:
#: about 150 MB before the file is read).
FILE_MEMORY_TARGET = 400 * 2**20
#: Longest path the generated files hold [m] (the readers' cap is 30 km).
FILE_PATH_LENGTH = 25_000.0


def paths() -> dict[str, Path]:
    field = Path.from_segments(
        [Straight(20.0), Arc(10.0, math.pi / 2), Straight(15.0), Arc(8.0, math.pi / 2),
         Arc(-12.0, math.pi / 2), Straight(20.0)]
    )
    clothoids = Path.from_segments(
        [Straight(10.0), Clothoid(10.0, 0.0, 0.2), Arc(5.0, 1.0), Clothoid(10.0, 0.2, -0.2),
         Straight(10.0)]
    )
    samples = field.sample(0.25)
    sampled = Path.from_points(np.column_stack((samples.x, samples.y)))
    return {"arcs+lines": field, "clothoids": clothoids, "sampled": sampled}


def best_us(statement, number: int) -> float:
    """Best time of ``statement`` over REPEATS repeats of ``number`` calls [µs per call]."""
    timer = timeit.Timer(statement, timer=time.process_time)
    return min(timer.repeat(number=number, repeat=REPEATS)) / number * 1e6


def time_path(path: Path,
              rng: np.random.Generator) -> tuple[float, float, float, float, float]:
    """µs per point: project with hint, global; project_many with step hints, hints, global."""
    s = rng.uniform(0.0, path.length, CALLS)
    d = rng.uniform(-1.0, 1.0, CALLS)
    points = path.position(s, d)
    hints = s + rng.uniform(-0.3, 0.3, CALLS)
    step_hints = s + rng.uniform(-STEP_HINT, STEP_HINT, CALLS)
    rows = [tuple(p) for p in points.tolist()]
    pairs = list(zip(rows, hints.tolist(), strict=True))

    def hinted() -> None:
        for xy, hint in pairs:
            path.project(xy, s_hint=hint)

    def global_search() -> None:
        for xy in rows:
            path.project(xy)

    return (
        best_us(hinted, 1) / CALLS,
        best_us(global_search, 1) / CALLS,
        best_us(lambda: path.project_many(points, s_hint=step_hints), 1) / CALLS,
        best_us(lambda: path.project_many(points, s_hint=hints), 1) / CALLS,
        best_us(lambda: path.project_many(points), 1) / CALLS,
    )


def field_points(count: int) -> tuple[np.ndarray, np.ndarray]:
    """Latitudes and longitudes [deg] of ``count`` points along a serpentine coverage path.

    Rows of 200 m, 6 m apart, joined by half-circle headland turns of radius 3 m, near
    45° N 3° E; the path is :data:`FILE_PATH_LENGTH` long at most, the points evenly spaced
    (0.25 m for 10⁵ points). A little noise (4 % of the spacing, 1 cm for 10⁵ points) keeps
    the samples from being exact.
    """
    spacing = min(0.25, FILE_PATH_LENGTH / count)
    rows = math.ceil(count * spacing / (200.0 + 3.0 * math.pi))
    segments = []
    for row in range(rows):
        segments.append(Straight(200.0))
        segments.append(Arc(3.0 if row % 2 == 0 else -3.0, math.pi))
    field = Path.from_segments(segments)
    s = spacing * np.arange(count)
    x, y = field.position(s).T
    noise = np.random.default_rng(1).normal(0.0, 0.04 * spacing, (2, count))
    frame = LocalFrame(45.0, 3.0)
    latitude, longitude = frame.to_geodetic(x + noise[0], y + noise[1])
    return np.asarray(latitude), np.asarray(longitude)


def write_field_file(kind: str, count: int, directory: str) -> str:
    """Write the :func:`field_points` path as a ``kind`` ("csv", "geojson", "kml") file."""
    latitude, longitude = field_points(count)
    pairs = zip(latitude.tolist(), longitude.tolist(), strict=True)
    name = os.path.join(directory, f"field.{kind}")
    with open(name, "w", encoding="utf-8") as file:
        if kind == "csv":
            file.write("lat,lon\n")
            file.writelines(f"{lat!r},{lon!r}\n" for lat, lon in pairs)
        elif kind == "geojson":
            file.write('{"type":"Feature","properties":{"name":"field"},"geometry":'
                       '{"type":"LineString","coordinates":[')
            file.write(",".join(f"[{lon!r},{lat!r}]" for lat, lon in pairs))
            file.write("]}}\n")
        else:
            file.write('<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.'
                       'net/kml/2.2"><Document><Placemark><name>field</name><LineString>\n'
                       '<coordinates>\n')
            file.writelines(f"{lon!r},{lat!r},0\n" for lat, lon in pairs)
            file.write("</coordinates></LineString></Placemark></Document></kml>\n")
    return name


def _read_one(name: str) -> None:
    """Read one path file and print its time [s] and this process's peak RSS [bytes]."""
    from hitchtrack.io import read_path

    start = time.perf_counter()
    read_path(name)
    elapsed = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    print(f"{elapsed} {peak}")


def time_files(count: int, formats: tuple[str, ...] = ("csv", "geojson", "kml")) -> bool:
    """Print the read time and peak memory per format; True if all meet the targets."""
    ok = True
    print(f"\nreading a {count}-point field path (lat/lon), one process per file; targets "
          f"for {FILE_POINTS} points: {FILE_TIME_TARGET:g} s, "
          f"{FILE_MEMORY_TARGET / 2**20:.0f} MiB peak RSS")
    print(f"{'format':<8} {'size [MB]':>9} {'time [s]':>9} {'peak [MiB]':>11}")
    scale = count / FILE_POINTS
    with tempfile.TemporaryDirectory() as directory:
        for kind in formats:
            name = write_field_file(kind, count, directory)
            result = subprocess.run(
                [sys.executable, os.path.abspath(__file__), "--read-one", name],
                capture_output=True, text=True, check=False)
            if result.returncode:
                print(f"{kind:<8} failed: {result.stderr.strip().splitlines()[-1]}")
                ok = False
                continue
            elapsed, peak = (float(v) for v in result.stdout.split())
            fine = (elapsed <= FILE_TIME_TARGET * max(1.0, scale)
                    and peak <= FILE_MEMORY_TARGET * max(1.0, scale))
            ok &= fine
            print(f"{kind:<8} {os.path.getsize(name) / 1e6:>9.1f} {elapsed:>9.2f} "
                  f"{peak / 2**20:>11.0f}  {'OK' if fine else 'SLOW'}")
    return ok


def main(argv: list[str] | None = None) -> None:
    """Print the timings of every benchmark path, then of the path file readers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=FILE_POINTS)
    parser.add_argument("--files-only", action="store_true")
    parser.add_argument("--formats", nargs="+", choices=("csv", "geojson", "kml"),
                        default=("csv", "geojson", "kml"))
    parser.add_argument("--read-one", help=argparse.SUPPRESS)
    arguments = parser.parse_args(argv)
    if arguments.read_one:
        _read_one(arguments.read_one)
        return
    if not arguments.files_only:
        rng = np.random.default_rng(0)
        print(f"{'path':<12} {'project, hint':>14} {'project, global':>16} "
              f"{'many, step hint':>16} {'many, hint':>11} {'many, global':>13}   "
              f"[µs per point, {CALLS} points]")
        for name, path in paths().items():
            hint, global_, many_step, many_hint, many_global = time_path(path, rng)
            print(f"{name:<12} {hint:>14.2f} {global_:>16.2f} {many_step:>16.3f} "
                  f"{many_hint:>11.3f} {many_global:>13.2f}")
    time_files(arguments.points, tuple(arguments.formats))


if __name__ == "__main__":
    main()
