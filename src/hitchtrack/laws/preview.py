"""The preview law: track the compensated robot reference, feedback on the implement's true error.

Not in the paper (``docs/preview.md`` derives it). The path is known ahead, so the robot
heading that keeps the implement exactly on it, ε_ref(σ) = θ − φ, and the robot curvature
κ_O(σ) that goes with it are integrated offline
(:func:`hitchtrack.paths.compensated.robot_reference`).
At each tick, with σ the implement's matched abscissa, e its true signed distance to the path
and ε = θ − φ(σ):

* feed-forward: the wheel angle δ_r that turns the robot at κ_O under the sideslip it has
  (:func:`steering_of_curvature`), passed through the exact inverse of the steering lag
  (first-order, time constant τ) over one control period T of zero-order hold:
  δ_ff = (δ_r⁺ − a δ_r) / (1 − a), a = e^(−T/τ), δ_r⁺ being the reference steering where the
  robot will be one period later. Held for T, it brings a lag that starts on δ_r exactly onto
  δ_r⁺; for T → 0 it is δ_r + τ dδ_r/dt;
* feedback, from the linearised error dynamics in distance (e' = z + D ρ̃, z' = ρ̃,
  ρ̃' = (ρ̃_c − ρ̃)/ℓ, z the course error ε + β_R − (ε_ref + β_R,ref) against the reference
  course (the reference is integrated with the sideslip it predicts), ρ̃ the curvature error, D the
  implement's lever I_s cos ε_ref − I_y sin ε_ref): ρ̃_c = −k1 e − k2 z − k3 ρ̃, with
  k1 = ω², k2 = 2ζω + ℓω² − D ω², k3 = 2ζωℓ, which places the closed-loop poles (in 1/m)
  at −1/ℓ (the actuator's own) and on s² + 2ζωs + ω² for every mount, front or rear;
* the commanded curvature is turned into a steering angle with the sideslip model of the
  paper (θ̇ = v cos β_R (tan(δ + β_F) − tan β_R) / L), so that the sideslip is compensated,
  and clipped to the steering range. Which sideslip (the observer's, or the prediction fitted
  to it) is the caller's choice: :func:`hitchtrack.controllers.preview.preview_tick`.
"""

from __future__ import annotations

import math

from hitchtrack._angles import wrap_angle
from hitchtrack.laws._numeric import kernel
from hitchtrack.laws.commands import SINGULARITY_MARGIN, finish_command

__all__ = ["MAX_APPROACH_ANGLE", "curvature_of_steering", "preview_command", "preview_gains",
           "steering_of_curvature"]

#: Largest course error the position feedback alone may ask for [rad]: far from the path the
#: robot approaches it at this angle instead of turning across it.
MAX_APPROACH_ANGLE = 0.7


@kernel
def preview_gains(speed: float, time_constant: float, bandwidth: float, damping: float,
                  lever: float) -> tuple[float, float, float]:
    """(k1 [1/m²], k2 [1/m], k3 [−]) of the preview law's feedback (module docstring).

    Parameters are v [m/s], τ [s], ω [1/m], ζ [−] and the lever D [m].
    """
    lag = math.fabs(speed) * time_constant
    square = bandwidth * bandwidth
    return square, 2.0 * damping * bandwidth + lag * square - lever * square, \
        2.0 * damping * bandwidth * lag


@kernel
def curvature_of_steering(steering: float, sideslip_rear: float, sideslip_front: float,
                          wheelbase: float) -> float:
    """Robot curvature θ̇/v [1/m] of wheel angle δ [rad] under sideslip β_R, β_F [rad].

    The paper's kinematic model with sideslip, θ̇ = v cos β_R (tan(δ + β_F) − tan β_R) / L,
    per metre travelled; L is the wheelbase [m].
    """
    return (math.cos(sideslip_rear) * (math.tan(steering + sideslip_front)
                                       - math.tan(sideslip_rear)) / wheelbase)


