"""The default study: backstepping against the predictive law for the four mounts.

``compare()`` is what ``hitchtrack compare`` runs: on the embedded validation path
(:func:`hitchtrack.paths.validation_path`) at 1 m/s, on the paper's simulated wet soil, with the
paper's simulation parameters (:func:`hitchtrack.controllers.parameter_sets.paper_params`, or
another of :data:`~hitchtrack.controllers.parameter_sets.PARAMETER_SETS`) and no sideslip
estimate, each controller drives each mount FL, FR, RL, RR once.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from tqdm.auto import tqdm

from hitchtrack.controllers.parameter_sets import PARAMETER_SETS, parameter_set_params
from hitchtrack.controllers.registry import make_controller
from hitchtrack.controllers.side_shift import ShiftController, steered_implement
from hitchtrack.experiments.analyses.metrics import RunRecord, summarize
from hitchtrack.observers import NoSideslip, SideslipEstimator, make_sideslip
from hitchtrack.params import ImplementPoint, mount
from hitchtrack.paths import Path
from hitchtrack.paths.library import validation_path
from hitchtrack.simulation import Scenario, SimResult, simulate

__all__ = ["MOUNT_NAMES", "Comparison", "RunRecord", "compare", "run_case", "simulate_case"]

#: The paper's four mounts, in its order.
MOUNT_NAMES = ("FL", "FR", "RL", "RR")


@dataclass(frozen=True)
class Comparison:
    """The runs of a study, with their full traces for plotting.

    Attributes
    ----------
    path : Path
        The reference path all runs followed.
    records : tuple of RunRecord
        One per run, in run order.
    results : tuple of SimResult
        The traces, aligned with ``records``.
    """

    path: Path
    records: tuple[RunRecord, ...]
    results: tuple[SimResult, ...]

    def to_json(self) -> dict[str, Any]:
        """``{"runs": [row, ...]}`` as written by ``--json``."""
        return {"runs": [record.to_json_row() for record in self.records]}

    def record(self, controller: str, mount_name: str) -> RunRecord:
        """The record of ``controller`` on ``mount_name`` (``KeyError`` if absent)."""
        for record in self.records:
            if record.controller == controller and record.mount == mount_name:
                return record
        raise KeyError(f"no run of {controller!r} with mount {mount_name!r}")


def _mount_label(implement: ImplementPoint) -> str:
    return implement.name or f"({implement.forward:g},{implement.left:g})"


def run_case(
    path: Path,
    controller: str,
    implement: ImplementPoint,
    *,
    speed: float = 1.0,
    params: Any = None,
    sideslip: SideslipEstimator | str | None = None,
    scenario_options: dict[str, Any] | None = None,
    progress: bool = False,
    shift_controller: str | None = None,
) -> tuple[RunRecord, SimResult]:
    """Simulate one controller with one implement on ``path`` and summarise the run.

    Parameters
    ----------
    path : Path
        Reference path.
    controller : str
        Registry name of the controller.
    implement : ImplementPoint
        The controlled point.
    speed : float
        Forward speed [m/s].
    params : optional
        Controller parameters; when omitted, those ``hitchtrack simulate`` runs
        (:func:`~hitchtrack.experiments.analyses.horizon_fit.simulate_params`: the paper's
        simulation set, the predictive law with the fitted s_h*(v, I_s)).
    sideslip : SideslipEstimator or str, optional
        Sideslip source (none by default), or its name (built with the scenario's model, as
        :func:`simulate_case` does).
    scenario_options : dict, optional
        Extra :class:`~hitchtrack.simulation.Scenario` fields (``terrain``, ``dt``, …).
    progress : bool
        Show the run's progress bar (:func:`~hitchtrack.simulation.simulate`).
    shift_controller : str, optional
        The side-shift frame's controller (its defaults;
        :data:`~hitchtrack.controllers.side_shift.SHIFT_CONTROLLERS`); the frame is
        ``scenario_options["side_shift"]``.

    Returns
    -------
    tuple of (RunRecord, SimResult)
        The summary row and the full traces.
    """
    if params is None:
        from hitchtrack.experiments.analyses.horizon_fit import simulate_params

        params = simulate_params(controller, implement, speed)
    record, result, _ = simulate_case(path, controller, implement, speed=speed, params=params,
                                      sideslip=sideslip, scenario_options=scenario_options,
                                      progress=progress, shift_controller=shift_controller)
    return record, result


def simulate_case(
    path: Path,
    controller: str,
    implement: ImplementPoint,
    *,
    speed: float = 1.0,
    params: Any = None,
    sideslip: SideslipEstimator | str | None = None,
    scenario_options: dict[str, Any] | None = None,
    progress: bool = False,
    shift_controller: str | None = None,
) -> tuple[RunRecord, SimResult, Any]:
    """:func:`run_case`, also returning the controller after the run (for its diagnostics).

    ``sideslip`` may also be a name of :data:`~hitchtrack.observers.SIDESLIP_SOURCES`: the
    source is then built with the scenario's model (the observer takes its wheelbase).

    Returns
    -------
    tuple of (RunRecord, SimResult, Controller)
        The summary row, the traces and the controller that drove the run.
    """
    scenario = Scenario(path=path, implement=implement, speed=speed, **(scenario_options or {}))
    shift = None
    if shift_controller is not None:
        if scenario.side_shift is None:
            raise ValueError("a shift controller needs a side-shift frame (side_shift)")
        shift = ShiftController(shift_controller, implement=implement,
                                shift=scenario.side_shift, path=path,
                                vehicle=scenario.model_vehicle)
    built = make_controller(controller,
                            steered_implement(shift_controller, implement,
                                              shift.params if shift is not None else None),
                            vehicle=scenario.model_vehicle, params=params, path=path)
    if isinstance(sideslip, str):
        sideslip = make_sideslip(sideslip, vehicle=scenario.model_vehicle)
    result = simulate(scenario, built, sideslip=sideslip if sideslip is not None else NoSideslip(),
                      progress=progress, shift=shift)
    chosen = getattr(built, "params", None)
    record = RunRecord(
        controller=controller,
        mount=_mount_label(implement),
        implement_forward=implement.forward,
        implement_left=implement.left,
        speed=speed,
        summary=summarize(result, path),
        status=result.status,
        params=(dataclasses.asdict(chosen)
                if dataclasses.is_dataclass(chosen) and not isinstance(chosen, type) else {}),
    )
    return record, result, built


def compare(
    *,
    path: Path | None = None,
    mounts: Iterable[str | ImplementPoint] = MOUNT_NAMES,
    controllers: Sequence[str] = ("backstepping", "predictive"),
    speed: float = 1.0,
    parameter_set: str = "simulation",
    progress: bool = False,
    scenario_options: dict[str, Any] | None = None,
) -> Comparison:
    """Run every controller on every mount and collect the paper's statistics.

    Parameters
    ----------
    path : Path, optional
        Reference path; the embedded validation path by default.
    mounts : iterable of str or ImplementPoint
        Mount names (``"FL"`` …) or custom implement points.
    controllers : sequence of str
        Registry names.
    speed : float
        Forward speed [m/s].
    parameter_set : {"simulation", "field", "tuned"}
        Where every controller's parameters come from
        (:func:`~hitchtrack.controllers.parameter_sets.parameter_set_params`): the paper's
        simulation gains (default), its experimental Tables, or the shipped tuned presets
        (named mounts only).
    progress : bool
        Show a progress bar on stderr.
    scenario_options : dict, optional
        Extra scenario fields applied to every run (``terrain``, ``sensor``, ``seed``, …).

    Returns
    -------
    Comparison
        Records and traces, mount-major then controller order.

    Raises
    ------
    ValueError
        For an unknown parameter set, mount or controller, or a controller and mount without
        a tuned preset.
    """
    if parameter_set not in PARAMETER_SETS:
        raise ValueError(f"parameter_set must be one of {PARAMETER_SETS}, got {parameter_set!r}")
    reference = path if path is not None else validation_path()
    implements = [item if isinstance(item, ImplementPoint) else mount(item) for item in mounts]
    cases = [(implement, name) for implement in implements for name in controllers]
    # Look every parameter up before the first run, so that a missing preset fails at once.
    chosen = [parameter_set_params(name, implement, parameter_set) for implement, name in cases]
    records: list[RunRecord] = []
    results: list[SimResult] = []
    bar = tqdm(cases, desc="compare", unit="run", disable=not progress, leave=False)
    for (implement, name), params in zip(bar, chosen):
        bar.set_postfix_str(f"{name} {_mount_label(implement)}")
        record, result = run_case(reference, name, implement, speed=speed, params=params,
                                  scenario_options=scenario_options)
        records.append(record)
        results.append(result)
    return Comparison(path=reference, records=tuple(records), results=tuple(results))
