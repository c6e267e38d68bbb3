"""Layers read one way: no module imports a higher layer, no import circle, each imports alone.

Every ``import`` statement of every module of ``src/hitchtrack`` counts, at the top of a file
or inside a function (an ``ast`` walk): a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
import os
import pathlib
import subprocess
import sys
from functools import cache

import pytest

import hitchtrack

ROOT = "hitchtrack"
FOLDER = pathlib.Path(hitchtrack.__file__).parent

#: The packages (and top-level modules) of hitchtrack, bottom to top. A module may import its
#: own layer and the layers below it, never one above. The name ``""`` is the root package
#: (its ``__init__``, the version). A package's ``__init__`` belongs to the package's own layer
#: (so ``hitchtrack.experiments`` may re-export its registry but not its studies).
LAYERS = (
    "",
    # numba in one place (every compiled kernel), then the angle helpers it compiles.
    "_compiled",
    "_angles",
    "_validation",
    "types",
    "params",
    # One description of a robot (plant or model), its files and populations.
    "robots",
    "geodesy",
    "laws",
    "models",
    "observers",
    "paths",
    # Input formats: paths, pose logs (they build paths.Path, so they sit above paths).
    "io",
    "controllers",
    "runtime",
    "simulation",
    # On the robot's wires: GNSS and steering-board protocols, the drive loop, robot-sim.
    "wire",
    # experiments: its package docstring, then analyses < running < studies.
    "experiments",
    "experiments.analyses",
    "experiments.running",
    "experiments.studies",
    "plots",
    # Tables, JSON, the reproduce report; it writes figures with plots.
    "reports",
    # Contract checkers and the path fuzzer, for tests: nothing in the library imports them.
    "testing",
    # The argument parsers, then the commands that call the library.
    "cli_options",
    "cli_common",
    "cli_robot",
    "cli_studies",
    "cli",
)


def _module_name(file: pathlib.Path) -> str:
    parts = file.relative_to(FOLDER.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


#: Every module of the package, by name, and its file.
FILES = {_module_name(file): file for file in sorted(FOLDER.rglob("*.py"))}
MODULES = sorted(FILES)


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS` of the longest layer name that ``module`` lies in."""
    relative = module[len(ROOT) + 1:] if module != ROOT else ""
    best = 0 if relative == "" else None
    for index, name in enumerate(LAYERS):
        if name and (relative == name or relative.startswith(name + ".")):
            if best is None or len(name) > len(LAYERS[best]):
                best = index
    if best is None:
        raise AssertionError(f"{module} lies in no layer: add its package to LAYERS")
    return best


@cache
def imports_of(module: str) -> frozenset[str]:
    """The hitchtrack modules ``module`` imports anywhere in its file (top or functions)."""
    file = FILES[module]
    package = module if file.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"), str(file))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            # ``from package import submodule`` imports the submodule (and, like ``import
            # package.submodule``, the package only as its parent); ``from module import
            # name`` imports the module.
            names = [f"{source}.{alias.name}" if f"{source}.{alias.name}" in FILES else source
                     for alias in node.names]
        else:
            continue
        found.update(name for name in names if name in FILES and name != module)
    return frozenset(found)


def _circle(graph: dict[str, frozenset[str]]) -> list[str] | None:
    """One circle of ``graph`` (node → nodes it imports), or ``None``."""
    finished: set[str] = set()
    for start in sorted(graph):
        if start in finished:
            continue
        stack = [(start, iter(sorted(graph[start])))]
        on_stack = [start]
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                stack.pop()
                on_stack.pop()
                finished.add(node)
            elif child in on_stack:
                return [*on_stack[on_stack.index(child):], child]
            elif child not in finished:
                stack.append((child, iter(sorted(graph[child]))))
                on_stack.append(child)
    return None


def test_the_layer_list_names_real_packages():
    for name in LAYERS[1:]:
        assert f"{ROOT}.{name}" in FILES, f"LAYERS names {name!r}, which is not a module"
    for module in MODULES:
        layer_of(module)  # raises for a module outside every layer


def test_no_module_imports_a_higher_layer():
    upward = [f"{module} ({LAYERS[layer_of(module)] or ROOT}) imports {imported} "
              f"({LAYERS[layer_of(imported)]})"
              for module in MODULES for imported in sorted(imports_of(module))
              if layer_of(imported) > layer_of(module)]
    assert not upward, "imports against the layers:\n" + "\n".join(upward)


