"""The scalar-kernel machinery behind the laws: one source, three evaluations."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from hitchtrack import _compiled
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


def _load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_source_tag_follows_the_files_of_the_kernels_a_kernel_calls(tmp_path):
    callee = tmp_path / "callee_kernels.py"
    callee.write_text("def g(x):\n    return x + 1.0\n")
    caller = tmp_path / "caller_kernels.py"
    caller.write_text("import callee_kernels\nfrom callee_kernels import g\n\n"
                      "def f(x):\n    return g(x) + callee_kernels.g(x)\n")
    import sys

    sys.path.insert(0, str(tmp_path))
    try:
        _load(callee, "callee_kernels")
        module = _load(caller, "caller_kernels")
        assert _compiled.reachable_sources(module.f) == sorted([str(callee), str(caller)])
        before = _compiled.source_tag(module.f)
        assert before == _compiled.source_tag(module.f)
        callee.write_text("def g(x):\n    return x + 2.0\n")
        assert _compiled.source_tag(module.f) != before
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("callee_kernels", None)


def test_compiled_copy_keeps_behaviour_and_is_named_after_its_tag():
    kernel = _compiled.compiled(implement_error_kernel)
    tag = _compiled.source_tag(implement_error_kernel)
    assert kernel.py_func.__qualname__ == f"implement_error_kernel_{tag}"
    assert implement_error_kernel.__qualname__ == "implement_error_kernel"
    assert kernel(0.1, 0.2, 0.05, 2.0, 0.5) == pytest.approx(
        implement_error_kernel(0.1, 0.2, 0.05, 2.0, 0.5), rel=1e-15)


def test_a_rebound_kernel_calls_the_function_it_was_given():
    def double(x):
        return 2.0 * x

    _compiled.jitable(double)
    probe = _compiled.rebound(_uses_tick, _tick=double)
    kernel = _compiled.compiled(_wraps, namespace={"_probe": probe}, name="double")
    assert kernel(3.0) == 6.0
    assert str(__file__) in _compiled.reachable_sources(_wraps, {"_probe": probe})


def _uses_tick(x):
    return _tick(x)  # noqa: F821 - bound by rebound()


def _wraps(x):
    return _probe(x)  # noqa: F821 - bound by compiled(namespace=...)


def test_the_tag_covers_the_modules_a_kernel_reads_constants_from():
    # The predictive tick calls nothing of controllers/kernel.py, but reads its observation
    # indices (compiled in as constants): editing them must recompile the tick.
    import hitchtrack.controllers.kernel as protocol
    from hitchtrack.controllers.offset_point import predictive_tick

    assert protocol.__file__ in _compiled.reachable_sources(predictive_tick)
