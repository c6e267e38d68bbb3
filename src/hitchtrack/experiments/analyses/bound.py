"""The physical limit of implement tracking: one optimal-control problem over the whole path.

A closed-loop controller sees the path only a short way ahead. In the field the whole path is
known before the robot drives it, so the best any steering can do is the solution of an
offline optimal-control problem (OCP) over the whole path, on the plant model (``docs/bound.md``):

* states at nodes tₖ = k·Δt (Δt = 0.1 s, the controller period): the rear-axle pose
  (x, y, θ), the actual steering angle δ and the implement's abscissa σ on the path;
* control: the commanded steering angle uₖ, held over [tₖ, tₖ₊₁) (what a controller at
  Δt commands, so the optimum is a steering sequence any controller could have sent);
* dynamics: the no-slip kinematic bicycle at constant speed v with the actuator's first-order
  lag δ̇ = (u − δ)/τ, integrated with the simulator's own RK4 steps (10 of 0.01 s per node), so
  that the OCP's discrete model *is* the simulator's kinematic plant;
* |uₖ| ≤ δ_max and |δ̇| ≤ δ̇_max (|uₖ − δₖ|/τ, the largest rate over the step);
* error: the implement's true distance to the path, eₖ = (Iₖ − r(σₖ))·n(σₖ) with the
  orthogonality condition (Iₖ − r(σₖ))·τ(σₖ) = 0 (σₖ the implement's closest path point),
  the path given to CasADi as a cubic B-spline of its samples;
* objectives: ``"rmse"`` Σ eₖ² Δt, ``"peak"`` min t s.t. |eₖ| ≤ t (epigraph), plus a small
  mean-square term.

The optimal commands are then replayed open-loop through :func:`hitchtrack.simulation.simulate`
on the scenario's kinematic plant, and both errors (the solve's own, at the nodes, and the
replayed one, at the plant's 100 Hz) are summarised with
:mod:`hitchtrack.experiments.analyses.metrics`.

CasADi is an optional dependency (``pip install hitchtrack[mpc]``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack._validation import require_range
from hitchtrack.controllers.registry import make_controller
from hitchtrack.experiments.analyses.metrics import (
    ErrorSummary,
    error_statistics,
    segment_medians,
    summarize,
    transition_maxima,
)
from hitchtrack.models.frames import body_point
from hitchtrack.models.kinematic import no_slip_pose_rates
from hitchtrack.models.side_shift import SideShiftParams, shift_rate, shifted_implement_point
from hitchtrack.params import (
    ALPO,
    ALPO_ACTUATOR,
    ImplementPoint,
    SteeringActuatorParams,
    TerrainParams,
    VehicleParams,
)
from hitchtrack.paths import Path
from hitchtrack.paths.projection import project_points
from hitchtrack.simulation import Scenario, SimResult, rk4_step, simulate
from hitchtrack.types import Command, Observation

__all__ = [
    "OBJECTIVES",
    "BoundResult",
    "BoundSettings",
    "SolverStats",
    "SteeringReplay",
    "format_bound_table",
    "replay_steering",
    "tracking_bound",
    "tracking_bounds",
]

#: What the OCP minimises: ``"rmse"`` the integral of the squared implement error,
#: Σ eₖ² Δt; ``"peak"`` its largest magnitude, max |eₖ| (as min t s.t. |eₖ| ≤ t).
OBJECTIVES = ("rmse", "peak")

#: Message of the ImportError raised when CasADi is missing.
_INSTALL_HINT = ("hitchtrack bound solves an optimal-control problem with CasADi/IPOPT, "
                 "which is the 'mpc' extra: pip install hitchtrack[mpc]")

#: IPOPT return statuses counted as a solved problem.
_SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _import_casadi() -> Any:
    """Import CasADi, or raise an ``ImportError`` naming the ``mpc`` extra."""
    try:
        import casadi
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(_INSTALL_HINT) from error
    return casadi


@dataclass(frozen=True)
class BoundSettings:
    """Discretisation and solver settings of :func:`tracking_bound`.

    Parameters
    ----------
    node_spacing : float
        Δt, time between nodes [s], in [0.01, 1]: the commanded steering is held over it, as
        a controller of that period holds its command. An integer multiple of
        ``plant_step``. 0.1 s, the controller period of every study.
    plant_step : float
        RK4 step of the OCP's dynamics [s], in (0, 0.01]: the simulator's plant step
        (:attr:`hitchtrack.simulation.Scenario.dt`), so the OCP integrates the plant exactly
        as the replay does.
    error_samples : int
        Where the error is measured, per node interval, ≥ 1: at its end and at
        ``error_samples − 1`` evenly spaced plant steps inside it (each with its own abscissa
        σ). ``node_spacing / plant_step`` must be a multiple of it. With 1 (nodes only) the
        optimum rings: the command alternates from node to node, the error is nil at the
        nodes and up to 10× larger between them (the sampled system's zeros); the default 2
        measures it every 0.05 s too.
    path_spacing : float
        Spacing of the path samples behind the CasADi B-spline [m], in (0, 1].
    end_margin : float
        How long the problem runs on after the warm start's implement reached the path's end
        [s], in [0, 30]; the error there is measured to the path's straight extension.
    max_iterations : int
        IPOPT iteration limit, 1 … 100000.
    tolerance : float
        IPOPT ``tol`` (on the problem scaled by ``error_scale``), in (0, 1).
    error_scale : float
        Error by which the objective is normalised [m], > 0: 1 mm, so that the objective is
        of order one at the errors this problem reaches and IPOPT's tolerances mean something.
    rate_weight : float
        Weight of the mean square of the steering rate δ̇ [per (rad/s)²] added to the
        objective, in [0, 1]: 10⁻⁶, a millionth of a (1 mm)² error per (1 rad/s)². It makes
        the commands well defined where the error barely depends on them (the last nodes: a
        command there moves the implement only after the problem ends) without changing the
        errors measurably.
    terminal_weight : float
        Weight, in [0, 1e6], of the robot's final misalignment with the path: the square of
        |OI|·sin ψ̃_N / ``error_scale`` (the offset the final heading error ψ̃_N would make
        one lever arm later), counted as that many nodes' errors. With a rear implement the
        robot's heading is otherwise free at the end: its zero dynamics are unstable, ψ̃ can
        grow as e^{v t/|I_s|} while the implement stays on the path. With the default
        ``end_margin`` the last node is on the path's straight extension, where ψ̃ = 0 is the
        steady state.
    peak_mean_square_weight : float
        Weight of the mean square of e/``error_scale`` added to the ``"peak"`` objective, in
        [0, 1]: it picks, among the steerings of the same peak, the one with the smallest
        errors elsewhere (the epigraph alone leaves them free).
    warm_start_controller : str
        Controller whose closed-loop run on the same plant starts IPOPT (a key of
        :data:`hitchtrack.controllers.registry.CONTROLLERS` that needs no path), ``"predictive"``.
    """

    node_spacing: float = 0.1
    plant_step: float = 0.01
    error_samples: int = 2
    path_spacing: float = 0.05
    end_margin: float = 1.0
    max_iterations: int = 3000
    tolerance: float = 1e-8
    error_scale: float = 1e-3
    rate_weight: float = 1e-6
    terminal_weight: float = 1.0
    peak_mean_square_weight: float = 1e-2
    warm_start_controller: str = "predictive"

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "node_spacing", self.node_spacing, low=0.01, high=1.0, unit="s")
        require_range(owner, "plant_step", self.plant_step, low=0.0, high=0.01,
                      low_inclusive=False, unit="s")
        ratio = self.node_spacing / self.plant_step
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise ValueError(
                f"{owner}.node_spacing ({self.node_spacing} s) must be an integer multiple of "
                f"plant_step ({self.plant_step} s); the ratio is {ratio:.6g}"
            )
        if isinstance(self.error_samples, bool) or not isinstance(self.error_samples, int):
            raise TypeError(f"{owner}.error_samples must be an int, got {self.error_samples!r}")
        if self.error_samples < 1 or round(ratio) % self.error_samples:
            raise ValueError(
                f"{owner}.error_samples ({self.error_samples}) must be >= 1 and divide the "
                f"{round(ratio)} plant steps of a node interval"
            )
        require_range(owner, "path_spacing", self.path_spacing, low=0.0, high=1.0,
                      low_inclusive=False, unit="m")
        require_range(owner, "end_margin", self.end_margin, low=0.0, high=30.0, unit="s")
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int):
            raise TypeError(f"{owner}.max_iterations must be an int, got {self.max_iterations!r}")
        require_range(owner, "max_iterations", self.max_iterations, low=1, high=100000)
        require_range(owner, "tolerance", self.tolerance, low=0.0, high=1.0,
                      low_inclusive=False, high_inclusive=False)
        require_range(owner, "error_scale", self.error_scale, low=0.0, low_inclusive=False,
                      unit="m")
        require_range(owner, "rate_weight", self.rate_weight, low=0.0, high=1.0)
        require_range(owner, "terminal_weight", self.terminal_weight, low=0.0, high=1e6)
        require_range(owner, "peak_mean_square_weight", self.peak_mean_square_weight,
                      low=0.0, high=1.0)
        if not isinstance(self.warm_start_controller, str):
            raise TypeError(f"{owner}.warm_start_controller must be a controller name, got "
                            f"{self.warm_start_controller!r}")

    @property
    def substeps(self) -> int:
        """RK4 steps per node interval, ``node_spacing / plant_step``."""
        return round(self.node_spacing / self.plant_step)


@dataclass(frozen=True)
class SolverStats:
    """How the OCP's solve went.

    Attributes
    ----------
    status : str
        IPOPT's return status (``"Solve_Succeeded"``, ``"Maximum_Iterations_Exceeded"``, …).
    success : bool
        Whether IPOPT solved the problem (to its tolerance or its acceptable level).
    iterations : int
        IPOPT iterations.
    objective : float
        Final value of the scaled objective (dimensionless).
    nodes : int
        N, number of node intervals (steering commands).
    variables : int
        Number of decision variables.
    warm_start_seconds : float
        Wall time of the warm start's closed-loop run [s].
    build_seconds : float
        Wall time of building the NLP [s].
    solve_seconds : float
        Wall time of IPOPT [s].
    replay_seconds : float
        Wall time of the open-loop replay [s].
    """

    status: str
    success: bool
    iterations: int
    objective: float
    nodes: int
    variables: int
    warm_start_seconds: float
    build_seconds: float
    solve_seconds: float
    replay_seconds: float

    def to_json(self) -> dict[str, Any]:
        """The fields as a JSON-friendly dict."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


@dataclass(frozen=True)
class BoundResult:
    """The limit of implement tracking on one path, for one implement and speed.

    Attributes
    ----------
    implement : ImplementPoint
        The implement point I.
    speed : float
        v [m/s].
    objective : str
        One of :data:`OBJECTIVES`.
    vehicle : VehicleParams
        The robot.
    actuator : SteeringActuatorParams
        The steering actuator of the OCP and of the replay.
    settings : BoundSettings
        Discretisation and solver settings.
    path_length : float
        Length of the path [m].
    time : ndarray
        Node times tₖ, k = 0 … N [s].
    rear_x, rear_y, heading : ndarray
        Optimal pose of the rear-axle centre O at the nodes [m, m, rad].
    steering : ndarray
        Optimal actual steering angle δₖ at the nodes [rad].
    steering_command : ndarray
        Optimal commands uₖ, k = 0 … N−1, each held over [tₖ, tₖ₊₁) [rad].
    implement_x, implement_y : ndarray
        The implement point at the nodes [m].
    implement_s : ndarray
        σₖ, abscissa of the implement's closest path point [m].
    implement_error : ndarray
        eₖ, the solve's signed implement error at the nodes, + left [m].
    sample_time, sample_s, sample_error : ndarray
        Every sample of the error in the OCP (the nodes and the
        ``settings.error_samples − 1`` points inside each interval), in time order: time [s],
        abscissa σ [m] and signed error [m].
    solve_summary : ErrorSummary
        Statistics of the solve's |e| over its samples with 0 ≤ σ ≤ length.
    replay : SimResult
        The commands replayed open-loop on the kinematic plant (100 Hz traces).
    replay_summary : ErrorSummary
        The same statistics as ``hitchtrack compare`` of the replayed run.
    max_abs_steering : float
        max |δ| of the replayed run [rad].
    max_abs_steering_rate : float
        max |δ̇| of the replayed run, from its 100 Hz steering trace [rad/s].
    solver : SolverStats
        Status, iterations and wall times.
    shift : SideShiftParams or None
        The side-shift frame of a two-input bound (``None``: steering only).
    shift_position : ndarray or None
        Optimal frame position qₖ at the nodes [m].
    shift_command : ndarray or None
        Optimal shift commands, k = 0 … N−1, each held over [tₖ, tₖ₊₁) [m].
    replay_shift : ndarray or None
        The frame's position in the replay, at the plant's 100 Hz [m]; the replay's implement
        trace is the shifted implement (I_s, I_y0 + q).
    max_abs_shift : float
        max |q| of the replayed run [m] (0 without shift).
    max_abs_shift_rate : float
        max |dq/dt| of the replayed run, from its 100 Hz trace [m/s] (0 without shift).
    """

    implement: ImplementPoint
    speed: float
    objective: str
    vehicle: VehicleParams
    actuator: SteeringActuatorParams
    settings: BoundSettings
    path_length: float
    time: np.ndarray
    rear_x: np.ndarray
    rear_y: np.ndarray
    heading: np.ndarray
    steering: np.ndarray
    steering_command: np.ndarray
    implement_x: np.ndarray
    implement_y: np.ndarray
    implement_s: np.ndarray
    implement_error: np.ndarray
    sample_time: np.ndarray
    sample_s: np.ndarray
    sample_error: np.ndarray
    solve_summary: ErrorSummary
    replay: SimResult = field(repr=False)
    replay_summary: ErrorSummary
    max_abs_steering: float
    max_abs_steering_rate: float
    solver: SolverStats
    shift: SideShiftParams | None = None
    shift_position: np.ndarray | None = None
    shift_command: np.ndarray | None = None
    replay_shift: np.ndarray | None = field(default=None, repr=False)
    max_abs_shift: float = 0.0
    max_abs_shift_rate: float = 0.0

    def to_json(self, *, traces: bool = True) -> dict[str, Any]:
        """A JSON-friendly dict (metres, radians, seconds; NaN stays a float).

        Parameters
        ----------
        traces : bool
            Include the node trajectories (``"nodes"``: lists of N + 1 values, the commands
            N); the 100 Hz replay traces are never included.

        Returns
        -------
        dict
            ``{"implement_forward", "implement_left", "mount", "speed", "objective",
            "path_length", "actuator", "settings", "solve": {summary}, "replay": {summary},
            "max_abs_steering", "max_abs_steering_rate", "replay_status", "solver",
            "side_shift", "nodes"?}``; ``"side_shift"`` is ``null`` for a steering-only
            bound, else ``{"stroke", "time_constant", "max_rate", "deadband", "max_abs_shift",
            "max_abs_shift_rate"}`` (and the nodes gain ``"shift"``, ``"shift_command"``).
        """
        document: dict[str, Any] = {
            "mount": self.implement.name,
            "implement_forward": self.implement.forward,
            "implement_left": self.implement.left,
            "speed": self.speed,
            "objective": self.objective,
            "path_length": self.path_length,
            "actuator": {"time_constant": self.actuator.time_constant,
                         "max_angle": self.actuator.max_angle,
                         "max_rate": self.actuator.max_rate},
            "settings": {name: getattr(self.settings, name)
                         for name in self.settings.__dataclass_fields__},
            "solve": _summary_json(self.solve_summary),
            "replay": _summary_json(self.replay_summary),
            "replay_status": self.replay.status,
            "max_abs_steering": self.max_abs_steering,
            "max_abs_steering_rate": self.max_abs_steering_rate,
            "solver": self.solver.to_json(),
            "side_shift": None,
        }
        names = {name: name for name in (
            "time", "rear_x", "rear_y", "heading", "steering", "steering_command",
            "implement_x", "implement_y", "implement_s", "implement_error")}
        if self.shift is not None:
            document["side_shift"] = {
                "stroke": self.shift.stroke, "time_constant": self.shift.time_constant,
                "max_rate": self.shift.max_rate, "deadband": self.shift.deadband,
                "max_abs_shift": self.max_abs_shift,
                "max_abs_shift_rate": self.max_abs_shift_rate}
            names.update(shift="shift_position", shift_command="shift_command")
        if traces:
            document["nodes"] = {
                key: [float(value) for value in getattr(self, name)]
                for key, name in names.items()
            }
        return document


def _summary_json(summary: ErrorSummary) -> dict[str, Any]:
    """An :class:`ErrorSummary` as the ``compare`` JSON rows give it (metres)."""
    return {
        "median": summary.median,
        "iqr": summary.iqr,
        "rmse": summary.rmse,
        "max": summary.max,
        "transition_max": list(summary.transition_max),
        "segment_median": dict(summary.segment_median),
        "segment_max": dict(summary.segment_max),
        "samples": summary.samples,
    }


class SteeringReplay:
    """An open-loop "controller": the k-th tick gets the k-th steering command of a sequence.

    Parameters
    ----------
    commands : sequence of float or ndarray
        Commanded steering angles, one per controller tick [rad]; after the last one it is
        held.
    implement : ImplementPoint
        The implement of the run (the controller contract's attribute; unused).
    vehicle : VehicleParams
        The robot; commands are clipped to ±``vehicle.max_steering``.

    Attributes
    ----------
    ticks : int
        Ticks since the last :meth:`reset`.
    """

    preview_distance: float = 0.0

    def __init__(self, commands: Sequence[float] | np.ndarray, *, implement: ImplementPoint,
                 vehicle: VehicleParams = ALPO) -> None:
        values = np.asarray(commands, dtype=float)
        if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
            raise ValueError("commands must be a non-empty 1-D sequence of finite angles [rad]")
        self.commands = values
        self.implement = implement
        self.vehicle = vehicle
        self.preview_distance = 0.0
        self.ticks = 0

    def reset(self) -> None:
        """Start again from the first command."""
        self.ticks = 0

    def step(self, observation: Observation) -> Command:
        """Return the next command of the sequence (the observation is ignored)."""
        index = min(self.ticks, self.commands.size - 1)
        self.ticks += 1
        limit = self.vehicle.max_steering
        value = float(self.commands[index])
        clipped = min(max(value, -limit), limit)
        return Command(steering=clipped, saturated=clipped != value)


def replay_steering(
    path: Path,
    implement: ImplementPoint,
    speed: float,
    commands: Sequence[float] | np.ndarray,
    *,
    vehicle: VehicleParams = ALPO,
    actuator: SteeringActuatorParams = ALPO_ACTUATOR,
    plant: str = "kinematic",
    terrain: TerrainParams | None = None,
    control_period: float = 0.1,
    dt: float = 0.01,
) -> SimResult:
    """Replay a steering sequence open-loop in the simulator, from the scenario's start pose.

    Parameters
    ----------
    path : Path
        The reference path.
    implement : ImplementPoint
        The implement point.
    speed : float
        v [m/s].
    commands : sequence of float or ndarray
        One commanded angle per controller tick [rad]; the last is held if the run needs more.
    vehicle : VehicleParams
        The robot.
    actuator : SteeringActuatorParams
        The steering actuator of the plant.
    plant : {"kinematic", "dynamic"}
        The simulator's plant (:data:`hitchtrack.simulation.PLANTS`).
    terrain : TerrainParams, optional
        Ground of the dynamic plant (the scenario's default, wet soil, when ``None``).
    control_period : float
        Time each command is held [s].
    dt : float
        Plant integration step [s].

    Returns
    -------
    SimResult
        The open-loop run (its ``controller`` is ``"SteeringReplay"``).
    """
    options: dict[str, Any] = {}
    if terrain is not None:
        options["terrain"] = terrain
    scenario = Scenario(path=path, implement=implement, speed=speed, vehicle=vehicle,
                        actuator=actuator, plant=plant, dt=dt, control_period=control_period,
                        **options)
    return simulate(scenario, SteeringReplay(commands, implement=implement, vehicle=vehicle))


def _warm_start(scenario: Scenario, controller: str, path: Path, nodes_margin: int,
                step: Any) -> tuple[np.ndarray, np.ndarray, SimResult]:
    """States (5 × N+1: x, y, θ, δ, σ) and commands (N) from a closed-loop run."""
    result = simulate(scenario, make_controller(controller, scenario.implement,
                                                vehicle=scenario.vehicle, path=path))
    if not result.completed:
        raise ValueError(
            f"the warm start ({controller} in closed loop on the kinematic plant) ended "
            f"{result.status!r} at t = {result.trace.time[-1]:.1f} s; the bound needs a run "
            "that reaches the path's end to start from"
        )
    ratio = scenario.control_ratio
    trace = result.trace
    last = trace.time.size - 1
    planned = math.ceil(last / ratio)
    commands = list(np.asarray(result.control.steering_command, dtype=float)[:planned])
    while len(commands) < planned:
        commands.append(commands[-1])
    samples = np.arange(0, last + 1, ratio)
    states = [np.array([trace.rear_x[i], trace.rear_y[i], trace.heading[i], trace.steering[i]])
              for i in samples]
    # Carry the last state on with the last command for the remaining and margin nodes.
    while len(states) < planned + 1 + nodes_margin:
        if len(commands) < len(states):
            commands.append(commands[-1])
        states.append(np.asarray(step(states[-1], commands[len(states) - 1]),
                                 dtype=float).ravel())
    commands = commands[: len(states) - 1]
    state = np.array(states).T
    implement_x, implement_y = body_point(state[0], state[1], np.cos(state[2]),
                                          np.sin(state[2]), scenario.implement.forward,
                                          scenario.implement.left)
    sigma = np.empty(state.shape[1])
    hint = 0.0
    for k in range(sigma.size):
        hint = float(path.project((float(implement_x[k]), float(implement_y[k])),
                                  s_hint=hint, window=3.0).s)
        sigma[k] = hint
    return np.vstack([state, sigma]), np.asarray(commands), result


def _path_spline(ca: Any, path: Path, margin: float, spacing: float) -> tuple[Any, float, float]:
    """CasADi B-spline σ ↦ (x, y, cos φ, sin φ) of the path, extended by ``margin`` [m]."""
    low, high = -margin, path.length + margin
    count = max(4, math.ceil((high - low) / spacing) + 1)
    grid = np.linspace(low, high, count)
    position = np.asarray(path.position(grid), dtype=float).reshape(count, 2)
    heading = np.asarray(path.heading_at(grid), dtype=float)
    values = np.column_stack([position, np.cos(heading), np.sin(heading)])
    spline = ca.interpolant("hitchtrack_path", "bspline", [grid], values.ravel())
    return spline, low, high


def tracking_bound(
    path: Path,
    implement: ImplementPoint,
    speed: float = 1.0,
    *,
    vehicle: VehicleParams = ALPO,
    actuator: SteeringActuatorParams = ALPO_ACTUATOR,
    objective: str = "rmse",
    settings: BoundSettings | None = None,
    shift: SideShiftParams | None = None,
) -> BoundResult:
    """The best implement tracking any steering achieves on ``path``: an OCP over the whole path.

    Parameters
    ----------
    path : Path
        The implement's reference path; the robot starts as in every
        :class:`~hitchtrack.simulation.Scenario` (implement on the path at s = 0, aligned).
    implement : ImplementPoint
        The implement point I (with a side shift: its fixed point, the frame centred).
    speed : float
        v, constant speed of the rear-axle centre [m/s], in [0.1, 10].
    vehicle : VehicleParams
        The robot (wheelbase, steering range).
    actuator : SteeringActuatorParams
        First-order lag τ, saturation and rate limit of the steering, in the OCP and in the
        replay; the Alpo robot's (1 s, 0.73 rad, 0.2433 rad/s) by default. With
        ``max_rate=None`` (:data:`hitchtrack.params.FIRST_ORDER_1S`, the paper's simulator)
        the rate is free.
    objective : {"rmse", "peak"}
        See :data:`OBJECTIVES`.
    settings : BoundSettings, optional
        Discretisation and solver settings; ``BoundSettings()`` by default.
    shift : SideShiftParams, optional
        A side-shift frame as a second input (:mod:`hitchtrack.models.side_shift`): the
        implement is at I_y0 + q, q follows its held command q_c through the frame's lag
        τ_q, |q_c| ≤ stroke and |dq/dt| ≤ its rate limit; the frame starts centred. Its dead
        zone is left out (a command beyond it reaches any position the ideal frame reaches).

    Returns
    -------
    BoundResult
        The optimal trajectories and commands, the solve's and the replay's errors, the
        largest steering angle and rate, the solver's statistics.

    Raises
    ------
    ImportError
        Without CasADi (the ``mpc`` extra).
    ValueError
        For an unknown objective, a path the robot cannot follow (as
        :class:`~hitchtrack.simulation.Scenario`), or a warm-start run that does not reach the
        path's end.

    Notes
    -----
    The problem is non-convex: IPOPT returns a local optimum near the warm start. The solve's
    error is sampled at the nodes; the replay's at the plant's 100 Hz, between the nodes too.
    """
    ca = _import_casadi()
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    settings = settings if settings is not None else BoundSettings()
    if not isinstance(settings, BoundSettings):
        raise TypeError(f"settings must be a BoundSettings, got {settings!r}")
    if shift is not None and not isinstance(shift, SideShiftParams):
        raise TypeError(f"shift must be a SideShiftParams or None, got {shift!r}")
    scenario = Scenario(path=path, implement=implement, speed=speed, vehicle=vehicle,
                        actuator=actuator, plant="kinematic", dt=settings.plant_step,
                        control_period=settings.node_spacing)
    dt = settings.node_spacing
    tau = actuator.time_constant
    max_command = min(actuator.max_angle, vehicle.max_steering)
    # The integrated state (x, y, θ, δ[, q]) and the inputs (u[, q_c]); a node adds σ.
    size = 4 if shift is None else 5
    inputs = 1 if shift is None else 2

    # ---- one node interval: the simulator's RK4 steps under held commands -------------------
    started = time.perf_counter()
    state = ca.SX.sym("state", size)
    command = ca.SX.sym("command", inputs)

    def rates(value: Any) -> Any:
        pose = no_slip_pose_rates(ca, value[2], value[3], speed=speed,
                                  wheelbase=vehicle.wheelbase)
        if shift is None:
            return ca.vertcat(*pose, (command[0] - value[3]) / tau)
        return ca.vertcat(*pose, (command[0] - value[3]) / tau,
                          (command[1] - value[4]) / shift.time_constant)

    h = settings.plant_step
    samples = settings.error_samples
    per_sample = settings.substeps // samples
    value = state
    inner = []
    for step in range(1, settings.substeps + 1):
        k1 = rates(value)
        k2 = rates(value + h / 2 * k1)
        k3 = rates(value + h / 2 * k2)
        k4 = rates(value + h * k3)
        value = value + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if step % per_sample == 0 and step < settings.substeps:
            inner.append(value)
    interval = ca.Function("interval", [state, command], [value, ca.horzcat(state, *inner)])

    # ---- warm start: the closed-loop run, the frame held centred ----------------------------
    margin_nodes = math.ceil(settings.end_margin / dt - 1e-9)
    padding = np.zeros(size - 4)
    still = np.zeros(inputs - 1)
    warm_states, warm_commands, _ = _warm_start(
        scenario, settings.warm_start_controller, path, margin_nodes,
        lambda x, u: interval(np.concatenate([np.ravel(x), padding]),
                              np.concatenate([[u], still]))[0].full()[:4])
    warm_seconds = time.perf_counter() - started
    nodes = warm_commands.size
    inner_count = (samples - 1) * nodes
    if shift is not None:
        warm_states = np.vstack([warm_states[:4], np.zeros((1, nodes + 1)), warm_states[4:]])
    warm_inputs = np.vstack([warm_commands[None, :], np.zeros((inputs - 1, nodes))])

    # ---- the error of the implement at one sample -------------------------------------------
    build_started = time.perf_counter()
    reach = shift.stroke if shift is not None else 0.0
    spline, low, high = _path_spline(ca, path, implement.lever_arm + reach + 5.0 + speed * (
        settings.end_margin + 5.0), settings.path_spacing)
    node = ca.SX.sym("node", size + 1)
    cos_h, sin_h = ca.cos(node[2]), ca.sin(node[2])
    implement_x, implement_y = shifted_implement_point(
        node[0], node[1], cos_h, sin_h, implement.forward, implement.left,
        node[4] if shift is not None else 0.0)
    reference = spline(node[size])
    dx = implement_x - reference[0]
    dy = implement_y - reference[1]
    along = dx * reference[2] + dy * reference[3]
    across = -dx * reference[3] + dy * reference[2]
    node_error = ca.Function("node_error", [node], [across, along])
    # sin ψ̃ of the robot against the path tangent at the implement's closest point.
    misalignment = ca.Function("misalignment", [node],
                               [sin_h * reference[2] - cos_h * reference[3]])

    # ---- the NLP ----------------------------------------------------------------------------
    # Decision variables: the nodes' states (x, y, θ, δ[, q], σ), the commands, the abscissae
    # σ of the samples inside the intervals, and for "peak" the epigraph variable.
    states = ca.MX.sym("states", size + 1, nodes + 1)
    commands = ca.MX.sym("commands", inputs, nodes)
    inner_abscissa = ca.MX.sym("inner_abscissa", 1, inner_count)
    errors, orthogonality = node_error.map(nodes + 1)(states)
    next_states, interval_samples = interval.map(nodes)(states[:size, :nodes], commands)
    constraints = [ca.vec(next_states - states[:size, 1:]), ca.vec(orthogonality)]
    lower = [np.zeros(size * nodes), np.zeros(nodes + 1)]
    upper = [np.zeros(size * nodes), np.zeros(nodes + 1)]
    sampled_errors = errors[1:]
    if inner_count:
        # Columns of interval_samples: per interval, its start state then the inner samples.
        columns = [j for j in range(samples * nodes) if j % samples != 0]
        inner_states = ca.vertcat(interval_samples[:, columns], inner_abscissa)
        inner_errors, inner_orthogonality = node_error.map(inner_count)(inner_states)
        constraints.append(ca.vec(inner_orthogonality))
        lower.append(np.zeros(inner_count))
        upper.append(np.zeros(inner_count))
        sampled_errors = ca.horzcat(sampled_errors, inner_errors)
    # A first-order lag moves fastest at the start of the interval: |u − x_k|/τ ≤ the limit
    # there holds it over the whole interval.
    if actuator.max_rate is not None:
        constraints.append(ca.vec(commands[0, :] - states[3, :nodes]))
        lower.append(np.full(nodes, -tau * actuator.max_rate))
        upper.append(np.full(nodes, tau * actuator.max_rate))
    regularisation = settings.rate_weight * ca.sumsqr(
        (commands[0, :] - states[3, :nodes]) / tau) / nodes
    if shift is not None:
        constraints.append(ca.vec(commands[1, :] - states[4, :nodes]))
        lower.append(np.full(nodes, -shift.time_constant * shift.max_rate))
        upper.append(np.full(nodes, shift.time_constant * shift.max_rate))
        regularisation = regularisation + settings.rate_weight * ca.sumsqr(
            (commands[1, :] - states[4, :nodes]) / shift.time_constant) / nodes
    scale = settings.error_scale
    count = nodes + inner_count
    mean_square = ca.sumsqr(sampled_errors / scale) / count
    # The lateral offset the final heading error would make one lever arm later, weighed as
    # that many samples' errors: without it, the heading of a rear implement's robot is free
    # at the end (its zero dynamics are unstable: ψ̃ can grow as e^{v t/|I_s|} with e = 0).
    terminal = settings.terminal_weight * (
        implement.lever_arm * misalignment(states[:, nodes]) / scale) ** 2 / count
    regularisation = regularisation + terminal
    decision = [ca.vec(states), ca.vec(commands), ca.vec(inner_abscissa)]
    if objective == "rmse":
        cost = mean_square + regularisation
    else:
        peak = ca.MX.sym("peak")
        decision.append(peak)
        constraints.append(ca.vec(sampled_errors) - peak * scale)
        constraints.append(-ca.vec(sampled_errors) - peak * scale)
        lower += [np.full(count, -np.inf)] * 2
        upper += [np.zeros(count)] * 2
        cost = peak + settings.peak_mean_square_weight * mean_square + regularisation

    start = warm_states[:, 0]
    limits = [np.inf, np.inf, np.inf, max_command] + ([shift.stroke] if shift else [])
    command_limits = np.array([max_command] + ([shift.stroke] if shift else []))
    state_low = np.tile([*(-np.array(limits)), low], (nodes + 1, 1)).T
    state_high = np.tile([*limits, high], (nodes + 1, 1)).T
    state_low[:size, 0] = start[:size]
    state_high[:size, 0] = start[:size]
    fractions = np.arange(1, samples) / samples
    warm_inner = (warm_states[size, :-1, None]
                  + np.diff(warm_states[size])[:, None] * fractions[None, :]).ravel()
    bounds_low = [state_low.ravel(order="F"), np.tile(-command_limits, nodes),
                  np.full(inner_count, low)]
    bounds_high = [state_high.ravel(order="F"), np.tile(command_limits, nodes),
                   np.full(inner_count, high)]
    guess = [warm_states.ravel(order="F"),
             np.clip(warm_inputs, -command_limits[:, None],
                     command_limits[:, None]).ravel(order="F"),
             warm_inner]
    if objective == "peak":
        warm_errors = np.asarray(node_error.map(nodes + 1)(warm_states)[0]).ravel()
        bounds_low.append(np.zeros(1))
        bounds_high.append(np.full(1, np.inf))
        guess.append(np.full(1, float(np.max(np.abs(warm_errors))) / scale))

    solver = ca.nlpsol("hitchtrack_bound", "ipopt",
                       {"x": ca.vertcat(*decision), "f": cost, "g": ca.vertcat(*constraints)},
                       {"print_time": False, "error_on_fail": False,
                        "ipopt": {"print_level": 0, "sb": "yes",
                                  "max_iter": settings.max_iterations,
                                  "tol": settings.tolerance}})
    build_seconds = time.perf_counter() - build_started

    solve_started = time.perf_counter()
    solution = solver(x0=np.concatenate(guess), lbx=np.concatenate(bounds_low),
                      ubx=np.concatenate(bounds_high), lbg=np.concatenate(lower),
                      ubg=np.concatenate(upper))
    solve_seconds = time.perf_counter() - solve_started
    stats = solver.stats()
    values = np.asarray(solution["x"]).ravel()
    state_count = (size + 1) * (nodes + 1)
    optimal_states = values[:state_count].reshape(nodes + 1, size + 1).T
    optimal_inputs = values[state_count: state_count + inputs * nodes].reshape(nodes, inputs).T
    optimal_commands = optimal_inputs[0]
    optimal_inner = values[state_count + inputs * nodes:
                           state_count + inputs * nodes + inner_count]
    optimal_errors = np.asarray(node_error.map(nodes + 1)(optimal_states)[0]).ravel()
    sample_time, sample_s, sample_error = _all_samples(
        interval, node_error, optimal_states, optimal_inputs, optimal_inner, optimal_errors,
        samples, dt)

    # ---- replay -----------------------------------------------------------------------------
    replay_started = time.perf_counter()
    replay = simulate(scenario, SteeringReplay(optimal_commands, implement=implement,
                                               vehicle=vehicle))
    shift_trace = None
    if shift is not None:
        shift_trace = _replay_shift(optimal_inputs[1], shift, replay.trace.time.size,
                                    settings.substeps, settings.plant_step)
        replay = _shifted_replay(replay, shift_trace, implement, path)
    replay_seconds = time.perf_counter() - replay_started
    steering_trace = replay.trace.steering

    node_x, node_y = shifted_implement_point(
        optimal_states[0], optimal_states[1], np.cos(optimal_states[2]),
        np.sin(optimal_states[2]), implement.forward, implement.left,
        optimal_states[4] if shift is not None else 0.0)
    status = str(stats.get("return_status", "unknown"))
    return BoundResult(
        implement=implement,
        speed=float(speed),
        objective=objective,
        vehicle=vehicle,
        actuator=actuator,
        settings=settings,
        path_length=path.length,
        time=dt * np.arange(nodes + 1),
        rear_x=optimal_states[0],
        rear_y=optimal_states[1],
        heading=optimal_states[2],
        steering=optimal_states[3],
        steering_command=optimal_commands,
        implement_x=np.asarray(node_x, dtype=float),
        implement_y=np.asarray(node_y, dtype=float),
        implement_s=optimal_states[size],
        implement_error=optimal_errors,
        sample_time=sample_time,
        sample_s=sample_s,
        sample_error=sample_error,
        solve_summary=_sample_summary(sample_s, sample_error, path),
        replay=replay,
        replay_summary=summarize(replay, path),
        max_abs_steering=float(np.max(np.abs(steering_trace))),
        max_abs_steering_rate=_max_rate(steering_trace, settings.plant_step),
        solver=SolverStats(
            status=status,
            success=bool(stats.get("success", False)) or status in _SOLVED,
            iterations=int(stats.get("iter_count", -1)),
            objective=float(solution["f"]),
            nodes=nodes,
            variables=int(values.size),
            warm_start_seconds=warm_seconds,
            build_seconds=build_seconds,
            solve_seconds=solve_seconds,
            replay_seconds=replay_seconds,
        ),
        shift=shift,
        shift_position=optimal_states[4] if shift is not None else None,
        shift_command=optimal_inputs[1] if shift is not None else None,
        replay_shift=shift_trace,
        max_abs_shift=(float(np.max(np.abs(shift_trace))) if shift_trace is not None
                       else 0.0),
        max_abs_shift_rate=(_max_rate(shift_trace, settings.plant_step)
                            if shift_trace is not None else 0.0),
    )


def _max_rate(trace: np.ndarray, step: float) -> float:
    """Largest |Δ| between consecutive samples of ``trace``, per second of ``step`` [s]."""
    return float(np.max(np.abs(np.diff(trace)))) / step if trace.size > 1 else 0.0


def _replay_shift(commands: np.ndarray, shift: SideShiftParams, samples: int, substeps: int,
                  step: float) -> np.ndarray:
    """The frame's position at the replay's ``samples`` plant steps under held ``commands``.

    The simulator's RK4 step (:func:`hitchtrack.simulation.rk4_step`) of the frame's equation
    (:func:`~hitchtrack.models.side_shift.shift_rate`: its rate limit, dead zone and stroke),
    from the centred frame; command k is held over plant steps k·substeps …
    (k + 1)·substeps − 1, the last one after the sequence ends.
    """
    def derivative(t: float, x: list[float], command: float) -> list[float]:
        return [shift_rate(x[0], command, shift)]

    trace = np.zeros(samples)
    x = [0.0]
    for k in range(1, samples):
        command = float(commands[min((k - 1) // substeps, commands.size - 1)])
        x = rk4_step(derivative, (k - 1) * step, x, command, step)
        trace[k] = x[0]
    return trace


def _shifted_replay(replay: SimResult, shift_trace: np.ndarray, implement: ImplementPoint,
                    path: Path) -> SimResult:
    """``replay`` with its implement moved sideways by the frame: I_y = I_y0 + q at every sample.

    The robot's own trace is unchanged (the kinematic plant does not feel the frame); the
    implement point, its match and its error are recomputed.
    """
    trace = replay.trace
    point_x, point_y = shifted_implement_point(trace.rear_x, trace.rear_y, np.cos(trace.heading),
                                               np.sin(trace.heading), implement.forward,
                                               implement.left, shift_trace)
    frenet = project_points(path.geometry, np.column_stack([point_x, point_y]),
                            np.asarray(trace.implement_s, dtype=float), 3.0)
    moved = dataclasses.replace(trace, implement_x=np.asarray(point_x, dtype=float),
                                implement_y=np.asarray(point_y, dtype=float),
                                implement_s=frenet[:, 0], implement_error=frenet[:, 1])
    return dataclasses.replace(replay, trace=moved)


def _all_samples(interval: Any, node_error: Any, states: np.ndarray, commands: np.ndarray,
                 inner_abscissa: np.ndarray, node_errors: np.ndarray, samples: int,
                 dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time [s], abscissa [m] and error [m] of every error sample of the OCP, in time order.

    ``states`` holds the nodes (the integrated state, then σ, by rows), ``commands`` the
    inputs (one row per input).
    """
    size = states.shape[0] - 1
    nodes = commands.shape[1]
    times = dt * np.arange(nodes + 1)
    if samples == 1:
        return times, states[size].copy(), node_errors.copy()
    _, inside = interval.map(nodes)(states[:size, :nodes], commands)
    inside = np.asarray(inside)
    columns = [j for j in range(samples * nodes) if j % samples != 0]
    inner = np.vstack([inside[:, columns], inner_abscissa.reshape(1, -1)])
    inner_errors = np.asarray(node_error.map(inner.shape[1])(inner)[0]).ravel()
    inner_times = (times[:-1, None] + dt * np.arange(1, samples)[None, :] / samples).ravel()
    time_all = np.concatenate([times, inner_times])
    order = np.argsort(time_all, kind="stable")
    return (time_all[order], np.concatenate([states[size], inner_abscissa])[order],
            np.concatenate([node_errors, inner_errors])[order])


def _sample_summary(abscissa: np.ndarray, errors: np.ndarray, path: Path) -> ErrorSummary:
    """:class:`ErrorSummary` of the errors at the samples whose abscissa lies on the path."""
    on_path = (abscissa >= 0.0) & (abscissa <= path.length)
    s = abscissa[on_path]
    e = errors[on_path]
    median, iqr, rmse, peak = error_statistics(e)
    medians, maxima = segment_medians(s, e, path)
    return ErrorSummary(median=median, iqr=iqr, rmse=rmse, max=peak,
                        transition_max=transition_maxima(s, e, path.transitions),
                        segment_median=medians, segment_max=maxima, samples=int(e.size))


def tracking_bounds(
    paths: Mapping[str, Path],
    implement: ImplementPoint,
    speed: float = 1.0,
    *,
    vehicle: VehicleParams = ALPO,
    actuator: SteeringActuatorParams = ALPO_ACTUATOR,
    objective: str = "rmse",
    settings: BoundSettings | None = None,
    progress: bool = False,
    shift: SideShiftParams | None = None,
) -> dict[str, BoundResult]:
    """:func:`tracking_bound` for each named path, in order.

    Parameters
    ----------
    paths : mapping of str to Path
        Named reference paths (e.g. :func:`hitchtrack.io.resolve_paths`).
    implement, speed, vehicle, actuator, objective, settings, shift
        As for :func:`tracking_bound` (speed [m/s]).
    progress : bool
        Show a progress bar (tqdm, on stderr) over the paths.

    Returns
    -------
    dict of str to BoundResult
        One result per path, under the path's name.
    """
    names = list(paths)
    if progress:
        from tqdm.auto import tqdm

        names = tqdm(names, desc="bound", unit="path", leave=False)
    return {name: tracking_bound(paths[name], implement, speed, vehicle=vehicle,
                                 actuator=actuator, objective=objective, settings=settings,
                                 shift=shift)
            for name in names}


def format_bound_table(results: Mapping[str, BoundResult], *, title: str = "") -> str:
    """A text table of bounds: one row per path (errors in mm, angles in rad, shifts in mm).

    Parameters
    ----------
    results : mapping of str to BoundResult
        Results by path name.
    title : str
        A first line.

    Returns
    -------
    str
        The table, without a trailing newline.
    """
    header = (f"{'path':<26} {'solver':<16} {'iter':>4} {'time':>6}  "
              f"{'solve rmse':>10} {'solve max':>9}  {'replay rmse':>11} {'replay max':>10}  "
              f"{'max |d|':>7} {'max rate':>8}")
    units = (f"{'':<26} {'':<16} {'':>4} {'[s]':>6}  {'[mm]':>10} {'[mm]':>9}  "
             f"{'[mm]':>11} {'[mm]':>10}  {'[rad]':>7} {'[rad/s]':>8}")
    shifted = any(result.shift is not None for result in results.values())
    if shifted:
        header += f"  {'max |q|':>7} {'q rate':>7}"
        units += f"  {'[mm]':>7} {'[mm/s]':>7}"
    lines = [title] if title else []
    lines += [header, units]
    for name, result in results.items():
        solver = result.solver
        seconds = solver.warm_start_seconds + solver.build_seconds + solver.solve_seconds
        status = solver.status if len(solver.status) <= 16 else solver.status[:15] + "…"
        lines.append(
            f"{name:<26} {status:<16} {solver.iterations:>4} {seconds:>6.1f}  "
            f"{1e3 * result.solve_summary.rmse:>10.4f} {1e3 * result.solve_summary.max:>9.4f}  "
            f"{1e3 * result.replay_summary.rmse:>11.4f} {1e3 * result.replay_summary.max:>10.4f}"
            f"  {result.max_abs_steering:>7.3f} {result.max_abs_steering_rate:>8.4f}"
            + (f"  {1e3 * result.max_abs_shift:>7.2f} {1e3 * result.max_abs_shift_rate:>7.2f}"
               if shifted else "")
        )
    return "\n".join(lines)
