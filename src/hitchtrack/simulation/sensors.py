"""Measurement models of the pose of O and the steering angle: perfect, or Gaussian noise."""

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
    steering_noise : float
        Standard deviation of the wheel-angle sensor's reading [rad], ≥ 0 (added to the
        wheel angle and the actuator's sensor offset; a potentiometer: ≈ 0.001–0.003 rad).

    Notes
    -----
    With the pose noises 0 (the default) the pose is exact and no random numbers are drawn for
    it; the steering sensor's noise comes from its own stream (seed, 2), so adding it leaves
    the pose draws as they were.
    """

    position_noise: float = 0.0
    heading_noise: float = 0.0
    steering_noise: float = 0.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_range(owner, "position_noise", self.position_noise, low=0.0, high=10.0, unit="m")
        require_range(owner, "heading_noise", self.heading_noise, low=0.0, high=1.0, unit="rad")
        require_range(owner, "steering_noise", self.steering_noise, low=0.0, high=0.1,
                      unit="rad")

    @property
    def is_perfect(self) -> bool:
        """Whether the sensor adds no noise (to the pose or the steering angle)."""
        return (self.position_noise == 0.0 and self.heading_noise == 0.0
                and self.steering_noise == 0.0)

    def measure(
        self, pose: tuple[float, float, float], rng: np.random.Generator
    ) -> tuple[float, float, float]:
        """Return a noisy copy of ``pose`` = (x [m], y [m], heading [rad])."""
        if self.position_noise == 0.0 and self.heading_noise == 0.0:
            return pose
        noise = rng.standard_normal(3)
        return (
            pose[0] + self.position_noise * float(noise[0]),
            pose[1] + self.position_noise * float(noise[1]),
            pose[2] + self.heading_noise * float(noise[2]),
        )
