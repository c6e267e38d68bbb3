"""The plant's RK4 across runs ("lanes"), against the engines' RK4 run by run.

``python benchmarks/lanes.py``

The batch engine integrates a block's runs together: their states laid out across runs
(state × lanes), the runs the innermost loop (``simulation.step._rk4_lanes``, the plant's
``plant_derivative_lanes``). It prints, for three builds of that loop, the CPU time per
sub-step and lane, the seconds numba took to compile it (no cache), the packed-double vector
instructions in its machine code and the largest difference of its states from the engines'
``_rk4`` run by run on the same states and commands:

* ``polynomial, inlined``: what the engine runs (``simulation.step.lanes_rk4``): the
  derivative's kernels and the polynomial atan2, sin and cos inlined by numba at its own IR
  level, which the loop vectoriser needs;
* ``polynomial, calls``: the same kernels left to LLVM to inline (numba's default);
* ``libm, inlined``: the derivative inlined, libm's atan2, sin and cos in place of the
  polynomial forms (no vector forms in numba's LLVM).
"""

from __future__ import annotations

import math
import re
import time
import types
from typing import Any

import numba
import numpy as np
from numba.extending import register_jitable

from hitchtrack._compiled import FASTMATH, inlined
from hitchtrack.models.dynamic import DynamicBicycle, plant_derivative_lanes, plant_row
from hitchtrack.simulation.step import _rk4_lanes, plant_loop

REPEATS = 5
LANES = 64
SUBSTEPS = 400


def _libm_atan2(y: float, x: float) -> float:
    return math.atan2(y, x)


def _libm_sincos(angle: float) -> tuple[float, float]:
    return math.sin(angle), math.cos(angle)


def _copies(function: Any, inline: bool, names: dict[str, Any],
            done: dict[Any, Any] | None = None) -> Any:
    """A jitable copy of ``function`` and of every hitchtrack function it calls, in turn,
    seeing ``names`` in place of those globals, inlined by numba if ``inline``."""
    done = {} if done is None else done
    if function in done:
        return done[function]
    scope = dict(function.__globals__, **names)
    copy = types.FunctionType(function.__code__, scope, function.__name__,
                              function.__defaults__, function.__closure__)
    copy.__qualname__ = f"{function.__qualname__}__bench_{int(inline)}_{sorted(names)}"
    done[function] = copy
    for name in function.__code__.co_names:
        value = scope.get(name)
        if (isinstance(value, types.FunctionType) and value not in names.values()
                and value.__module__.startswith("hitchtrack")):
            scope[name] = _copies(value, inline, names, done)
    register_jitable(inline="always" if inline else "never")(copy)
    return copy


def _runs(t, states, commands, rows, table, h, substeps, work):  # type: ignore[no-untyped-def]
    for run in range(states.shape[0]):
        for _ in range(substeps):
            _rk4(t, states[run], commands[run], rows[run], table, h, work)


def _kernel(function: Any, names: dict[str, Any]) -> Any:
    """``function`` compiled as the engines compile (flags, error model), without cache."""
    scope = dict(function.__globals__, **names)
    copy = types.FunctionType(function.__code__, scope, function.__name__)
    return numba.njit(fastmath=set(FASTMATH), error_model="numpy")(copy)


def _forms() -> list[tuple[str, Any]]:
    libm = {"poly_atan2": _libm_atan2, "poly_sincos": _libm_sincos}
    for function in libm.values():
        register_jitable(inline="always")(function)
    return [(label, _kernel(_rk4_lanes, {"plant_derivative_lanes": derivative}))
            for label, derivative in (
                ("polynomial, inlined", inlined(plant_derivative_lanes)),
                ("polynomial, calls", _copies(plant_derivative_lanes, False, {})),
                ("libm, inlined", _copies(plant_derivative_lanes, True, libm)))]


def main() -> None:
    """Print, per build, ns per sub-step and lane, compile seconds, vector instructions and
    the largest state difference from the engines' RK4 run by run."""
    numba.set_num_threads(1)
    rng = np.random.default_rng(0)
    row, table = plant_row(DynamicBicycle(speed=1.0))
    rows = np.repeat(row[None, :], LANES, axis=0)
    rows[:, 0] = rng.uniform(0.5, 2.0, LANES)
    states = np.column_stack([rng.uniform(-50, 50, LANES), rng.uniform(-50, 50, LANES),
                              rng.uniform(-3, 3, LANES), rng.uniform(-0.1, 0.1, LANES),
                              rng.uniform(-0.3, 0.3, LANES), rng.uniform(-0.4, 0.4, LANES)])
    commands = rng.uniform(-0.4, 0.4, LANES)
    h = 0.01
    runs = _kernel(_runs, {"_rk4": plant_loop("dynamic")["_rk4"]})
    runs(0.0, states.copy(), commands, rows, table, h, 1, np.zeros((6, 6)))
    by_runs = states.copy()
    runs(0.0, by_runs, commands, rows, table, h, SUBSTEPS, np.zeros((6, 6)))

    def per_step(kernel: Any, first: np.ndarray, *arguments: Any) -> float:
        values = first.copy()
        start = time.process_time()
        kernel(0.0, values, commands, *arguments)
        return (time.process_time() - start) / (SUBSTEPS * LANES)

    seconds = np.median([per_step(runs, states, rows, table, h, SUBSTEPS, np.zeros((6, 6)))
                         for _ in range(REPEATS)])
    print(f"RK4 run by run (engines' _rk4)       {seconds * 1e9:6.0f} ns per sub-step "
          f"({LANES} runs, {SUBSTEPS} sub-steps, 1 thread)")
    for label, kernel in _forms():
        work = np.zeros((5, 6, LANES))
        start = time.perf_counter()
        kernel(0.0, states.T.copy(), commands, rows.T.copy(), h, 1, work)
        compile_seconds = time.perf_counter() - start
        seconds = np.median([per_step(kernel, states.T, rows.T.copy(), h, SUBSTEPS, work)
                             for _ in range(REPEATS)])
        across = states.T.copy()
        kernel(0.0, across, commands, rows.T.copy(), h, SUBSTEPS, work)
        machine = next(iter(kernel.inspect_asm().values()))
        vector = len(re.findall(r"\tv?\w+pd\t", machine))
        print(f"RK4 across runs, {label:<20} {seconds * 1e9:6.0f} ns per sub-step and lane; "
              f"compiled in {compile_seconds:5.1f} s; {vector} packed-double vector "
              f"instructions; largest state difference {np.abs(across.T - by_runs).max():.1e}")


_rk4 = None  # bound by _kernel

if __name__ == "__main__":
    main()
