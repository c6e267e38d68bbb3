"""``hitchtrack reproduce --quick``: every file, every study in the report, and the resume."""

from __future__ import annotations

import os
import re

import pytest

from conftest import nonblank_lines
from hitchtrack.cli import main
from hitchtrack.experiments.studies.reproduce import (
    REPRODUCED_STUDIES,
    SIMULATION_STUDY_NAMES,
    mpc_available,
)

pytestmark = pytest.mark.slow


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
    total = sum(int(found) for found in re.findall(r": done, (\d+) runs", first))
    assert f"{len(REPRODUCED_STUDIES)} studies, {total} runs in " in first
    for name in REPRODUCED_STUDIES:
        assert f"## {name}" in report
    if not mpc_available():
        assert "CasADi is not installed" in report

    checkpoints = {name: nonblank_lines(os.path.join(out, f"{name}_checkpoint.jsonl"))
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
    assert "1 study, " in third and " runs in " in third
    assert {name: nonblank_lines(os.path.join(out, f"{name}_checkpoint.jsonl"))
            for name in SIMULATION_STUDY_NAMES} == checkpoints


def test_without_casadi_the_mpc_cases_are_skipped_with_a_note(tmp_path, monkeypatch):
    from hitchtrack.reports import reproduce as module

    monkeypatch.setattr(module, "mpc_available", lambda: False)
    result = module.reproduce(tmp_path, only=["rear-mpc"], figures=False)
    (study,) = result.studies
    # 2 runs with the field gains, 2 more with the simulation gains (the predictive law's differ).
    assert study.runs == 4 and "CasADi is not installed" in study.notes[0]
    assert "parameter set `simulation` for predictive" in study.notes[1]
    rows = result.data["rear-mpc"]["runs"]
    assert {row["controller"] for row in rows} == {"predictive"}
    report = open(result.report, encoding="utf-8").read()
    assert "CasADi is not installed" in report
    assert "– With the implement at the rear the MPC fails to converge" in report


def test_the_report_says_why_and_what_the_simulation_gains_give(tmp_path):
    from hitchtrack.experiments.studies import paper
    from hitchtrack.reports import reproduce as module

    result = module.reproduce(tmp_path, only=["mounts"], figures=False)
    study = result.data["mounts"]
    field_rows = study["runs"]
    simulation_rows = study["alternative_parameter_set"]["runs"]
    assert [row["mount"] for row in simulation_rows] == [row["mount"] for row in field_rows]
    assert all(a["params"] != b["params"] for a, b in zip(field_rows, simulation_rows))

    def counts(data):
        numbers = [number for number in paper.PAPER_NUMBERS if number.study == "mounts"]
        agree = 0
        for number in numbers:
            row = paper.find_row(data["runs"], number.select)
            agree += paper.agrees(paper.metric_value(row, number.metric), number.value)
        checks = paper.check_claims("mounts", data)
        return agree, len(numbers), sum(c.holds is True for _, c in checks), len(checks)

    agree, numbers, hold, claims = counts({"runs": simulation_rows})
    field_agree, _, field_hold, _ = counts(study)
    report = open(result.report, encoding="utf-8").read()
    assert result.summary().startswith(f"1 study, {4 + 4} runs in ")
    summary = report.split("## mounts")[0]
    assert "- Why: the experiment studies (mounts) run the paper's *experimental* gains" in summary
    assert (f"(`--params simulation`) the same studies give {agree} of {numbers} numbers and "
            f"{hold} of {claims} claims (`field`: {field_agree} of {numbers} and {field_hold} "
            f"of {claims})") in summary.replace("\n", " ")
