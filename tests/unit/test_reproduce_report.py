"""The paper's numbers, the claim checks and the report builder, on hand-made results."""

from __future__ import annotations

import pytest

from hitchtrack.experiments.studies import paper
from hitchtrack.experiments.studies.reproduce import REPRODUCED_STUDIES
from hitchtrack.experiments.studies.simulation_studies import QUICK_GRID
from hitchtrack.reports.reproduce import build_report, load_finished


def verdict(study: str, data: dict, starts: str) -> paper.ClaimCheck:
    """The check of the one claim of ``study`` whose text starts with ``starts``."""
    found = [check for claim, check in paper.check_claims(study, data)
             if claim.text.startswith(starts)]
    assert len(found) == 1, f"{len(found)} claims of {study} start with {starts!r}"
    return found[0]


def run(**fields) -> dict:
    row = {"status": "completed", "median": 0.05, "iqr": 0.05, "max": 0.3,
           "transition_max": [0.2] * 5, "observer": "observer", "speed": 1.0}
    row.update(fields)
    return row


def methods(predictive_median: float) -> dict:
    return {"runs": [
        run(controller="lateral-servoing", median=0.06, iqr=0.18,
            transition_max=[0.34, 0.35, 0.46, 0.78, 0.49]),
        run(controller="backstepping", median=0.06, iqr=0.11,
            transition_max=[0.33, 0.29, 0.34, 0.65, 0.53]),
        run(controller="mpc", median=0.09, iqr=0.11,
            transition_max=[0.24, 0.23, 0.12, 0.27, 0.25]),
        run(controller="predictive", median=predictive_median, iqr=0.06,
            transition_max=[0.17, 0.12, 0.17, 0.31, 0.12]),
    ]}


def horizon(widths: float, optimum: float, edge: str | None = None) -> dict:
    return {"study": "horizon", "searches": [
        {"mount": mount, "speed": speed, "optimal_horizon": optimum + speed * grow,
         "optimal_rmse": 0.05, "near_optimal_width": widths, "at_edge": edge}
        for mount in ("FL", "RR") for speed in (0.5, 1.0, 1.5) for grow in (0.4,)]}


def speed(rear_median: float) -> dict:
    aggregates = []
    for value in (0.5, 1.0):
        aggregates.append({"controller": "predictive", "group": "front", "speed": value,
                           "median": 0.03, "iqr": 0.05})
        aggregates.append({"controller": "predictive", "group": "rear", "speed": value,
                           "median": rear_median, "iqr": 0.08})
    searches = [{"mount": "FL", "speed": v, "optimal_horizon": h}
                for v, h in ((0.5, 1.0), (1.0, 1.5))]
    return {"aggregates": aggregates, "optimal_horizons": searches}


def offsets(origin: float, left_factor: float = 1.0) -> dict:
    cells = []
    for s in (-2.0, 0.0, 2.0):
        for y in (-2.0, 0.0, 2.0):
            median = origin + (0.04 if s < 0 else 0.02) * abs(s) / 2
            if y > 0:
                median *= left_factor
            cells.append({"controller": "predictive", "implement_forward": s,
                          "implement_left": y, "median": median, "iqr": 2 * median,
                          "status": "completed"})
    return {"cells": cells}


def test_paper_numbers_are_the_tables():
    by = {(n.study, n.case, n.label): n.value for n in paper.PAPER_NUMBERS}
    assert by["methods", "Predictive", "Median"] == 0.04
    assert by["methods", "MPC", "4th t.p. max"] == 0.27
    assert by["mounts", "RL", "4th t.p. max (arc→arc)"] == 0.66
    assert by["ablation", "without S.O.", "Median during C2"] == 0.14
    assert by["field", "cultivator Lateral servoing", "Max during D1"] == 1.34
    assert sum(n.study == "methods" for n in paper.PAPER_NUMBERS) == 28
    assert sum(n.study == "field" for n in paper.PAPER_NUMBERS) == 24
    assert all(n.source for n in paper.PAPER_NUMBERS)


def test_metric_value_reads_dotted_paths():
    row = run(segment_median={"C1": 0.03}, section_max={"D1": None})
    assert paper.metric_value(row, "transition_max.3") == 0.2
    assert paper.metric_value(row, "segment_median.C1") == 0.03
    assert paper.metric_value(row, "section_max.D1") is None
    assert paper.metric_value(row, "transition_max.9") is None
    assert paper.metric_value(None, "median") is None


def test_agrees_uses_both_tolerances():
    assert paper.agrees(0.055, 0.04)          # within 2 cm
    assert paper.agrees(1.2, 1.0)             # within 25 %
    assert not paper.agrees(0.112, 0.04)
    assert not paper.agrees(None, 0.04)