def test_no_import_circle_between_files():
    circle = _circle({module: imports_of(module) for module in MODULES})
    assert circle is None, "import circle: " + " -> ".join(circle or [])


def _package_of(module: str) -> str:
    """The layer (package or top-level module) holding ``module``."""
    return LAYERS[layer_of(module)] or ROOT


def test_no_import_circle_between_packages():
    graph: dict[str, set[str]] = {}
    for module in MODULES:
        own = _package_of(module)
        graph.setdefault(own, set()).update(
            _package_of(imported) for imported in imports_of(module)
            if _package_of(imported) != own)
    circle = _circle({name: frozenset(targets) for name, targets in graph.items()})
    assert circle is None, "package import circle: " + " -> ".join(circle or [])


def test_the_input_formats_import_no_study_nor_report():
    above = ("experiments", "simulation", "controllers", "runtime", "reports", "plots", "cli")
    wrong = [f"{module} imports {imported}" for module in MODULES
             if module.startswith(f"{ROOT}.io") for imported in sorted(imports_of(module))
             if imported.startswith(tuple(f"{ROOT}.{name}" for name in above))]
    assert not wrong, "\n".join(wrong)


@pytest.mark.slow
def test_only_the_plots_import_matplotlib():
    wrong = []
    for module in MODULES:
        if module.startswith(f"{ROOT}.plots"):
            continue
        tree = ast.parse(FILES[module].read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([alias.name for alias in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            wrong += [f"{module} imports {name}" for name in names
                      if name.split(".")[0] == "matplotlib"]
    assert not wrong, "\n".join(wrong)


def test_the_checker_finds_an_upward_import_and_a_circle(tmp_path):
    """The checks above can fail: an upward import and a two-file circle are caught."""
    assert layer_of(f"{ROOT}.io.logs") < layer_of(f"{ROOT}.experiments.analyses.evaluate")
    assert layer_of(f"{ROOT}.experiments") < layer_of(f"{ROOT}.experiments.analyses.metrics")
    assert layer_of(ROOT) == 0
    assert _circle({"a": frozenset({"b"}), "b": frozenset({"a"})}) == ["a", "b", "a"]
    assert _circle({"a": frozenset({"b"}), "b": frozenset()}) is None


#: Imports each module of argv in a child forked from one interpreter that has loaded only the
#: third-party libraries: each child starts with no hitchtrack module, as a fresh interpreter
#: would, without paying the libraries' start-up once per module. Prints "module<TAB>error"
#: for each module that fails.
_FORKED_IMPORTS = r"""
import os, sys, traceback
import numpy, scipy, scipy.optimize, numba, matplotlib, matplotlib.figure, tqdm
for module in sys.argv[1:]:
    read, write = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(read)
        try:
            __import__(module)
        except BaseException:
            os.write(write, traceback.format_exc().encode())
            os._exit(1)
        os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as stream:
        message = stream.read().decode()
    _, status = os.waitpid(child, 0)
    if status != 0:
        print(module + "\t" + (message or f"exit status {status}").replace("\n", "\\n"))
"""


@pytest.fixture(scope="module")
def import_failures() -> dict[str, str]:
    """Module → traceback of every module that does not import on its own."""
    completed = subprocess.run([sys.executable, "-c", _FORKED_IMPORTS, *MODULES],
                               capture_output=True, text=True, timeout=900, check=False)
    assert completed.returncode == 0, completed.stderr
    failures = {}
    for line in completed.stdout.splitlines():
        module, _, message = line.partition("\t")
        failures[module] = message.replace("\\n", "\n")
    return failures


@pytest.mark.slow
@pytest.mark.parametrize("module", MODULES)
def test_each_module_imports_alone(module, import_failures):
    assert module not in import_failures, import_failures.get(module)


@pytest.mark.slow
def test_the_import_check_catches_a_module_that_does_not_import(tmp_path):
    (tmp_path / "broken_module_for_the_check.py").write_text("import no_such_module_here\n")
    completed = subprocess.run(
        [sys.executable, "-c", _FORKED_IMPORTS, "json", "broken_module_for_the_check"],
        capture_output=True, text=True, timeout=120, check=False,
        env={**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}"
             + os.environ.get("PYTHONPATH", "")})
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.startswith("broken_module_for_the_check\t")
    assert "no_such_module_here" in completed.stdout
