"""Shared fixtures and named tolerances for the hitchtrack test suite."""

from __future__ import annotations

import numpy as np
import pytest

#: Tolerance for exact identities (closed-form against closed-form) [m or rad].
EXACT = 1e-9
#: Tolerance for results that depend on a discretisation (integration step, sampling) [m or rad].
DISCRETE = 1e-3


def nonblank_lines(file: str) -> int:
    """How many non-blank lines ``file`` has (e.g. the runs in a checkpoint)."""
    with open(file, encoding="utf-8") as stream:
        return sum(1 for line in stream if line.strip())


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded random generator, so that every test run sees the same numbers."""
    return np.random.default_rng(20261214)


@pytest.fixture(autouse=True, scope="session")
def registry_left_as_found():
    """No test leaves a controller registered (the registry is global state)."""
    from hitchtrack.controllers.registry import CONTROLLER_LABELS, CONTROLLERS

    before = (dict(CONTROLLERS), dict(CONTROLLER_LABELS))
    yield
    assert (dict(CONTROLLERS), dict(CONTROLLER_LABELS)) == before, "a test changed the registry"
