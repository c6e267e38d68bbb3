"""Fixed-step integrators: pure functions of a derivative, no state."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["euler_step", "rk4_step"]

Derivative = Callable[[float, list[float], float], list[float]]


def rk4_step(derivative: Derivative, t: float, x: list[float], u: float, dt: float) -> list[float]:
    """Advance ``x`` by one classical Runge–Kutta (RK4) step of ``dt`` [s] with input ``u`` held.

    Parameters
    ----------
    derivative : callable
        ``derivative(t, x, u) -> dx/dt``.
    t : float
        Time at the start of the step [s].
    x : list of float
        State at ``t``.
    u : float
        Input, constant over the step.
    dt : float
        Step [s].

    Returns
    -------
    list of float
        State at ``t + dt``.
    """
    half = 0.5 * dt
    k1 = derivative(t, x, u)
    k2 = derivative(t + half, [xi + half * ki for xi, ki in zip(x, k1)], u)
    k3 = derivative(t + half, [xi + half * ki for xi, ki in zip(x, k2)], u)
    k4 = derivative(t + dt, [xi + dt * ki for xi, ki in zip(x, k3)], u)
    sixth = dt / 6.0
    return [
        xi + sixth * (a + 2.0 * b + 2.0 * c + d)
        for xi, a, b, c, d in zip(x, k1, k2, k3, k4)
    ]


def euler_step(
    derivative: Derivative, t: float, x: list[float], u: float, dt: float
) -> list[float]:
    """Advance ``x`` by one explicit Euler step of ``dt`` [s] (for comparisons and tests)."""
    return [xi + dt * ki for xi, ki in zip(x, derivative(t, x, u))]
