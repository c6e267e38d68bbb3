"""Run many independent tasks, in parallel processes, with progress and a resumable checkpoint.

Long studies (grid searches, sweeps) must not lose work when they are interrupted: with a
``checkpoint`` file every finished task is appended as one JSON line, and a re-run skips the
tasks already there.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from tqdm.auto import tqdm

__all__ = ["default_workers", "run_tasks"]

Task = TypeVar("Task")


def default_workers() -> int:
    """Number of worker processes to use by default: the CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _load_checkpoint(file: str) -> dict[str, Any]:
    done: dict[str, Any] = {}
    if not os.path.exists(file):
        return done
    with open(file, encoding="utf-8") as stream:
        for number, line in enumerate(stream, start=1):
            line = line.strip()
            if not line:
                continue
            try:
                entry = json.loads(line)
            except json.JSONDecodeError:
                # A line cut by an interruption: that task simply runs again.
                continue
            if not isinstance(entry, dict) or "key" not in entry or "result" not in entry:
                raise ValueError(f"{file}:{number}: not a hitchtrack checkpoint line")
            done[str(entry["key"])] = entry["result"]
    return done


def run_tasks(
    function: Callable[[Task], Any],
    tasks: Sequence[Task],
    *,
    key: Callable[[Task], Hashable] | None = None,
    workers: int = 1,
    progress: bool = False,
    desc: str = "runs",
    checkpoint: str | os.PathLike[str] | None = None,
) -> list[Any]:
    """Apply ``function`` to every task and return the results in task order.

    Parameters
    ----------
    function : callable
        A module-level (picklable) function of one task. With a checkpoint its results must be
        JSON-serialisable.
    tasks : sequence
        The inputs (picklable when ``workers > 1``).
    key : callable, optional
        ``key(task)`` → a unique, stable identifier (``str(task)`` by default); used by the
        checkpoint.
    workers : int
        Worker processes; 1 runs in this process.
    progress : bool
        Show a progress bar on stderr.
    desc : str
        Label of the progress bar.
    checkpoint : path-like, optional
        JSON-lines file of finished tasks. Existing entries are reused, new ones appended as
        they finish, so an interrupted run resumes where it stopped.

    Returns
    -------
    list
        ``function(task)`` for each task, in order.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    identify = key if key is not None else str
    keys = [str(identify(task)) for task in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("task keys must be unique")
    done = _load_checkpoint(os.fspath(checkpoint)) if checkpoint is not None else {}
    results: dict[int, Any] = {i: done[k] for i, k in enumerate(keys) if k in done}
    pending = [i for i in range(len(tasks)) if i not in results]
    sink = None
    if checkpoint is not None:
        directory = os.path.dirname(os.path.abspath(os.fspath(checkpoint)))
        os.makedirs(directory, exist_ok=True)
        sink = open(os.fspath(checkpoint), "a", encoding="utf-8")

    def record(index: int, value: Any) -> None:
        results[index] = value
        if sink is not None:
            sink.write(json.dumps({"key": keys[index], "result": value}) + "\n")
            sink.flush()

    bar = tqdm(total=len(tasks), initial=len(tasks) - len(pending), desc=desc, unit="run",
               disable=not progress, leave=False)
    try:
        if workers == 1 or len(pending) <= 1:
            for index in pending:
                record(index, function(tasks[index]))
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(function, tasks[index]): index for index in pending}
                try:
                    for future in as_completed(futures):
                        record(futures[future], future.result())
                        bar.update()
                except BaseException:
                    for future in futures:
                        future.cancel()
                    raise
    finally:
        bar.close()
        if sink is not None:
            sink.close()
    return [results[i] for i in range(len(tasks))]

