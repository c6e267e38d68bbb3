"""Time Path.project (scalar, the simulator's hot path) and Path.project_many.

Run ``python benchmarks/bench_paths.py``; prints µs per call (best of several repeats, CPU
time, so that other processes on the machine weigh less). ``project`` includes the Python
call; ``many`` is the compiled kernel alone, the cost the simulators pay per match. ``step
hint`` hints are a simulator step away from the point (±0.02 m, the previous match at
1 m/s), ``hint`` ones up to ±0.3 m.
"""

from __future__ import annotations

import math
import time
import timeit

import numpy as np

from hitchtrack.paths import Arc, Clothoid, Path, Straight

REPEATS = 5
CALLS = 20_000
#: Largest distance of a "step hint" from the point's abscissa [m].
STEP_HINT = 0.02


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


def main() -> None:
    """Print the timings of every benchmark path."""
    rng = np.random.default_rng(0)
    print(f"{'path':<12} {'project, hint':>14} {'project, global':>16} "
          f"{'many, step hint':>16} {'many, hint':>11} {'many, global':>13}   "
          f"[µs per point, {CALLS} points]")
    for name, path in paths().items():
        hint, global_, many_step, many_hint, many_global = time_path(path, rng)
        print(f"{name:<12} {hint:>14.2f} {global_:>16.2f} {many_step:>16.3f} {many_hint:>11.3f} "
              f"{many_global:>13.2f}")


if __name__ == "__main__":
    main()
