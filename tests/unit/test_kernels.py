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


#: Largest difference allowed between the polynomial forms and libm, in units in the last
#: place of libm's result (each is within about one unit of the true value).
POLY_ULPS = 2.0


def _ulps(value, reference):
    return abs(value - reference) / math.ulp(max(abs(reference), 1e-300))


def test_polynomial_trigonometry_is_within_two_ulps_of_libm(rng):
    from hitchtrack._angles import poly_atan2, poly_cos, poly_sin, poly_sincos

    angles = np.concatenate([rng.uniform(-7.0, 7.0, 4000), rng.uniform(-1e5, 1e5, 1000),
                             rng.uniform(-1e-6, 1e-6, 500), [0.0, -0.0, math.pi, -math.pi,
                                                             0.5 * math.pi, 1e-300]])
    for angle in angles.tolist():
        sine, cosine = poly_sincos(angle)
        assert _ulps(sine, math.sin(angle)) <= POLY_ULPS, angle
        assert _ulps(cosine, math.cos(angle)) <= POLY_ULPS, angle
        assert (poly_sin(angle), poly_cos(angle)) == (sine, cosine)
    scales = rng.choice([1e-6, 1.0, 1e6], size=(2, 3000))
    pairs = rng.standard_normal((2, 3000)) * scales
    for y, x in pairs.T.tolist():
        assert _ulps(poly_atan2(y, x), math.atan2(y, x)) <= POLY_ULPS, (y, x)
    for y, x in ((0.0, 1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 0.0), (1.0, -1.0), (-1.0, -1.0),
                 (math.inf, 1.0), (1.0, math.inf)):
        assert poly_atan2(y, x) == pytest.approx(math.atan2(y, x), rel=1e-15, abs=0.0), (y, x)
    assert math.isnan(poly_atan2(math.nan, 1.0)) and math.isnan(poly_sincos(math.nan)[0])


def test_polynomial_trigonometry_compiled_equals_python(rng):
    import numba

    from hitchtrack._angles import poly_atan2, poly_sincos

    @numba.njit
    def evaluate(values):
        out = np.empty((values.shape[0], 3))
        for k in range(values.shape[0]):
            out[k, 0], out[k, 1] = poly_sincos(values[k])
            out[k, 2] = poly_atan2(values[k], 0.7)
        return out

    values = rng.uniform(-50.0, 50.0, 2000)
    expected = [(*poly_sincos(v), poly_atan2(v, 0.7)) for v in values.tolist()]
    np.testing.assert_array_equal(evaluate(values), np.array(expected))


def test_a_compilation_is_announced_once_and_a_compiled_kernel_not_at_all():
    import io

    import numba

    def first(x):  # type: ignore[no-untyped-def]
        return x + 1.0

    def second(x):  # type: ignore[no-untyped-def]
        return x * 2.0

    told = io.StringIO()
    with _compiled.compile_notice(told):
        assert numba.njit(first)(1.0) == 2.0       # compiled here
        assert numba.njit(second)(1.0) == 2.0      # a second compilation: said already
    assert told.getvalue() == _compiled.COMPILE_NOTICE + "\n"
    quiet = io.StringIO()
    with _compiled.compile_notice(quiet):
        assert numba.njit(first)(3.0) == 4.0       # a new dispatcher: compiled again
    assert quiet.getvalue() == _compiled.COMPILE_NOTICE + "\n"
    outside = numba.njit(second)
    silent = io.StringIO()
    outside(1.0)                                   # compiled before the block
    with _compiled.compile_notice(silent):
        assert outside(2.0) == 4.0                 # already compiled: nothing to say
    assert silent.getvalue() == ""
