"""The functional controller protocol: params → ``pack`` → compiled ``tick``, on every engine.

A closed-form controller is one module that exports

* its parameters (a frozen dataclass);
* ``pack(params, implement, vehicle, path) -> Packed``: a pure function giving the float row the
  tick reads, an optional 2-D table (e.g. the preview controller's robot reference) and the
  preview distance (where ``curvature_ahead`` is read);
* ``init_state() -> ndarray``: the tick's memory at the start of a run (may be empty);
* ``tick(row, table, state, geometry, info, observation) -> (steering, saturated, status,
  h5_holds)``: a numba-jitable function. ``observation`` is the tuple
  :data:`OBSERVATION_FIELDS`; ``geometry`` is the path's
  :meth:`~hitchtrack.paths.Path.geometry` arrays as a tuple (``()`` for a controller that does
  not read the path); ``state`` and ``info`` (:attr:`ControllerKernel.info`, reported in
  ``Command.info``) are updated in place; ``status`` is a code of
  :data:`hitchtrack.types.COMMAND_STATUSES`.

:class:`ControllerKernel` bundles them; :mod:`hitchtrack.controllers.registry` registers it
under a name. The scalar engine and the tracker run it through :class:`KernelController`
(``step(Observation) -> Command``, the runtime contract), the batch engine calls the same
``tick`` inside its compiled loop (:mod:`hitchtrack.simulation.batch`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack._compiled import compiled, jitable
from hitchtrack.controllers.base import checked_params, matched_abscissa
from hitchtrack.laws import H5Error, implement_error
from hitchtrack.params import ALPO, ImplementPoint, VehicleParams
from hitchtrack.paths.projection import frenet_pose
from hitchtrack.types import COMMAND_STATUSES, Command, Observation

__all__ = [
    "NO_GEOMETRY",
    "OBSERVATION_FIELDS",
    "ControllerKernel",
    "KernelController",
    "Packed",
    "TickKernel",
    "default_pack",
    "observation_tuple",
    "observed_pose",
]

#: The observation a tick reads, in order: the Frenet errors and path of O (y [m], ψ̃ [rad],
#: c(s_R) [1/m], c(s_R + preview) [1/m]), speed [m/s], measured steering [rad], sideslip
#: estimates β_R, β_F [rad], yaw rate [rad/s] and 1.0 when it is measured (0.0 otherwise),
#: s_R [m] and the pose of O the observation was made from (x [m], y [m], heading [rad]; NaN
#: when unknown, :func:`observed_pose`).
OBSERVATION_FIELDS = ("lateral_error", "heading_error", "curvature", "curvature_ahead", "speed",
                      "steering", "sideslip_rear", "sideslip_front", "yaw_rate",
                      "has_yaw_rate", "arc_length", "x", "y", "heading")
(LATERAL_ERROR, HEADING_ERROR, CURVATURE, CURVATURE_AHEAD, SPEED, STEERING, SIDESLIP_REAR,
 SIDESLIP_FRONT, YAW_RATE, HAS_YAW_RATE, ARC_LENGTH, POSE_X, POSE_Y,
 POSE_HEADING) = range(len(OBSERVATION_FIELDS))

#: The observation a controller's tick is compiled with at construction (at rest on the path).
_WARM_UP = tuple(1.0 if name == "speed" else math.nan if name in ("x", "y", "heading") else 0.0
                 for name in OBSERVATION_FIELDS)
#: The pose an :class:`Observation` gives a tick: unknown (see :func:`observed_pose`).
_NO_POSE = (math.nan, math.nan, math.nan)
#: The geometry argument of a tick that does not read the path.
NO_GEOMETRY: tuple[()] = ()

#: The first entries of :func:`default_pack`'s row: I_s, I_y [m], wheelbase [m], max steering
#: [rad]; the parameters' fields follow in their order.
(IMPLEMENT_FORWARD, IMPLEMENT_LEFT, WHEELBASE, MAX_STEERING, FIRST_PARAM) = range(5)


@dataclass(frozen=True)
class Packed:
    """What :attr:`ControllerKernel.pack` gives a tick.

    Attributes
    ----------
    row : ndarray
        1-D float row of the tick's constants (its layout is the controller module's).
    table : ndarray
        2-D float table (a (1, 1) zero array when the controller has none).
    preview_distance : float
        Where ``curvature_ahead`` is read, ahead of s_R [m].
    extra : object
        Anything else the pack computed that the runtime class keeps (not given to the tick).
    """

    row: np.ndarray
    table: np.ndarray = field(default_factory=lambda: np.zeros((1, 1)))
    preview_distance: float = 0.0
    extra: Any = None


def default_pack(params: Any, implement: ImplementPoint, vehicle: VehicleParams,
                 path: Any = None) -> Packed:
    """Row (I_s, I_y, wheelbase, max steering, then every field of ``params`` as a float)."""
    values = [implement.forward, implement.left, vehicle.wheelbase, vehicle.max_steering]
    values += [float(getattr(params, item.name)) for item in dataclasses.fields(params)]
    return Packed(np.array(values, dtype=float))


def _no_state() -> np.ndarray:
    return np.zeros(0)


@dataclass(frozen=True)
class TickKernel:
    """A jitable tick and the parameters type it is packed from (what every kernel has).

    Attributes
    ----------
    params : type
        The parameters dataclass.
    tick : callable
        The jitable tick (registered with numba here).
    """

    params: type
    tick: Callable[..., Any]
    _compiled: list[Any] = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not dataclasses.is_dataclass(self.params):
            raise TypeError(f"params must be a dataclass type, got {self.params!r}")
        jitable(self.tick)

    @property
    def compiled_tick(self) -> Any:
        """The tick compiled on its own (what the runtime calls), built on first use."""
        if not self._compiled:
            self._compiled.append(compiled(self.tick))
        return self._compiled[0]


@dataclass(frozen=True)
class ControllerKernel(TickKernel):
    """A closed-form controller as the engines see it (see the module docstring).

    Attributes
    ----------
    params : type
        Its parameters dataclass (instances select this kernel on the batch engine).
    tick : callable
        The jitable tick (registered with numba here).
    pack : callable
        ``pack(params, implement, vehicle, path) -> Packed``; :func:`default_pack` by default.
    init_state : callable
        ``init_state() -> ndarray``, the tick's memory at the start of a run.
    info : tuple of str
        Names of the ``info`` entries the tick writes (reported in ``Command.info``).
    needs_path : bool
        Whether ``pack`` and the tick read the path (the tick then gets its geometry).
    """

    pack: Callable[..., Packed] = default_pack
    init_state: Callable[[], np.ndarray] = _no_state
    info: tuple[str, ...] = ()
    needs_path: bool = False


def observation_tuple(observation: Observation, pose: tuple[float, float, float]
                      ) -> tuple[float, ...]:
    """:data:`OBSERVATION_FIELDS` of an :class:`Observation` and the pose of O it came from."""
    yaw_rate = observation.yaw_rate
    ahead = observation.curvature_ahead
    arc_length = observation.arc_length
    return (float(observation.lateral_error), float(observation.heading_error),
            float(observation.curvature), math.nan if ahead is None else float(ahead),
            float(observation.speed), float(observation.steering),
            float(observation.sideslip_rear), float(observation.sideslip_front),
            0.0 if yaw_rate is None else float(yaw_rate), 0.0 if yaw_rate is None else 1.0,
            math.nan if arc_length is None else float(arc_length),
            float(pose[0]), float(pose[1]), float(pose[2]))


def observed_pose(geometry: Any, observation: Any) -> tuple[float, float, float]:
    """The pose of O (x [m], y [m], heading [rad]) in ``observation``, for a tick on the path.

    When the observation carries none (NaN: an :class:`Observation` from the runtime), it is
    rebuilt from the Frenet observation as :func:`hitchtrack.controllers.base.rear_axle_pose`
    does: O at ``position(s_R, y)``, heading ``heading_at(s_R) + ψ̃``.
    """
    if not math.isnan(observation[POSE_X]):
        return observation[POSE_X], observation[POSE_Y], observation[POSE_HEADING]
    pieces, poses, _, length, _, nodes, weights = geometry
    return frenet_pose(pieces, poses, length, nodes, weights, observation[ARC_LENGTH],
                       observation[LATERAL_ERROR], observation[HEADING_ERROR])


jitable(observed_pose)


class KernelController:
    """The runtime contract (``reset()``, ``step(Observation) -> Command``) around a kernel.

    Parameters
    ----------
    kernel : ControllerKernel
        The controller.
    params : dataclass
        Its parameters (an instance of ``kernel.params``).
    implement : ImplementPoint
        The controlled point.
    vehicle : VehicleParams
        The robot.
    path : Path, optional
        The reference path (required when ``kernel.needs_path``).
    """

    preview_distance: float = 0.0

    def __init__(self, kernel: ControllerKernel, params: Any, *, implement: ImplementPoint,
                 vehicle: VehicleParams = ALPO, path: Any = None) -> None:
        if not isinstance(implement, ImplementPoint):
            raise TypeError(f"implement must be an ImplementPoint, got {implement!r}")
        if not isinstance(vehicle, VehicleParams):
            raise TypeError(f"vehicle must be a VehicleParams, got {vehicle!r}")
        if kernel.needs_path and path is None:
            raise ValueError(f"{type(self).__name__} reads the path itself: pass path=...")
        self.kernel = kernel
        self.params: Any = checked_params(params, kernel.params)
        self.implement = implement
        self.vehicle = vehicle
        self.path = path
        packed = kernel.pack(self.params, implement, vehicle, path)
        self.preview_distance = float(packed.preview_distance)
        self._packed = packed
        self._geometry = tuple(path.geometry) if kernel.needs_path else NO_GEOMETRY
        self._state = kernel.init_state()
        self._given_pose: tuple[float, float, float] | None = None
        self._info = np.zeros(max(1, len(kernel.info)))
        self._tick = kernel.compiled_tick
        # Compile (or load) the tick now rather than on the first control period.
        self._tick(packed.row, packed.table, kernel.init_state(), self._geometry,
                   np.zeros_like(self._info), _WARM_UP)

    def reset(self) -> None:
        """Start afresh (the tick's memory back to ``init_state()``)."""
        self._state[:] = self.kernel.init_state()

    def _pose(self, observation: Observation) -> tuple[float, float, float]:
        """The pose of O :meth:`step_at` was given, else NaN (the tick rebuilds it)."""
        if self.kernel.needs_path:
            matched_abscissa(observation)  # path-aware ticks need s_R
        return self._given_pose if self._given_pose is not None else _NO_POSE

    def step(self, observation: Observation) -> Command:
        """Steering for one tick (raises ``ValueError`` on NaN input, H5Error outside H5)."""
        return self._run(observation)

    def step_at(self, observation: Observation, pose: tuple[float, float, float]) -> Command:
        """:meth:`step` for an observation made at the measured pose of O ``pose``.

        ``pose`` is (x [m], y [m], heading [rad]); the tick then reads it instead of rebuilding
        it from the Frenet observation, exactly as inside the batch engine's compiled loop (the
        simulator calls this).
        """
        self._given_pose = pose
        try:
            return self.step(observation)
        finally:
            self._given_pose = None

    def _run(self, observation: Observation, validated: bool = False) -> Command:
        """:meth:`step` (the subclasses check more of the observation first)."""
        if not validated:
            observation.validate()
        packed = self._packed
        steering, saturated, status, h5 = self._tick(
            packed.row, packed.table, self._state, self._geometry, self._info,
            observation_tuple(observation, self._pose(observation)))
        if not h5:
            # Raises H5Error with the measured numbers (the law is undefined there).
            implement_error(lateral_error=observation.lateral_error,
                            heading_error=observation.heading_error,
                            curvature=observation.curvature,
                            implement_forward=self.implement.forward,
                            implement_left=self.implement.left)
            raise H5Error("hypothesis H5 violated")  # pragma: no cover - raised just above
        info = dict(zip(self.kernel.info, self._info.tolist()))
        return Command(float(steering), bool(saturated), info, COMMAND_STATUSES[status])