@pytest.mark.parametrize(("study", "good", "bad", "starts"), [
    ("methods", methods(0.04), methods(0.10), "The predictive law has the lowest median"),
    ("horizon", horizon(0.5, 1.0), horizon(0.5, 3.0, edge="upper"), "At 0.5, 1.0 and 1.5"),
    ("horizon", horizon(0.5, 1.0), horizon(0.2, 1.0), "Performance stays within 5 %"),
    ("speed", speed(0.05), speed(0.2), "Every median stays below 15 cm"),
    ("speed", speed(0.05), speed(0.02), "Median and IQR are larger with the implement"),
    ("offsets", offsets(0.02), offsets(0.005), "At the origin the median is about 2 cm"),
    ("offsets", offsets(0.02), offsets(0.02, left_factor=2.0), "The median is symmetric"),
])
def test_each_claim_can_hold_and_not_hold(study, good, bad, starts):
    assert verdict(study, good, starts).holds is True
    failed = verdict(study, bad, starts)
    assert failed.holds is False
    assert any(ch.isdigit() for ch in failed.measured)


def test_offsets_growth_claims():
    growing = offsets(0.02)
    assert verdict("offsets", growing, "The median grows as I_s").holds is True
    assert verdict("offsets", growing, "The median grows more when").holds is True
    flat = offsets(0.02)
    for cell in flat["cells"]:
        if cell["implement_forward"] < 0:
            cell["median"] = 0.01
    assert verdict("offsets", flat, "The median grows as I_s").holds is False
    assert verdict("offsets", flat, "The median grows more when").holds is False


def test_horizon_growth_with_speed():
    assert verdict("speed", speed(0.05), "The optimal prediction horizon").holds is True
    shrinking = speed(0.05)
    shrinking["optimal_horizons"][1]["optimal_horizon"] = 0.8
    check = verdict("speed", shrinking, "The optimal prediction horizon")
    assert check.holds is False and "0.800" in check.measured


def test_claims_that_cannot_be_checked_say_so():
    mpc_skipped = {"runs": [run(controller="predictive", column="Predictive RL",
                                implement_forward=-2.0)]}
    assert verdict("rear-mpc", mpc_skipped, "With the implement at the rear").holds is None
    assert verdict("speed", {"aggregates": []}, "Every median").holds is None


def test_rear_mpc_divergence():
    rows = [run(controller="mpc", column="MPC FL", implement_forward=2.0),
            run(controller="mpc", column="MPC RL", implement_forward=-2.0, status="diverged")]
    assert verdict("rear-mpc", {"runs": rows}, "With the implement").holds is True
    rows[1]["status"] = "completed"
    assert verdict("rear-mpc", {"runs": rows}, "With the implement").holds is False


def test_report_lists_every_study_and_every_disagreement():
    meta = {"runs": 4, "seconds": 1.5, "notes": ["a note"], "from_checkpoint": 0}
    data = {"methods": {**methods(0.10), "reproduce": meta,
                        "conditions": {"parameter_set": "field", "speed": [1.0]}},
            "speed": {**speed(0.05), "reproduce": meta, "conditions": {}}}
    report = build_report(data, grid=QUICK_GRID)
    assert "**Quick run**" in report
    for name in REPRODUCED_STUDIES:
        assert f"**{name}**" in report or f"## {name}" in report
    assert "**mounts**: not run" in report
    # The predictive median 0.10 is 0.06 from the paper's 0.04: a disagreement, in the table.
    assert "| Predictive | Median | 0.04 | 0.100 | +0.060 | **no** |" in report
    assert "**methods** claim does not hold: The predictive law has the lowest median" in report
    assert "✔ Every median stays below 15 cm" in report
    assert "[figure](methods.png)" in report and "[JSON](methods.json)" in report
    assert "wall time 1.5 s" in report and "a note" in report
    summary = report.split("## methods")[0]
    assert "Disagreements:" in summary


def test_load_finished_needs_the_same_grid(tmp_path):
    from hitchtrack.experiments.studies.simulation_studies import FULL_GRID
    from hitchtrack.io.outputs import write_json_atomic

    for suffix in ("_table.txt", ".png"):
        (tmp_path / f"mounts{suffix}").write_text("x")
    finished = {"runs": [], "reproduce": {"grid": QUICK_GRID.to_json(), "runs": 0,
                                          "seconds": 0.0}}
    # An experiment study is finished once it also ran with the simulation gains.
    write_json_atomic(finished, tmp_path / "mounts.json")
    assert load_finished(tmp_path, "mounts", QUICK_GRID) is None
    finished["alternative_parameter_set"] = {"parameter_set": "simulation", "runs": []}
    write_json_atomic(finished, tmp_path / "mounts.json")
    assert load_finished(tmp_path, "mounts", QUICK_GRID) is not None
    assert load_finished(tmp_path, "mounts", FULL_GRID) is None
    (tmp_path / "mounts.png").unlink()
    assert load_finished(tmp_path, "mounts", QUICK_GRID) is None
    assert load_finished(tmp_path, "mounts", QUICK_GRID, figures=False) is not None
