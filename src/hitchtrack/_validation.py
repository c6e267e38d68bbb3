"""Small helpers that check parameter values and raise errors naming the problem."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


def require_finite(owner: str, name: str, value: float) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite real number."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise TypeError(f"{owner}.{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}")


def require_range(
    owner: str,
    name: str,
    value: float,
    *,
    low: float | None = None,
    high: float | None = None,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
    unit: str = "",
) -> None:
    """Raise ``ValueError`` unless ``value`` is finite and inside the given bounds."""
    require_finite(owner, name, value)
    unit_text = f" {unit}" if unit else ""
    if low is not None and (value < low or (value == low and not low_inclusive)):
        relation = ">=" if low_inclusive else ">"
        raise ValueError(f"{owner}.{name} must be {relation} {low}{unit_text}, got {value}")
    if high is not None and (value > high or (value == high and not high_inclusive)):
        relation = "<=" if high_inclusive else "<"
        raise ValueError(f"{owner}.{name} must be {relation} {high}{unit_text}, got {value}")


def from_mapping(cls: type[T], data: Mapping[str, Any]) -> T:
    """Build the frozen dataclass ``cls`` from a mapping, rejecting unknown keys.

    Parameters
    ----------
    cls : type
        A dataclass type.
    data : Mapping[str, Any]
        Field values. Keys that are not fields of ``cls`` raise ``ValueError`` (a typo must not
        be silently ignored).

    Returns
    -------
    cls
        The new instance (its ``__post_init__`` checks the values).
    """
    names = {field.name for field in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(
            f"unknown {cls.__name__} key(s) {unknown}; valid keys are {sorted(names)}"
        )
    return cls(**data)
