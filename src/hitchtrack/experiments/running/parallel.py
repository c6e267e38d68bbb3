"""Run many independent tasks in chunks, here or on a cluster, with progress and a checkpoint.

Long studies (grid searches, sweeps) must not lose work when they are interrupted: with a
``checkpoint`` file every finished task is appended as one JSON line, and a re-run skips the
tasks already there.

Where the tasks run
-------------------
:func:`run_tasks` runs the same list of tasks, with the same results in the same order, on
any of three backends:

* in this process (``workers=1``, the default);
* in ``workers`` local processes (:class:`concurrent.futures.ProcessPoolExecutor`);
* on the workers of a running ``dask.distributed`` cluster (``scheduler="tcp://HOST:8786"``,
  or a ``dask.distributed.Client``). This needs the ``dist`` extra
  (``pip install "hitchtrack[dist]"``) here and on every worker machine, and every worker
  must be able to import hitchtrack (and the task function's module).

To start a cluster::

    dask scheduler                                          # on HOST, listens on :8786
    dask worker tcp://HOST:8786 --nthreads 1 --nworkers N   # on each worker machine

One thread per worker process suits these CPU-bound, pure-Python simulations. With a
scheduler, ``workers`` is not used. With ``workers > 1`` but a single chunk to run, the chunk
runs in this process (starting processes would buy nothing).

For example, the same runs three ways::

    from hitchtrack.experiments.running.runs import RunSpec, simulate_many, simulate_spec

    outcomes = run_tasks(simulate_spec, specs, key=RunSpec.key)               # here
    outcomes = run_tasks(simulate_spec, specs, key=RunSpec.key, workers=4)    # 4 processes
    outcomes = run_tasks(None, specs, key=RunSpec.key, chunk_function=simulate_many,
                         chunk_size=200, scheduler="tcp://HOST:8786")         # a cluster

Chunks
------
The pending tasks are grouped, in task order, into chunks of ``chunk_size`` tasks; one chunk
is one job (a process-pool future or a Dask task), so thousands of short runs do not drown in
scheduling overhead. By default there are about :data:`CHUNKS_PER_WORKER` chunks per worker
(local processes, or the cluster's worker threads), each of at most
:data:`MAX_DEFAULT_CHUNK_SIZE` tasks. A ``chunk_function`` receives a whole chunk at once,
which lets a vectorised engine simulate it in one call.

Checkpoint
----------
One JSON line ``{"key": KEY, "result": RESULT}`` per finished task, appended when its chunk
comes back (in this process without ``chunk_function``: when the task finishes). A re-run
reuses these lines and sends only the missing tasks; a chunk cut by an interruption or an
error is redone for its missing tasks only. With ``validate``, every reused result is checked
first: a line that fails (valid JSON, but a field missing or a value out of range) is skipped
with a :class:`CheckpointWarning` giving its line number, and its task runs again. A resumed
run says how many tasks it took from the checkpoint: on the progress bar (``progress=True``)
and as an INFO message of the ``hitchtrack.experiments.running.parallel`` logger.

When one task raises, the tasks of its chunk that finished before it are still recorded
(unless a ``chunk_function`` processes the chunk as a whole), the jobs not started yet are
cancelled, the chunks that finish without error are recorded (local processes: also those
still running, which are waited for; on a cluster, those already back), and the error is
raised with its original type, the worker's traceback as its cause. Ctrl-C does the same (the
local worker processes are interrupted too, so their running chunks are redone). Each chunk's
lines are written in one call, so an interruption cannot leave a line half written in the
middle of the file. A parent killed outright (SIGKILL) takes its local worker processes with
it: they exit within :data:`PARENT_POLL_PERIOD` seconds (on Linux at once); a re-run resumes
from the checkpoint.
"""

from __future__ import annotations

import concurrent.futures
import json
import logging
import math
import multiprocessing
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Hashable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

from tqdm.auto import tqdm

