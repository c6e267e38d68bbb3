"""Measurement models for the rear-axle pose: perfect, or GNSS-like Gaussian noise."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hitchtrack._validation import require_range

__all__ = ["PoseSensor"]


@dataclass(frozen=True)
class PoseSensor:
    """GNSS-RTK + heading measurement of the rear-axle centre O, with white Gaussian noise.

    Parameters
    ----------
    position_noise : float
        Standard deviation of each horizontal coordinate [m], ≥ 0 (RTK: ≈ 0.01–0.02 m).
    heading_noise : float
        Standard deviation of the heading [rad], ≥ 0 (dual antenna: ≈ 0.0035 rad = 0.2°).

    Notes
    -----
    With both noises 0 (the default) the sensor is perfect and draws no random numbers.
    """

    position_noise: float = 0.0
    heading_noise: float = 0.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "position_noise", self.position_noise, low=0.0, high=10.0, unit="m")
        require_range(owner, "heading_noise", self.heading_noise, low=0.0, high=1.0, unit="rad")

    @property
    def is_perfect(self) -> bool:
        """Whether the sensor adds no noise."""
        return self.position_noise == 0.0 and self.heading_noise == 0.0

    def measure(
        self, pose: tuple[float, float, float], rng: np.random.Generator
    ) -> tuple[float, float, float]:
        """Return a noisy copy of ``pose`` = (x [m], y [m], heading [rad])."""
        if self.is_perfect:
            return pose
        noise = rng.standard_normal(3)
        return (
            pose[0] + self.position_noise * float(noise[0]),
            pose[1] + self.position_noise * float(noise[1]),
            pose[2] + self.heading_noise * float(noise[2]),
        )
