"""One formula per law, evaluated on floats, on numpy arrays or inside a compiled kernel.

Every law is written once, as a *scalar kernel*: a plain function of floats that uses only
``math`` functions, arithmetic and the two helpers :func:`where` and :func:`guard` (no ``if``
on its inputs). The same source then serves three callers:

* the runtime controllers and the scalar simulator call the kernel as it is (``math`` on
  Python floats: fast, no allocation);
* batch studies call :func:`vectorised` (kernel), the same code object with numpy in place
  of ``math`` (broadcasting over arrays);
* compiled code (the controller ticks, the batch engine) calls the kernel from numba:
  :func:`kernel` registers it with numba (:func:`hitchtrack._compiled.jitable`) and returns the
  ordinary Python function.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from hitchtrack._angles import poly_atan, poly_atan2, poly_cos, poly_sin, poly_sincos
from hitchtrack._compiled import jitable

__all__ = [
    "DENOMINATOR_FLOOR",
    "away_from_zero",
    "evaluate",
    "guard",
    "is_scalar",
    "kernel",
    "vectorised",
    "where",
]

#: Smallest magnitude a denominator of a law may take (α, 1 − γ I_y, cos ψ̃, …). Below it the
#: denominator is replaced by ± this value with its sign kept (0 counts as positive), so the
#: laws stay finite at their singularities instead of dividing by zero. Dimensionless.
DENOMINATOR_FLOOR = 1e-6

F = TypeVar("F", bound=Callable[..., Any])

#: Every registered scalar kernel (so that :func:`vectorised` can rebind the kernels a kernel
#: calls to their numpy twins).
_KERNELS: set[Callable[..., Any]] = set()
_VECTORISED: dict[Callable[..., Any], Callable[..., Any]] = {}


def kernel(function: F) -> F:
    """Register a scalar kernel: callable from numba code and vectorisable by :func:`vectorised`.

    Returns the function itself (an ordinary Python function).
    """
    _KERNELS.add(function)
    jitable(function)
    return function


@kernel
def where(condition: Any, when_true: Any, when_false: Any) -> Any:
    """``when_true`` if ``condition`` else ``when_false`` (both already evaluated)."""
    return when_true if condition else when_false


@kernel
def guard(value: float) -> float:
    """``value``, or ±:data:`DENOMINATOR_FLOOR` (sign kept, 0 → +) when it is smaller."""
    if -DENOMINATOR_FLOOR < value < DENOMINATOR_FLOOR:
        return -DENOMINATOR_FLOOR if value < 0.0 else DENOMINATOR_FLOOR
    return value


def _array_guard(value: Any) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    return np.where(np.abs(array) < DENOMINATOR_FLOOR,
                    np.where(array < 0.0, -DENOMINATOR_FLOOR, DENOMINATOR_FLOOR), array)


#: ``math`` as the vectorised kernels see it.
_NUMPY_MATH = types.SimpleNamespace(
    sin=np.sin, cos=np.cos, tan=np.tan, atan=np.arctan, atan2=np.arctan2, sqrt=np.sqrt,
    hypot=np.hypot, exp=np.exp, fabs=np.abs, pi=math.pi, isfinite=np.isfinite,
)

#: The polynomial forms of :mod:`hitchtrack._angles` as the vectorised kernels see them.
_NUMPY_TWINS = {poly_atan: np.arctan, poly_atan2: np.arctan2, poly_sin: np.sin,
                poly_cos: np.cos, poly_sincos: lambda angle: (np.sin(angle), np.cos(angle))}


def vectorised(function: Callable[..., Any]) -> Callable[..., Any]:
    """The numpy twin of a scalar kernel: the same code, with numpy in place of ``math``.

    Kernels it calls are replaced by their own twins, :func:`where` by ``numpy.where``,
    :func:`guard` by its elementwise version and the polynomial forms of
    :mod:`hitchtrack._angles` by numpy's functions. The twin broadcasts its arguments together.
    """
    if function not in _KERNELS:
        raise ValueError(f"{function.__qualname__} is not a registered law kernel")
    twin = _VECTORISED.get(function)
    if twin is not None:
        return twin
    namespace = dict(function.__globals__)
    namespace["math"] = _NUMPY_MATH
    namespace["where"] = np.where
    namespace["guard"] = _array_guard
    for name in function.__code__.co_names:
        called = namespace.get(name)
        if callable(called) and called in _NUMPY_TWINS:
            namespace[name] = _NUMPY_TWINS[called]
        elif callable(called) and called in _KERNELS and called not in (where, guard):
            namespace[name] = vectorised(called)
    twin = types.FunctionType(function.__code__, namespace, function.__name__,
                              function.__defaults__, function.__closure__)
    twin.__doc__ = function.__doc__
    _VECTORISED[function] = twin
    return twin


def is_scalar(*inputs: Any) -> bool:
    """Whether every input is a plain ``int``/``float`` (the kernels then run on ``math``)."""
    for item in inputs:
        if not isinstance(item, (float, int)):
            return False
    return True


def _array_output(value: Any) -> Any:
    array = np.asarray(value, dtype=float)
    return float(array) if array.ndim == 0 else array


def evaluate(function: Callable[..., Any], *inputs: Any) -> Any:
    """Evaluate a one-output kernel on floats (→ float) or on arrays (→ ndarray, broadcast)."""
    if is_scalar(*inputs):
        return float(function(*inputs))
    return _array_output(vectorised(function)(*(np.asarray(item, dtype=float)
                                                 for item in inputs)))


def away_from_zero(value: Any, floor: float = DENOMINATOR_FLOOR) -> Any:
    """Return ``value`` with every entry of magnitude below ``floor`` replaced by ±``floor``.

    Parameters
    ----------
    value : float or ndarray
        Denominator(s).
    floor : float
        Smallest allowed magnitude, > 0.

    Returns
    -------
    float or ndarray
        Same shape as ``value``; the sign is kept and an exact zero becomes ``+floor``.
    """
    if isinstance(value, (float, int)):
        number = float(value)
        if -floor < number < floor:
            return -floor if number < 0.0 else floor
        return number
    array = np.asarray(value, dtype=float)
    return np.where(np.abs(array) < floor, np.where(array < 0.0, -floor, floor), array)
