"""The named parameter sets of the controllers: ``"simulation"``, ``"field"`` and ``"tuned"``.

* ``"simulation"`` (:func:`paper_params`): the paper's simulation gains with the s_h found by
  grid search, the default of ``hitchtrack compare`` and ``hitchtrack simulate``;
* ``"field"`` (:func:`field_params`): the paper's experimental Tables, the default of the
  studies;
* ``"tuned"`` (:func:`tuned_params`): every method tuned by the same grid search on the
  training paths (:mod:`hitchtrack.experiments.studies.equal_tuning`), read from the presets
  document shipped as ``hitchtrack/data/tuned_presets.json`` or from a file written by
  ``hitchtrack tune``.

This module sits below the controller registry (:mod:`hitchtrack.controllers.registry`, which
builds controllers with :func:`paper_params` unless given parameters) and the tuning modules: it
imports only the controllers' parameter presets, so that nothing imports back into it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import types
import typing
from collections.abc import Callable, Mapping
from functools import lru_cache
from importlib import resources
from typing import Any

from hitchtrack._validation import from_mapping
from hitchtrack.controllers import (
    BACKSTEPPING_PRESETS,
    LATERAL_SERVOING_PRESETS,
    PREDICTIVE_PRESETS,
    PreviewParams,
    PurePursuitParams,
    StanleyParams,
)
from hitchtrack.params import ImplementPoint, SteeringActuatorParams, mount

__all__ = [
    "ADAPTIVE_PREVIEW",
    "DEAD_TIME_FIELD",
    "PARAMETERISED_CONTROLLERS",
    "PARAMETER_SETS",
    "PRESETS_RESOURCE",
    "field_params",
    "load_tuned_presets",
    "paper_params",
    "parameter_set_params",
    "params_from_json",
    "params_to_json",
    "tuned_params",
    "with_model_lag",
]

#: The parameter field through which a controller models the steering lag τ [s] (the preview
#: law and the MPC); :func:`with_model_lag` sets it from the model robot.
LAG_FIELD = "actuator_time_constant"

#: The parameter field through which the preview law models the steering dead time T_d [s].
DEAD_TIME_FIELD = "actuator_dead_time"

#: The adapting preview controller ("preview-adaptive"): the steering lag, dead time and dead
#: zone estimated online (the dead zone compensated), the sideslip scale fitted only once the
#: predicted sideslip has varied by more than ≈ 3 mrad and the biases grown from 0 over
#: 10 s of samples (a noisy pose on the first straight moves neither), a stiffer feedback
#: (ω = 0.85 1/m) and a longer sideslip memory (60 s) than the defaults (``docs/preview.md``).
ADAPTIVE_PREVIEW = PreviewParams(bandwidth=0.85, sideslip_memory=60.0, adaptation=True,
                                 sideslip_scale_prior=1e-5, sideslip_bias_prior=10.0,
                                 compensate_deadband=True)

#: The named parameter sets, in the order the CLI lists them.
PARAMETER_SETS = ("simulation", "field", "tuned")

#: The shipped tuned presets, inside the package.
PRESETS_RESOURCE = "data/tuned_presets.json"


def _mpc_preset(implement: ImplementPoint) -> Any:
    # Imported on use, as the registry imports controller classes: the other controllers'
    # parameters do not load the MPC module.
    from hitchtrack.controllers.mpc import MPC_PRESETS

    return MPC_PRESETS["expe3"]


def _predictive_field(implement: ImplementPoint) -> Any:
    return PREDICTIVE_PRESETS["expe2-front" if implement.is_front else "expe2-rear"]


def _backstepping_field(implement: ImplementPoint) -> Any:
    # Front: Table "parameters_expe3". Rear: the agricultural scenario uses "the same
    # parameters as listed in Table parameters_expe2 for the Rear-Right case" (k = λ = 0.2,
    # k_θ = 0.8).
    if implement.is_front:
        return BACKSTEPPING_PRESETS["expe3"]
    return BACKSTEPPING_PRESETS["expe2-rear"]


#: Controller name → ``implement -> params`` of the paper's simulations.
_SIMULATION: dict[str, Callable[[ImplementPoint], Any]] = {
    "lateral-servoing": lambda implement: LATERAL_SERVOING_PRESETS["expe3"],
    "backstepping": lambda implement: BACKSTEPPING_PRESETS["expe3"],
    "mpc": _mpc_preset,
    "predictive": lambda implement: PREDICTIVE_PRESETS["simulation"],
    "pure-pursuit": lambda implement: PurePursuitParams(),
    "stanley": lambda implement: StanleyParams(),
    "preview": lambda implement: PreviewParams(),
    "preview-adaptive": lambda implement: ADAPTIVE_PREVIEW,
}

#: Controller name → ``implement -> params`` of the paper's experiments.
_FIELD: dict[str, Callable[[ImplementPoint], Any]] = {
    "lateral-servoing": lambda implement: LATERAL_SERVOING_PRESETS["expe3"],
    "backstepping": _backstepping_field,
    "mpc": _mpc_preset,
    "predictive": _predictive_field,
    "pure-pursuit": lambda implement: PurePursuitParams(),
    "stanley": lambda implement: StanleyParams(),
    # The field scenario's tools push the implement sideways with the soil: a stiffer
    # feedback and a longer sideslip memory (docs/choices.md).
    "preview": lambda implement: PreviewParams(bandwidth=1.0, sideslip_memory=60.0),
    "preview-adaptive": lambda implement: dataclasses.replace(ADAPTIVE_PREVIEW, bandwidth=1.0),
}

#: The controllers that have parameter sets (the registry's names, checked by the tests).
PARAMETERISED_CONTROLLERS = tuple(_SIMULATION)


def _check_name(name: str) -> None:
    if name not in _SIMULATION:
        raise ValueError(
            f"unknown controller {name!r}; choose one of {sorted(PARAMETERISED_CONTROLLERS)}")


def paper_params(name: str, implement: ImplementPoint) -> Any:
    """Parameters of controller ``name`` for ``implement`` in the paper's simulator.

    * ``"predictive"``: the SIMULATIONS section's gains λ = 0.15, k_ψ = 0.6 with the horizon
      s_h = 3.0 m found by grid search on the training paths for every mount at 1 m/s
      (``PREDICTIVE_PRESETS["simulation"]``, ``docs/choices.md``).
    * ``"backstepping"``: Table "parameters_expe3", k_y = 0.15, k_θ = 0.6 — the same gains, so
      the two controllers differ only by the prediction.
    * the baselines: their paper presets (lateral servoing k_d = 0.7, k_p = 0.13; MPC
      Q = [1, 5, 1], R = [0.15, 1], h = 1 s) or hitchtrack's defaults (pure pursuit, Stanley).

    Parameters
    ----------
    name : str
        Registry name of the controller.
    implement : ImplementPoint
        The controlled point (I_s, I_y [m]).

    Returns
    -------
    Any
        The controller's parameter dataclass.

    Raises
    ------
    ValueError
        For an unknown controller name.

    Examples
    --------
    >>> from hitchtrack.params import mount
    >>> paper_params("predictive", mount("RR")).horizon_length
    3.0
    """
    _check_name(name)
    return _SIMULATION[name](implement)


def field_params(name: str, implement: ImplementPoint) -> Any:
    """The paper's experimental parameters of controller ``name`` for ``implement``.

    Predictive: Table "parameters_expe2" (front λ = 0.15, k_θ = 0.4, s_h = 0.5 m; rear
    λ = 0.2, k_θ = 0.8, s_h = 2.0 m). Backstepping: Table "parameters_expe3" in front, the
    Rear-Right gains of Table "parameters_expe2" at the rear (as the agricultural scenario
    says). Lateral servoing and MPC: Table "parameters_expe3".

    Raises
    ------
    ValueError
        For an unknown controller name.

    Examples
    --------
    >>> from hitchtrack.params import mount
    >>> field_params("predictive", mount("FL")).horizon_length
    0.5
    """
    _check_name(name)
    return _FIELD[name](implement)


def parameter_set_params(name: str, implement: ImplementPoint, parameter_set: str) -> Any:
    """Parameters of controller ``name`` for ``implement`` from one of :data:`PARAMETER_SETS`.

    ``"simulation"``: :func:`paper_params`; ``"field"``: :func:`field_params`; ``"tuned"``:
    :func:`tuned_params` (named mounts only). The preview controller is not tuned: its
    ``"tuned"`` parameters are its defaults.

    Raises
    ------
    ValueError
        For an unknown name or parameter set, or a controller and mount without a tuned preset.
    """
    if parameter_set == "simulation":
        return paper_params(name, implement)
    if parameter_set == "field":
        return field_params(name, implement)
    if parameter_set == "tuned":
        _check_name(name)
        if name == "preview":
            return PreviewParams()
        if name == "preview-adaptive":
            return ADAPTIVE_PREVIEW
        return tuned_params(name, implement)
    raise ValueError(f"parameter_set must be one of {PARAMETER_SETS}, got {parameter_set!r}")


def params_to_json(params: Any) -> dict[str, Any]:
    """A parameter dataclass as a JSON-ready dict (tuples become lists).

    Examples
    --------
    >>> from hitchtrack.controllers import StanleyParams
    >>> params_to_json(StanleyParams(gain=2.0))["gain"]
    2.0
    """
    return {key: list(value) if isinstance(value, tuple) else value
            for key, value in dataclasses.asdict(params).items()}


def _is_tuple_type(annotation: Any) -> bool:
    origins = {typing.get_origin(annotation)}
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        origins = {typing.get_origin(member) for member in typing.get_args(annotation)}
    return tuple in origins or annotation is tuple


def params_from_json(controller: str, data: Mapping[str, Any]) -> Any:
    """Rebuild the parameter dataclass of ``controller`` from :func:`params_to_json` output.

    Raises
    ------
    ValueError
        For an unknown controller or unknown keys (``from_mapping``), or values out of range.
    """
    _check_name(controller)
    cls = type(paper_params(controller, mount("FL")))
    hints = typing.get_type_hints(cls)
    values = {key: tuple(value) if isinstance(value, list) and _is_tuple_type(hints.get(key))
              else value for key, value in data.items()}
    return from_mapping(cls, values)


@lru_cache(maxsize=8)
def _read_presets(file: str | None) -> dict[str, Any]:
    if file is None:
        text = resources.files("hitchtrack").joinpath(PRESETS_RESOURCE).read_text("utf-8")
    else:
        with open(file, encoding="utf-8") as stream:
            text = stream.read()
    document = json.loads(text)
    if not isinstance(document, dict) or not isinstance(document.get("presets"), dict):
        raise ValueError(f"{file or PRESETS_RESOURCE}: not a hitchtrack tuned-presets file")
    return document


def load_tuned_presets(file: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """The presets document written by ``hitchtrack tune`` (the shipped one by default).

    Raises
    ------
    ValueError
        When the file is not a presets document.
    OSError
        When it cannot be read.
    """
    return _read_presets(None if file is None else os.fspath(file))


def tuned_params(name: str, implement: ImplementPoint,
                 file: str | os.PathLike[str] | None = None) -> Any:
    """The tuned parameters of controller ``name`` for the mount ``implement``.

    Parameters
    ----------
    name : str
        Registry name.
    implement : ImplementPoint
        A named mount (``FL``, ``FR``, ``RL``, ``RR``): presets are per mount.
    file : path-like, optional
        A presets file from ``hitchtrack tune --write-presets``; the shipped one by default.

    Returns
    -------
    Any
        The controller's parameter dataclass.

    Raises
    ------
    ValueError
        When there is no tuned preset for this controller and mount.
    """
    document = load_tuned_presets(file)
    presets = document["presets"]
    label = implement.label()
    entry = presets.get(label, {}).get(name)
    if entry is None:
        why = document.get("skipped", {}).get(f"{label}/{name}")
        reason = f" ({why})" if why else ""
        raise ValueError(f"no tuned parameters for controller {name!r} with mount {label}"
                         f"{reason}; tuned mounts: {sorted(presets)}")
    params = params_from_json(name, entry["params"])
    if not math.isfinite(float(entry.get("rmse", math.nan))):
        raise ValueError(f"the tuned preset of {name!r} for {label} has no finite score")
    return params


def with_model_lag(params: Any, actuator: SteeringActuatorParams) -> Any:
    """``params`` with the model's steering lag τ where the controller models it.

    Parameters
    ----------
    params : dataclass
        A controller's parameters.
    actuator : SteeringActuatorParams
        The model's actuator (what the controller believes).

    Returns
    -------
    dataclass
        ``params`` with :data:`LAG_FIELD` set to ``actuator.time_constant`` [s] when it has
        that field (preview, MPC), and for the preview law :data:`DEAD_TIME_FIELD` to
        ``actuator.dead_time`` [s] and ``steering_max_rate`` to the rate limit [rad/s] (0
        when none); ``params`` itself otherwise (the other laws ignore the lag).
    """
    if not dataclasses.is_dataclass(params) or isinstance(params, type):
        return params
    names = {item.name for item in dataclasses.fields(params)}
    if LAG_FIELD not in names:
        return params
    changes: dict[str, float] = {LAG_FIELD: actuator.time_constant}
    if DEAD_TIME_FIELD in names:
        changes[DEAD_TIME_FIELD] = actuator.dead_time
        rate = actuator.rate_limit
        changes["steering_max_rate"] = rate if math.isfinite(rate) else 0.0
    return dataclasses.replace(params, **changes)
