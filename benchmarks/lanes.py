"""The plant's RK4 across runs ("lanes"), against the engines' RK4 run by run.

``python benchmarks/lanes.py`` (also run by ``benchmarks/profile_step.py``).

The layout the batch engine would take to vectorise the plant: a block of runs' states laid
out across runs (state × lanes), the runs the innermost loop. The RK4 and the plant's
equations are the project's own: ``dynamic_bicycle_derivative`` and ``external_forces_kernel``
of :mod:`hitchtrack.models.dynamic` on each lane's entries, in three forms:

* ``libm``: as they are (libm's ``atan2``, ``sin``, ``cos``);
* ``polynomial, inlined``: ``math`` seen as the polynomial forms of :mod:`hitchtrack._angles`,
  and every kernel of the derivative inlined by numba at its own IR level (jitable with
  ``inline``), which the loop vectoriser needs;
* ``polynomial, calls``: the same forms left to LLVM to inline (numba's default).

For each it prints the CPU time per sub-step and lane, the seconds numba took to compile it
(no cache), the vector instructions in its machine code and the largest difference of its
states from the engines' ``_rk4`` (``simulation.step``) on the same states and commands.
"""

from __future__ import annotations

import re
import time
import types
from typing import Any

import numba
import numpy as np
from numba.core.errors import NumbaIRAssumptionWarning
from numba.extending import register_jitable

from hitchtrack import _angles
from hitchtrack._compiled import FASTMATH
from hitchtrack.models import dynamic
from hitchtrack.models.dynamic import ROW_FIELDS, DynamicBicycle, plant_row
from hitchtrack.simulation.step import plant_loop

REPEATS = 5
LANES = 64
SUBSTEPS = 400



def _polynomial_math(inline: bool) -> types.ModuleType:
    """``math`` as the polynomial forms (copies inlined by numba when ``inline``)."""
    module = types.ModuleType(f"polynomial_math_{int(inline)}")
    module.atan2 = _copies(_angles.poly_atan2, inline, {})  # type: ignore[attr-defined]
    module.sin = _copies(_angles.poly_sin, inline, {})  # type: ignore[attr-defined]
    module.cos = _copies(_angles.poly_cos, inline, {})  # type: ignore[attr-defined]
    return module


# The plant row's entries the derivative reads (hitchtrack.models.dynamic.ROW_FIELDS).
(_SPEED, _SLOPE, _DOWNHILL, _DRAFT, _LATERAL_STIFFNESS, _ARM_X, _ARM_Y, _SPACING, _FRONT, _REAR,
 _MASS, _INERTIA, _CF, _CR, _MAX_ANGLE, _TAU, _MAX_RATE, _DEADBAND, _OFFSET) = (
    ROW_FIELDS.index(name) for name in (
        "speed", "slope_force", "downhill_direction", "draft_force", "lateral_stiffness",
        "arm_x", "arm_y", "draft_spacing", "cog_to_front", "cog_to_rear", "mass",
        "yaw_inertia", "stiffness_front", "stiffness_rear", "max_angle", "time_constant",
        "max_rate", "deadband", "sensor_offset"))


def _copies(function: Any, inline: bool, names: dict[str, Any],
            done: dict[Any, Any] | None = None) -> Any:
    """A jitable copy of ``function`` and of every hitchtrack function it calls, in turn,
    seeing ``names`` in place of their globals (``math``), inlined by numba if ``inline``."""
    done = {} if done is None else done
    if function in done:
        return done[function]
    scope = dict(function.__globals__, **names)
    copy = types.FunctionType(function.__code__, scope, function.__name__,
                              function.__defaults__, function.__closure__)
    copy.__qualname__ = f"{function.__qualname__}__lanes_{int(inline)}_{sorted(names)}"
    done[function] = copy
    for name in function.__code__.co_names:
        value = scope.get(name)
        if isinstance(value, types.FunctionType) and value.__module__.startswith("hitchtrack"):
            scope[name] = _copies(value, inline, names, done)
    register_jitable(inline="always" if inline else "never")(copy)
    return copy


def _lane_rates(t, xs, lane, u, rows, table):  # type: ignore[no-untyped-def]
    """The plant's dx/dt of column ``lane`` (``plant_derivative_shifted``'s body, lane-wise)."""
    lateral, moment = external_forces_kernel(
        t, xs[2, lane], xs[3, lane], xs[4, lane], rows[_SPEED, lane], rows[_SLOPE, lane],
        rows[_DOWNHILL, lane], rows[_DRAFT, lane], rows[_LATERAL_STIFFNESS, lane],
        rows[_ARM_X, lane], rows[_ARM_Y, lane], table, rows[_SPACING, lane])
    return dynamic_bicycle_derivative(
        xs[2, lane], xs[3, lane], xs[4, lane], xs[5, lane], u, rows[_SPEED, lane],
        rows[_FRONT, lane], rows[_REAR, lane], rows[_MASS, lane], rows[_INERTIA, lane],
        rows[_CF, lane], rows[_CR, lane], lateral, moment, rows[_MAX_ANGLE, lane],
        rows[_TAU, lane], rows[_MAX_RATE, lane], rows[_DEADBAND, lane], rows[_OFFSET, lane])


