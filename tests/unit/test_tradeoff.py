"""The tradeoff study's maths: Pareto fronts and knee points, hand-made cases and invariants."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hitchtrack.experiments.studies.tradeoff import (
    FAMILIES,
    SIDE_SHIFT_GRID,
    Family,
    TradeoffPoint,
    TradeoffStudy,
    knee_point,
    label_of,
    pareto_front,
    study_conditions,
)

OBJECTIVES = ("e", "u")


def points(*pairs: tuple[float, float]) -> list[dict[str, float]]:
    return [{"e": e, "u": u} for e, u in pairs]


def dominates(a: dict[str, float], b: dict[str, float], names=OBJECTIVES) -> bool:
    return (all(a[n] <= b[n] for n in names) and any(a[n] < b[n] for n in names))


def test_front_of_a_hand_made_set():
    cloud = points((0.1, 3.0), (0.2, 2.0), (0.3, 2.5), (0.4, 1.0), (0.5, 1.0), (1.0, 0.5))
    # (0.3, 2.5) is dominated by (0.2, 2.0); (0.5, 1.0) by (0.4, 1.0).
    assert pareto_front(cloud, OBJECTIVES) == [0, 1, 3, 5]


def test_one_point_dominating_every_other_is_the_whole_front():
    assert pareto_front(points((1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (3.0, 3.0)), OBJECTIVES) == [0]


def test_equal_points_are_all_on_the_front_and_nan_never():
    cloud = points((1.0, 1.0), (1.0, 1.0), (math.nan, 0.0), (0.5, math.nan))
    assert pareto_front(cloud, OBJECTIVES) == [0, 1]
    assert pareto_front([{"e": None, "u": 1.0}], OBJECTIVES) == []


def test_front_reads_attributes_and_takes_any_number_of_objectives():
    row = dict(family="f", label="a", parameters=(), runs=1, completed=1, median=0.01,
               worst_transition=0.1, steering_rate_rms=0.05, steering_jerk_rms=0.3,
               shift_travel=0.0, shift_stroke_p95=0.0)
    a = TradeoffPoint(**row)
    b = TradeoffPoint(**{**row, "label": "b", "worst_transition": 0.2, "median": 0.005})
    c = TradeoffPoint(**{**row, "label": "c", "worst_transition": 0.2, "median": 0.02})
    assert pareto_front([a, b, c], ("worst_transition",)) == [0]
    assert pareto_front([a, b, c], ("worst_transition", "median")) == [0, 1]
    with pytest.raises(ValueError, match="at least one objective"):
        pareto_front([a], ())


def test_chord_knee_of_a_hand_made_front():
    # After scaling to [0, 1]: (0, 1), (0.1, 0.2), (0.5, 0.05), (1, 0). The chord is
    # e + u = 1; distances (1 - e - u)/√2: 0, 0.7/√2, 0.45/√2, 0 -> the second point.
    front = points((0.0, 10.0), (1.0, 2.0), (5.0, 0.5), (10.0, 0.0))
    assert knee_point(front, OBJECTIVES) == 1
    assert knee_point(front, OBJECTIVES, method="utopia") == 1
    # The knee does not depend on the objectives' units (each is scaled first).
    scaled = [{"e": p["e"] * 1e3, "u": p["u"] * 1e-3} for p in front]
    assert knee_point(scaled, OBJECTIVES) == 1


def test_chord_and_utopia_knees_can_differ():
    # Already scaled; chord e + u = 1: the distances of (0.05, 0.5) and (0.3, 0.3) to it are
    # 0.45/√2 and 0.4/√2 -> the chord picks (0.05, 0.5); their distances to (0, 0) are 0.50
    # and 0.42 -> utopia picks (0.3, 0.3).
    front = points((0.0, 1.0), (0.05, 0.5), (0.3, 0.3), (1.0, 0.0))
    assert knee_point(front, OBJECTIVES) == 1
    assert knee_point(front, OBJECTIVES, method="utopia") == 2


def test_knee_of_one_or_two_points_and_bad_input():
    assert knee_point(points((1.0, 1.0)), OBJECTIVES) == 0
    # Two extremes: both on the chord, both at distance 1 from the ideal point -> the first.
    assert knee_point(points((0.0, 1.0), (1.0, 0.0)), OBJECTIVES) == 0
    with pytest.raises(ValueError, match="method"):
        knee_point(points((1.0, 1.0)), OBJECTIVES, method="elbow")
    with pytest.raises(ValueError, match="two objectives"):
        knee_point([{"a": 1.0, "b": 1.0, "c": 1.0}], ("a", "b", "c"))
    with pytest.raises(ValueError, match="at least one point"):
        knee_point([], OBJECTIVES)
    with pytest.raises(ValueError, match="a number"):
        knee_point(points((math.nan, 1.0)), OBJECTIVES)
    assert knee_point([{"a": 1.0, "b": 2.0, "c": 0.0}, {"a": 0.0, "b": 0.0, "c": 1.0}],
                      ("a", "b", "c"), method="utopia") == 1


values = st.floats(min_value=0.0, max_value=10.0, allow_nan=False)
clouds = st.lists(st.tuples(values, values, values), min_size=1, max_size=25)


@settings(max_examples=300, deadline=None)
@given(clouds, st.integers(min_value=1, max_value=3))
def test_no_front_point_is_dominated_and_every_other_point_is(cloud, count):
    names = ("a", "b", "c")[:count]
    rows = [dict(zip(("a", "b", "c"), point)) for point in cloud]
    front = pareto_front(rows, names)
    assert front, "a finite set has a non-empty front"
    for index in front:
        assert not any(dominates(other, rows[index], names) for other in rows)
    for index in set(range(len(rows))) - set(front):
        assert any(dominates(rows[member], rows[index], names) for member in front)


@settings(max_examples=200, deadline=None)
@given(clouds, st.sampled_from(("chord", "utopia")))
def test_the_knee_is_a_point_of_the_front(cloud, method):
    rows = [{"e": a, "u": b} for a, b, _ in cloud]
    front = [rows[index] for index in pareto_front(rows, OBJECTIVES)]
    knee = knee_point(front, OBJECTIVES, method=method)
    assert 0 <= knee < len(front)
    # The knee is itself non-dominated within the front (no front point beats it).
    assert not any(dominates(other, front[knee]) for other in front)


def test_grids_and_conditions():
    names = [family.name for family in FAMILIES]
    assert names == ["preview", "predictive", "backstepping", "side-shift"]
    # The side-shift grid spans the requested strokes and rates.
    assert (min(SIDE_SHIFT_GRID["stroke"]), max(SIDE_SHIFT_GRID["stroke"])) == (0.05, 0.3)
    assert (min(SIDE_SHIFT_GRID["max_rate"]), max(SIDE_SHIFT_GRID["max_rate"])) == (0.05, 0.3)
    preview = FAMILIES[0]
    assert len(preview.configurations(False)) == (len(preview.grid["bandwidth"])
                                                  * len(preview.grid["damping"]))
    assert label_of(preview.configurations(True)[0]) == "ω 0.5 ζ 0.9"
    full = study_conditions(False)
    assert full[0].name == "validation"
    assert len(full) == 1 + 17 + 2 and {c.tool for c in full} == {"none", "weeder", "cultivator"}
    assert len(study_conditions(True)) == 4
    with pytest.raises(ValueError, match="the same parameters"):
        Family("x", "preview", {"bandwidth": (1.0,)}, {"damping": (0.9,)})
    with pytest.raises(ValueError, match="at least one value"):
        Family("x", "preview", {"bandwidth": ()}, {"bandwidth": (1.0,)})
    with pytest.raises(ValueError, match="knee_method"):
        TradeoffStudy(True, (), (), (), knee_method="elbow")
