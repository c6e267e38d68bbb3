"""The fitted horizon s_h*(v, I_s) against the horizon study's optima."""

from __future__ import annotations

import numpy as np
import pytest

from hitchtrack.controllers.parameter_sets import parameter_set_params
from hitchtrack.experiments.analyses.horizon_fit import (
    HORIZON_OPTIMA,
    fit_horizon,
    fitted_horizon,
    simulate_params,
    with_fitted_horizon,
)
from hitchtrack.params import mount

#: Largest error of the fit against a grid optimum [m] (docs/choices.md reports it).
FIT_TOLERANCE = 0.25


def test_the_fit_stays_close_to_every_grid_optimum():
    fit = fit_horizon()
    errors = [abs(fit(speed, forward) - optimum) for forward, speed, optimum in HORIZON_OPTIMA]
    assert max(errors) <= FIT_TOLERANCE
    assert fit.max_error == pytest.approx(max(errors))
    assert fit.rms_error == pytest.approx(float(np.sqrt(np.mean(np.square(errors)))))


def test_the_horizon_grows_with_speed_for_every_mount():
    for forward in (-2.0, 0.0, 2.0):
        values = [fitted_horizon(speed, forward) for speed in np.linspace(0.25, 2.0, 8)]
        assert np.all(np.diff(values) > 0.0)


def test_a_fit_recovers_an_exact_model():
    truth = [(forward, speed, 1.0 + 0.5 * speed + 0.1 * speed**2 - 0.2 * forward)
             for forward in (-2.0, 0.0, 2.0) for speed in (0.5, 1.0, 1.5, 2.0)]
    fit = fit_horizon(truth)
    assert fit.max_error < 1e-12
    assert fit(1.2, 1.0) == pytest.approx(1.0 + 0.6 + 0.144 - 0.2)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="at least 5"):
        fit_horizon([(0.0, 1.0, 2.0)])
    with pytest.raises(ValueError, match="finite"):
        fitted_horizon(float("nan"), 2.0)


def test_the_simulation_set_takes_the_fitted_horizon_when_the_speed_is_known():
    plain = parameter_set_params("predictive", mount("RR"), "simulation")
    fitted = with_fitted_horizon(plain, 2.0, -2.0)
    assert plain.horizon_length == 3.0
    assert fitted.horizon_length == round(fitted_horizon(2.0, -2.0), 2)
    assert fitted.convergence_rate == plain.convergence_rate
    backstepping = parameter_set_params("backstepping", mount("RR"), "simulation")
    assert with_fitted_horizon(backstepping, 2.0, -2.0) == backstepping


def test_one_run_s_default_parameters_are_simulate_s():
    """simulate_params: the fitted s_h with the simulation set only; --horizon wins."""
    from hitchtrack.experiments.running.runs import RunSpec
    from hitchtrack.paths import validation_path

    rr = mount("RR")
    assert simulate_params("predictive", rr, 2.0).horizon_length == round(
        fitted_horizon(2.0, -2.0), 2)
    assert simulate_params("predictive", rr, 2.0, horizon=1.5).horizon_length == 1.5
    field = parameter_set_params("predictive", rr, "field")
    assert simulate_params("predictive", rr, 2.0, parameter_set="field") == field
    assert simulate_params("backstepping", rr, 2.0) == parameter_set_params(
        "backstepping", rr, "simulation")
    with pytest.raises(ValueError, match="applies to the predictive law, not backstepping"):
        simulate_params("backstepping", rr, 2.0, horizon=1.5)
    spec = RunSpec(validation_path(), "validation", "predictive", rr, speed=2.0)
    assert spec.params == simulate_params("predictive", rr, 2.0)
