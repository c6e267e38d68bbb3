"""Tracking-bound benchmarks: ``python benchmarks/bench_bound.py [--mounts FL RR ...]``.

Target (issue #8, item 1; printed as OK / SLOW):
:func:`hitchtrack.experiments.analyses.bound.tracking_bound` on each of the 17 evaluation paths
(30–150 m) at 1 m/s, with the default settings (nodes every
0.1 s, error sampled every 0.05 s), in under ``PATH_TARGET_S`` = 30 s of wall time per path
(warm start, NLP build, IPOPT and the open-loop replay), so that a study can call it once per
path × mount × speed. Needs CasADi (the ``mpc`` extra); skipped with a note otherwise.
"""

from __future__ import annotations

import argparse
import statistics
import time

from hitchtrack.params import MOUNTS, mount
from hitchtrack.paths import evaluation_paths

PATH_TARGET_S = 30.0


def main(argv: list[str] | None = None) -> None:
    """Time the bound on every evaluation path for the given mounts and print the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mounts", nargs="+", default=["RR"], choices=sorted(MOUNTS),
                        help="mounts to time (default: RR)")
    options = parser.parse_args(argv)
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("tracking bound: skipped (needs CasADi, pip install hitchtrack[mpc])")
        return
    from hitchtrack.experiments.analyses.bound import tracking_bound

    walls: list[float] = []
    print(f"{'tracking bound':<28} {'mount':>5} {'length':>7} {'status':<16} {'iter':>4} "
          f"{'wall':>6} {'replay max':>10}   [m, s, mm]")
    for name, path in evaluation_paths().items():
        for mount_name in options.mounts:
            started = time.perf_counter()
            result = tracking_bound(path, mount(mount_name), 1.0)
            wall = time.perf_counter() - started
            walls.append(wall)
            print(f"{name:<28} {mount_name:>5} {path.length:>7.1f} "
                  f"{result.solver.status[:16]:<16} {result.solver.iterations:>4} {wall:>6.2f} "
                  f"{1e3 * result.replay_summary.max:>10.4f}")
    worst = max(walls)
    print(f"tracking bound, {len(walls)} solves: median {statistics.median(walls):.2f} s, "
          f"max {worst:.2f} s, total {sum(walls):.1f} s   "
          f"[{'OK' if worst <= PATH_TARGET_S else 'SLOW'}: <= {PATH_TARGET_S:g} s per path]")


if __name__ == "__main__":
    main()