def _rk4_across(t, xs, commands, rows, table, h, substeps, work):  # type: ignore[no-untyped-def]
    """``substeps`` RK4 steps of every lane: the stages and arithmetic of the engines' _rk4."""
    size = xs.shape[0]
    lanes = xs.shape[1]
    half = 0.5 * h
    sixth = h / 6.0
    stage = work[4]
    for _ in range(substeps):
        for i in range(size):
            for lane in range(lanes):
                stage[i, lane] = xs[i, lane]
        for k in range(4):  # one call site of the derivative: a smaller inlined body
            offset = 0.0 if k == 0 else (h if k == 3 else half)
            for lane in range(lanes):
                (work[k, 0, lane], work[k, 1, lane], work[k, 2, lane], work[k, 3, lane],
                 work[k, 4, lane], work[k, 5, lane]) = _lane_rates(
                    t + offset, stage, lane, commands[lane], rows, table)
            if k < 3:
                weight = h if k == 2 else half
                for i in range(size):
                    for lane in range(lanes):
                        stage[i, lane] = xs[i, lane] + weight * work[k, i, lane]
        for i in range(size):
            for lane in range(lanes):
                xs[i, lane] = xs[i, lane] + sixth * (work[0, i, lane] + 2.0 * work[1, i, lane]
                                                     + 2.0 * work[2, i, lane]
                                                     + work[3, i, lane])


def _runs(t, states, commands, rows, table, h, substeps, work):  # type: ignore[no-untyped-def]
    for run in range(states.shape[0]):
        for _ in range(substeps):
            _rk4(t, states[run], commands[run], rows[run], table, h, work)


def _kernel(function: Any, names: dict[str, Any]) -> Any:
    scope = dict(function.__globals__, **names)
    copy = types.FunctionType(function.__code__, scope, function.__name__)
    return numba.njit(fastmath=set(FASTMATH), error_model="numpy")(copy)


def _form(label: str, polynomial: bool, inline: bool) -> Any:
    names = {"math": _polynomial_math(inline)} if polynomial else {}
    rates = _copies(_lane_rates, inline, names)
    return label, _kernel(_rk4_across, {"_lane_rates": rates})


def main() -> None:
    """Print, per form, ns per sub-step and lane, compile seconds, vector instructions and
    the largest state difference from the engines' RK4 run by run."""
    import warnings

    warnings.simplefilter("ignore", NumbaIRAssumptionWarning)  # numba's, on inlined phis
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

    def per_step(kernel: Any, first: np.ndarray, work: np.ndarray, lanes_first: bool) -> float:
        values = first.copy()
        start = time.process_time()
        kernel(0.0, values, commands, rows.T.copy() if lanes_first else rows, table, h,
               SUBSTEPS, work)
        return (time.process_time() - start) / (SUBSTEPS * LANES)

    seconds = np.median([per_step(runs, states, np.zeros((6, 6)), False)
                         for _ in range(REPEATS)])
    print(f"RK4 run by run (engines' _rk4)       {seconds * 1e9:6.0f} ns per sub-step "
          f"({LANES} runs, {SUBSTEPS} sub-steps, 1 thread)")
    for label, kernel in (_form("libm", False, True),
                          _form("polynomial, inlined", True, True),
                          _form("polynomial, calls", True, False)):
        work = np.zeros((5, 6, LANES))
        start = time.perf_counter()
        kernel(0.0, states.T.copy(), commands, rows.T.copy(), table, h, 1, work)
        compile_seconds = time.perf_counter() - start
        seconds = np.median([per_step(kernel, states.T, work, True) for _ in range(REPEATS)])
        across = states.T.copy()
        kernel(0.0, across, commands, rows.T.copy(), table, h, SUBSTEPS, work)
        machine = next(iter(kernel.inspect_asm().values()))
        vector = len(re.findall(r"\tv?\w+pd\t", machine))
        print(f"RK4 across runs, {label:<20} {seconds * 1e9:6.0f} ns per sub-step and lane; "
              f"compiled in {compile_seconds:5.1f} s; {vector} packed-double vector "
              f"instructions; largest state difference {np.abs(across.T - by_runs).max():.1e}")


# Kernels the copies resolve by name (the derivative's, from the plant module).
external_forces_kernel = dynamic.external_forces_kernel
dynamic_bicycle_derivative = dynamic.dynamic_bicycle_derivative
_rk4 = None  # bound per kernel by _kernel

if __name__ == "__main__":
    main()
