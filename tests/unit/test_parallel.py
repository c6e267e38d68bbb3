"""run_tasks (hitchtrack.experiments.running.parallel): chunks, order, checkpoint resume."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from hitchtrack.experiments.running import parallel
from hitchtrack.experiments.running.parallel import (
    MAX_DEFAULT_CHUNK_SIZE,
    default_chunk_size,
    run_tasks,
)

TASKS = list(range(10))


def _square(task: int) -> int:
    return task * task


def _squares(chunk: list[int]) -> list[int]:
    return [task * task for task in chunk]


def _slow_first_square(task: int) -> int:
    # The first tasks take longest, so they complete last.
    time.sleep(0.02 * (len(TASKS) - task))
    return task * task


def _count_call(directory: pathlib.Path, value: int) -> None:
    with open(directory / f"calls-{value}", "a", encoding="utf-8") as stream:
        stream.write("x")


def _calls(directory: pathlib.Path, value: int) -> int:
    file = directory / f"calls-{value}"
    return len(file.read_text()) if file.exists() else 0


def _flaky(task: tuple[int, str, int]) -> int:
    """Square ``value``; raise the first time it is called for ``fail_on``."""
    value, directory, fail_on = task
    _count_call(pathlib.Path(directory), value)
    marker = pathlib.Path(directory) / "failed"
    if value == fail_on and not marker.exists():
        marker.touch()
        raise RuntimeError(f"interrupted at task {value}")
    return value * value


def _slow_flaky(task: tuple[int, str, int]) -> int:
    if task[0] != task[2]:
        time.sleep(0.1)
    return _flaky(task)


def _flaky_chunk(chunk: list[tuple[int, str, int]]) -> list[int]:
    return [_flaky(task) for task in chunk]


def _task_key(task: tuple[int, str, int]) -> str:
    return f"task-{task[0]}"


@pytest.mark.parametrize("chunk_size", [None, 1, 3, len(TASKS)])
@pytest.mark.parametrize("use_chunk_function", [False, True])
def test_chunking_gives_the_results_of_unchunked_runs(chunk_size, use_chunk_function):
    expected = run_tasks(_square, TASKS)
    assert expected == [t * t for t in TASKS]
    if use_chunk_function:
        got = run_tasks(None, TASKS, chunk_function=_squares, chunk_size=chunk_size)
    else:
        got = run_tasks(_square, TASKS, chunk_size=chunk_size)
    assert got == expected


@pytest.mark.parametrize(("chunk_size", "use_chunk_function"),
                         [(1, False), (3, False), (3, True), (len(TASKS), True)])
def test_processes_keep_task_order(chunk_size, use_chunk_function):
    if use_chunk_function:
        got = run_tasks(None, TASKS, chunk_function=_squares, workers=2, chunk_size=chunk_size)
    else:
        got = run_tasks(_slow_first_square, TASKS, workers=2, chunk_size=chunk_size)
    assert got == [t * t for t in TASKS]


def test_chunk_function_sees_chunks_in_task_order():
    seen: list[list[int]] = []

    def collect(chunk):
        seen.append(list(chunk))
        return _squares(chunk)

    assert run_tasks(None, TASKS, chunk_function=collect, chunk_size=4) == _squares(TASKS)
    assert seen == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]


def test_exactly_one_of_function_and_chunk_function():
    with pytest.raises(ValueError, match="exactly one"):
        run_tasks(None, TASKS)
    with pytest.raises(ValueError, match="exactly one"):
        run_tasks(_square, TASKS, chunk_function=_squares)


def test_invalid_chunk_size_and_workers_are_refused():
    with pytest.raises(ValueError, match="chunk_size"):
        run_tasks(_square, TASKS, chunk_size=0)
    with pytest.raises(ValueError, match="workers"):
        run_tasks(_square, TASKS, workers=0)


def test_chunk_function_must_return_one_result_per_task():
    with pytest.raises(ValueError, match="2 results for a chunk of 3"):
        run_tasks(None, TASKS, chunk_function=lambda chunk: chunk[:2], chunk_size=3)


def test_default_chunk_size_aims_at_four_chunks_per_worker_and_is_capped():
    assert default_chunk_size(0, 1) == 1
    assert default_chunk_size(10, 4) == 1
    assert default_chunk_size(80, 2) == 10
    assert default_chunk_size(81, 2) == 11
    assert default_chunk_size(1_000_000, 2) == MAX_DEFAULT_CHUNK_SIZE
    with pytest.raises(ValueError):
        default_chunk_size(10, 0)


def test_progress_bar_counts_tasks_not_chunks(monkeypatch, tmp_path):
    bars = []

    class Bar:
        def __init__(self, total, initial, **options):
            self.total = total
            self.count = initial
            bars.append(self)

        def update(self, n=1):
            self.count += n

        def close(self):
            pass

    monkeypatch.setattr(parallel, "tqdm", Bar)
    checkpoint = tmp_path / "c.jsonl"
    run_tasks(None, TASKS[:4], chunk_function=_squares, chunk_size=3, checkpoint=checkpoint)
    run_tasks(None, TASKS, chunk_function=_squares, chunk_size=3, checkpoint=checkpoint)
    assert [(bar.total, bar.count) for bar in bars] == [(4, 4), (10, 10)]


def _checkpoint_keys(file: pathlib.Path) -> list[str]:
    return [json.loads(line)["key"] for line in file.read_text().splitlines()]


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, None), (2, 1), (2, 3)])
def test_an_interrupted_run_resumes_without_losing_or_repeating_a_task(tmp_path, workers,
                                                                       chunk_size):
    fail_on = 5
    tasks = [(value, str(tmp_path), fail_on) for value in range(12)]
    checkpoint = tmp_path / "run.jsonl"
    with pytest.raises(RuntimeError, match="interrupted at task 5"):
        run_tasks(_flaky, tasks, key=_task_key, workers=workers, chunk_size=chunk_size,
                  checkpoint=checkpoint)
    # Every task that finished is in the checkpoint, once; the failed one is not.
    first = _checkpoint_keys(checkpoint)
    assert len(first) == len(set(first))
    finished = {f"task-{v}" for v in range(12) if _calls(tmp_path, v) and v != fail_on}
    assert set(first) == finished
    assert f"task-{fail_on}" not in first

    results = run_tasks(_flaky, tasks, key=_task_key, workers=workers, chunk_size=chunk_size,
                        checkpoint=checkpoint)
    assert results == [v * v for v in range(12)]
    # The re-run computed only the missing tasks: each ran once, the failed one twice.
    assert [_calls(tmp_path, v) for v in range(12)] == [2 if v == fail_on else 1
                                                        for v in range(12)]
    assert sorted(_checkpoint_keys(checkpoint)) == sorted(f"task-{v}" for v in range(12))
    # A third run computes nothing and leaves the checkpoint as it is.
    lines = checkpoint.read_text()
    assert run_tasks(_flaky, tasks, key=_task_key, workers=workers, chunk_size=chunk_size,
                     checkpoint=checkpoint) == results
    assert checkpoint.read_text() == lines
    assert sum(_calls(tmp_path, v) for v in range(12)) == 13


def test_a_chunk_cut_by_an_error_is_redone_and_the_others_are_not(tmp_path):
    fail_on = 4
    tasks = [(value, str(tmp_path), fail_on) for value in range(9)]
    checkpoint = tmp_path / "run.jsonl"
    with pytest.raises(RuntimeError):
        run_tasks(None, tasks, key=_task_key, chunk_function=_flaky_chunk, chunk_size=3,
                  checkpoint=checkpoint)
    # The chunk function handles a chunk as a whole: only the first chunk is recorded.
    assert _checkpoint_keys(checkpoint) == ["task-0", "task-1", "task-2"]
    results = run_tasks(None, tasks, key=_task_key, chunk_function=_flaky_chunk, chunk_size=3,
                        checkpoint=checkpoint)
    assert results == [v * v for v in range(9)]
    # Chunk 0 ran once; chunk 1 (3, 4, 5) twice, as 3 ran before the error; chunk 2 once.
    assert [_calls(tmp_path, v) for v in range(9)] == [1, 1, 1, 2, 2, 1, 1, 1, 1]


def test_a_line_cut_by_an_interruption_is_rerun_and_does_not_spoil_the_next(tmp_path):
    checkpoint = tmp_path / "run.jsonl"
    checkpoint.write_text(json.dumps({"key": "0", "result": 0}) + "\n" + '{"key": "1", "res')
    assert run_tasks(_square, [0, 1, 2], checkpoint=checkpoint) == [0, 1, 4]
    assert run_tasks(_square, [0, 1, 2], checkpoint=checkpoint) == [0, 1, 4]
    assert sorted(_checkpoint_keys_valid(checkpoint)) == ["0", "1", "2"]


def _checkpoint_keys_valid(file: pathlib.Path) -> list[str]:
    keys = []
    for line in file.read_text().splitlines():
        try:
            keys.append(json.loads(line)["key"])
        except json.JSONDecodeError:
            continue
    return keys


def test_errors_from_processes_keep_their_type_and_the_remote_traceback(tmp_path):
    tasks = [(value, str(tmp_path), 2) for value in range(4)]
    with pytest.raises(RuntimeError, match="interrupted at task 2") as caught:
        run_tasks(_flaky, tasks, key=_task_key, workers=2, chunk_size=1)
    assert "_flaky" in str(caught.value.__cause__)


def test_scheduler_without_dask_asks_for_the_dist_extra(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_distributed(name, *args, **kwargs):
        if name == "distributed" or name.startswith("distributed."):
            raise ImportError("No module named 'distributed'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_distributed)
    with pytest.raises(ImportError, match=r"hitchtrack\[dist\]"):
        run_tasks(_square, TASKS, scheduler="tcp://127.0.0.1:8786")


@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_in_the_parent_leaves_a_checkpoint_that_resumes_exactly(monkeypatch, tmp_path,
                                                                       workers):
    class InterruptedBar:
        """A progress bar that raises KeyboardInterrupt once, after 4 tasks (Ctrl-C)."""

        interrupted = False

        def __init__(self, total, initial, **options):
            self.count = initial

        def update(self, n=1):
            self.count += n
            if self.count >= 4 and not InterruptedBar.interrupted:
                InterruptedBar.interrupted = True
                raise KeyboardInterrupt

        def close(self):
            pass

    tasks = [(value, str(tmp_path), -1) for value in range(10)]
    checkpoint = tmp_path / "run.jsonl"
    monkeypatch.setattr(parallel, "tqdm", InterruptedBar)
    with pytest.raises(KeyboardInterrupt):
        run_tasks(_flaky, tasks, key=_task_key, workers=workers, chunk_size=2,
                  checkpoint=checkpoint)
    first = _checkpoint_keys(checkpoint)  # every line parses
    assert len(first) >= 4  # processes: chunks already running are waited for
    assert set(first) == {f"task-{v}" for v in range(10) if _calls(tmp_path, v)}
    assert run_tasks(_flaky, tasks, key=_task_key, workers=workers, chunk_size=2,
                     checkpoint=checkpoint) == [v * v for v in range(10)]
    assert [_calls(tmp_path, v) for v in range(10)] == [1] * 10


def test_an_error_stops_the_other_processes_before_their_next_task(tmp_path):
    tasks = [(value, str(tmp_path), 0) for value in range(20)]
    checkpoint = tmp_path / "run.jsonl"
    with pytest.raises(RuntimeError, match="interrupted at task 0"):
        run_tasks(_slow_flaky, tasks, key=_task_key, workers=2, chunk_size=10,
                  checkpoint=checkpoint)
    # Task 0 fails at once; the other chunk (1 s of work) stops early, its tasks recorded.
    ran = [v for v in range(1, 20) if _calls(tmp_path, v)]
    assert len(ran) < 9
    assert sorted(_checkpoint_keys(checkpoint)) == sorted(f"task-{v}" for v in ran)


def test_an_empty_scheduler_address_is_refused():
    pytest.importorskip("distributed")
    with pytest.raises(ValueError, match="address is empty"):
        run_tasks(_square, TASKS, scheduler="")
    with pytest.raises(TypeError, match="scheduler must be"):
        run_tasks(_square, TASKS, scheduler=8786)


def test_a_fully_checkpointed_run_does_not_contact_the_scheduler(tmp_path):
    checkpoint = tmp_path / "run.jsonl"
    expected = run_tasks(_square, TASKS, checkpoint=checkpoint)
    # No scheduler listens there (and dask need not be installed): nothing is left to send.
    assert run_tasks(_square, TASKS, checkpoint=checkpoint,
                     scheduler="tcp://127.0.0.1:1") == expected


#: The script of the orphan test: a run of 2 local workers whose tasks record their pid and
#: then sleep for a minute.
_ORPHAN_SCRIPT = '''
import os, pathlib, sys, time
from hitchtrack.experiments.running.parallel import run_tasks

def task(directory):
    (pathlib.Path(directory) / f"worker-{os.getpid()}").write_text("")
    time.sleep(60.0)
    return 0

if __name__ == "__main__":
    if sys.argv[2] == "poll":  # as on a system without prctl: only the polling thread
        sys.platform = "other"
    run_tasks(task, [sys.argv[1], sys.argv[1] + "/."], workers=2, chunk_size=1)
'''
#: How long the workers may outlive their killed parent [s] (the poll period is 0.5 s).
ORPHAN_GRACE = 5.0


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie waiting to be reaped does not)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stream:
            return stream.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False
    except OSError:  # pragma: no cover - no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True


@pytest.mark.slow
@pytest.mark.parametrize("watch", ["prctl", "poll"])
def test_local_workers_exit_when_their_parent_is_killed(tmp_path, watch):
    script = tmp_path / "orphans.py"
    script.write_text(_ORPHAN_SCRIPT, encoding="utf-8")
    parent = subprocess.Popen([sys.executable, str(script), str(tmp_path), watch],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120.0  # imports and the pool's start on a loaded machine
        while len(list(tmp_path.glob("worker-*"))) < 2:
            assert parent.poll() is None, "the run ended before its workers started"
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.05)
        workers = [int(file.name.split("-")[1]) for file in tmp_path.glob("worker-*")]
        assert all(_alive(pid) for pid in workers)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + ORPHAN_GRACE
        while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [pid for pid in workers if _alive(pid)]
    finally:
        parent.kill()
        for file in tmp_path.glob("worker-*"):  # never leave a worker behind
            pid = int(file.name.split("-")[1])
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
