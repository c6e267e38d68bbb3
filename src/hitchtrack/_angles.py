"""Angle helpers."""

from __future__ import annotations

import math

from numba.extending import overload as _overload
from numba.extending import register_jitable as _register_jitable

__all__ = ["poly_atan", "poly_atan2", "poly_cos", "poly_sin", "poly_sincos", "wrap_angle"]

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


# -- Polynomial forms of atan2, sin and cos ------------------------------------------------
#
# The path kernels (arcs and clothoids of the projection) and the dynamic plant's derivative
# use these. libm's versions are opaque calls to LLVM that stop the loop vectoriser (current
# llvmlite wheels ship no vector math library); in scalar compiled code they are about as fast.
# These forms are arithmetic, comparisons and selects only, within about one unit in the last
# place of libm's (tests/unit/test_kernels.py), and every engine calls the same ones, so the
# scalar and batch engines keep agreeing to the bit. Plain Python floats
# give the same values (the functions are ordinary Python too).

_PI = math.pi
_PIO2 = 0.5 * math.pi
_PIO4 = 0.25 * math.pi
# Cephes atan: tan(3π/8), the low bits of π/2, and the rational form on [−0.66, 0.66]
# (relative error ≤ 2e-16 there; the two other ranges are reduced to it).
_T3P8 = 2.41421356237309504880
_MOREBITS = 6.123233995736765886130e-17
_P0, _P1, _P2, _P3, _P4 = (-8.750608600031904122785e-1, -1.615753718733365076637e1,
                           -7.500855792314704667340e1, -1.228866684490136173410e2,
                           -6.485021904942025371773e1)
_Q0, _Q1, _Q2, _Q3, _Q4 = (2.485846490142306297962e1, 1.650270098316988542046e2,
                           4.328810604912902668951e2, 4.853903996359136964868e2,
                           1.945506571482613964425e2)
# Cody–Waite reduction by π/2 in three parts (the first two have 33 significant bits, so
# k·part is exact for |k| < 2^20, i.e. |x| below about 1.6e6 rad), and fdlibm's kernels of
# sin and cos on [−π/4, π/4].
_TWO_OVER_PI = 0.63661977236758134308
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21
_SHIFT = 6755399441055744.0  # 1.5·2^52: (t + shift) − shift rounds t to an integer
_S1, _S2, _S3, _S4, _S5, _S6 = (-1.66666666666666324348e-01, 8.33333333332248946124e-03,
                                -1.98412698298579493134e-04, 2.75573137070700676789e-06,
                                -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C1, _C2, _C3, _C4, _C5, _C6 = (4.16666666666666019037e-02, -1.38888888888741095749e-03,
                                2.48015872894767294178e-05, -2.75573143513906633035e-07,
                                2.08757232129817482790e-09, -1.13596475577881948265e-11)


def poly_atan(x: float) -> float:
    """atan(x) [rad] in polynomial form (Cephes' reduction and rational function).

    :func:`poly_atan2` of (x, 1): the same operations (x / 1 is exact).
    """
    return poly_atan2(x, 1.0)


def poly_atan2(y: float, x: float) -> float:
    """atan2(y, x) [rad] in (−π, π] in polynomial form (Cephes' atan of y/x, by quadrant)."""
    # One function without calls, which the compiler inlines into its callers; x = 0
    # divides by 1 (t is not used then), not by zero.
    t = y / (x if x != 0.0 else 1.0)
    a = abs(t)
    big = a > _T3P8
    middle = a > 0.66
    r = -1.0 / a if big else ((a - 1.0) / (a + 1.0) if middle else a)
    base = _PIO2 if big else (_PIO4 if middle else 0.0)
    extra = _MOREBITS if big else (0.5 * _MOREBITS if middle else 0.0)
    z = r * r
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    w = base + ((r * (z * p / q) + r) + extra)
    w = -w if t < 0.0 else w
    if x > 0.0:
        return w
    if x < 0.0:
        return w + _PI if y >= 0.0 else w - _PI
    if x == 0.0:
        return _PIO2 if y > 0.0 else (-_PIO2 if y < 0.0 else y)
    return x + y  # NaN


def poly_sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x) of an angle x [rad] in polynomial form (one shared reduction)."""
    k = (x * _TWO_OVER_PI + _SHIFT) - _SHIFT
    z = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    quarter = k * 0.25
    whole = (quarter + _SHIFT) - _SHIFT
    if whole > quarter:
        whole -= 1.0
    quadrant = k - 4.0 * whole  # k mod 4
    zz = z * z
    sine = z + zz * z * (_S1 + zz * (_S2 + zz * (_S3 + zz * (_S4 + zz * (_S5 + zz * _S6)))))
    tail = zz * zz * (_C1 + zz * (_C2 + zz * (_C3 + zz * (_C4 + zz * (_C5 + zz * _C6)))))
    half = 0.5 * zz
    w = 1.0 - half
    cosine = w + (((1.0 - w) - half) + tail)
    odd = quadrant == 1.0 or quadrant == 3.0
    s = cosine if odd else sine
    c = sine if odd else cosine
    return (-s if quadrant >= 2.0 else s,
            -c if quadrant == 1.0 or quadrant == 2.0 else c)


def poly_sin(x: float) -> float:
    """The sine of an angle x [rad] (:func:`poly_sincos`)."""
    return poly_sincos(x)[0]


def poly_cos(x: float) -> float:
    """The cosine of an angle x [rad] (:func:`poly_sincos`)."""
    return poly_sincos(x)[1]


for _function in (poly_atan, poly_atan2, poly_sincos, poly_sin, poly_cos):
    _register_jitable(_function)
