"""The paper's laws against hand-derived values, geometry and identities."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

from conftest import EXACT
from hitchtrack.laws import (
    DENOMINATOR_FLOOR,
    H5Error,
    backstepping_heading,
    heading_rate_ratio,
    horizon_sums,
    implement_error,
    implement_error_rate,
    implement_error_second_derivative,
    predictive_heading,
    steering_for_heading,
)

WHEELBASE = 2.0
#: Agreement of two optimisers of the same smooth 1-D cost [rad].
OPTIMISER = 1e-7

finite_angle = st.floats(-1.2, 1.2)
small_angle = st.floats(-0.3, 0.3)


def test_implement_error_on_a_straight_line_is_plain_geometry():
    # c = 0: e_I = y + I_s sin ψ̃ + I_y cos ψ̃, the lateral coordinate of I.
    value = implement_error(lateral_error=0.3, heading_error=0.2, curvature=0.0,
                            implement_forward=2.0, implement_left=-0.5)
    assert value == pytest.approx(0.3 + 2.0 * math.sin(0.2) - 0.5 * math.cos(0.2), abs=EXACT)


def test_implement_error_matches_the_theory_notes_example():
    # theory.md §1a: (y, ψ̃, I_s, I_y, c) = (0.3, 0.1, 2, 0.5, 0.1) gives 0.787 m.
    value = implement_error(lateral_error=0.3, heading_error=0.1, curvature=0.1,
                            implement_forward=2.0, implement_left=0.5)
    assert value == pytest.approx(0.787, abs=5e-4)


def _distance_along_normal_to_circle(y: float, i_s: float, i_y: float, c: float) -> float:
    """Signed offset of I from the circle, measured along the normal at O's matched point.

    Local frame: the matched point at the origin, tangent along x, normal along y (left). The
    path is the circle of curvature c through the origin. With ψ̃ = 0, I = (I_s, y + I_y); the
    circle point with the same x is found by root finding on its angle.
    """
    radius = 1.0 / c

    def x_on_circle(angle: float) -> float:
        return radius * math.sin(angle) - i_s

    # The circle point reached after travelling along the path by ~I_s (same branch as O).
    angle = brentq(x_on_circle, -math.pi / 2 * 0.999, math.pi / 2 * 0.999) if c > 0 else \
        brentq(lambda a: -radius * math.sin(a) - i_s, -math.pi / 2 * 0.999, math.pi / 2 * 0.999)
    circle_y = radius * (1.0 - math.cos(angle))
    return (y + i_y) - circle_y


@settings(max_examples=200, deadline=None)
@given(
    y=st.floats(-1.0, 1.0),
    i_s=st.floats(-3.0, 3.0),
    i_y=st.floats(-1.0, 1.0),
    radius=st.floats(5.0, 200.0),
    left=st.booleans(),
)
def test_implement_error_is_exact_against_geometry_without_heading_error(y, i_s, i_y, radius,
                                                                          left):
    c = 1.0 / radius if left else -1.0 / radius
    value = implement_error(lateral_error=y, heading_error=0.0, curvature=c,
                            implement_forward=i_s, implement_left=i_y)
    assert value == pytest.approx(_distance_along_normal_to_circle(y, i_s, i_y, c), abs=EXACT)


def test_implement_error_is_continuous_at_zero_curvature():
    kwargs = dict(lateral_error=0.2, heading_error=0.05, implement_forward=-2.0,
                  implement_left=0.5)
    at_zero = implement_error(curvature=0.0, **kwargs)
    for c in (1e-12, -1e-12, 1e-10, 1e-8):
        assert implement_error(curvature=c, **kwargs) == pytest.approx(at_zero, abs=1e-7)


def test_h5_violation_is_an_error():
    with pytest.raises(H5Error, match="H5"):
        implement_error(lateral_error=0.0, heading_error=0.0, curvature=0.5,
                        implement_forward=2.0, implement_left=0.5)
    with pytest.raises(ValueError):  # H5Error is a ValueError
        implement_error(lateral_error=np.zeros(3), heading_error=0.0,
                        curvature=np.array([0.0, 0.1, -0.6]), implement_forward=-2.0,
                        implement_left=0.0)


def test_gamma_vanishes_on_a_steady_circle_without_slip():
    c = 0.1
    gamma = heading_rate_ratio(steering=math.atan(WHEELBASE * c), sideslip_rear=0.0,
                               sideslip_front=0.0, wheelbase=WHEELBASE, curvature=c,
                               heading_error=0.0, lateral_error=0.0)
    assert gamma == pytest.approx(0.0, abs=EXACT)


def test_gamma_with_slip_matches_the_extended_kinematic_model():
    # ψ̃̇ / v from the exact model of theory.md §0 with v·cos β_R... the seed's form: the yaw rate
    # per metre minus c cos ψ̃ / α.
    delta, beta_r, beta_f, c, psi, y = 0.2, 0.03, -0.02, 0.05, 0.1, 0.4
    yaw_per_metre = (math.tan(delta + beta_f) - math.tan(beta_r)) * math.cos(beta_r) / WHEELBASE
    expected = yaw_per_metre - c * math.cos(psi) / (1.0 - c * y)
    gamma = heading_rate_ratio(steering=delta, sideslip_rear=beta_r, sideslip_front=beta_f,
                               wheelbase=WHEELBASE, curvature=c, heading_error=psi,
                               lateral_error=y)
    assert gamma == pytest.approx(expected, abs=EXACT)


def test_zero_errors_on_a_straight_line_give_zero_steering():
    desired = backstepping_heading(implement_error=0.0, lateral_error=0.0, curvature=0.0,
                                   gamma=0.0, sideslip_rear=0.0, implement_left=0.5, gain=0.15)
    steering = steering_for_heading(heading_error=0.0, desired_heading_error=desired,
                                    lateral_error=0.0, curvature=0.0, sideslip_rear=0.0,
                                    sideslip_front=0.0, wheelbase=WHEELBASE, gain=0.6)
    assert desired == 0.0
    assert steering == 0.0


@pytest.mark.parametrize("c", [0.2, 0.1, -0.05, -0.125])
def test_steady_circle_gives_ackermann_steering(c):
    steering = steering_for_heading(heading_error=0.0, desired_heading_error=0.0,
                                    lateral_error=0.0, curvature=c, sideslip_rear=0.0,
                                    sideslip_front=0.0, wheelbase=WHEELBASE, gain=0.6)
    assert steering == pytest.approx(math.atan(WHEELBASE * c), abs=EXACT)


def test_steering_compensates_constant_sideslip_on_a_straight_line():
    # With ψ̃ = ψ̃_d the law asks for a yaw rate of zero: tan(δ + β_F) = tan β_R.
    beta_r, beta_f = 0.04, -0.03
    steering = steering_for_heading(heading_error=0.1, desired_heading_error=0.1,
                                    lateral_error=0.0, curvature=0.0, sideslip_rear=beta_r,
                                    sideslip_front=beta_f, wheelbase=WHEELBASE, gain=0.6)
    assert math.tan(steering + beta_f) == pytest.approx(math.tan(beta_r), abs=EXACT)


def test_stage_two_makes_heading_error_decay_at_the_gain_rate():
    # eq. derivEtheta: dψ̃/ds = α (tan(δ+β_F) − tan β_R) cos β_R / (L cos ψ̃) − c; ControlLawB
    # must make it equal −k_ψ (ψ̃ − ψ̃_d) (eq. Cond02).
    psi, psi_d, y, c, beta_r, beta_f, gain = 0.15, -0.05, 0.3, 0.08, 0.02, -0.01, 0.6
    delta = steering_for_heading(heading_error=psi, desired_heading_error=psi_d,
                                 lateral_error=y, curvature=c, sideslip_rear=beta_r,
                                 sideslip_front=beta_f, wheelbase=WHEELBASE, gain=gain)
    alpha = 1.0 - c * y
    rate = alpha * (math.tan(delta + beta_f) - math.tan(beta_r)) * math.cos(beta_r) / (
        WHEELBASE * math.cos(psi)) - c
    assert rate == pytest.approx(-gain * (psi - psi_d), abs=EXACT)


def test_stage_one_imposes_the_convergence_of_eq_cond01():
    # e'_I(ψ̃_d) = −k_y e_I + α γ I_s (eq. Cond01), with e'_I from eq. DerivYT.
    e_i, y, c, gamma, beta_r, i_s, i_y, k_y = 0.4, 0.2, 0.05, 0.02, 0.03, -2.0, 0.5, 0.15
    desired = backstepping_heading(implement_error=e_i, lateral_error=y, curvature=c,
                                   gamma=gamma, sideslip_rear=beta_r, implement_left=i_y,
                                   gain=k_y)
    rate = implement_error_rate(lateral_error=y, heading_error=desired, curvature=c,
                                gamma=gamma, sideslip_rear=beta_r, implement_forward=i_s,
                                implement_left=i_y)
    alpha = 1.0 - c * y
    assert rate == pytest.approx(-k_y * e_i + alpha * gamma * i_s, abs=EXACT)


def test_backstepping_turns_towards_the_path():
    # Implement left of the path (e_I > 0): head right (ψ̃_d < 0), and vice versa.
    common = dict(lateral_error=0.0, curvature=0.0, gamma=0.0, sideslip_rear=0.0,
                  implement_left=0.5, gain=0.15)
    assert backstepping_heading(implement_error=0.3, **common) < 0.0
    assert backstepping_heading(implement_error=-0.3, **common) > 0.0


@pytest.mark.parametrize("n_h", [1, 2, 5, 10, 37])
def test_horizon_sums_have_their_closed_forms(n_h):
    s_h, lam = 2.5, 0.2
    sums = horizon_sums(horizon_length=s_h, horizon_points=n_h, convergence_rate=lam)
    step = s_h / n_h
    assert sums.sigma1 == pytest.approx(step * n_h * (n_h + 1) / 2, rel=1e-12)
    assert sums.sigma2 == pytest.approx(step**2 * n_h * (n_h + 1) * (2 * n_h + 1) / 6, rel=1e-12)
    assert sums.sigma3 == pytest.approx(0.5 * step**3 * (n_h * (n_h + 1) / 2) ** 2, rel=1e-12)
    direct = sum(k * step * math.exp(-lam * k * step) for k in range(1, n_h + 1))
    assert sums.sigma_e == pytest.approx(direct, rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(horizon_length=0.0, horizon_points=10, convergence_rate=0.1), "horizon_length"),
        (dict(horizon_length=1.0, horizon_points=0, convergence_rate=0.1), "horizon_points"),
        (dict(horizon_length=1.0, horizon_points=2.5, convergence_rate=0.1), "horizon_points"),
        (dict(horizon_length=1.0, horizon_points=10, convergence_rate=-0.1), "convergence_rate"),
        (dict(horizon_length=math.nan, horizon_points=10, convergence_rate=0.1), "horizon_length"),
    ],
)
def test_horizon_sums_reject_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        horizon_sums(**kwargs)


def _predictive_case(**overrides):
    case = dict(implement_error=0.35, lateral_error=0.25, heading_error=0.08, curvature=0.1,
                curvature_ahead=-0.08, steering=0.15, sideslip_rear=0.03, sideslip_front=-0.02,
                implement_forward=-2.0, implement_left=0.5, horizon_length=2.0,
                horizon_points=10, convergence_rate=0.2)
    case.update(overrides)
    gamma = heading_rate_ratio(steering=case["steering"], sideslip_rear=case["sideslip_rear"],
                               sideslip_front=case["sideslip_front"], wheelbase=WHEELBASE,
                               curvature=case["curvature"], heading_error=case["heading_error"],
                               lateral_error=case["lateral_error"])
    gamma_ahead = heading_rate_ratio(steering=case["steering"],
                                     sideslip_rear=case["sideslip_rear"],
                                     sideslip_front=case["sideslip_front"], wheelbase=WHEELBASE,
                                     curvature=case["curvature_ahead"],
                                     heading_error=case["heading_error"],
                                     lateral_error=case["lateral_error"])
    return case, gamma, gamma_ahead


def _law(case, gamma, gamma_ahead):
    return predictive_heading(
        implement_error=case["implement_error"], lateral_error=case["lateral_error"],
        heading_error=case["heading_error"], curvature=case["curvature"],
        curvature_ahead=case["curvature_ahead"], gamma=gamma, gamma_ahead=gamma_ahead,
        sideslip_rear=case["sideslip_rear"], implement_left=case["implement_left"],
        horizon_length=case["horizon_length"], horizon_points=case["horizon_points"],
        convergence_rate=case["convergence_rate"])


def _cost(candidate_heading, case, gamma, second):
    """J of eq. optimisatiocriterion, written from eqs. eIfutur, DerivYT and h, term by term."""
    c, y = case["curvature"], case["lateral_error"]
    alpha = 1.0 - c * y
    i_s, i_y = case["implement_forward"], case["implement_left"]
    tan_psi = math.tan(candidate_heading)
    slope = alpha * (tan_psi + math.tan(case["sideslip_rear"]) + gamma * (i_s - i_y * tan_psi))
    step = case["horizon_length"] / case["horizon_points"]
    e0, lam = case["implement_error"], case["convergence_rate"]
    total = 0.0
    for k in range(1, case["horizon_points"] + 1):
        distance = k * step
        predicted = e0 + slope * distance + 0.5 * second * distance**2
        profile = e0 * math.exp(-lam * distance) + alpha * gamma * i_s * distance
        total += (predicted - profile) ** 2
    return total


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        dict(implement_forward=2.0, implement_left=-0.5, horizon_length=0.5),
        dict(horizon_points=1, horizon_length=0.3),
        dict(curvature=0.0, curvature_ahead=0.0, sideslip_rear=0.0, sideslip_front=0.0),
        dict(implement_error=-0.6, heading_error=-0.2, horizon_points=25, horizon_length=3.0),
    ],
)
def test_closed_form_equals_numerical_minimiser_of_the_cost(overrides):
    case, gamma, gamma_ahead = _predictive_case(**overrides)
    # e''_I is frozen at its horizon-end value while ψ̃ varies (it is "assumed constant").
    second = implement_error_second_derivative(
        lateral_error=case["lateral_error"], heading_error=case["heading_error"],
        curvature=case["curvature_ahead"], gamma=gamma_ahead, sideslip_rear=case["sideslip_rear"])
    found = minimize_scalar(_cost, bounds=(-1.4, 1.4), method="bounded",
                            args=(case, gamma, second), options={"xatol": 1e-12})
    assert _law(case, gamma, gamma_ahead) == pytest.approx(found.x, abs=OPTIMISER)


@pytest.mark.parametrize("lam", [0.1, 0.15, 0.3])
def test_single_point_small_horizon_is_backstepping_with_ky_equal_lambda(lam):
    case, gamma, gamma_ahead = _predictive_case(horizon_points=1, horizon_length=1e-5,
                                                convergence_rate=lam,
                                                curvature_ahead=0.1)
    reference = backstepping_heading(
        implement_error=case["implement_error"], lateral_error=case["lateral_error"],
        curvature=case["curvature"], gamma=gamma, sideslip_rear=case["sideslip_rear"],
        implement_left=case["implement_left"], gain=lam)
    # The difference is O(Δs): λ² e_I Δs / 2 and e''_I Δs / 2.
    assert _law(case, gamma, gamma_ahead) == pytest.approx(reference, abs=1e-5)


def test_predictive_law_anticipates_a_left_turn_ahead():
    # On a straight line with zero error, a left turn ahead (c_h > 0, so γ_h < 0 with straight
    # wheels) makes e''_I < 0: the law heads left (ψ̃_d > 0) before the turn.
    common = dict(implement_error=0.0, lateral_error=0.0, heading_error=0.0, curvature=0.0,
                  gamma=0.0, sideslip_rear=0.0, implement_left=0.5, horizon_length=2.0,
                  horizon_points=10, convergence_rate=0.15)
    gamma_ahead = heading_rate_ratio(steering=0.0, sideslip_rear=0.0, sideslip_front=0.0,
                                     wheelbase=WHEELBASE, curvature=0.1, heading_error=0.0,
                                     lateral_error=0.0)
    assert predictive_heading(curvature_ahead=0.1, gamma_ahead=gamma_ahead, **common) > 0.0
    assert predictive_heading(curvature_ahead=0.0, gamma_ahead=0.0, **common) == 0.0


def test_laws_broadcast_over_arrays_like_their_scalar_calls(rng):
    n = 50
    y = rng.uniform(-1, 1, n)
    psi = rng.uniform(-0.4, 0.4, n)
    c = rng.uniform(-0.2, 0.2, n)
    delta = rng.uniform(-0.5, 0.5, n)
    vector = heading_rate_ratio(steering=delta, sideslip_rear=0.01, sideslip_front=0.0,
                                wheelbase=WHEELBASE, curvature=c, heading_error=psi,
                                lateral_error=y)
    errors = implement_error(lateral_error=y, heading_error=psi, curvature=c,
                             implement_forward=-2.0, implement_left=0.5)
    desired = predictive_heading(implement_error=errors, lateral_error=y, heading_error=psi,
                                 curvature=c, curvature_ahead=c[::-1], gamma=vector,
                                 gamma_ahead=vector[::-1], sideslip_rear=0.01,
                                 implement_left=0.5, horizon_length=2.0, horizon_points=10,
                                 convergence_rate=0.2)
    assert isinstance(desired, np.ndarray) and desired.shape == (n,)
    for i in range(n):
        assert isinstance(errors[i], float)
        scalar = predictive_heading(implement_error=float(errors[i]), lateral_error=float(y[i]),
                                    heading_error=float(psi[i]), curvature=float(c[i]),
                                    curvature_ahead=float(c[::-1][i]), gamma=float(vector[i]),
                                    gamma_ahead=float(vector[::-1][i]), sideslip_rear=0.01,
                                    implement_left=0.5, horizon_length=2.0, horizon_points=10,
                                    convergence_rate=0.2)
        assert isinstance(scalar, float)
        assert scalar == pytest.approx(desired[i], abs=EXACT)


@settings(max_examples=300, deadline=None)
@given(
    y=st.floats(-20.0, 20.0),
    psi=finite_angle,
    c=st.floats(-0.4, 0.4),
    c_ahead=st.floats(-0.4, 0.4),
    delta=st.floats(-0.73, 0.73),
    beta_r=small_angle,
    beta_f=small_angle,
    i_y=st.floats(-3.0, 3.0),
    e_i=st.floats(-5.0, 5.0),
)
def test_laws_stay_finite_near_their_singularities(y, psi, c, c_ahead, delta, beta_r, beta_f,
                                                   i_y, e_i):
    gamma = heading_rate_ratio(steering=delta, sideslip_rear=beta_r, sideslip_front=beta_f,
                               wheelbase=WHEELBASE, curvature=c, heading_error=psi,
                               lateral_error=y)
    gamma_ahead = heading_rate_ratio(steering=delta, sideslip_rear=beta_r,
                                     sideslip_front=beta_f, wheelbase=WHEELBASE,
                                     curvature=c_ahead, heading_error=psi, lateral_error=y)
    values = [
        gamma,
        gamma_ahead,
        backstepping_heading(implement_error=e_i, lateral_error=y, curvature=c, gamma=gamma,
                             sideslip_rear=beta_r, implement_left=i_y, gain=0.15),
        predictive_heading(implement_error=e_i, lateral_error=y, heading_error=psi,
                           curvature=c, curvature_ahead=c_ahead, gamma=gamma,
                           gamma_ahead=gamma_ahead, sideslip_rear=beta_r, implement_left=i_y,
                           horizon_length=2.0, horizon_points=10, convergence_rate=0.2),
    ]
    values.append(steering_for_heading(heading_error=psi, desired_heading_error=values[-1],
                                       lateral_error=y, curvature=c, sideslip_rear=beta_r,
                                       sideslip_front=beta_f, wheelbase=WHEELBASE, gain=0.6))
    assert all(math.isfinite(value) for value in values)


@pytest.mark.parametrize("c", [0.1, -0.1, 0.25])
def test_laws_are_finite_exactly_at_the_singular_points(c):
    # α = 0 (O on the centre of curvature) and 1 − γ I_y = 0 (v/ψ̃̇ = −I_y).
    y_singular = 1.0 / c
    i_y = 0.5
    gamma_singular = 1.0 / i_y
    for y, gamma in ((y_singular, 0.1), (0.0, gamma_singular), (y_singular, gamma_singular)):
        bs = backstepping_heading(implement_error=0.2, lateral_error=y, curvature=c, gamma=gamma,
                                  sideslip_rear=0.01, implement_left=i_y, gain=0.15)
        pr = predictive_heading(implement_error=0.2, lateral_error=y, heading_error=0.1,
                                curvature=c, curvature_ahead=c, gamma=gamma, gamma_ahead=gamma,
                                sideslip_rear=0.01, implement_left=i_y, horizon_length=1.0,
                                horizon_points=10, convergence_rate=0.15)
        st_ = steering_for_heading(heading_error=0.1, desired_heading_error=pr, lateral_error=y,
                                   curvature=c, sideslip_rear=0.01, sideslip_front=0.0,
                                   wheelbase=WHEELBASE, gain=0.6)
        assert all(math.isfinite(v) for v in (bs, pr, st_))
        assert abs(bs) < math.pi / 2 and abs(pr) < math.pi / 2
    assert DENOMINATOR_FLOOR > 0
