"""The README's quick start: two commands, and CI runs the second one verbatim."""

from __future__ import annotations

import pathlib
import re

import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _quick_start_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [block.strip() for block in re.findall(r"```bash\n(.*?)```", section, re.S)]


def test_the_quick_start_has_two_commands_and_ci_runs_the_second():
    commands = _quick_start_commands()
    assert len(commands) == 2 and all("\n" not in command for command in commands)
    ci = [line for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
          if line and not line.startswith("#") and not line.startswith(("set ", "cd "))]
    assert ci == [commands[1]]


def test_the_test_command_installs_the_plugin_it_runs_with():
    # ``-n`` (tests on every CPU) needs pytest-xdist from the extras the command installs.
    command = _quick_start_commands()[1]
    extras = re.search(r'-e "\.\[([^\]]*)\]"', command)
    assert extras is not None and " -n " in f"{command} "
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    optional = project["optional-dependencies"]
    installed = [requirement for name in extras.group(1).split(",")
                 for requirement in optional[name]]
    assert any(requirement.startswith("pytest-xdist") for requirement in installed)