if TYPE_CHECKING:  # pragma: no cover - typing only
    from distributed import Client

__all__ = [
    "CHUNKS_PER_WORKER",
    "MAX_DEFAULT_CHUNK_SIZE",
    "CheckpointWarning",
    "default_chunk_size",
    "default_workers",
    "run_tasks",
]

Task = TypeVar("Task")

#: Chunks per worker that the default chunk size aims at (load balance against overhead).
CHUNKS_PER_WORKER = 4
#: Largest default chunk size [tasks] (bounds the work an interruption can lose).
MAX_DEFAULT_CHUNK_SIZE = 64

_LOG = logging.getLogger(__name__)

_DIST_MISSING = ('running tasks on a Dask cluster needs dask.distributed: '
                 'pip install "hitchtrack[dist]"')


def default_workers() -> int:
    """Number of worker processes to use by default: the CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def default_chunk_size(tasks: int, workers: int) -> int:
    """The chunk size :func:`run_tasks` uses when none is given.

    Parameters
    ----------
    tasks : int
        Number of tasks to run (>= 0).
    workers : int
        Number of workers running them in parallel (>= 1).

    Returns
    -------
    int
        ``ceil(tasks / (CHUNKS_PER_WORKER * workers))``, clipped to
        [1, :data:`MAX_DEFAULT_CHUNK_SIZE`].
    """
    if tasks < 0:
        raise ValueError(f"tasks must be >= 0, got {tasks}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    size = math.ceil(tasks / (CHUNKS_PER_WORKER * workers))
    return max(1, min(MAX_DEFAULT_CHUNK_SIZE, size))


class CheckpointWarning(UserWarning):
    """A checkpoint line was skipped (its task runs again): the message says where and why."""


def _load_checkpoint(file: str,
                     validate: Callable[[Any], None] | None = None) -> dict[str, Any]:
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
            if validate is not None:
                try:
                    validate(entry["result"])
                except (ValueError, TypeError, KeyError) as error:
                    warnings.warn(f"{file}: line {number} skipped, its run is done again: "
                                  f"{error}", CheckpointWarning, stacklevel=3)
                    done.pop(str(entry["key"]), None)
                    continue
            done[str(entry["key"])] = entry["result"]
    return done


def _open_checkpoint(file: str) -> Any:
    """Open ``file`` for appending, ending a line cut by an earlier interruption first."""
    directory = os.path.dirname(os.path.abspath(file))
    os.makedirs(directory, exist_ok=True)
    cut = False
    if os.path.exists(file) and os.path.getsize(file) > 0:
        with open(file, "rb") as stream:
            stream.seek(-1, os.SEEK_END)
            cut = stream.read(1) != b"\n"
    sink = open(file, "a", encoding="utf-8")
    if cut:
        sink.write("\n")
        sink.flush()
    return sink


class _RemoteTraceback(Exception):
    """The traceback of an error raised in a worker, attached as the error's cause."""

    def __init__(self, text: str) -> None:
        super().__init__(text)
        self.text = text

    def __str__(self) -> str:
        return self.text


#: In a local worker process: the parent's "stop" event (set on an error or a Ctrl-C).
_stop_event: Any = None
#: How often a local worker checks that its parent is alive [s] (where the OS cannot tell it).
PARENT_POLL_PERIOD = 0.5
#: prctl option asking Linux to send a signal to this process when its parent dies.
_PR_SET_PDEATHSIG = 1


def _exit_with_parent(parent: int | None) -> None:
    """End this worker process as soon as its parent process is gone.

    ``parent`` is the pid the parent should have (the process that started the pool), or
    ``None`` when the worker comes from an intermediary (the ``forkserver`` start method: the
    server, which exits with the pool's process, is then the parent watched).

    A parent killed outright (SIGKILL, the OOM killer) cannot shut its pool down, and its
    workers would otherwise run (and wait) forever. On Linux the kernel sends SIGKILL to this
    process when its parent dies (``prctl(PR_SET_PDEATHSIG)``); everywhere, a daemon thread
    also polls the parent's pid every :data:`PARENT_POLL_PERIOD` seconds.
    """
    import signal
    import sys
    import threading
    import time

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl: the thread does
            pass
    if parent is None:
        parent = os.getppid()
    elif os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_PERIOD)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="hitchtrack-parent-watch", daemon=True).start()


