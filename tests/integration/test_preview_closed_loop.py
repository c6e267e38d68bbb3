"""The preview controller in closed loop on the dynamic plant: what the sideslip model buys."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hitchtrack.controllers import Preview, PreviewParams
from hitchtrack.experiments.analyses.metrics import transition_maxima
from hitchtrack.observers import make_sideslip
from hitchtrack.params import MOUNTS, terrain
from hitchtrack.paths import validation_path
from hitchtrack.simulation import Scenario, simulate

#: Worst transition peak with the true sideslip angles and the plant's own stiffness [m]: the
#: reference and the lag are exact, what is left is the quasi-steady model's neglect of β̇
#: (measured ≤ 1.1 mm on the four mounts).
ORACLE_PEAK = 0.002
#: Worst transition peak with the observer, wet soil (the paper's conditions) [m] (measured
#: 4–11 mm; issue #8's target is 0.02 m).
OBSERVER_PEAK = 0.02


def _worst_peak(result, path) -> float:
    trace = result.trace
    inside = (trace.implement_s >= 0.0) & (trace.implement_s <= path.length)
    return max(transition_maxima(trace.implement_s[inside], trace.implement_error[inside],
                                 path.transitions))


@pytest.mark.slow
@pytest.mark.parametrize("mount", list(MOUNTS), ids=str)
def test_with_the_true_sideslip_the_implement_stays_within_two_millimetres(mount):
    path = validation_path()
    scenario = Scenario(path=path, implement=MOUNTS[mount], terrain=terrain("wet-soil"))
    controller = Preview(implement=MOUNTS[mount], path=path)
    result = simulate(scenario, controller, sideslip=make_sideslip("oracle"))
    assert result.completed
    assert _worst_peak(result, path) <= ORACLE_PEAK


@pytest.mark.slow
def test_the_sideslip_model_is_what_holds_a_rear_implement():
    """Same run without the prediction: the rear implement leaves the path by centimetres."""
    path = validation_path()
    scenario = Scenario(path=path, implement=MOUNTS["RR"], terrain=terrain("wet-soil"))
    peaks = {}
    for predict in (True, False):
        params = dataclasses.replace(PreviewParams(), predict_sideslip=predict)
        controller = Preview(params, implement=MOUNTS["RR"], path=path)
        result = simulate(scenario, controller, sideslip=make_sideslip("observer"))
        peaks[predict] = _worst_peak(result, path)
    assert peaks[True] <= OBSERVER_PEAK
    assert peaks[False] > 2.0 * peaks[True]


@pytest.mark.slow
def test_the_fitted_scale_finds_a_softer_ground():
    """On damp grass (3000 N/rad against the nominal 7500) the scale converges near 2.5."""
    path = validation_path()
    scenario = Scenario(path=path, implement=MOUNTS["FL"], terrain=terrain("damp-grass"))
    controller = Preview(implement=MOUNTS["FL"], path=path)
    result = simulate(scenario, controller, sideslip=make_sideslip("observer"))
    assert result.completed
    assert controller.sideslip_scale == pytest.approx(7500.0 / 3000.0, rel=0.15)
    assert np.isfinite(result.control.steering_command).all()
