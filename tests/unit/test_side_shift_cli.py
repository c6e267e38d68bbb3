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