def _init_worker(stop_event: Any, parent: int | None) -> None:
    """Initialise a local worker process: the parent's stop event, exit when it dies."""
    global _stop_event
    _stop_event = stop_event
    _exit_with_parent(parent)


class _Stopped(Exception):
    """A chunk stopped early because the run was stopped (an error elsewhere, or Ctrl-C)."""


def _stopped() -> bool:
    return _stop_event is not None and _stop_event.is_set()


def _run_chunk(function: Callable[[Any], Any] | None,
               chunk_function: Callable[[list[Any]], list[Any]] | None,
               tasks: list[Any]) -> tuple[list[Any], BaseException | None, str | None]:
    """Run one chunk in a worker.

    Returns the results of the leading tasks that finished, and the error that stopped the
    chunk (with its formatted traceback, which does not survive pickling), if any. In a local
    worker process, a chunk stops before its next task once the parent has set the stop event.
    """
    results: list[Any] = []
    try:
        if chunk_function is not None:
            if _stopped():
                return results, _Stopped(), None
            results = list(chunk_function(tasks))
        else:
            assert function is not None
            for task in tasks:
                if _stopped():
                    return results, _Stopped(), None
                results.append(function(task))
    except (Exception, KeyboardInterrupt) as error:  # Ctrl-C reaches the workers too
        return results, error, traceback.format_exc()
    return results, None, None


@contextmanager
def _dask_client(scheduler: Any) -> Iterator[Client]:
    """A client of ``scheduler`` (an address, or a client that stays open afterwards)."""
    try:
        import distributed
    except ImportError as error:
        raise ImportError(_DIST_MISSING) from error
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    if not isinstance(scheduler, str):
        raise TypeError("scheduler must be an address like 'tcp://HOST:8786' or a "
                        f"dask.distributed.Client, got {type(scheduler).__name__}")
    if not scheduler.strip():
        # Client("") would quietly start a cluster on this machine instead.
        raise ValueError("scheduler address is empty; give one like 'tcp://HOST:8786'")
    try:
        client = distributed.Client(scheduler, set_as_default=False)
    except OSError as error:
        raise OSError(f"could not connect to the Dask scheduler at {scheduler}: {error}") \
            from error
    try:
        yield client
    finally:
        client.close()