@kernel
def steering_of_curvature(curvature: float, sideslip_rear: float, sideslip_front: float,
                          wheelbase: float) -> float:
    """Wheel angle δ [rad] that turns the robot at ``curvature`` [1/m] under sideslip.

    The inverse of :func:`curvature_of_steering`:
    δ = arctan(L κ / cos β_R + tan β_R) − β_F.
    """
    return (math.atan(wheelbase * curvature / math.cos(sideslip_rear)
                      + math.tan(sideslip_rear)) - sideslip_front)


@kernel
def preview_command(implement_error: float, heading_offset: float, speed: float,
                    steering: float, sideslip_rear: float, sideslip_front: float,
                    reference_offset: float, reference_sideslip_rear: float,
                    robot_curvature: float, reference_steering: float, next_steering: float,
                    implement_forward: float, implement_left: float, wheelbase: float,
                    max_steering: float, time_constant: float, control_period: float,
                    bandwidth: float, damping: float) -> tuple[float, bool, int, float, float]:
    """One tick of the preview law (module docstring).

    Parameters
    ----------
    implement_error : float
        e, signed distance of the implement to the path [m], + left.
    heading_offset : float
        ε = θ − φ(σ), robot heading minus the path tangent at the implement's match [rad].
    speed : float
        v [m/s].
    steering : float
        Measured δ [rad].
    sideslip_rear, sideslip_front : float
        β_R, β_F the robot has now [rad] (the observer's, or the reference's prediction plus
        the observed bias).
    reference_offset, reference_sideslip_rear : float
        ε_ref and the β_R the reference was integrated with at σ [rad]: the reference course
        is ε_ref + β_R,ref.
    robot_curvature : float
        κ_O [1/m] of the robot reference at σ.
    reference_steering, next_steering : float
        δ_r, the wheel angle that turns the robot at κ_O under the sideslip at σ, and δ_r⁺, the
        one where the robot will be one control period later [rad]
        (:func:`steering_of_curvature`).
    implement_forward, implement_left : float
        I_s, I_y [m].
    wheelbase : float
        L [m].
    max_steering : float
        Steering range [rad].
    time_constant : float
        τ, the steering actuator's time constant [s] (0: no lag to invert).
    control_period : float
        T, how long the command is held [s], > 0.
    bandwidth, damping : float
        ω [1/m] and ζ of the feedback.

    Returns
    -------
    tuple
        ``(steering [rad], saturated, status code, commanded robot curvature [1/m], course
        error z [rad])``; the status is singular when the robot points more than
        arccos(0.1) away from the reference course.
    """
    lever = (implement_forward * math.cos(reference_offset)
             - implement_left * math.sin(reference_offset))
    k1, k2, k3 = preview_gains(speed, time_constant, bandwidth, damping, lever)
    course_error = wrap_angle(heading_offset + sideslip_rear - reference_offset
                              - reference_sideslip_rear)
    measured_curvature = curvature_of_steering(steering, sideslip_rear, sideslip_front,
                                               wheelbase)
    position_term = k1 * implement_error
    bound = math.fabs(k2) * MAX_APPROACH_ANGLE
    if position_term > bound:
        position_term = bound
    elif position_term < -bound:
        position_term = -bound
    if time_constant > 0.0:
        decay = math.exp(-control_period / time_constant)
        feedforward = (next_steering - decay * reference_steering) / (1.0 - decay)
    else:
        feedforward = next_steering
    # Beyond the steering range the lag cannot be inverted (and tan would fold over).
    if feedforward > max_steering:
        feedforward = max_steering
    elif feedforward < -max_steering:
        feedforward = -max_steering
    curvature = (curvature_of_steering(feedforward, sideslip_rear, sideslip_front, wheelbase)
                 - position_term - k2 * course_error
                 - k3 * (measured_curvature - robot_curvature))
    command = steering_of_curvature(curvature, sideslip_rear, sideslip_front, wheelbase)
    clipped, saturated, status = finish_command(
        command, max_steering, math.fabs(math.cos(course_error)) < SINGULARITY_MARGIN)
    return clipped, saturated, status, curvature, course_error
