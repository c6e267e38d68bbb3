"""The experiments modules import each other without a circle, and each imports on its own."""

from __future__ import annotations

import ast
import pathlib
import subprocess
import sys

import pytest

import hitchtrack.experiments

PACKAGE = "hitchtrack.experiments"
FOLDER = pathlib.Path(hitchtrack.experiments.__file__).parent
MODULES = sorted(f"{PACKAGE}.{file.stem}" for file in FOLDER.glob("*.py")
                 if file.stem != "__init__")


def _imported_experiments_modules(module: str) -> set[str]:
    """The experiments modules ``module`` imports, at its top or inside functions."""
    file = FOLDER / f"{module.rsplit('.', 1)[1]}.py"
    imported = set()
    for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # ``from package import submodule`` imports the submodule too.
            names = [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
        else:
            continue
        imported.update(name for name in names if name in MODULES or name == PACKAGE)
    return imported


def test_the_experiments_modules_form_no_import_circle():
    graph = {module: _imported_experiments_modules(module) for module in MODULES}
    for module, imported in graph.items():
        # The package's __init__ imports its submodules: importing it back is a circle.
        assert PACKAGE not in imported, f"{module} imports {PACKAGE} itself"
    finished: set[str] = set()

    def visit(module: str, stack: tuple[str, ...]) -> None:
        if module in stack:
            circle = " -> ".join((*stack[stack.index(module):], module))
            pytest.fail(f"import circle: {circle}")
        if module in finished:
            return
        for imported in sorted(graph[module]):
            visit(imported, (*stack, module))
        finished.add(module)

    for module in MODULES:
        visit(module, ())


def test_the_parameter_sets_sit_below_the_registry_and_the_tuning():
    assert _imported_experiments_modules(f"{PACKAGE}.parameter_sets") == set()


@pytest.mark.slow
@pytest.mark.parametrize("module", MODULES)
def test_each_experiments_module_imports_alone(module):
    completed = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True,
                               text=True, timeout=120, check=False)
    assert completed.returncode == 0, completed.stderr