def run_tasks(
    function: Callable[[Task], Any] | None,
    tasks: Sequence[Task],
    *,
    key: Callable[[Task], Hashable] | None = None,
    workers: int = 1,
    progress: bool = False,
    desc: str = "runs",
    checkpoint: str | os.PathLike[str] | None = None,
    scheduler: str | Client | None = None,
    chunk_size: int | None = None,
    chunk_function: Callable[[list[Task]], list[Any]] | None = None,
    validate: Callable[[Any], None] | None = None,
) -> list[Any]:
    """Apply ``function`` to every task and return the results in task order.

    See the module docstring for the backends, the chunks and the checkpoint.

    Parameters
    ----------
    function : callable or None
        A module-level (picklable) function of one task. With a checkpoint its results must be
        JSON-serialisable. ``None`` when ``chunk_function`` is given (exactly one of the two).
    tasks : sequence
        The inputs (picklable when they run in other processes).
    key : callable, optional
        ``key(task)`` → a unique, stable identifier (``str(task)`` by default); used by the
        checkpoint. Always evaluated in this process.
    workers : int
        Local worker processes; 1 runs in this process. Not used with ``scheduler``.
    progress : bool
        Show a progress bar on stderr; it counts tasks, not chunks.
    desc : str
        Label of the progress bar.
    checkpoint : path-like, optional
        JSON-lines file of finished tasks. Existing entries are reused (their tasks are not
        run again), new ones appended as their chunks finish, so an interrupted run resumes
        where it stopped.
    scheduler : str or dask.distributed.Client, optional
        Address of a running ``dask.distributed`` scheduler (``"tcp://HOST:PORT"``), or a
        client of one (left open). The chunks then run on the cluster's workers. Needs
        ``pip install "hitchtrack[dist]"``.
    chunk_size : int, optional
        Tasks per job (>= 1). By default :func:`default_chunk_size` of the pending tasks and
        of the workers (local processes, or the cluster's worker threads).
    chunk_function : callable, optional
        ``chunk_function(chunk_tasks)`` → the list of the chunk's results, in the chunk's
        order; replaces ``[function(task) for task in chunk_tasks]`` (e.g. to simulate a
        chunk of runs at once). Module-level (picklable) outside this process.
    validate : callable, optional
        ``validate(result)`` raises ValueError (TypeError, KeyError) for a checkpointed
        result that is not one a task could have returned (a missing field, a value out of
        range, an edited line). Such a line is skipped with a :class:`CheckpointWarning`
        naming the file, the line and the reason, and its task runs again.

    Returns
    -------
    list
        The result of each task, in task order, whichever backend and completion order.

    Raises
    ------
    ValueError
        For invalid arguments, duplicate keys, or a ``chunk_function`` returning the wrong
        number of results.
    ImportError
        With ``scheduler`` when dask.distributed is not installed.
    OSError
        When the scheduler cannot be reached.
    Exception
        The first error a task raised, with its type (from another process: the worker's
        traceback as its ``__cause__``).
    """
    if (function is None) == (chunk_function is None):
        raise ValueError("give exactly one of function and chunk_function")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if chunk_size is not None and chunk_size < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
    identify = key if key is not None else str
    keys = [str(identify(task)) for task in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("task keys must be unique")
    done = (_load_checkpoint(os.fspath(checkpoint), validate) if checkpoint is not None
            else {})
    results: dict[int, Any] = {i: done[k] for i, k in enumerate(keys) if k in done}
    pending = [i for i in range(len(tasks)) if i not in results]
    resumed = (f"{os.fspath(checkpoint)}: resuming, {len(results)} of {len(tasks)} {desc} "
               "taken from the checkpoint" if results and checkpoint is not None else None)
    sink = _open_checkpoint(os.fspath(checkpoint)) if checkpoint is not None else None

    def record(indices: Sequence[int], values: Sequence[Any]) -> None:
        lines = []
        for index, value in zip(indices, values):
            results[index] = value
            if sink is not None:
                lines.append(json.dumps({"key": keys[index], "result": value}) + "\n")
        if sink is not None and lines:
            sink.write("".join(lines))  # one write: a Ctrl-C cannot split a chunk's line
            sink.flush()
        bar.update(len(indices))

    def chunks_of(size: int) -> list[list[int]]:
        return [pending[start:start + size] for start in range(0, len(pending), size)]

    def record_chunk(indices: list[int],
                     outcome: tuple[list[Any], BaseException | None, str | None], *,
                     raise_error: bool = True) -> None:
        values, error, text = outcome
        if len(values) > len(indices) or (error is None and len(values) != len(indices)):
            raise ValueError(f"chunk_function returned {len(values)} results for a chunk of "
                             f"{len(indices)} tasks")
        record(indices[:len(values)], values)
        if error is not None and raise_error:
            if text is not None and error.__cause__ is None:
                error.__cause__ = _RemoteTraceback(text)
            raise error

    bar = tqdm(total=len(tasks), initial=len(tasks) - len(pending), desc=desc, unit="run",
               disable=not progress, leave=False)
    if resumed is not None:
        _LOG.info(resumed)
        if progress:
            bar.write(resumed, file=sys.stderr)
    try:
        if not pending:
            pass
        elif scheduler is not None:
            with _dask_client(scheduler) as client:
                threads = max(1, sum(client.nthreads().values()))
                chunks = chunks_of(chunk_size or default_chunk_size(len(pending), threads))
                _run_on_dask(client, function, chunk_function, tasks, chunks, record_chunk)
        else:
            chunks = chunks_of(chunk_size or default_chunk_size(len(pending), workers))
            if workers > 1 and len(chunks) > 1:
                _run_in_processes(workers, function, chunk_function, tasks, chunks,
                                  record_chunk)
            elif chunk_function is None:
                # In this process chunks buy nothing: record every task as it finishes.
                assert function is not None
                for index in pending:
                    record([index], [function(tasks[index])])
            else:
                for indices in chunks:
                    values = list(chunk_function([tasks[i] for i in indices]))
                    record_chunk(indices, (values, None, None))
    finally:
        bar.close()
        if sink is not None:
            sink.close()
    return [results[i] for i in range(len(tasks))]


def _record_finished(futures: dict[Any, list[int]], record_chunk: Callable[..., None], *,
                     wait: bool) -> None:
    """After an error: record every task that came back with a result, ignore the errors.

    With ``wait``, first block until the futures that were not cancelled are done; without,
    look only at the ones already done.
    """
    if wait:
        concurrent.futures.wait([future for future in futures if not future.cancelled()])
    for future, indices in futures.items():
        if not future.done() or future.cancelled():
            continue
        try:
            outcome = future.result()
        except BaseException:  # the first error is the one raised
            continue
        values, error = outcome[0], outcome[1]
        if len(values) < len(indices) or (error is None and len(values) == len(indices)):
            record_chunk(indices, outcome, raise_error=False)


def _run_in_processes(workers: int, function: Callable[[Any], Any] | None,
                      chunk_function: Callable[[list[Any]], list[Any]] | None,
                      tasks: Sequence[Any], chunks: list[list[int]],
                      record_chunk: Callable[..., None]) -> None:
    """Run the chunks in a local process pool, recording each as it completes.

    On an error or a Ctrl-C, the jobs not started are cancelled, the running ones stop before
    their next task, and the tasks finished by then are recorded.
    """
    context = multiprocessing.get_context()
    stop = context.Event()
    pool = ProcessPoolExecutor(max_workers=min(workers, len(chunks)), mp_context=context,
                               initializer=_init_worker,
                               initargs=(stop, None if context.get_start_method() == "forkserver"
                                         else os.getpid()))
    futures: dict[Future[Any], list[int]] = {}
    try:
        for indices in chunks:
            future = pool.submit(_run_chunk, function, chunk_function,
                                 [tasks[i] for i in indices])
            futures[future] = indices
        remaining = dict(futures)
        try:
            for future in as_completed(futures):
                indices = remaining.pop(future)
                record_chunk(indices, future.result())
        except BaseException:
            stop.set()
            for future in remaining:
                future.cancel()
            _record_finished(remaining, record_chunk, wait=True)
            raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_on_dask(client: Client, function: Callable[[Any], Any] | None,
                 chunk_function: Callable[[list[Any]], list[Any]] | None,
                 tasks: Sequence[Any], chunks: list[list[int]],
                 record_chunk: Callable[..., None]) -> None:
    """Run the chunks on a Dask cluster, recording each as it completes."""
    import distributed

    futures = {}
    for indices in chunks:
        future = client.submit(_run_chunk, function, chunk_function,
                               [tasks[i] for i in indices], pure=False)
        futures[future] = indices
    remaining = dict(futures)
    try:
        for future in distributed.as_completed(list(futures), loop=client.loop):
            indices = remaining.pop(future)
            record_chunk(indices, future.result())
    except BaseException:
        _record_finished(remaining, record_chunk, wait=False)
        client.cancel(list(remaining))
        raise
