"""Property tests: any mutation of a valid path file reads as paths or as a clear PathError.

The 10⁴-files-per-format run is ``benchmarks/fuzz_paths.py``; these keep a modest number of
examples per format so that they stay fast.
"""

from __future__ import annotations

import io
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hitchtrack.paths import PathError
from hitchtrack.testing.path_fuzz import FUZZ_FORMATS, MUTATIONS, mutate, read_outcome, seed_file

EXAMPLES = 60


def _stream(data: bytes, format: str) -> io.BytesIO:
    stream = io.BytesIO(data)
    stream.name = f"fuzzed{FUZZ_FORMATS[format]}"
    return stream


@pytest.mark.parametrize("format", sorted(FUZZ_FORMATS))
def test_seed_files_are_valid(format: str) -> None:
    rng = random.Random(11)
    for _ in range(5):
        outcome, detail = read_outcome(_stream(seed_file(format, rng), format))
        assert outcome == "path", detail


@pytest.mark.parametrize("format", sorted(FUZZ_FORMATS))
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rng=st.randoms(use_true_random=False), names=st.lists(
    st.sampled_from(sorted(MUTATIONS)), min_size=1, max_size=3))
def test_mutated_files_give_paths_or_clear_errors(format: str, rng: random.Random,
                                                  names: list[str]) -> None:
    data = seed_file(format, rng)
    for name in names:
        data = MUTATIONS[name](data, format, rng)
    outcome, detail = read_outcome(_stream(data, format))
    assert outcome in ("path", "error"), detail


@pytest.mark.parametrize("format", sorted(FUZZ_FORMATS))
@settings(max_examples=EXAMPLES, deadline=None)
@given(data=st.binary(max_size=400))
def test_arbitrary_bytes_give_clear_errors(format: str, data: bytes) -> None:
    outcome, detail = read_outcome(_stream(data, format))
    assert outcome in ("path", "error"), detail


@settings(max_examples=EXAMPLES, deadline=None)
@given(text=st.text(alphabet=st.sampled_from(list('0123456789.,-eE \nlatonxy#{}[]":<>/NaIf')),
                    max_size=200),
       format=st.sampled_from(sorted(FUZZ_FORMATS)))
def test_near_miss_text_gives_clear_errors(text: str, format: str) -> None:
    outcome, detail = read_outcome(_stream(text.encode(), format))
    assert outcome in ("path", "error"), detail


def test_read_outcome_tells_a_crash_from_a_clear_error(monkeypatch) -> None:
    import hitchtrack.io.path_files as path_files

    def broken(file, **_):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(path_files, "read_paths", broken)
    assert read_outcome(_stream(b"", "csv")) == ("crash", "ZeroDivisionError: boom")

    def anonymous(file, **_):
        raise PathError("no file named")

    monkeypatch.setattr(path_files, "read_paths", anonymous)
    assert read_outcome(_stream(b"", "csv"))[0] == "crash"


def test_mutate_changes_the_file() -> None:
    rng = random.Random(4)
    seed = seed_file("geojson", rng)
    assert sum(mutate(seed, "geojson", rng) != seed for _ in range(20)) >= 15
