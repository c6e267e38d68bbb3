"""The paper-robot search: its scoring against the paper's Table and its batch-engine runs."""

from __future__ import annotations

import math

import pytest

from hitchtrack.experiments.running.runs import RunOutcome
from hitchtrack.experiments.studies.paper_robot import (
    MATCH_FACTOR,
    PAPER_RATIOS,
    PaperRobotSearch,
    Variant,
    VariantResult,
    one_factor_variants,
    paper_values,
    run_paper_robot_search,
    search_variants,
)
from hitchtrack.reports.paper_robot import format_paper_robot_table
from hitchtrack.robots import Robot

#: The paper's Table "quantitative_comparison_expe3", backstepping and predictive columns [m].
BACKSTEPPING = (0.06, 0.11, 0.33, 0.29, 0.34, 0.65, 0.53)
PREDICTIVE = (0.04, 0.06, 0.17, 0.12, 0.17, 0.31, 0.12)


def _outcome(values, status="completed"):
    median, iqr, *peaks = values
    return RunOutcome(status, median, iqr, 0.0, max(peaks), tuple(peaks), 100, 0.0, 1.0,
                      "batch")


def test_the_paper_row_is_read_from_the_transcribed_table():
    assert paper_values("Backstepping") == BACKSTEPPING
    assert paper_values("Predictive") == PREDICTIVE
    assert PAPER_RATIOS[0] == pytest.approx(0.04 / 0.06)
    assert PAPER_RATIOS[2] == pytest.approx(0.17 / 0.33)


def test_a_result_with_the_papers_numbers_matches_and_one_with_swapped_laws_does_not():
    paper = VariantResult(Variant("paper", "test"), _outcome(BACKSTEPPING),
                          _outcome(PREDICTIVE))
    assert paper.distance == pytest.approx(0.0, abs=1e-12)
    assert paper.plausible and paper.matches
    swapped = VariantResult(Variant("swapped", "test"), _outcome(PREDICTIVE),
                            _outcome(BACKSTEPPING))
    assert swapped.distance == pytest.approx(2 * sum(
        abs(math.log(r)) for r in PAPER_RATIOS) / len(PAPER_RATIOS))
    assert not swapped.matches and not swapped.plausible  # 0.04 m is within 2x, 0.12 is not
    # Each ratio just inside, then just outside, the match factor.
    inside = tuple(p * MATCH_FACTOR ** 0.99 for p in PREDICTIVE)
    outside = (PREDICTIVE[0] * MATCH_FACTOR ** 1.01, *PREDICTIVE[1:])
    assert VariantResult(Variant("in", "t"), _outcome(BACKSTEPPING), _outcome(inside)).matches
    assert not VariantResult(Variant("out", "t"), _outcome(BACKSTEPPING),
                             _outcome(outside)).matches
    failed = VariantResult(Variant("failed", "t"), _outcome(BACKSTEPPING),
                           _outcome(PREDICTIVE, status="diverged"))
    assert failed.distance == math.inf and not failed.matches
    assert all(math.isnan(ratio) for ratio in failed.ratios)
    table = format_paper_robot_table(PaperRobotSearch((paper, swapped)))
    assert "2 variants, 1 plausible" in table and "1 of them with the seven ratios" in table


def test_a_variant_runs_both_laws_with_the_papers_gains_on_its_plant():
    plant = Robot(steering_dead_time=0.2)
    backstepping, predictive = Variant("v", "f", robot=plant, yaw_rate_source="gyro",
                                       horizon_points=3).specs()
    assert (backstepping.controller, predictive.controller) == ("backstepping", "predictive")
    assert backstepping.implement == predictive.implement and backstepping.implement.name == "FL"
    assert backstepping.params.position_gain == 0.15 and backstepping.params.heading_gain == 0.6
    assert predictive.params.horizon_length == 0.5 and predictive.params.heading_gain == 0.4
    assert {backstepping.params.yaw_rate_source, predictive.params.yaw_rate_source} == {"gyro"}
    assert predictive.params.horizon_points == 3
    assert backstepping.robot == predictive.robot == plant
    assert backstepping.terrain == "damp-grass" and backstepping.sideslip == "observer"
    labels = [variant.label for variant in search_variants(quick=True, population=2)]
    assert len(labels) == len(set(labels)) and labels[0] == "nominal"
    assert "population #1, gyro" in labels and "wide population #1" in labels


@pytest.mark.slow
def test_the_nominal_robot_gives_the_documented_numbers_and_a_long_horizon_the_paper_order(
        tmp_path):
    variants = [variant for variant in one_factor_variants(quick=True)
                if variant.label in ("nominal", "s_h = 3 m")]
    checkpoint = tmp_path / "runs.jsonl"
    search = run_paper_robot_search(variants, checkpoint=checkpoint)
    nominal, longer = search.results
    # docs/studies.md, study methods with --params field: 0.112 against 0.079 m.
    assert nominal.predictive.median == pytest.approx(0.112, abs=5e-4)
    assert nominal.backstepping.median == pytest.approx(0.079, abs=5e-4)
    assert nominal.ratios[0] > 1.0 and not nominal.matches
    # With s_h = 3 m the predictive law is better than backstepping at every transition.
    assert longer.backstepping == nominal.backstepping
    assert all(ratio < 1.0 for ratio in longer.ratios[:5])
    assert len(checkpoint.read_text(encoding="utf-8").splitlines()) == 3  # one shared run
    again = run_paper_robot_search(variants, checkpoint=checkpoint)
    assert again.results == search.results


def test_the_cli_refuses_conditions_the_search_fixes(capsys):
    from hitchtrack.cli import main

    assert main(["compare", "--study", "paper-robot", "--observer", "none"]) == 2
    assert "does not apply to --study paper-robot" in capsys.readouterr().err
