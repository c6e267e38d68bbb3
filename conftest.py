"""Collection rules for the whole suite: the tests and the doctests of ``src/hitchtrack``.

``pyproject.toml`` runs the docstring examples with ``--doctest-modules``. Examples of modules
that need an optional dependency get that extra's marker and are skipped, not failed, when the
dependency is missing: the module itself imports without it (the import happens when the
solver is built), so only its examples need it.
"""

from __future__ import annotations

import importlib

import pytest

#: Module whose docstring examples need an optional dependency → (dependency, marker).
OPTIONAL_EXAMPLES = {"hitchtrack.controllers.mpc": ("casadi", "mpc"),
                     "hitchtrack.wire.gnss": ("pynmeagps", "robot")}


def _importable(module: str) -> bool:
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark (and skip without their dependency) the doctests listed in OPTIONAL_EXAMPLES."""
    for item in items:
        example = getattr(item, "dtest", None)  # set on doctest items only
        if example is None:
            continue
        module = example.globs.get("__name__", "")
        if module not in OPTIONAL_EXAMPLES:
            continue
        dependency, marker = OPTIONAL_EXAMPLES[module]
        item.add_marker(getattr(pytest.mark, marker))
        if not _importable(dependency):
            item.add_marker(pytest.mark.skip(
                reason=f"needs the optional {dependency} (pip install hitchtrack[{marker}])"))
