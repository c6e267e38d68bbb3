"""Numerical backends of the laws: one formula, evaluated with ``math`` or with numpy.

Every law is written once against a small namespace of functions. When all its inputs are
plain numbers it runs on :data:`SCALAR` (the ``math`` module: fast, no allocation, returns a
``float``, the runtime path of the controllers); otherwise on :data:`ARRAY` (numpy, broadcasting,
returns an ``ndarray``, for batch studies).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np

__all__ = ["ARRAY", "DENOMINATOR_FLOOR", "SCALAR", "away_from_zero", "backend"]

#: Smallest magnitude a denominator of a law may take (α, 1 − γ I_y, cos ψ̃, …). Below it the
#: denominator is replaced by ± this value with its sign kept (0 counts as positive), so the
#: laws stay finite at their singularities instead of dividing by zero. Dimensionless.
DENOMINATOR_FLOOR = 1e-6


def _scalar_guard(value: float, floor: float = DENOMINATOR_FLOOR) -> float:
    if -floor < value < floor:
        return -floor if value < 0.0 else floor
    return value


def _array_guard(value: Any, floor: float = DENOMINATOR_FLOOR) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    return np.where(np.abs(array) < floor, np.where(array < 0.0, -floor, floor), array)


def _array_output(value: Any) -> Any:
    array = np.asarray(value, dtype=float)
    return float(array) if array.ndim == 0 else array


def _scalar_where(condition: bool, when_true: float, when_false: float) -> float:
    return when_true if condition else when_false


#: ``math`` backend for plain numbers.
SCALAR = SimpleNamespace(
    sin=math.sin, cos=math.cos, tan=math.tan, arctan=math.atan, sqrt=math.sqrt,
    hypot=math.hypot, abs=abs, exp=math.exp, where=_scalar_where, guard=_scalar_guard,
    any=bool, max=lambda value: value, asarray=float, output=float,
)

#: numpy backend for arrays (and mixes of arrays and numbers).
ARRAY = SimpleNamespace(
    sin=np.sin, cos=np.cos, tan=np.tan, arctan=np.arctan, sqrt=np.sqrt, hypot=np.hypot,
    abs=np.abs, exp=np.exp, where=np.where, guard=_array_guard, any=np.any, max=np.max,
    asarray=lambda value: np.asarray(value, dtype=float),
    output=lambda value: _array_output(value),
)


def backend(*inputs: Any) -> SimpleNamespace:
    """:data:`SCALAR` when every input is a plain ``int``/``float`` (or 0-d), else :data:`ARRAY`."""
    for item in inputs:
        if not isinstance(item, (float, int)):
            return ARRAY
    return SCALAR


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
        return _scalar_guard(float(value), floor)
    return _array_guard(value, floor)
