"""The scalar-kernel machinery behind the laws: one source, three evaluations."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from hitchtrack.laws import _numeric
from hitchtrack.laws.offset import implement_error_kernel


def test_vectorised_twin_equals_the_scalar_kernel_entry_by_entry(rng):
    values = rng.uniform(-1.0, 1.0, size=(5, 64))
    values[2] *= 0.05  # curvatures within H5 for the offsets below
    twin = _numeric.vectorised(implement_error_kernel)
    arrays = twin(*values)
    scalars = [implement_error_kernel(*column) for column in values.T.tolist()]
    np.testing.assert_array_equal(arrays, scalars)


def test_only_registered_kernels_are_vectorised():
    with pytest.raises(ValueError, match="not a registered"):
        _numeric.vectorised(math.hypot)


def test_source_tag_changes_when_a_tagged_file_changes(tmp_path):
    file = tmp_path / "some_kernels.py"
    file.write_text("def f(x):\n    return x + 1.0\n")
    spec = importlib.util.spec_from_file_location("some_kernels", file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    before = _numeric.source_tag(module)
    assert before == _numeric.source_tag(module)
    file.write_text("def f(x):\n    return x + 2.0\n")
    assert _numeric.source_tag(module) != before


def test_tagged_copy_keeps_behaviour_and_renames():
    copy = _numeric.tagged_copy(implement_error_kernel, "abc")
    assert copy.__qualname__.endswith("_abc")
    assert implement_error_kernel.__qualname__ == "implement_error_kernel"
    assert copy(0.1, 0.2, 0.05, 2.0, 0.5) == implement_error_kernel(0.1, 0.2, 0.05, 2.0, 0.5)
