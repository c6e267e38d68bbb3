"""The paper's equations as pure functions (SI units, angles in rad, keyword-only arguments).

Each function names the paper equation it implements. They accept floats or numpy arrays
(broadcast together) and return a float for float input, so the same code serves the runtime
controllers, the scalar simulator and batch studies. None of them returns NaN for finite input:
singular denominators are kept away from zero (:data:`DENOMINATOR_FLOOR`), and
:func:`implement_error` raises :class:`H5Error` when hypothesis H5 does not hold.
"""

from hitchtrack.laws._numeric import DENOMINATOR_FLOOR
from hitchtrack.laws.backstepping import backstepping_heading, steering_for_heading
from hitchtrack.laws.geometric import pure_pursuit_steering, stanley_steering
from hitchtrack.laws.lateral_servo import desired_lateral_offset, lenain_steering
from hitchtrack.laws.offset import (
    H5Error,
    gyro_heading_rate_ratio,
    h5_holds,
    heading_rate_ratio,
    implement_error,
    implement_error_rate,
    implement_error_second_derivative,
)
from hitchtrack.laws.predictive import (
    HorizonSums,
    horizon_sums,
    predictive_heading,
    predictive_heading_from_sums,
)

__all__ = [
    "DENOMINATOR_FLOOR",
    "H5Error",
    "HorizonSums",
    "backstepping_heading",
    "desired_lateral_offset",
    "gyro_heading_rate_ratio",
    "h5_holds",
    "heading_rate_ratio",
    "horizon_sums",
    "implement_error",
    "implement_error_rate",
    "implement_error_second_derivative",
    "lenain_steering",
    "predictive_heading",
    "predictive_heading_from_sums",
    "pure_pursuit_steering",
    "stanley_steering",
    "steering_for_heading",
]
