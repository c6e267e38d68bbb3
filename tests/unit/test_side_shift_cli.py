"""``simulate --side-shift --shift-controller`` and the side-shift study's targets."""

from __future__ import annotations

import json

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.side_shift_study import (
    GNSS_NOISE,
    SideShiftRow,
    SideShiftStudy,
    side_shift_specs,
    side_shift_targets,
)

#: The statistics of a run row.
STATISTICS = ("median", "iqr", "rmse", "max", "transition_max")


def _simulate(tmp_path, *extra: str) -> dict:
    out = tmp_path / "run.json"
    assert main(["simulate", "--controller", "preview", "--mount", "RR", "--path",
                 "validation", "--quiet", "--json", str(out), *extra]) == 0
    row = json.loads(out.read_text())["runs"][0]
    return {name: row[name] for name in STATISTICS}


@pytest.mark.slow
def test_simulate_runs_the_frame_and_prints_the_stroke(tmp_path, capsys):
    alone = _simulate(tmp_path)
    capsys.readouterr()
    held = _simulate(tmp_path, "--side-shift", "0.1", "0.05", "0.3")
    assert "side shift: stroke p95 0.000 m, max 0.000 m, travel 0.00 m" in capsys.readouterr().out
    assert held == alone  # held centred: the fixed implement's run
    steered = _simulate(tmp_path, "--side-shift", "--shift-controller", "tool-steer")
    text = capsys.readouterr().out
    assert "and the tool-steer side-shift" in text and "side shift: stroke p95" in text
    assert steered != alone


def test_simulate_refuses_a_bad_frame(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--controller", "preview", "--mount", "RR", "--shift-controller",
              "nothing"])
    assert "invalid choice" in capsys.readouterr().err
    assert main(["simulate", "--controller", "preview", "--mount", "RR", "--quiet",
                 "--side-shift", "0.1", "0.05"]) != 0
    assert "three" in capsys.readouterr().err
    assert main(["simulate", "--controller", "preview", "--mount", "RR", "--quiet",
                 "--shift-controller", "coordinated"]) != 0
    assert "side-shift" in capsys.readouterr().err


def _row(arm: str, mount: str, worst: float, travel: float, *, condition: str = "validation",
         stroke: float = 0.05) -> SideShiftRow:
    return SideShiftRow(condition, "none", mount, 0, arm, "completed", worst, float("nan"),
                        float("nan"), 0.005, 0.01, stroke, travel)


def test_the_targets_compare_the_arms_run_by_run():
    rows = (_row("robot only", "FL", 0.10, 0.0), _row("+ tool-steer", "FL", 0.05, 2.0),
            _row("+ coordinated", "FL", 0.02, 1.0),
            _row("robot only", "RR", 0.10, 0.0), _row("+ tool-steer", "RR", 0.05, 2.0),
            _row("+ coordinated", "RR", 0.04, 3.0, stroke=0.12))
    targets = {target.name: target for target in side_shift_targets(SideShiftStudy(rows, True))}
    ratio = targets["validation: coordinated worst transition ≤ 0.3 × robot only, every mount"]
    assert ratio.measured == pytest.approx(0.4) and not ratio.met
    stroke = targets["validation: coordinated stroke p95 ≤ 0.10 m"]
    assert stroke.measured == pytest.approx(0.12) and not stroke.met
    beats = targets["coordinated beats tool-steer on worst transition and travel, every run"]
    assert beats.measured == 1.0 and not beats.met and "1 of 2 runs" in beats.detail


def test_the_study_runs_three_arms_on_every_mount_and_condition():
    quick = side_shift_specs(quick=True)
    full = side_shift_specs(quick=False)
    # field: 2 tools × 4 mounts × seeds × 3 arms; validation: 4 mounts × 3 arms.
    assert len(quick) == 2 * 4 * 1 * 3 + 12 and len(full) == 2 * 4 * 3 * 3 + 12
    assert len({spec.key() for _, spec in full}) == len(full)
    arms = {(spec.shift_controller, spec.side_shift is None) for _, spec in full}
    assert arms == {(None, True), ("tool-steer", False), ("coordinated", False)}
    assert {spec.gnss_noise for _, spec in full} == {GNSS_NOISE}


@pytest.mark.slow
def test_the_quick_study_writes_its_figure_and_its_close_up_is_the_studys_run(tmp_path):
    import math

    import numpy as np

    from hitchtrack.experiments.studies.side_shift_study import (
        ARMS,
        CLOSEUP,
        run_side_shift_study,
    )
    from hitchtrack.models.side_shift import SIDE_SHIFTS
    from hitchtrack.paths import field_path
    from hitchtrack.plots import plot_side_shift_study

    out = tmp_path / "out"
    assert main(["compare", "--study", "side-shift", "--quick", "--out", str(out)]) == 0
    for name in ("study_side-shift.png", "study_side-shift.json",
                 "study_side-shift_table.txt"):
        assert (out / name).stat().st_size > 0
    document = json.loads((out / "study_side-shift.json").read_text())
    assert len(document["rows"]) == len(side_shift_specs(quick=True))
    assert len(document["targets"]) == 5
    study = run_side_shift_study(quick=True)
    condition, tool, mount, seed, section = CLOSEUP
    assert [trace.arm for trace in study.closeup] == list(ARMS)
    for trace in study.closeup:
        row = study.select(condition=condition, tool=tool, mount=mount, seed=seed,
                           arm=trace.arm)[0]
        # The close-up is the study's run: its largest |e| over D1 is the row's D1 max.
        assert section == "D1" and math.isfinite(row.d1_max)
        spans = {span.name: span for span in field_path().segments}
        start, end = spans["D1-in"].start, spans["D1-out"].end
        inside = (trace.implement_s >= start) & (trace.implement_s <= end)
        assert np.max(np.abs(trace.implement_error[inside])) == row.d1_max
        if ARMS[trace.arm] is None:
            assert np.all(trace.shift == 0.0)
        else:
            assert 0.0 < np.max(np.abs(trace.shift)) <= SIDE_SHIFTS["default"].stroke
    figure = plot_side_shift_study(study, title="t")
    assert set(figure.axes) == {"field D1/D2", "field row SD", "validation", "close-up error",
                                "close-up shift"}


@pytest.mark.slow
def test_reproduce_runs_the_side_shift_study(tmp_path):
    from hitchtrack.reports.reproduce import reproduce

    said: list[str] = []
    done = reproduce(tmp_path, quick=True, only=["side-shift"], log=said.append)
    runs = len(side_shift_specs(quick=True))
    assert f"side-shift: starting, {runs} runs" in said[0]
    assert f"side-shift: done, {runs} runs" in said[1]
    assert [study.name for study in done.studies] == ["side-shift"]
    for suffix in ("_table.txt", ".png", ".json"):
        assert (tmp_path / f"side-shift{suffix}").stat().st_size > 0
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    section = report.split("## side-shift")[1]
    assert "Targets:" in section and "coordinated straight-row SD" in section
