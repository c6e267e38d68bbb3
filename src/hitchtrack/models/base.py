"""The plant contract shared by every vehicle model the simulator can integrate."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["Plant"]


@runtime_checkable
class Plant(Protocol):
    """A vehicle model: a pure derivative plus the maps from its state to what sensors see.

    ``derivative(t, x, u)`` follows python-control's argument order (time [s], state, input);
    the parameters are the model object's own frozen fields. The input ``u`` is the commanded
    steering angle [rad]. Integration lives in :mod:`hitchtrack.simulation`.
    """

    # Read-only members, so that the frozen dataclass models satisfy the protocol.
    @property
    def speed(self) -> float:
        """Constant forward speed [m/s]."""
        ...

    @property
    def state_labels(self) -> tuple[str, ...]:
        """Names of the state entries, in order."""
        ...

    def derivative(self, t: float, x: list[float], u: float) -> list[float]:
        """Return dx/dt."""
        ...

    def initial_state(self, rear_axle_x: float, rear_axle_y: float, heading: float,
                      steering: float = 0.0) -> list[float]:
        """Return a state with the rear-axle centre at the given pose."""
        ...

    def rear_axle_pose(self, x: list[float]) -> tuple[float, float, float]:
        """Return the world pose (x, y, heading) of the rear-axle centre O."""
        ...

    def sideslip(self, x: list[float]) -> tuple[float, float]:
        """Return the true sideslip angles (β_R, β_F) [rad]."""
        ...

    def steering(self, x: list[float]) -> float:
        """Return the actual steering angle [rad]."""
        ...

    def yaw_rate(self, x: list[float]) -> float:
        """Return the yaw rate [rad/s]."""
        ...

    def stable_step(self) -> float:
        """Return the largest integration step [s] the simulator may take."""
        ...
