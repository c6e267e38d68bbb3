"""Where the controllers' sideslip angles come from: the estimator contract and trivial sources."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from hitchtrack.types import Observation

__all__ = ["NoSideslip", "OracleSideslip", "SideslipEstimator"]


@runtime_checkable
class SideslipEstimator(Protocol):
    """A source of sideslip estimates (β_R, β_F) for the controllers.

    ``update`` is called once per controller tick, before the controller, with the measured
    Frenet observation (its sideslip fields are 0) and the tick period ``dt`` [s]. Simulations
    also pass the plant's true sideslip angles; only :class:`OracleSideslip` may use them.
    """

    #: Short label for tables: ``"none"``, ``"oracle"``, ``"observer"``, …
    name: str

    def reset(self) -> None:
        """Forget all internal state."""
        ...

    def update(
        self, observation: Observation, dt: float, true_sideslip: tuple[float, float]
    ) -> tuple[float, float]:
        """Return the estimates (β_R, β_F) [rad] for this tick."""
        ...


class NoSideslip:
    """β_R = β_F = 0 always: the paper's "without sliding observer" ablation."""

    name = "none"

    def reset(self) -> None:
        """Nothing to forget."""

    def update(
        self, observation: Observation, dt: float, true_sideslip: tuple[float, float]
    ) -> tuple[float, float]:
        """Return (0, 0)."""
        return 0.0, 0.0


class OracleSideslip:
    """The plant's true sideslip angles, for analysis only (no robot can measure them)."""

    name = "oracle"

    def reset(self) -> None:
        """Nothing to forget."""

    def update(
        self, observation: Observation, dt: float, true_sideslip: tuple[float, float]
    ) -> tuple[float, float]:
        """Return ``true_sideslip`` unchanged."""
        return true_sideslip
