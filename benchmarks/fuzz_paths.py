"""Fuzz the path readers: 10⁴ mutated files per format, only clear errors, no crash or hang.

``python benchmarks/fuzz_paths.py [--count 10000] [--seed 0] [--time-limit 30] [--keep DIR]``

Writes ``--count`` files per format (CSV, GeoJSON, KML), each a valid random path file
(:func:`hitchtrack.testing.path_fuzz.seed_file`) with 1–3 mutations
(:data:`hitchtrack.testing.path_fuzz.MUTATIONS`: truncation, byte flips, deleted/duplicated/swapped
lines, nasty numbers, scaled numbers, swapped coordinates, junk, wrong types, deep nesting,
repeats, empty files, other encodings, entity bombs), then reads each in a worker process with
``read_paths`` and counts the outcomes: paths, clear errors (a PathError naming the file),
crashes (anything else) and hangs (no answer within ``--time-limit`` seconds; the worker is
killed and replaced). Exits 1 on any crash or hang.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import random
import sys
import tempfile
import time
from collections import Counter

from tqdm import tqdm

from hitchtrack.testing.path_fuzz import FUZZ_FORMATS, mutate, read_outcome, seed_file

COUNT = 10_000
TIME_LIMIT_S = 30.0
SHOWN = 5
#: Words by which an error message points into the file (the other errors concern the whole
#: file: empty, not UTF-8, too deep, points spanning too far …).
LOCATIONS = ("line ", "feature ", "position ", "placemark ", "LineString ", "the geometry")


def _worker(connection) -> None:
    while True:
        file = connection.recv()
        if file is None:
            return
        start = time.perf_counter()
        outcome, detail = read_outcome(file)
        connection.send((outcome, detail, time.perf_counter() - start))


class _Reader:
    """A worker process that reads files on request; replaced when it hangs."""

    def __init__(self) -> None:
        self._context = multiprocessing.get_context("spawn")
        self._start()

    def _start(self) -> None:
        self.connection, child = self._context.Pipe()
        self.process = self._context.Process(target=_worker, args=(child,), daemon=True)
        self.process.start()

    def read(self, file: str, limit: float) -> tuple[str, str, float]:
        self.connection.send(file)
        if self.connection.poll(limit):
            try:
                return self.connection.recv()
            except EOFError:
                pass
            outcome = ("crash", "the worker process died", limit)
        else:
            outcome = ("hang", f"no answer within {limit:g} s", limit)
        self.process.kill()
        self.process.join()
        self._start()
        return outcome

    def close(self) -> None:
        self.connection.send(None)
        self.process.join(5)


def write_files(folder: str, count: int, seed: int) -> dict[str, list[str]]:
    """Write ``count`` mutated files per format into ``folder``; their names by format."""
    rng = random.Random(seed)
    files: dict[str, list[str]] = {}
    for format, extension in FUZZ_FORMATS.items():
        names = []
        for index in range(count):
            name = os.path.join(folder, f"{format}-{index:05d}{extension}")
            with open(name, "wb") as stream:
                stream.write(mutate(seed_file(format, rng), format, rng))
            names.append(name)
        files[format] = names
    return files


def main(argv: list[str] | None = None) -> int:
    """Run the fuzzer; print the counts; return 1 on any crash or hang, else 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=COUNT, help="files per format")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=TIME_LIMIT_S,
                        help="seconds a read may take before it counts as a hang")
    parser.add_argument("--keep", metavar="DIR", help="write the files here and keep them")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    options = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="hitchtrack-fuzz-") as scratch:
        folder = options.keep or scratch
        os.makedirs(folder, exist_ok=True)
        started = time.perf_counter()
        files = write_files(folder, options.count, options.seed)
        reader = _Reader()
        failures = 0
        print(f"fuzzed path files: {options.count} per format, seed {options.seed}, time limit "
              f"{options.time_limit:g} s per file")
        print(f"{'format':<8} {'files':>6} {'paths':>6} {'errors':>6} {'located':>7} "
              f"{'crashes':>7} {'hangs':>5} {'slowest [s]':>11}")
        try:
            for format, names in files.items():
                counts: Counter[str] = Counter()
                located = 0
                slowest = 0.0
                bad: list[str] = []
                for name in tqdm(names, desc=format, disable=options.quiet, leave=False):
                    outcome, detail, seconds = reader.read(name, options.time_limit)
                    counts[outcome] += 1
                    slowest = max(slowest, seconds)
                    if outcome == "error" and any(word in detail for word in LOCATIONS):
                        located += 1
                    if outcome in ("crash", "hang"):
                        bad.append(f"  {outcome}: {os.path.basename(name)}: {detail[:300]}")
                failures += counts["crash"] + counts["hang"]
                print(f"{format:<8} {len(names):>6} {counts['path']:>6} {counts['error']:>6} "
                      f"{located:>7} {counts['crash']:>7} {counts['hang']:>5} {slowest:>11.2f}")
                for line in bad[:SHOWN]:
                    print(line)
        finally:
            reader.close()
        elapsed = time.perf_counter() - started
        verdict = "OK" if failures == 0 else "FAIL"
        print(f"[{verdict}: 0 crashes and 0 hangs expected, {failures} found; {elapsed:.0f} s]")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
