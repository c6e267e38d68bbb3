"""The preview step-cost benchmark's logic (benchmarks/bench_preview.py): no timed assertion.

The percentile summary against closed-form order statistics, the OK / SLOW boundaries, the
lap-and-reset replay of the timing loop, and a tiny run writing its JSON.
"""

from __future__ import annotations

import gc
import json
import pathlib
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hitchtrack.params import MOUNTS

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))

import bench_preview

#: Percentiles of a sorted uniform grid are exact up to floating-point rounding [µs].
ROUNDING = 1e-9


def test_summary_of_a_uniform_grid_is_its_order_statistics():
    # 0, 1, ..., 1000 µs (in ns), shuffled: with linear interpolation the q-th percentile of
    # 1001 equally spaced values is the value at index q/100 · 1000, i.e. 10·q µs.
    samples = np.random.default_rng(3).permutation(np.arange(1001) * 1000)
    summary = bench_preview.summarize(samples.tolist())
    assert summary["steps"] == 1001
    assert summary["median_us"] == pytest.approx(500.0, abs=ROUNDING)
    assert summary["p99_us"] == pytest.approx(990.0, abs=ROUNDING)
    assert summary["p999_us"] == pytest.approx(999.0, abs=ROUNDING)
    assert summary["max_us"] == pytest.approx(1000.0, abs=ROUNDING)
    assert summary["tail_ratio"] == pytest.approx(999.0 / 500.0, rel=ROUNDING)
    assert tuple(summary) == bench_preview.SUMMARY_KEYS


def test_summary_interpolates_between_two_samples():
    # Two samples a < b: the q-th percentile is a + (b − a)·q/100.
    summary = bench_preview.summarize([10_000, 20_000])
    assert summary["median_us"] == pytest.approx(15.0, abs=ROUNDING)
    assert summary["p99_us"] == pytest.approx(19.9, abs=ROUNDING)
    assert summary["p999_us"] == pytest.approx(19.99, abs=ROUNDING)


@given(st.lists(st.integers(min_value=1, max_value=10**9), min_size=1, max_size=300))
def test_summary_is_ordered(samples):
    summary = bench_preview.summarize(samples)
    assert min(samples) / 1e3 <= summary["median_us"] <= summary["p99_us"]
    assert summary["p99_us"] <= summary["p999_us"] <= summary["max_us"] == max(samples) / 1e3
    assert summary["tail_ratio"] == summary["p999_us"] / summary["median_us"]


def test_summary_of_no_samples_is_an_error():
    with pytest.raises(ValueError, match="no samples"):
        bench_preview.summarize([])


@pytest.mark.parametrize(("median", "tail", "median_ok", "tail_ok"), [
    (50.0, 150.0, True, True),      # both targets met exactly
    (50.001, 60.0, False, True),
    (20.0, 60.001, True, False),
])
def test_verdicts_at_the_targets(median, tail, median_ok, tail_ok):
    assert bench_preview.MEDIAN_TARGET_US == 50.0
    assert bench_preview.TAIL_FACTOR == 3.0
    assert bench_preview.verdicts({"median_us": median, "p999_us": tail}) == {
        "median_ok": median_ok, "tail_ok": tail_ok}


def test_timing_loop_replays_laps_with_a_reset_before_each():
    calls: list[object] = []
    resets: list[int] = []

    def step(value):
        calls.append(value)
        return SimpleNamespace(status="odd" if value % 2 else "even")

    wall, cpu, statuses = bench_preview.time_calls(step, [(1,), (2,), (3,)], 7,
                                                   lambda: resets.append(len(calls)))
    assert calls == [1, 2, 3, 1, 2, 3, 1]
    assert resets == [0, 3, 6]  # before each lap, none after the last call
    assert len(wall) == len(cpu) == 7
    assert all(v >= 0 for v in wall + cpu)
    assert statuses == {"odd": 5, "even": 2}
    assert gc.isenabled()


def test_timing_loop_enables_the_collector_again_after_an_error():
    def step(value):
        raise RuntimeError("law failed")

    with pytest.raises(RuntimeError):
        bench_preview.time_calls(step, [(1,)], 3, lambda: None)
    assert gc.isenabled()


def _check_row(row, steps):
    assert set(bench_preview.SUMMARY_KEYS) <= set(row)
    assert row["steps"] == steps
    assert set(bench_preview.SUMMARY_KEYS) <= set(row["cpu"])
    assert sum(row["statuses"].values()) == steps
    assert 0.0 < row["median_us"] <= row["p99_us"] <= row["p999_us"] <= row["max_us"]


@pytest.mark.slow
def test_a_run_without_the_mpc_writes_its_numbers(tmp_path):
    out = tmp_path / "numbers.json"
    bench_preview.main(["--steps", "30", "--mpc-steps", "0", "--mounts", "RR",
                        "--json", str(out)])
    numbers = json.loads(out.read_text(encoding="utf-8"))
    assert numbers["gc_disabled_during_timing"] is True
    assert numbers["clock"] == "time.perf_counter_ns"
    assert list(numbers["mounts"]) == ["RR"]
    rows = numbers["mounts"]["RR"]
    assert rows["mpc.step"] is None and rows["speedup"] is None
    for name in ("tracker+preview", "preview.step", "tracker+preview-adaptive",
                 "preview-adaptive.step"):
        _check_row(rows[name], 30)
    assert rows["tracker+preview-adaptive"]["median_ok"] == (
        rows["tracker+preview-adaptive"]["median_us"] <= bench_preview.ADAPTIVE_MEDIAN_TARGET_US)
    # One observation per recorded tick: the tracker ran the law on every tick of the run.
    assert rows["observations"] == rows["recording_ticks"] > 30


@pytest.mark.slow
@pytest.mark.mpc
def test_a_small_run_writes_valid_json_with_every_mount_and_row(tmp_path):
    pytest.importorskip("casadi")
    out = tmp_path / "numbers.json"
    bench_preview.main(["--steps", "50", "--mpc-steps", "5", "--json", str(out)])
    numbers = json.loads(out.read_text(encoding="utf-8"))
    assert numbers["steps"] == 50 and numbers["mpc_steps"] == 5
    assert numbers["mpc_preset"] == "expe3-actuator"
    assert numbers["targets"] == {"median_us": 50.0, "tail_factor": 3.0}
    assert list(numbers["mounts"]) == list(MOUNTS)
    for rows in numbers["mounts"].values():
        _check_row(rows["tracker+preview"], 50)
        _check_row(rows["preview.step"], 50)
        _check_row(rows["mpc.step"], 5)
        for name in ("tracker+preview", "preview.step"):
            assert isinstance(rows[name]["median_ok"], bool)
            assert isinstance(rows[name]["tail_ok"], bool)
            assert rows["speedup"][name] == pytest.approx(
                rows["mpc.step"]["median_us"] / rows[name]["median_us"])
