"""The paper's numbers and claims, as data, and the checks of the claims on hitchtrack's results.

Every number here is transcribed by hand from the LaTeX source of "A Predictive Control
Strategy to Offset-Point Tracking for Agricultural Mobile Robots"; the comment next to each
names the table (by its LaTeX label) or the sentence it comes from. ``hitchtrack reproduce``
(:mod:`hitchtrack.reports.reproduce`) puts hitchtrack's number next to each
:class:`PaperNumber` and runs each :class:`Claim` on the measured results.

A claim's check reads the study's JSON (what ``hitchtrack reproduce`` writes as ``NAME.json``,
the ``to_json()`` of the study result), so it works the same on fresh and on resumed results,
and on hand-made dicts in the tests. It returns a :class:`ClaimCheck`: ``holds`` is ``True``,
``False``, or ``None`` when the results cannot decide (e.g. the MPC was skipped, or the grid
lacks the speeds the claim is about); ``measured`` gives the numbers behind the verdict.

Where the paper says "about", the tolerance used is a named constant below, so a reader can
see how strict each check is.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

__all__ = [
    "ABSOLUTE_TOLERANCE",
    "CLAIMS",
    "NEAR_OPTIMAL_MIN_WIDTH",
    "ORIGIN_MEDIAN",
    "ORIGIN_MEDIAN_TOLERANCE",
    "PAPER_NUMBERS",
    "RELATIVE_TOLERANCE",
    "SPEED_MEDIAN_LIMIT",
    "SYMMETRY_ABSOLUTE",
    "SYMMETRY_RELATIVE",
    "Claim",
    "ClaimCheck",
    "PaperNumber",
    "agrees",
    "check_claims",
    "find_row",
    "metric_value",
]

#: A hitchtrack number "agrees" with the paper's when within this many metres of it …
ABSOLUTE_TOLERANCE = 0.02
#: … or within this fraction of the paper's value, whichever is larger.
RELATIVE_TOLERANCE = 0.25
#: "all median values remaining below 15 cm" (SIMULATIONS, Influence of the velocity) [m].
SPEED_MEDIAN_LIMIT = 0.15
#: "close to optimal at 5 % over an interval of 0.5 m": the narrowest width accepted [m].
NEAR_OPTIMAL_MIN_WIDTH = 0.4
#: "a median value of approximately 2 cm" at the origin (Influence of the offset point) [m] …
ORIGIN_MEDIAN = 0.02
#: … within this many metres.
ORIGIN_MEDIAN_TOLERANCE = 0.01
#: Symmetry in I_y: |median(I_s, y) − median(I_s, −y)| at most this many metres …
SYMMETRY_ABSOLUTE = 0.005
#: … or this fraction of the larger of the two, whichever is larger.
SYMMETRY_RELATIVE = 0.25


@dataclass(frozen=True)
class PaperNumber:
    """One number of the paper that hitchtrack's results are compared with.

    Attributes
    ----------
    study : str
        The ``hitchtrack reproduce`` study it belongs to.
    case : str
        Label of the case (a column of the paper's table).
    select : tuple of (str, object)
        Field values that pick hitchtrack's run in the study's ``runs`` (e.g.
        ``(("controller", "mpc"),)``).
    metric : str
        Where the number is in a run row: ``"median"``, ``"iqr"``, ``"transition_max.3"``
        (the 4th transition), ``"segment_median.C1"``, ``"section_max.D1"``.
    label : str
        Row label in the report.
    value : float
        The paper's value [m].
    source : str
        The table's LaTeX label (and row) or sentence it is transcribed from.
    """

    study: str
    case: str
    select: tuple[tuple[str, Any], ...]
    metric: str
    label: str
    value: float
    source: str


def _table(study: str, source: str, columns: Sequence[tuple[str, tuple[tuple[str, Any], ...]]],
           rows: Sequence[tuple[str, str, Sequence[float]]]) -> list[PaperNumber]:
    return [PaperNumber(study, case, select, metric, label, value, f"{source}, row {label}")
            for label, metric, values in rows
            for (case, select), value in zip(columns, values, strict=True)]


_METHOD_COLUMNS = (("Lateral servoing", (("controller", "lateral-servoing"),)),
                   ("Backstepping", (("controller", "backstepping"),)),
                   ("MPC", (("controller", "mpc"),)),
                   ("Predictive", (("controller", "predictive"),)))
_MOUNT_COLUMNS = tuple((name, (("mount", name),)) for name in ("FL", "FR", "RL", "RR"))
_FIELD_COLUMNS = (("Lateral servoing", (("controller", "lateral-servoing"),)),
                  ("Backstepping", (("controller", "backstepping"),)),
                  ("Predictive", (("controller", "predictive"),)))


def _field(tool: str, rows: Sequence[tuple[str, str, Sequence[float]]]) -> list[PaperNumber]:
    columns = [(f"{tool} {case}", (*select, ("tool", tool))) for case, select in _FIELD_COLUMNS]
    return _table("field", f"Table quantitative_comparison_agri_scenario ({tool})", columns, rows)


#: Every number of the paper the report compares, in the report's order.
PAPER_NUMBERS: tuple[PaperNumber, ...] = (
    # Table "quantitative_comparison_expe3" (EXPERIMENTS, Approaches Comparison), FL mount,
    # columns Lateral Servoing, Back stepping, MPC, Predictive (Ours), unit metres.
    *_table("methods", "Table quantitative_comparison_expe3", _METHOD_COLUMNS, (
        ("Median", "median", (0.06, 0.06, 0.09, 0.04)),
        ("IQR", "iqr", (0.18, 0.11, 0.11, 0.06)),
        ("1st t.p. max", "transition_max.0", (0.34, 0.33, 0.24, 0.17)),
        ("2nd t.p. max", "transition_max.1", (0.35, 0.29, 0.23, 0.12)),
        ("3rd t.p. max", "transition_max.2", (0.46, 0.34, 0.12, 0.17)),
        ("4th t.p. max", "transition_max.3", (0.78, 0.65, 0.27, 0.31)),
        ("5th t.p. max", "transition_max.4", (0.49, 0.53, 0.25, 0.12)),
    )),
    # Text after Fig. "control_law_validation" (EXPERIMENTS, Impact of the implement's
    # position): "the tracking error during the line-to-arc transition reaches 17 cm for the
    # front-left position and 18 cm for the front-right position ... the arc-to-arc
    # transition ... 31 cm for the front-left ... 36 cm for the front-right"; "when the
    # implement is mounted at the rear, ... line-to-arc ... up to 27 cm for the rear-left
    # position and 20 cm for the rear-right ... arc-to-arc ... 66 cm and 55 cm ... for the
    # rear-left and rear-right". Line-to-arc is the 1st transition, arc-to-arc the 4th.
    *_table("mounts", "text after Fig. control_law_validation", _MOUNT_COLUMNS, (
        ("1st t.p. max (line→arc)", "transition_max.0", (0.17, 0.18, 0.27, 0.20)),
        ("4th t.p. max (arc→arc)", "transition_max.3", (0.31, 0.36, 0.66, 0.55)),
    )),
    # Table "observer_ablation": predictive (FL) with S.O. / without S.O. (β^F = β^R = 0).
    *_table("ablation", "Table observer_ablation",
            (("with S.O.", (("observer", "observer"),)),
             ("without S.O.", (("observer", "none"),))), (
        ("Median during C1", "segment_median.C1", (0.03, 0.06)),
        ("Median during C2", "segment_median.C2", (0.05, 0.14)),
        ("Median during C3", "segment_median.C3", (0.04, 0.11)),
    )),
    # Table "quantitative_comparison_agri_scenario", block "Weeder" …
    *_field("weeder", (
        ("Median", "median", (0.22, 0.17, 0.13)),
        ("IQR", "iqr", (0.49, 0.40, 0.16)),
        ("Max during D1", "section_max.D1", (0.92, 1.03, 0.27)),
        ("Max during D2", "section_max.D2", (1.21, 1.26, 0.38)),
    )),
    # … and block "Spring Tine Cultivator".
    *_field("cultivator", (
        ("Median", "median", (0.22, 0.18, 0.14)),
        ("IQR", "iqr", (0.48, 0.38, 0.23)),
        ("Max during D1", "section_max.D1", (1.34, 1.22, 0.51)),
        ("Max during D2", "section_max.D2", (1.20, 1.17, 0.41)),
    )),
)


def agrees(measured: float | None, paper: float) -> bool:
    """Whether ``measured`` is within :data:`ABSOLUTE_TOLERANCE` or :data:`RELATIVE_TOLERANCE`.

    Parameters
    ----------
    measured : float or None
        hitchtrack's value [m]; ``None`` or NaN (the run did not give one) never agrees.
    paper : float
        The paper's value [m].
    """
    if measured is None or not math.isfinite(measured):
        return False
    return abs(measured - paper) <= max(ABSOLUTE_TOLERANCE, RELATIVE_TOLERANCE * abs(paper))


# --------------------------------------------------------------------------- reading rows


def find_row(rows: Sequence[Mapping[str, Any]], select: Sequence[tuple[str, Any]]
             ) -> Mapping[str, Any] | None:
    """The first row whose fields equal every ``(field, value)`` of ``select``, else ``None``."""
    for row in rows:
        if all(row.get(name) == value for name, value in select):
            return row
    return None


def metric_value(row: Mapping[str, Any] | None, metric: str) -> float | None:
    """The number at ``metric`` (dotted path, list indices as integers) in ``row`` [m].

    ``None`` when the row, the key or the index is missing, or the value is ``null``/NaN.
    """
    value: Any = row
    for part in metric.split("."):
        if value is None:
            return None
        if isinstance(value, Mapping):
            value = value.get(part)
        elif isinstance(value, (list, tuple)) and part.isdigit():
            index = int(part)
            value = value[index] if index < len(value) else None
        else:
            return None
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return None if not math.isfinite(float(value)) else float(value)


# --------------------------------------------------------------------------- claims


@dataclass(frozen=True)
class ClaimCheck:
    """The verdict of one claim on one set of results.

    Attributes
    ----------
    holds : bool or None
        ``True``: holds; ``False``: does not hold; ``None``: the results cannot decide.
    measured : str
        The measured numbers behind the verdict, in words.
    """

    holds: bool | None
    measured: str


@dataclass(frozen=True)
class Claim:
    """A qualitative statement of the paper, checked on one study's results.

    Attributes
    ----------
    study : str
        The study whose JSON :attr:`check` reads.
    text : str
        The claim, close to the paper's words.
    source : str
        Where in the paper it is stated.
    check : callable
        ``study JSON -> ClaimCheck``.
    """

    study: str
    text: str
    source: str
    check: Callable[[Mapping[str, Any]], ClaimCheck]


def _m(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


def _runs(data: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return list(data.get("runs") or [])


def _row(data: Mapping[str, Any], **select: Any) -> Mapping[str, Any] | None:
    return find_row(_runs(data), tuple(select.items()))


# -- methods


def _methods_lowest(metric: str) -> Callable[[Mapping[str, Any]], ClaimCheck]:
    def check(data: Mapping[str, Any]) -> ClaimCheck:
        values = {name: metric_value(_row(data, controller=name), metric)
                  for name in ("lateral-servoing", "backstepping", "mpc", "predictive")}
        text = ", ".join(f"{name} {_m(value)}" for name, value in values.items())
        if values["predictive"] is None:
            return ClaimCheck(None, f"no predictive run ({text})")
        others = {k: v for k, v in values.items() if k != "predictive" and v is not None}
        missing = [k for k, v in values.items() if v is None]
        note = f"; not run: {', '.join(missing)}" if missing else ""
        if not others:
            return ClaimCheck(None, text + note)
        return ClaimCheck(all(values["predictive"] < v for v in others.values()),
                          f"{metric} [m]: {text}{note}")
    return check


def _methods_predictive_transitions(data: Mapping[str, Any]) -> ClaimCheck:
    reactive = [_row(data, controller=name) for name in ("lateral-servoing", "backstepping")]
    predictive = [_row(data, controller=name) for name in ("mpc", "predictive")]
    if any(row is None for row in reactive) or predictive[1] is None:
        return ClaimCheck(None, "a reactive or the predictive run is missing")
    failures, parts = [], []
    for index in range(5):
        best_reactive = min(metric_value(r, f"transition_max.{index}") or math.inf
                            for r in reactive)
        for name, row in zip(("MPC", "predictive"), predictive):
            if row is None:
                continue
            value = metric_value(row, f"transition_max.{index}")
            if value is None or not value < best_reactive:
                failures.append(f"{name} t.p. {index + 1}: {_m(value)} ≥ {best_reactive:.3f}")
        values = [_m(metric_value(row, f"transition_max.{index}")) for row in predictive
                  if row is not None]
        parts.append(f"t.p. {index + 1}: {'/'.join(values)} vs {best_reactive:.3f}")
    note = "" if predictive[0] is not None else " (MPC not run)"
    text = ("MPC/predictive vs the better reactive law [m]: " + "; ".join(parts) + note
            + (". Not below: " + "; ".join(failures) if failures else ""))
    return ClaimCheck(not failures, text)


# -- mounts


def _mounts_rear_worse(index: int) -> Callable[[Mapping[str, Any]], ClaimCheck]:
    def check(data: Mapping[str, Any]) -> ClaimCheck:
        values = {name: metric_value(_row(data, mount=name), f"transition_max.{index}")
                  for name in ("FL", "FR", "RL", "RR")}
        text = ", ".join(f"{k} {_m(v)}" for k, v in values.items())
        measured = {k: v for k, v in values.items() if v is not None}
        if len(measured) < len(values):
            return ClaimCheck(None, text)
        front = max(measured["FL"], measured["FR"])
        rear = min(measured["RL"], measured["RR"])
        return ClaimCheck(rear > front, f"{text} [m] (rear min {rear:.3f} vs front max "
                          f"{front:.3f})")
    return check


def _all_completed(data: Mapping[str, Any]) -> ClaimCheck:
    runs = _runs(data)
    if not runs:
        return ClaimCheck(None, "no runs")
    statuses = {f"{row.get('column') or row.get('mount')}": row.get("status") for row in runs}
    broken = {k: v for k, v in statuses.items() if v != "completed"}
    return ClaimCheck(not broken, "all completed" if not broken else
                      "not completed: " + ", ".join(f"{k} {v}" for k, v in broken.items()))


# -- rear-mpc


def _rear_mpc_diverges(data: Mapping[str, Any]) -> ClaimCheck:
    rows = [row for row in _runs(data) if row.get("controller") == "mpc"]
    rear = [row for row in rows if (row.get("implement_forward") or 0.0) < 0.0]
    front = [row for row in rows if (row.get("implement_forward") or 0.0) >= 0.0]
    if not rear:
        return ClaimCheck(None, "the MPC was not run")
    text = "; ".join(f"{row.get('column')}: {row.get('status')}" for row in (*front, *rear))
    holds = (all(row.get("status") != "completed" for row in rear)
             and all(row.get("status") == "completed" for row in front))
    return ClaimCheck(holds, text)


def _rear_predictive_completes(data: Mapping[str, Any]) -> ClaimCheck:
    rows = [row for row in _runs(data) if row.get("controller") == "predictive"]
    if not rows:
        return ClaimCheck(None, "no predictive run")
    return ClaimCheck(all(row.get("status") == "completed" for row in rows),
                      "; ".join(f"{row.get('column')}: {row.get('status')}, max "
                                f"{_m(metric_value(row, 'max'))} m" for row in rows))


# -- ablation


def _ablation_observer_helps(data: Mapping[str, Any]) -> ClaimCheck:
    with_so = _row(data, observer="observer")
    without = _row(data, observer="none")
    if with_so is None or without is None:
        return ClaimCheck(None, "a run with or without the observer is missing")
    parts, holds = [], True
    for arc in ("C1", "C2", "C3"):
        a = metric_value(with_so, f"segment_median.{arc}")
        b = metric_value(without, f"segment_median.{arc}")
        ok = a is not None and b is not None and a < b
        holds = holds and ok
        change = f" ({(a / b - 1.0) * 100:+.0f} %)" if a is not None and b else ""
        parts.append(f"{arc}: {_m(a)} vs {_m(b)}{change}")
    return ClaimCheck(holds, "median with vs without S.O. [m]: " + "; ".join(parts))


# -- field


def _field_predictive_lowest(metric: str) -> Callable[[Mapping[str, Any]], ClaimCheck]:
    def check(data: Mapping[str, Any]) -> ClaimCheck:
        parts, holds = [], True
        for tool_name in ("weeder", "cultivator"):
            values = {name: metric_value(_row(data, controller=name, tool=tool_name), metric)
                      for name in ("lateral-servoing", "backstepping", "predictive")}
            measured = {k: v for k, v in values.items() if v is not None}
            if len(measured) < len(values):
                return ClaimCheck(None, f"{tool_name}: a run is missing or did not finish")
            ours = measured.pop("predictive")
            best = min(measured.values())
            holds = holds and ours < best
            parts.append(f"{tool_name}: predictive {ours:.3f} vs best reactive {best:.3f} "
                         f"({(ours / best - 1.0) * 100:+.0f} %)")
        return ClaimCheck(holds, f"{metric} [m]: " + "; ".join(parts))
    return check


# -- horizon


def _searches(data: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return list(data.get("searches") or data.get("optimal_horizons") or [])


#: The speeds the paper's Fig. "square_error_vs_sh" depicts [m/s].
DEPICTED_SPEEDS = (0.5, 1.0, 1.5)


def _depicted(data: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return [s for s in _searches(data)
            if any(abs(float(s["speed"]) - v) < 1e-9 for v in DEPICTED_SPEEDS)]


def _search_label(search: Mapping[str, Any]) -> str:
    return f"{search.get('mount') or 'I'} {float(search['speed']):g} m/s"


def _horizon_interior(data: Mapping[str, Any]) -> ClaimCheck:
    searches = _depicted(data)
    if not searches:
        return ClaimCheck(None, "no search at 0.5, 1.0 or 1.5 m/s")
    edge = [f"{_search_label(s)}: s_h* {_m(s.get('optimal_horizon'))} ({s.get('at_edge')})"
            for s in searches if s.get("at_edge") or s.get("optimal_horizon") is None]
    inside = len(searches) - len(edge)
    return ClaimCheck(not edge, f"{inside} of {len(searches)} optima inside the interval"
                      + (". On an edge: " + "; ".join(edge) if edge else ""))


def _horizon_flat(data: Mapping[str, Any]) -> ClaimCheck:
    searches = _depicted(data)
    if not searches:
        return ClaimCheck(None, "no search at 0.5, 1.0 or 1.5 m/s")
    widths = [(s, metric_value(s, "near_optimal_width")) for s in searches]
    text = "; ".join(f"{_search_label(s)}: {_m(w)}" + (" (edge)" if s.get("at_edge") else "")
                     for s, w in widths)
    holds = all(w is not None and w >= NEAR_OPTIMAL_MIN_WIDTH for _, w in widths)
    return ClaimCheck(holds, f"width within 5 % [m]: {text}")


# -- speed


def _aggregates(data: Mapping[str, Any], controller: str = "predictive"
                ) -> dict[tuple[str, float], Mapping[str, Any]]:
    return {(row["group"], float(row["speed"])): row for row in data.get("aggregates") or []
            if row.get("controller") == controller}


def _speed_below_limit(data: Mapping[str, Any]) -> ClaimCheck:
    rows = _aggregates(data)
    if not rows:
        return ClaimCheck(None, "no predictive aggregates")
    values = {key: metric_value(row, "median") for key, row in rows.items()}

    def badness(key: tuple[str, float]) -> float:
        median = values[key]
        return -1.0 if median is None else median

    worst_key = max(values, key=badness)
    failed = [f"{g} {v:g} m/s: {_m(median)}" for (g, v), median in sorted(values.items())
              if median is None or median >= SPEED_MEDIAN_LIMIT]
    text = (f"largest median {_m(values[worst_key])} m ({worst_key[0]}, {worst_key[1]:g} m/s) "
            f"over {len(values)} (group, speed) pairs")
    return ClaimCheck(not failed, text + ("; at or above 0.15 m or failed: " + ", ".join(failed)
                                          if failed else ""))


def _speed_rear_worse(data: Mapping[str, Any]) -> ClaimCheck:
    rows = _aggregates(data)
    speeds = sorted({speed for _, speed in rows})
    if not speeds:
        return ClaimCheck(None, "no predictive aggregates")
    parts, holds = [], True
    for speed in speeds:
        front, rear = rows.get(("front", speed)), rows.get(("rear", speed))
        m_f, m_r = metric_value(front, "median"), metric_value(rear, "median")
        i_f, i_r = metric_value(front, "iqr"), metric_value(rear, "iqr")
        ok = (m_f is not None and m_r is not None and i_f is not None and i_r is not None
              and m_r > m_f and i_r > i_f)
        holds = holds and ok
        parts.append(f"{speed:g} m/s: median {_m(m_r)} vs {_m(m_f)}, IQR {_m(i_r)} vs {_m(i_f)}"
                     + ("" if ok else " ✘"))
    return ClaimCheck(holds, "rear vs front [m]: " + "; ".join(parts))


def _speed_horizon_grows(data: Mapping[str, Any]) -> ClaimCheck:
    by_mount: dict[str, list[tuple[float, float | None]]] = {}
    for search in _searches(data):
        by_mount.setdefault(search.get("mount") or "I", []).append(
            (float(search["speed"]), metric_value(search, "optimal_horizon")))
    if not by_mount or all(len(v) < 2 for v in by_mount.values()):
        return ClaimCheck(None, "fewer than two speeds per mount")
    parts, holds = [], True
    for mount_name, pairs in by_mount.items():
        pairs.sort()
        values = [h for _, h in pairs]
        found = [h for h in values if h is not None]
        ok = (len(found) == len(values) and all(b >= a for a, b in pairwise(found))
              and found[-1] > found[0])
        holds = holds and ok
        parts.append(f"{mount_name}: " + ", ".join(f"{_m(h)}" for h in values)
                     + ("" if ok else " ✘"))
    speeds = sorted({s for pairs in by_mount.values() for s, _ in pairs})
    return ClaimCheck(holds, f"s_h* [m] at {', '.join(f'{s:g}' for s in speeds)} m/s: "
                      + "; ".join(parts))


# -- offsets


def _cells(data: Mapping[str, Any], controller: str = "predictive"
           ) -> dict[tuple[float, float], Mapping[str, Any]]:
    return {(round(float(c["implement_forward"]), 9), round(float(c["implement_left"]), 9)): c
            for c in data.get("cells") or [] if c.get("controller") == controller}


def _offsets_origin(data: Mapping[str, Any]) -> ClaimCheck:
    cells = _cells(data)
    origin = metric_value(cells.get((0.0, 0.0)), "median")
    if origin is None:
        return ClaimCheck(None, "no completed predictive cell at the origin")
    holds = abs(origin - ORIGIN_MEDIAN) <= ORIGIN_MEDIAN_TOLERANCE
    return ClaimCheck(holds, f"median at (0, 0): {origin:.3f} m (paper about 0.02 m; accepted "
                      f"{ORIGIN_MEDIAN - ORIGIN_MEDIAN_TOLERANCE:.2f}–"
                      f"{ORIGIN_MEDIAN + ORIGIN_MEDIAN_TOLERANCE:.2f} m)")


def _offsets_origin_minimal(data: Mapping[str, Any]) -> ClaimCheck:
    cells = _cells(data)
    origin = cells.get((0.0, 0.0))
    if metric_value(origin, "median") is None:
        return ClaimCheck(None, "no completed predictive cell at the origin")
    parts, holds = [], True
    for statistic in ("median", "iqr"):
        values = {k: metric_value(c, statistic) for k, c in cells.items()}
        finite = {k: v for k, v in values.items() if v is not None}
        lowest = min(finite, key=finite.__getitem__)
        ok = finite[(0.0, 0.0)] <= finite[lowest]
        holds = holds and ok
        parts.append(f"{statistic} at origin {finite[(0.0, 0.0)]:.3f} m, lowest "
                     f"{finite[lowest]:.3f} m at I_s = {lowest[0]:g}, I_y = {lowest[1]:g}")
    return ClaimCheck(holds, "; ".join(parts))


def _offsets_symmetric(data: Mapping[str, Any]) -> ClaimCheck:
    cells = _cells(data)
    pairs = [(k, (k[0], -k[1])) for k in cells if k[1] > 0.0 and (k[0], -k[1]) in cells]
    if not pairs:
        return ClaimCheck(None, "no pair of cells mirrored in I_y")
    worst, worst_pair, failed = 0.0, None, 0
    for a, b in pairs:
        m_a, m_b = metric_value(cells[a], "median"), metric_value(cells[b], "median")
        if m_a is None or m_b is None:
            failed += 1
            continue
        gap = abs(m_a - m_b)
        limit = max(SYMMETRY_ABSOLUTE, SYMMETRY_RELATIVE * max(m_a, m_b))
        if gap > limit:
            failed += 1
        if gap >= worst:
            worst, worst_pair = gap, (a, m_a, m_b)
    text = f"{len(pairs)} mirrored pairs, {failed} beyond tolerance"
    if worst_pair is not None:
        (s, y), m_a, m_b = worst_pair
        text += (f"; largest gap {worst:.3f} m at I_s = {s:g}: {m_a:.3f} (I_y = {y:g}) vs "
                 f"{m_b:.3f} (I_y = {-y:g})")
    return ClaimCheck(failed == 0, text)


def _column_means(data: Mapping[str, Any], statistic: str) -> dict[float, float | None]:
    columns: dict[float, list[float | None]] = {}
    for (forward, _), cell in _cells(data).items():
        columns.setdefault(forward, []).append(metric_value(cell, statistic))
    return {k: _mean_or_none(v) for k, v in sorted(columns.items())}


def _mean_or_none(values: Sequence[float | None]) -> float | None:
    """The mean of ``values``, or ``None`` when any of them is ``None``."""
    found = [v for v in values if v is not None]
    return None if len(found) < len(values) else sum(found) / len(found)


def _offsets_grows(data: Mapping[str, Any]) -> ClaimCheck:
    means = _column_means(data, "median")
    if 0.0 not in means or len(means) < 3:
        return ClaimCheck(None, "the grid needs I_s = 0 and offsets on both sides")
    text = "mean median over I_y [m] per I_s: " + ", ".join(
        f"{k:g}: {_m(v)}" for k, v in means.items())
    found = {k: v for k, v in means.items() if v is not None}
    if len(found) < len(means):
        return ClaimCheck(False, text + " (a column has failed runs)")
    front = [found[k] for k in sorted(k for k in found if k >= 0.0)]
    rear = [found[k] for k in sorted((k for k in found if k <= 0.0), reverse=True)]
    holds = all(all(b > a for a, b in pairwise(side)) for side in (front, rear))
    return ClaimCheck(holds, text)


def _offsets_rear_stronger(statistic: str) -> Callable[[Mapping[str, Any]], ClaimCheck]:
    def check(data: Mapping[str, Any]) -> ClaimCheck:
        means = _column_means(data, statistic)
        distances = sorted(k for k in means if k > 0.0 and -k in means)
        if not distances:
            return ClaimCheck(None, "no I_s = ±d pair in the grid")
        parts, holds = [], True
        for d in distances:
            front, rear = means[d], means[-d]
            ok = front is not None and rear is not None and rear > front
            holds = holds and ok
            parts.append(f"I_s = −{d:g}: {_m(rear)} vs +{d:g}: {_m(front)}")
        return ClaimCheck(holds, f"mean {statistic} over I_y [m]: " + "; ".join(parts))
    return check


#: Every claim checked, in the report's order.
CLAIMS: tuple[Claim, ...] = (
    Claim("methods", "The predictive law has the lowest median of the four methods",
          "Table quantitative_comparison_expe3 (bold) and the text after it",
          _methods_lowest("median")),
    Claim("methods", "The predictive law has the lowest IQR of the four methods",
          "Table quantitative_comparison_expe3 (bold)", _methods_lowest("iqr")),
    Claim("methods", "Predictive methods (MPC and ours) have smaller transient peaks than "
          "the reactive ones", "text after Table quantitative_comparison_expe3",
          _methods_predictive_transitions),
    Claim("mounts", "The implement converges whatever its position",
          "text after Fig. control_law_validation", _all_completed),
    Claim("mounts", "Rear mounts have larger line→arc (1st) peaks than front mounts",
          "text after Fig. control_law_validation (27/20 cm vs 17/18 cm)",
          _mounts_rear_worse(0)),
    Claim("mounts", "Rear mounts have larger arc→arc (4th) peaks than front mounts",
          "text after Fig. control_law_validation (66/55 cm vs 31/36 cm)",
          _mounts_rear_worse(3)),
    Claim("rear-mpc", "With the implement at the rear the MPC fails to converge (it does "
          "with FL)", "text before Fig. approaches_comparison", _rear_mpc_diverges),
    Claim("rear-mpc", "The predictive law completes with the rear mounts",
          "text after Fig. control_law_validation", _rear_predictive_completes),
    Claim("ablation", "The sliding observer lowers the median in C1, C2 and C3",
          "Table observer_ablation and the text before it", _ablation_observer_helps),
    Claim("field", "The predictive law has the lowest median with both tools",
          "Table quantitative_comparison_agri_scenario (bold)",
          _field_predictive_lowest("median")),
    Claim("field", "The predictive law has the lowest IQR with both tools",
          "Table quantitative_comparison_agri_scenario (bold)", _field_predictive_lowest("iqr")),
    Claim("field", "The predictive law has the lowest max during D1 with both tools",
          "Table quantitative_comparison_agri_scenario (bold)",
          _field_predictive_lowest("section_max.D1")),
    Claim("field", "The predictive law has the lowest max during D2 with both tools",
          "Table quantitative_comparison_agri_scenario (bold)",
          _field_predictive_lowest("section_max.D2")),
    Claim("horizon", "At 0.5, 1.0 and 1.5 m/s an optimal s_h can be identified inside "
          "[0.5, 3] m", "SIMULATIONS, text before Fig. square_error_vs_sh", _horizon_interior),
    Claim("horizon", "Performance stays within 5 % of the optimum over about 0.5 m of s_h "
          f"(checked: width ≥ {NEAR_OPTIMAL_MIN_WIDTH:g} m) at every depicted speed",
          "SIMULATIONS, text before Fig. square_error_vs_sh", _horizon_flat),
    Claim("speed", "Every median stays below 15 cm, at every speed, front and rear",
          "SIMULATIONS, Influence of the velocity", _speed_below_limit),
    Claim("speed", "Median and IQR are larger with the implement at the rear than at the front",
          "SIMULATIONS, Influence of the velocity", _speed_rear_worse),
    Claim("speed", "The optimal prediction horizon s_h* increases with speed",
          "SIMULATIONS, Influence of the velocity (Fig. erreur_en_fonction_vitesse, top)",
          _speed_horizon_grows),
    Claim("offsets", "At the origin the median is about 2 cm "
          f"(checked: within ±{ORIGIN_MEDIAN_TOLERANCE * 100:g} cm)",
          "SIMULATIONS, Influence of the offset point position", _offsets_origin),
    Claim("offsets", "At the origin the median and the IQR are minimal",
          "SIMULATIONS, Influence of the offset point position", _offsets_origin_minimal),
    Claim("offsets", "The median is symmetric with respect to I_y = 0",
          "SIMULATIONS, Influence of the offset point position", _offsets_symmetric),
    Claim("offsets", "The median grows as I_s moves away from the origin, front and rear",
          "SIMULATIONS, Influence of the offset point position", _offsets_grows),
    Claim("offsets", "The median grows more when the implement is at the rear (I_s < 0)",
          "SIMULATIONS, Influence of the offset point position",
          _offsets_rear_stronger("median")),
    Claim("offsets", "The IQR degrades more for rear offsets",
          "SIMULATIONS, Influence of the offset point position", _offsets_rear_stronger("iqr")),
)


def check_claims(study: str, data: Mapping[str, Any]) -> list[tuple[Claim, ClaimCheck]]:
    """Every claim of :data:`CLAIMS` about ``study``, checked on its JSON ``data``."""
    return [(claim, claim.check(data)) for claim in CLAIMS if claim.study == study]
