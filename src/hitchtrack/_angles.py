"""Angle helpers."""

from __future__ import annotations

import math

from numba.extending import overload as _overload

__all__ = ["wrap_angle"]

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """Wrap ``angle`` [rad] to (−π, π]."""
    wrapped = math.remainder(angle, _TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped


# numba has no math.remainder: compiled code wraps by the nearest whole turn instead.
@_overload(wrap_angle)
def _wrap_angle_compiled(angle):  # type: ignore[no-untyped-def]
    def implementation(angle):  # type: ignore[no-untyped-def]
        # Equal to math.remainder(angle, 2π) up to one rounding of the subtraction.
        if not math.isfinite(angle):
            return angle - angle
        wrapped = angle - _TWO_PI * math.floor(angle / _TWO_PI + 0.5)
        if wrapped <= -math.pi:
            wrapped += _TWO_PI
        elif wrapped > math.pi:
            wrapped -= _TWO_PI
        return wrapped

    return implementation
