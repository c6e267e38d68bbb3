"""The robustness study's rows and targets, on hand-made runs (no simulation)."""

from __future__ import annotations

import math

import pytest

from hitchtrack.experiments.studies.robustness import (
    ADAPTIVE,
    VARIANTS,
    RobustnessRun,
    RobustnessStudy,
    Variant,
    format_robustness_table,
    robustness_targets,
    study_variants,
)
from hitchtrack.params import MOUNTS
from hitchtrack.robots import NOMINAL_ROBOT


def _study(adaptive: dict[str, float], predictive: float = 0.2,
           identified: float = 0.0205, true: float = 0.02,
           status: str = "completed") -> RobustnessStudy:
    runs = []
    for robot in range(2):
        for mount in MOUNTS:
            for path in ("validation", "E02"):
                for variant, worst in ((ADAPTIVE, adaptive[mount]), ("predictive", predictive),
                                       ("preview-identified", identified),
                                       ("preview-true", true)):
                    runs.append(RobustnessRun(robot, variant, path, mount,
                                              status if variant == ADAPTIVE else "completed",
                                              worst * (1 + robot), 0.005 * (1 + robot)))
    return RobustnessStudy((NOMINAL_ROBOT,) * 2, (NOMINAL_ROBOT,) * 2, 0,
                           (ADAPTIVE, "preview-identified", "preview-true", "predictive"),
                           ("validation", "E02"), tuple(runs))


def _targets(study: RobustnessStudy) -> dict[str, bool]:
    return {target.name.split(":")[0]: target.met for target in robustness_targets(study)}


def test_the_summary_counts_the_runs_and_orders_its_percentiles():
    study = _study(dict.fromkeys(MOUNTS, 0.01))
    rows = study.summary()
    assert len(rows) == 4 * len(MOUNTS)
    for row in rows:
        assert row.runs == 4 and row.completed == 4
        for spread in (row.worst, row.median):
            assert spread[0] <= spread[1] <= spread[2]
    row = rows[0]
    # Worst transitions 0.01 (robot 0, two paths) and 0.02 (robot 1, two paths).
    assert row.worst[0] == pytest.approx(0.015) and row.worst[2] == pytest.approx(0.02)
    assert row.worst[1] == pytest.approx(0.01 + 0.95 * 0.01, rel=0.05)


def test_the_targets_are_met_when_the_numbers_are_and_missed_otherwise():
    good = _targets(_study(dict.fromkeys(MOUNTS, 0.01)))
    assert all(good.values()) and len(good) == 4 + 3
    # One mount over the max; the others fine.
    bad = _targets(_study({**dict.fromkeys(MOUNTS, 0.01), "RR": 0.04}))
    assert not bad[f"{ADAPTIVE} RR"] and bad[f"{ADAPTIVE} FL"]
    # Not half the predictive law's any more.
    assert not _targets(_study(dict.fromkeys(MOUNTS, 0.01), predictive=0.015))[ADAPTIVE]
    # A run that did not complete.
    assert not _targets(_study(dict.fromkeys(MOUNTS, 0.01),
                               status="diverged"))[f"{ADAPTIVE} completes every run"]
    # The identified model within 3 mm of the true one but 12 % off: still within.
    assert _targets(_study(dict.fromkeys(MOUNTS, 0.01), identified=0.0112,
                           true=0.01))["preview-identified"]
    # 20 mm off a 0.1 m run: beyond both 10 % and 3 mm.
    assert not _targets(_study(dict.fromkeys(MOUNTS, 0.01), identified=0.12,
                               true=0.1))["preview-identified"]


def test_the_table_prints_ok_and_slow_lines_and_the_json_has_every_run():
    study = _study({**dict.fromkeys(MOUNTS, 0.01), "FL": 0.05})
    table = format_robustness_table(study)
    assert "[OK] " in table and "[SLOW] " in table and "nan" not in table
    document = study.to_json()
    assert len(document["runs"]) == len(study.runs)
    assert RobustnessRun.from_json(document["runs"][0]) == study.runs[0]
    assert {row["variant"] for row in document["rows"]} == set(study.variants)


def test_the_variants_are_registry_names_and_unregistered_ones_are_left_out():
    chosen = study_variants()
    from hitchtrack.controllers.registry import CONTROLLERS

    assert all(variant.controller in CONTROLLERS for variant in chosen)
    assert (ADAPTIVE in CONTROLLERS) == any(v.label == ADAPTIVE for v in chosen)
    assert {v.label for v in VARIANTS} >= {"preview", "preview-identified", "preview-true",
                                            "predictive", "backstepping", "lateral-servoing",
                                            "stanley"}
    with pytest.raises(ValueError, match="unknown controllers"):
        study_variants(["preview", "nope"])
    with pytest.raises(ValueError, match="model"):
        Variant("x", "preview", "guessed")
    assert math.isnan(_study(dict.fromkeys(MOUNTS, math.nan)).summary()[0].worst[0])


@pytest.mark.parametrize(("arguments", "message"), [
    (["--study", "robustness", "--gnss-noise", "0.02", "0.0035"],
     "--gnss-noise does not apply to --study robustness"),
    (["--study", "robustness", "--terrain", "damp-grass"],
     "--terrain does not apply to --study robustness"),
    (["--study", "limit", "--robots", "3"], "--robots applies to --study robustness only"),
    (["--study", "horizon", "--robots", "3"], "--robots applies to --study robustness only"),
    (["--robots", "3"], "--robots applies to --study runs only"),
])
def test_options_that_do_not_apply_to_the_robustness_study_are_errors(arguments, message,
                                                                       tmp_path, capsys):
    from hitchtrack.cli import main

    assert main(["compare", *arguments, "--out", str(tmp_path), "--quiet"]) != 0
    assert message in capsys.readouterr().err


def test_the_adaptive_controller_joins_the_study_once_registered():
    from hitchtrack.controllers.preview import PREVIEW_KERNEL
    from hitchtrack.controllers.registry import CONTROLLERS, register, unregister

    added = ADAPTIVE not in CONTROLLERS
    if added:  # until the adapting controller is merged, a stand-in under its name
        register(ADAPTIVE, PREVIEW_KERNEL)
    try:
        labels = [variant.label for variant in study_variants()]
        assert labels.index(ADAPTIVE) == 1 and labels[0] == "preview"
    finally:
        if added:
            unregister(ADAPTIVE)
    assert (ADAPTIVE in [variant.label for variant in study_variants()]) == (not added)
