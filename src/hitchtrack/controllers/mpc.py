"""Model predictive control of the implement point: hitchtrack's reconstruction of "Lukassek 2020".

The paper compares its closed-form predictive law with an MPC "designed for front-mounted
implements", which "computes the control input that minimizes the distance between the
implement point and its corresponding matched point over the prediction horizon" with a
numerical solver and no sideslip model, tuned with Q = [1, 5, 1], R = [0.15, 1] and a horizon
h = 1.0 s (Table "parameters_expe3"). The original formulation could not be found, so
:class:`MPC` is **our reconstruction** from those facts (theory notes §4, ``docs/mpc.md``):

* prediction model: kinematic bicycle of the rear-axle centre O (no slip), explicit Euler with
  step Δt, N = h / Δt steps, optionally with the first-order steering lag as a state;
* implement point p_I = p_O + R(θ) [I_s, I_y]ᵀ;
* reference: the implement's matched path point now (projection of the current implement
  position), then points advancing along the path at the implement's speed;
* cost ``Σ_{k=1..N} eₖᵀ Q eₖ + Σ_{k=0..N−1} uₖᵀ R uₖ`` with e = (e_long, e_lat, e_head) of I in
  the reference point's path frame and u = (δₖ, δₖ − δₖ₋₁);
* |δ| ≤ δ_max, optionally |δₖ − δₖ₋₁| ≤ δ̇_max Δt;
* CasADi + IPOPT, single shooting, the NLP built once with parameters, warm-started from the
  previous solution shifted by one step; the first input is applied.

CasADi is an optional dependency (``pip install hitchtrack[mpc]``), imported when an
:class:`MPC` is built.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._angles import wrap_angle
from hitchtrack._validation import require_range
from hitchtrack.controllers.base import clip_steering, rear_axle_pose
from hitchtrack.models.frames import body_point
from hitchtrack.models.kinematic import no_slip_pose_rates
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths import Path
from hitchtrack.types import Command, Observation

__all__ = [
    "INCREMENT_UNITS",
    "MPC",
    "MPC_PRESETS",
    "REFERENCE_SPEEDS",
    "STEERING_REFERENCES",
    "MPCParams",
]

#: How many solve times ``MPC.solve_seconds`` keeps (the latest ones): 2.8 h at 10 Hz, so that
#: a controller running for a whole field day does not grow without bound.
SOLVE_TIMES_KEPT = 100_000

#: What the first input weight R[0] penalises: ``"zero"`` the steering angle δₖ itself (the
#: default reading of R = [0.15, 1]); ``"curvature"`` its deviation from the no-slip steady
#: steering of the reference curvature, δₖ − atan(L·c_O(sₖ)), which removes the arc offset
#: that the magnitude penalty causes.
STEERING_REFERENCES = ("zero", "curvature")
#: How the second input δₖ − δₖ₋₁ is measured: ``"step"`` in rad per controller step,
#: ``"rate"`` divided by Δt, in rad/s (100× heavier at Δt = 0.1 s for the same weight).
INCREMENT_UNITS = ("step", "rate")
#: How fast the reference point advances along the path: ``"implement"`` at the speed the
#: implement point has when it follows the path without slip,
#: v / (c·I_y + √(1 − c²I_s²)) (so e_long = 0 on an arc followed exactly); ``"robot"`` at the
#: robot's speed v (the implement's speed only on straights).
REFERENCE_SPEEDS = ("implement", "robot")

#: Message of the ImportError raised when CasADi is missing.
_INSTALL_HINT = "the MPC controller needs CasADi: pip install hitchtrack[mpc]"


def _import_casadi() -> Any:
    """Import CasADi, or raise an ``ImportError`` saying how to install it."""
    try:
        import casadi
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(_INSTALL_HINT) from error
    return casadi


def _check_choice(owner: str, name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{owner}.{name} must be one of {choices}, got {value!r}")


def _check_weights(owner: str, name: str, weights: tuple[float, ...], count: int) -> None:
    if not isinstance(weights, tuple) or len(weights) != count:
        raise ValueError(f"{owner}.{name} must be a tuple of {count} weights, got {weights!r}")
    for index, weight in enumerate(weights):
        require_range(owner, f"{name}[{index}]", weight, low=0.0, high=1e6)


@dataclass(frozen=True)
class MPCParams:
    """Parameters of the implement-point MPC (hitchtrack's reconstruction of Lukassek 2020).

    Parameters
    ----------
    horizon_time : float
        h, prediction horizon [s], in (0, 10]; an integer multiple of ``step``.
    step : float
        Δt, prediction step [s], in (0, 1]. 0.1 s, the controller period of every study.
    error_weights : tuple of 3 float
        Q, weights of the implement's errors in the reference point's path frame, in order
        (e_long [m], e_lat [m], e_head [rad]): along the tangent, along the left normal, and
        robot heading minus path tangent [1/m², 1/m², 1/rad²], each in [0, 1e6].
    input_weights : tuple of 2 float
        R, weights of (δₖ − δ_ref,ₖ, δₖ − δₖ₋₁) [1/rad², and 1/rad² or s²/rad² depending on
        ``increment_unit``], each in [0, 1e6]. δ is the **commanded** angle; δ_ref is 0 or
        the curvature feed-forward (``steering_reference``); δ₋₁ is the previous command.
    steering_reference : {"zero", "curvature"}
        See :data:`STEERING_REFERENCES`.
    increment_unit : {"step", "rate"}
        See :data:`INCREMENT_UNITS`.
    reference_speed : {"implement", "robot"}
        See :data:`REFERENCE_SPEEDS`.
    model_actuator_lag : bool
        Whether the prediction model includes the first-order steering lag
        dδ/dt = (δ_cmd − δ)/τ (discretised exactly under zero-order hold) with the measured
        angle as initial state; otherwise the command acts instantly. Off by default, which
        is the kinematic model the paper describes for its MPC baseline and matches the
        behaviour the paper reports for it (good transitions, a steady offset in arcs,
        median ≈ 0.09 m); on, the MPC knows the 1 s actuator lag and tracks an order of
        magnitude better in this simulator (``docs/mpc.md``, preset ``"expe3-actuator"``).
    actuator_time_constant : float
        τ of the modelled lag [s], in (0, 100].
    max_steering_rate : float or None
        δ̇_max, largest change of the command per second [rad/s], > 0, imposed as
        |δₖ − δₖ₋₁| ≤ δ̇_max·Δt; ``None`` for none (the paper's simulated actuator has none).
    max_iterations : int
        IPOPT iteration limit per solve, 1 … 10000. Reaching it counts as a failure.
    tolerance : float
        IPOPT convergence tolerance ``tol``, in (0, 1).
    warm_start : bool
        Start each solve from the previous solution shifted by one step (otherwise from the
        measured steering angle held over the horizon).
    """

    horizon_time: float = 1.0
    step: float = 0.1
    error_weights: tuple[float, float, float] = (1.0, 5.0, 1.0)
    input_weights: tuple[float, float] = (0.15, 1.0)
    steering_reference: str = "zero"
    increment_unit: str = "step"
    reference_speed: str = "implement"
    model_actuator_lag: bool = False
    actuator_time_constant: float = 1.0
    max_steering_rate: float | None = None
    max_iterations: int = 100
    tolerance: float = 1e-8
    warm_start: bool = True

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "horizon_time", self.horizon_time, low=0.0, high=10.0,
                      low_inclusive=False, unit="s")
        require_range(owner, "step", self.step, low=0.0, high=1.0, low_inclusive=False,
                      unit="s")
        ratio = self.horizon_time / self.step
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise ValueError(
                f"{owner}.horizon_time ({self.horizon_time} s) must be a positive integer "
                f"multiple of step ({self.step} s); the ratio is {ratio:.6g}"
            )
        _check_weights(owner, "error_weights", self.error_weights, 3)
        _check_weights(owner, "input_weights", self.input_weights, 2)
        _check_choice(owner, "steering_reference", self.steering_reference,
                      STEERING_REFERENCES)
        _check_choice(owner, "increment_unit", self.increment_unit, INCREMENT_UNITS)
        _check_choice(owner, "reference_speed", self.reference_speed, REFERENCE_SPEEDS)
        for name in ("model_actuator_lag", "warm_start"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{owner}.{name} must be a bool, got {getattr(self, name)!r}")
        require_range(owner, "actuator_time_constant", self.actuator_time_constant, low=0.0,
                      high=100.0, low_inclusive=False, unit="s")
        if self.max_steering_rate is not None:
            require_range(owner, "max_steering_rate", self.max_steering_rate, low=0.0,
                          low_inclusive=False, unit="rad/s")
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int):
            raise TypeError(f"{owner}.max_iterations must be an int, got {self.max_iterations!r}")
        require_range(owner, "max_iterations", self.max_iterations, low=1, high=10000)
        require_range(owner, "tolerance", self.tolerance, low=0.0, high=1.0,
                      low_inclusive=False, high_inclusive=False)

    @property
    def horizon_steps(self) -> int:
        """N = h / Δt, number of prediction steps."""
        return round(self.horizon_time / self.step)


#: The paper's MPC parameters. ``"expe3"``: Table "parameters_expe3", Q = [1, 5, 1],
#: R = [0.15, 1], h = 1.0 s, read as described in :class:`MPCParams` (our reconstruction).
MPC_PRESETS: dict[str, MPCParams] = {
    "expe3": MPCParams(horizon_time=1.0, error_weights=(1.0, 5.0, 1.0),
                       input_weights=(0.15, 1.0)),
    "expe3-actuator": MPCParams(horizon_time=1.0, error_weights=(1.0, 5.0, 1.0),
                                input_weights=(0.15, 1.0), model_actuator_lag=True),
}


def _steady_rear_curvature(curvature: np.ndarray, implement: ImplementPoint) -> np.ndarray:
    """Curvature of O's circle when I follows a circle of curvature ``curvature`` [1/m].

    Without slip O turns about a centre on its rear axle line; I at distance 1/|c| from it
    gives 1/c_O = I_y + √(1/c² − I_s²) (signed), i.e. c_O = c / (c·I_y + √(1 − c²I_s²)).
    """
    return curvature / _speed_denominator(curvature, implement)


def _speed_denominator(curvature: np.ndarray, implement: ImplementPoint) -> np.ndarray:
    """c·I_y + √(1 − c²I_s²), O's speed over the implement's speed in a no-slip turn."""
    root = np.sqrt(np.maximum(1.0 - (curvature * implement.forward) ** 2, 1e-6))
    return np.maximum(curvature * implement.left + root, 1e-3)


class MPC:
    """Nonlinear MPC of the implement point (our reconstruction of the paper's "Lukassek 2020").

    Parameters
    ----------
    params : MPCParams, optional
        Horizon, weights, model and solver settings; ``MPCParams()`` (the ``"expe3"`` values)
        by default.
    implement : ImplementPoint
        The controlled point I.
    vehicle : VehicleParams
        The robot (wheelbase and steering range are used).
    path : Path
        The reference path of the implement; the controller reads its geometry itself.

    Attributes
    ----------
    solve_seconds : collections.deque of float
        Wall-clock time of the NLP solve of every step since the last :meth:`reset` [s]; the
        latest :data:`SOLVE_TIMES_KEPT` are kept.
    solver_failures : int
        Steps since the last reset whose solve failed (IPOPT status not successful, an
        exception, or a non-finite result); those steps repeat the previous command.

    Raises
    ------
    ImportError
        If CasADi is not installed (``pip install hitchtrack[mpc]``).

    Notes
    -----
    ``preview_distance`` is 0: the controller needs ``Observation.arc_length`` (s of O's
    matched point) and reads the path itself. It rebuilds O's world pose from the observation,
    position ``path.position(s, y)`` and heading ``path.heading_at(s) + ψ̃``, which is exact
    when the observation comes from the path's own projection (as in the simulator).

    The NLP is written in the robot frame at the current pose (O at the origin, heading 0), so
    its conditioning does not depend on where the robot is in the world.

    Examples
    --------
    >>> from hitchtrack.controllers.mpc import MPC
    >>> from hitchtrack.params import mount
    >>> from hitchtrack.paths import validation_path
    >>> from hitchtrack.types import Observation
    >>> ctrl = MPC(implement=mount("FL"), path=validation_path())
    >>> obs = Observation(lateral_error=-0.5, heading_error=0.0, curvature=0.0, speed=1.0,
    ...                   steering=0.0, arc_length=5.0)
    >>> abs(ctrl.step(obs).steering) < 1e-9
    True
    """

    preview_distance: float = 0.0

    def __init__(
        self,
        params: MPCParams | None = None,
        *,
        implement: ImplementPoint,
        vehicle: VehicleParams = ALPO,
        path: Path,
    ) -> None:
        if not isinstance(implement, ImplementPoint):
            raise TypeError(f"implement must be an ImplementPoint, got {implement!r}")
        if not isinstance(vehicle, VehicleParams):
            raise TypeError(f"vehicle must be a VehicleParams, got {vehicle!r}")
        if not isinstance(path, Path):
            raise TypeError(f"path must be a hitchtrack.paths.Path, got {path!r}")
        self.params = params if params is not None else MPCParams()
        if not isinstance(self.params, MPCParams):
            raise TypeError(f"params must be an MPCParams, got {self.params!r}")
        self.implement = implement
        self.vehicle = vehicle
        self.path = path
        self.preview_distance = 0.0
        self._build()
        self.reset()

    # ------------------------------------------------------------------------------------------
    # The NLP, built once
    # ------------------------------------------------------------------------------------------

    def _build(self) -> None:
        ca = _import_casadi()
        params = self.params
        steps = params.horizon_steps
        dt = params.step
        wheelbase = self.vehicle.wheelbase
        i_s, i_y = self.implement.forward, self.implement.left
        q_long, q_lat, q_head = params.error_weights
        r_steer, r_increment = params.input_weights
        increment_scale = 1.0 if params.increment_unit == "step" else 1.0 / dt

        commands = ca.SX.sym("steering_command", steps)
        reference = ca.SX.sym("reference", 3 * steps)  # x, y, heading of the reference points
        feedforward = ca.SX.sym("steering_feedforward", steps)
        measured = ca.SX.sym("steering_measured")
        previous = ca.SX.sym("steering_previous")
        speed = ca.SX.sym("speed")

        lag = params.model_actuator_lag
        decay = math.exp(-dt / params.actuator_time_constant)
        # Mean of the lagged angle over one step under a held command u from δ:
        # u + (δ − u)·mean_factor, mean_factor = (τ/Δt)(1 − e^{−Δt/τ}).
        mean_factor = params.actuator_time_constant / dt * (1.0 - decay)

        x = ca.SX(0.0)
        y = ca.SX(0.0)
        heading = ca.SX(0.0)
        steering = measured
        cost = ca.SX(0.0)
        last = previous
        for k in range(steps):
            command = commands[k]
            if lag:
                acting = command + (steering - command) * mean_factor
                steering = command + (steering - command) * decay
            else:
                acting = command
            rate_x, rate_y, rate_heading = no_slip_pose_rates(
                ca, heading, acting, speed=speed, wheelbase=wheelbase)
            x = x + dt * rate_x
            y = y + dt * rate_y
            heading = heading + dt * rate_heading
            implement_x, implement_y = body_point(x, y, ca.cos(heading), ca.sin(heading), i_s,
                                                  i_y)
            ref_x = reference[3 * k]
            ref_y = reference[3 * k + 1]
            ref_heading = reference[3 * k + 2]
            dx = implement_x - ref_x
            dy = implement_y - ref_y
            along = ca.cos(ref_heading) * dx + ca.sin(ref_heading) * dy
            across = -ca.sin(ref_heading) * dx + ca.cos(ref_heading) * dy
            turned = heading - ref_heading
            increment = (command - last) * increment_scale
            cost = (cost + q_long * along**2 + q_lat * across**2 + q_head * turned**2
                    + r_steer * (command - feedforward[k]) ** 2 + r_increment * increment**2)
            last = command

        parameters = ca.vertcat(reference, feedforward, measured, previous, speed)
        problem: dict[str, Any] = {"x": commands, "p": parameters, "f": cost}
        self._rate_limited = params.max_steering_rate is not None
        if self._rate_limited:
            shifted = ca.vertcat(previous, commands[: steps - 1])
            problem["g"] = commands - shifted
        options = {
            "print_time": False,
            "error_on_fail": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": params.max_iterations,
                "tol": params.tolerance,
            },
        }
        self._solver = ca.nlpsol("hitchtrack_mpc", "ipopt", problem, options)
        self._steps = steps

    # ------------------------------------------------------------------------------------------
    # Runtime
    # ------------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the warm start, the previous command and the counters."""
        self.solve_seconds: deque[float] = deque(maxlen=SOLVE_TIMES_KEPT)
        self.solver_failures = 0
        self._guess: np.ndarray | None = None
        self._previous: float | None = None

    def _reference(self, s_matched: float, speed: float, rear_heading: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Abscissae [m], headings relative to the robot [rad] and feed-forward steering [rad].

        Returns the reference abscissae s₁ … s_N, their tangent headings minus the robot's
        heading (continuous along the horizon, the first wrapped to (−π, π]) and the
        feed-forward steering at s₀ … s_{N−1}.
        """
        path = self.path
        steps = self._steps
        dt = self.params.step
        abscissa = np.empty(steps + 1)
        abscissa[0] = s_matched
        if self.params.reference_speed == "robot":
            abscissa[1:] = s_matched + speed * dt * np.arange(1, steps + 1)
        else:
            for k in range(steps):
                curvature = np.asarray(path.curvature_at(abscissa[k]), dtype=float)
                abscissa[k + 1] = abscissa[k] + speed * dt / float(
                    _speed_denominator(curvature, self.implement))
        heading = np.asarray(path.heading_at(abscissa), dtype=float)
        relative = np.unwrap(heading - rear_heading)
        relative += wrap_angle(float(relative[0])) - relative[0]
        if self.params.steering_reference == "curvature":
            curvature = np.asarray(path.curvature_at(abscissa[:steps]), dtype=float)
            feedforward = np.arctan(
                self.vehicle.wheelbase * _steady_rear_curvature(curvature, self.implement))
        else:
            feedforward = np.zeros(steps)
        return abscissa[1:], relative[1:], feedforward

    def step(self, observation: Observation) -> Command:
        """Return the steering command for ``observation``.

        Parameters
        ----------
        observation : Observation
            Must carry ``arc_length`` (s of O's matched point [m]) besides y, ψ̃, v and the
            measured δ; the curvature fields and sideslip estimates are not used (the model
            has no slip).

        Returns
        -------
        Command
            δ₀ of the solution, within ±``vehicle.max_steering``; when the solve failed, the
            previous command (the measured angle if there is none yet since the last reset).
            ``info`` holds ``implement_error`` (signed distance of I to its matched point,
            from the rebuilt pose [m]), ``solve_seconds`` (wall time of the NLP solve [s]),
            ``solver_failed`` (1.0 or 0.0), ``iterations`` (IPOPT's) and ``cost`` (J of the
            returned iterate; NaN if the solver raised).

        Raises
        ------
        ValueError
            If a field of ``observation`` is not finite, or ``arc_length`` is ``None``: the
            MPC rebuilds O's world pose from s, y and ψ̃ and cannot do without s.
        """
        observation.validate()
        path = self.path
        limit = self.vehicle.max_steering
        rear_x, rear_y, heading = rear_axle_pose(path, observation)
        s = float(observation.arc_length)  # type: ignore[arg-type]  # checked above
        cos_h, sin_h = math.cos(heading), math.sin(heading)
        i_s, i_y = self.implement.forward, self.implement.left
        implement_xy = body_point(rear_x, rear_y, cos_h, sin_h, i_s, i_y)
        # The implement's abscissa is within its lever arm of s + (its offset along the
        # tangent); the hint comes from this observation alone, so that steps stay
        # independent of the order of the observations.
        hint = s + i_s * math.cos(observation.heading_error) \
            - i_y * math.sin(observation.heading_error)
        matched = path.project(implement_xy, s_hint=hint,
                               window=self.implement.lever_arm + 1.0)
        speed = observation.speed

        abscissa, relative_heading, feedforward = self._reference(matched.s, speed, heading)
        world = path.position(abscissa)
        dx = world[:, 0] - rear_x
        dy = world[:, 1] - rear_y
        reference = np.empty(3 * self._steps)
        reference[0::3] = cos_h * dx + sin_h * dy
        reference[1::3] = -sin_h * dx + cos_h * dy
        reference[2::3] = relative_heading

        measured = min(max(observation.steering, -limit), limit)
        previous = self._previous if self._previous is not None else measured
        if self._guess is not None and self.params.warm_start:
            guess = self._guess
        else:
            guess = np.full(self._steps, measured)
        parameters = np.concatenate((reference, feedforward, (measured, previous, speed)))
        arguments: dict[str, Any] = {
            "x0": guess, "p": parameters,
            "lbx": np.full(self._steps, -limit), "ubx": np.full(self._steps, limit),
        }
        if self._rate_limited:
            assert self.params.max_steering_rate is not None  # narrowed by _rate_limited
            bound = self.params.max_steering_rate * self.params.step
            arguments["lbg"] = np.full(self._steps, -bound)
            arguments["ubg"] = np.full(self._steps, bound)

        failed = False
        iterations = math.nan
        cost = math.nan
        solution = guess
        tick = time.perf_counter()
        try:
            result = self._solver(**arguments)
            stats = self._solver.stats()
            solution = np.asarray(result["x"], dtype=float).ravel()
            cost = float(result["f"])
            iterations = float(stats.get("iter_count", math.nan))
            failed = not bool(stats.get("success", False)) or not np.all(np.isfinite(solution))
        except Exception:  # any solver error: keep driving with the previous command
            failed = True
        elapsed = time.perf_counter() - tick
        self.solve_seconds.append(elapsed)

        if failed:
            self.solver_failures += 1
            steering = previous
            # Keep the last good plan, shifted, as the next starting point.
            self._guess = np.append(guess[1:], guess[-1])
        else:
            steering = float(solution[0])
            self._guess = np.append(solution[1:], solution[-1])
        clipped, saturated = clip_steering(steering, limit)
        saturated = saturated or abs(clipped) >= limit - 1e-6
        self._previous = clipped
        return Command(
            steering=clipped,
            saturated=saturated,
            status="non-finite" if not math.isfinite(steering) else "ok",
            info={
                "implement_error": float(matched.d),
                "solve_seconds": elapsed,
                "solver_failed": 1.0 if failed else 0.0,
                "iterations": iterations,
                "cost": cost,
            },
        )

    # ------------------------------------------------------------------------------------------
    # Pickling: the CasADi solver is rebuilt, not copied
    # ------------------------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_solver"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._build()
