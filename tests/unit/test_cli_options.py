"""The options several sub-commands share: the implement choice and the path options."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import quad

from hitchtrack.cli import main

# The loop: a prolate trochoid x = R t - d sin t, y = R - d cos t, t in [-pi, pi], with
# R = 2.5 m, d = 10 m. It crosses itself once, at t = ±t* where sin t* / t* = R / d.
ROLLING_RADIUS = 2.5  # [m]
TRACING_RADIUS = 10.0  # [m]
LENGTH_TOLERANCE = 0.5  # [m]: the path is a smoothed fit of 121 points of the curve


def _loop_length() -> float:
    """Arc length of the trochoid over one period [m]: ∫ |r'(t)| dt."""
    length, _ = quad(lambda t: np.hypot(ROLLING_RADIUS - TRACING_RADIUS * np.cos(t),
                                        TRACING_RADIUS * np.sin(t)), -np.pi, np.pi)
    return float(length)


@pytest.fixture
def loop(tmp_path) -> str:
    """A CSV path file (x,y in metres) of the self-crossing loop."""
    t = np.linspace(-np.pi, np.pi, 121)
    x = ROLLING_RADIUS * t - TRACING_RADIUS * np.sin(t)
    y = ROLLING_RADIUS - TRACING_RADIUS * np.cos(t)
    file = tmp_path / "loop.csv"
    file.write_text("x,y\n" + "".join(f"{a:.4f},{b:.4f}\n" for a, b in zip(x, y, strict=True)),
                    encoding="utf-8")
    return str(file)


# Each command that reads path files, and what it says once the loop is read with
# --allow-crossings (None: the command succeeds). The later errors are cheap stand-ins for a
# whole run: they come after the paths are read.
PATH_COMMANDS = [
    (["paths", "--set", "LOOP"], None),
    (["simulate", "--controller", "backstepping", "--mount", "FL", "--path", "LOOP", "--quiet"],
     None),
    (["check", "--path", "LOOP", "--mount", "FL", "--no-drive"], None),
    (["sweep", "--controller", "backstepping", "--mount", "FL", "--paths", "LOOP",
      "--seeds", "0.5"], "expected whole numbers"),
    (["bound", "--path", "LOOP", "--mount", "FL", "--node-spacing", "0"], "node_spacing"),
    (["evaluate", "OUT/missing.csv", "--path", "LOOP", "--mount", "FL"], "no such log"),
    (["compare", "--study", "speed", "--training-paths", "LOOP", "--paths", "OUT/nowhere.csv",
      "--out", "OUT"], "nowhere.csv' is neither a path set"),
]


def _arguments(template: list[str], loop: str, out: str) -> list[str]:
    return [loop if item == "LOOP" else item.replace("OUT", out) for item in template]


@pytest.mark.parametrize(("template", "after_reading"), PATH_COMMANDS,
                         ids=[template[0] for template, _ in PATH_COMMANDS])
def test_a_self_crossing_path_file_needs_allow_crossings(template, after_reading, loop,
                                                         tmp_path, capsys):
    arguments = _arguments(template, loop, str(tmp_path))
    assert main(arguments) == 2
    refused = capsys.readouterr().err
    assert "loop.csv" in refused and "crosses itself" in refused
    status = main([*arguments, "--allow-crossings"])
    error = capsys.readouterr().err
    assert "crosses itself" not in error
    if after_reading is None:
        assert status == 0, error
    else:
        assert status == 2 and after_reading in error


def test_the_loop_read_with_allow_crossings_has_the_trochoid_length(loop, tmp_path):
    described = tmp_path / "paths.json"
    assert main(["paths", "--set", loop, "--allow-crossings", "--json", str(described)]) == 0
    (path,) = json.loads(described.read_text(encoding="utf-8"))["paths"]
    assert path["name"] == "loop"
    assert path["length"] == pytest.approx(_loop_length(), abs=LENGTH_TOLERANCE)


def test_overlaps_stay_errors_with_allow_crossings(tmp_path, capsys):
    back = tmp_path / "back.csv"
    back.write_text("x,y\n0,0\n10,0\n10,5\n5,5\n5,0\n2,0\n", encoding="utf-8")
    assert main(["paths", "--set", str(back), "--allow-crossings"]) == 2
    assert "runs over itself" in capsys.readouterr().err


# -- --mount | --implement ----------------------------------------------------------------------

REQUIRING_THE_IMPLEMENT = [
    ["simulate", "--controller", "backstepping"],
    ["check", "--path", "validation"],
    ["bound", "--path", "validation"],
]


@pytest.mark.parametrize("arguments", REQUIRING_THE_IMPLEMENT, ids=lambda item: item[0])
def test_the_implement_is_required_once(arguments, capsys):
    with pytest.raises(SystemExit) as missing:
        main(arguments)
    assert missing.value.code == 2
    assert "one of the arguments --mount --implement is required" in capsys.readouterr().err
    with pytest.raises(SystemExit) as both:
        main([*arguments, "--mount", "FL", "--implement", "2", "0.5"])
    assert both.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_a_mount_name_in_any_case_is_its_implement_point(capsys):
    reports = []
    for implement in (["--mount", "rr"], ["--implement", "-2", "-0.5"]):
        assert main(["check", "--path", "validation", "--no-drive", *implement]) == 0
        reports.append(capsys.readouterr().out)
    assert reports[0] == reports[1]
    assert "implement (-2, -0.5) m" in reports[0]
