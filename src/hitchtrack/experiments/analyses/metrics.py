"""Error statistics of a run, as the paper reports them (Tables "quantitative_comparison_*").

All statistics are of the absolute true implement error |e| over the samples whose implement
abscissa lies on the path (0 ≤ s ≤ length). The plant trace is uniform in time, hence in
distance at the constant speed of every study.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hitchtrack.paths import Path, transition_labels
from hitchtrack.simulation import SimResult

__all__ = [
    "TRANSITION_WINDOW",
    "ErrorSummary",
    "RunRecord",
    "error_statistics",
    "ordinal",
    "segment_medians",
    "summarize",
    "summarize_errors",
    "transition_labels",
    "transition_maxima",
]

#: Half-width of the window around a curvature transition in which its peak error is taken
#: (the paper's "t.p. max": "within a window of 10 m before and after each transition") [m].
TRANSITION_WINDOW = 10.0


@dataclass(frozen=True)
class ErrorSummary:
    """Statistics of |implement error| over one run [m].

    Attributes
    ----------
    median, iqr, rmse, max : float
        Median, inter-quartile range (75th − 25th percentile), root mean square and maximum of
        |e| [m].
    transition_max : tuple of float
        For each curvature transition of the path, in order, the max of |e| within
        ±``TRANSITION_WINDOW`` of it [m] (NaN if the run never got there).
    segment_median : dict of str to float
        Median of |e| over each named segment of the path [m] (NaN if never reached).
    segment_max : dict of str to float
        Max of |e| over each named segment [m].
    samples : int
        Number of samples used.
    """

    median: float
    iqr: float
    rmse: float
    max: float
    transition_max: tuple[float, ...]
    segment_median: dict[str, float] = field(default_factory=dict)
    segment_max: dict[str, float] = field(default_factory=dict)
    samples: int = 0


def error_statistics(errors: np.ndarray) -> tuple[float, float, float, float]:
    """Median, IQR, RMSE and max of ``|errors|`` [m]; all NaN for an empty array.

    Parameters
    ----------
    errors : ndarray
        Signed errors [m].

    Returns
    -------
    tuple of float
        (median, iqr, rmse, max) of the absolute errors.
    """
    magnitude = np.abs(np.asarray(errors, dtype=float))
    if magnitude.size == 0:
        return (float("nan"),) * 4
    q25, q50, q75 = np.percentile(magnitude, [25.0, 50.0, 75.0])
    return (
        float(q50),
        float(q75 - q25),
        float(np.sqrt(np.mean(magnitude**2))),
        float(np.max(magnitude)),
    )


def transition_maxima(
    abscissa: np.ndarray,
    errors: np.ndarray,
    transitions: Sequence[float],
    window: float = TRANSITION_WINDOW,
) -> tuple[float, ...]:
    """Max |error| within ±``window`` [m] of each transition abscissa [m] (NaN when no sample)."""
    s = np.asarray(abscissa, dtype=float)
    magnitude = np.abs(np.asarray(errors, dtype=float))
    maxima = []
    for where in transitions:
        inside = np.abs(s - where) <= window
        maxima.append(float(np.max(magnitude[inside])) if np.any(inside) else float("nan"))
    return tuple(maxima)


def segment_medians(
    abscissa: np.ndarray, errors: np.ndarray, path: Path
) -> tuple[dict[str, float], dict[str, float]]:
    """Median and max of |error| [m] over each named segment of ``path``.

    Returns
    -------
    tuple of dict
        ``(medians, maxima)`` keyed by segment name; NaN for a segment without samples.
    """
    s = np.asarray(abscissa, dtype=float)
    magnitude = np.abs(np.asarray(errors, dtype=float))
    medians: dict[str, float] = {}
    maxima: dict[str, float] = {}
    for span in path.segments:
        inside = (s >= span.start) & (s <= span.end)
        if np.any(inside):
            medians[span.name] = float(np.median(magnitude[inside]))
            maxima[span.name] = float(np.max(magnitude[inside]))
        else:
            medians[span.name] = float("nan")
            maxima[span.name] = float("nan")
    return medians, maxima


def summarize(result: SimResult, path: Path, *, window: float = TRANSITION_WINDOW) -> ErrorSummary:
    """Summarise the true implement error of ``result`` on ``path``.

    Parameters
    ----------
    result : SimResult
        A closed-loop run on ``path``.
    path : Path
        The reference path of the run (its transitions and segments define the windows).
    window : float
        Half-width of the transition windows [m].

    Returns
    -------
    ErrorSummary
        The paper's statistics plus RMSE and per-segment medians
        (:func:`summarize_errors` of the run's implement trace).
    """
    return summarize_errors(result.trace.implement_s, result.trace.implement_error, path,
                            window=window)


def summarize_errors(
    abscissa: np.ndarray, errors: np.ndarray, path: Path, *, window: float = TRANSITION_WINDOW
) -> ErrorSummary:
    """Summarise implement errors given as arrays (a simulated run's trace or a recorded log).

    Parameters
    ----------
    abscissa : ndarray
        Abscissa of the implement's closest path point at each sample [m].
    errors : ndarray
        Signed implement error at each sample [m], + left.
    path : Path
        The reference path (its transitions and segments define the windows).
    window : float
        Half-width of the transition windows [m].

    Returns
    -------
    ErrorSummary
        Statistics over the samples whose abscissa lies on the path (0 ≤ s ≤ length).
    """
    s = np.asarray(abscissa, dtype=float)
    errors = np.asarray(errors, dtype=float)
    on_path = (s >= 0.0) & (s <= path.length)
    s = s[on_path]
    errors = errors[on_path]
    median, iqr, rmse, peak = error_statistics(errors)
    medians, maxima = segment_medians(s, errors, path)
    return ErrorSummary(
        median=median,
        iqr=iqr,
        rmse=rmse,
        max=peak,
        transition_max=transition_maxima(s, errors, path.transitions, window),
        segment_median=medians,
        segment_max=maxima,
        samples=int(errors.size),
    )


def ordinal(number: int) -> str:
    """Return the English ordinal of ``number``: 1st, 2nd, 3rd, 4th, …, 11th, 21st."""
    if 10 <= number % 100 <= 20:
        suffix = "th"
    else:
        suffix = {1: "st", 2: "nd", 3: "rd"}.get(number % 10, "th")
    return f"{number}{suffix}"


@dataclass(frozen=True)
class RunRecord:
    """One run of one controller with one implement: its settings and error statistics.

    Attributes
    ----------
    controller : str
        Registry name (``"backstepping"``, ``"predictive"``, …).
    mount : str
        ``"FL"``, ``"FR"``, ``"RL"``, ``"RR"`` or a custom label.
    implement_forward, implement_left : float
        I_s, I_y [m].
    speed : float
        [m/s].
    summary : ErrorSummary
        Statistics of |true implement error| [m].
    status : str
        How the run ended (``"completed"``, ``"diverged"``, ``"timeout"``).
    params : dict
        The controller's parameters, for the record.
    extra : dict
        Study-specific fields added to the JSON row.
    """

    controller: str
    mount: str
    implement_forward: float
    implement_left: float
    speed: float
    summary: ErrorSummary
    status: str
    params: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json_row(self) -> dict[str, Any]:
        """The row of the ``--json`` schema (metres, m/s)."""
        summary = self.summary
        row: dict[str, Any] = {
            "controller": self.controller,
            "mount": self.mount,
            "implement_forward": self.implement_forward,
            "implement_left": self.implement_left,
            "speed": self.speed,
            "median": summary.median,
            "iqr": summary.iqr,
            "rmse": summary.rmse,
            "max": summary.max,
            "transition_max": list(summary.transition_max),
            "status": self.status,
            "params": self.params,
        }
        row.update(self.extra)
        return row
