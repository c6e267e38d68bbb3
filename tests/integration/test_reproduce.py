"""``hitchtrack reproduce --quick``: every file, every study in the report, and the resume."""

from __future__ import annotations

import os

import pytest

from hitchtrack.cli import main
from hitchtrack.experiments.studies.reproduce import (
    REPRODUCED_STUDIES,
    SIMULATION_STUDY_NAMES,
    mpc_available,
)

pytestmark = pytest.mark.slow


def _lines(file: str) -> int:
    with open(file, encoding="utf-8") as stream:
        return sum(1 for line in stream if line.strip())


def test_reproduce_quick_writes_everything_and_resumes(tmp_path, capsys):
    out = str(tmp_path / "reproduce")
    assert main(["reproduce", "--quick", "--out", out, "--workers", "2", "--quiet"]) == 0
    first = capsys.readouterr().out
    for name in REPRODUCED_STUDIES:
        for suffix in ("_table.txt", ".png", ".json"):
            assert os.path.getsize(os.path.join(out, f"{name}{suffix}")) > 0, name + suffix
        assert f"{name}: starting" in first and f"{name}: done" in first
    report = open(os.path.join(out, "report.md"), encoding="utf-8").read()
    assert "**Quick run**" in report
    for name in REPRODUCED_STUDIES:
        assert f"## {name}" in report
    if not mpc_available():
        assert "CasADi is not installed" in report

    checkpoints = {name: _lines(os.path.join(out, f"{name}_checkpoint.jsonl"))
                   for name in SIMULATION_STUDY_NAMES}
    stamps = {name: os.stat(os.path.join(out, f"{name}.json")).st_mtime_ns
              for name in REPRODUCED_STUDIES}
    os.remove(os.path.join(out, "report.md"))

    # Everything finished: the second call runs nothing and only rebuilds the report.
    assert main(["reproduce", "--quick", "--out", out, "--workers", "2", "--quiet"]) == 0
    second = capsys.readouterr().out
    assert "starting" not in second
    assert second.count("finished earlier") == len(REPRODUCED_STUDIES)
    assert open(os.path.join(out, "report.md"), encoding="utf-8").read() == report
    assert {name: os.stat(os.path.join(out, f"{name}.json")).st_mtime_ns
            for name in REPRODUCED_STUDIES} == stamps

    # An interrupted simulation study (its JSON missing) resumes from its checkpoint.
    os.remove(os.path.join(out, "offsets.json"))
    assert main(["reproduce", "--quick", "--out", out, "--only", "offsets", "--quiet"]) == 0
    third = capsys.readouterr().out
    assert f"{checkpoints['offsets']} already in its checkpoint" in third
    assert {name: _lines(os.path.join(out, f"{name}_checkpoint.jsonl"))
            for name in SIMULATION_STUDY_NAMES} == checkpoints


def test_without_casadi_the_mpc_cases_are_skipped_with_a_note(tmp_path, monkeypatch):
    from hitchtrack.reports import reproduce as module

    monkeypatch.setattr(module, "mpc_available", lambda: False)
    result = module.reproduce(tmp_path, only=["rear-mpc"], figures=False)
    (study,) = result.studies
    assert study.runs == 2 and "CasADi is not installed" in study.notes[0]
    rows = result.data["rear-mpc"]["runs"]
    assert {row["controller"] for row in rows} == {"predictive"}
    report = open(result.report, encoding="utf-8").read()
    assert "CasADi is not installed" in report
    assert "– With the implement at the rear the MPC fails to converge" in report
