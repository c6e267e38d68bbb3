"""numba in one place: :func:`compiled` compiles a kernel, cached on disk under a source tag.

numba's on-disk cache checks only the file of the function it compiles. A compiled kernel
that inlines kernels from other files (a controller tick calling the laws, the batch engine
calling everything) would load a stale binary after one of those files changed. So
:func:`compiled` names the compiled copy after a hash of the source files of every Python
function the kernel can reach (:func:`reachable_sources`): the functions and numba
dispatchers it names, the functions it reads off modules (``module.function``), and theirs in
turn, plus the hitchtrack modules their modules import from (the constants they read). No list
of files is written by hand anywhere.

numba is a required dependency of hitchtrack: the laws are registered with it
(:func:`jitable`), the runtime calls compiled kernels, the batch engine is one.
"""

from __future__ import annotations

import hashlib
import os
import sys
import types
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any, TextIO

import numba
from numba.core import event
from numba.core.errors import NumbaIRAssumptionWarning
from numba.extending import register_jitable

__all__ = ["COMPILE_NOTICE", "FASTMATH", "compile_notice", "compiled", "inlined", "jitable",
           "reachable_sources", "rebound", "source_tag", "specialised"]

#: LLVM fast-math flags every compiled kernel gets: none. Strict IEEE arithmetic, so that a
#: run's result does not depend on how the compiler shaped the code around it: no contraction
#: to fused multiply–adds (LLVM fuses differently in a loop vectorised across the batch's lanes
#: and in one run's code, which changed results in the last bit), no reassociation, no
#: ``nnan``/``ninf`` (the kernels test for NaN and infinity), no signed-zero or approximate
#: shortcuts.
FASTMATH: frozenset[str] = frozenset()


def jitable(function: Callable[..., Any], *, inline: bool = False) -> Callable[..., Any]:
    """Make ``function`` callable from compiled code; return it unchanged (a Python function).

    With ``inline``, numba inlines its body into every compiled caller (numba's
    ``inline="always"``) instead of calling it: for the small kernels of a plant step, where
    a call (its arguments passed through memory) costs as much as the body.
    """
    register_jitable(inline="always" if inline else "never")(function)
    return function


def inlined(function: Callable[..., Any],
            _copies: dict[Callable[..., Any], Callable[..., Any]] | None = None
            ) -> Callable[..., Any]:
    """A copy of ``function`` and of every hitchtrack kernel it calls, in turn, all inlined.

    numba inlines the copies into their compiled callers at its own IR level (``jitable``
    with ``inline``), before LLVM optimises: a loop whose body calls them becomes one body,
    which LLVM's loop vectoriser can vectorise (it does not when the calls are inlined by LLVM
    later). The same code, so the same arithmetic; it costs compile time (seconds per call
    site of a large tree), so it is kept for one loop (the batch engine's lanes).
    """
    copies = {} if _copies is None else _copies
    found = copies.get(function)
    if found is not None:
        return found
    scope = dict(function.__globals__)
    copy = types.FunctionType(function.__code__, scope, function.__name__,
                              function.__defaults__, function.__closure__)
    copy.__qualname__ = f"{function.__qualname__}__inlined"
    copy.__doc__ = function.__doc__
    copy.__module__ = function.__module__
    copies[function] = copy
    for name in _names(function.__code__):
        value = scope.get(name)
        if (isinstance(value, types.FunctionType)
                and value.__module__.split(".")[0] == "hitchtrack"):
            scope[name] = inlined(value, copies)
    return jitable(copy, inline=True)


# numba's SSA pass warns, pedantically, on the phi nodes of a kernel with branches inlined at
# its IR level ("variable ... is not in scope"); the compiled code is right (the lanes agree
# with the single runs to the bit, tests/integration/test_batch_agreement.py).
warnings.filterwarnings("ignore", category=NumbaIRAssumptionWarning)


def _python_function(value: Any) -> types.FunctionType | None:
    if isinstance(value, types.FunctionType):
        return value
    inner = getattr(value, "py_func", None)  # a numba dispatcher
    return inner if isinstance(inner, types.FunctionType) else None


def _names(code: types.CodeType) -> set[str]:
    names = set(code.co_names) | set(code.co_freevars)
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            names |= _names(constant)
    return names


def _module_sources(module_name: str) -> set[str]:
    """The files of hitchtrack's modules that ``module_name`` imports names from.

    numba freezes the global constants a kernel reads (a row index, a window) into the
    compiled code; they may come from another module than any function the kernel calls, so
    that module's file belongs to the tag too. Over-approximated: every hitchtrack module
    whose function, class or submodule the module holds.
    """
    module = sys.modules.get(module_name)
    files: set[str] = set()
    if module is None:
        return files
    for value in vars(module).values():
        source = value if isinstance(value, types.ModuleType) else sys.modules.get(
            getattr(value, "__module__", None) or "")
        if source is not None and source.__name__.split(".")[0] == __package__:
            name = getattr(source, "__file__", None)
            if name:
                files.add(name)
    return files


def reachable_sources(function: Callable[..., Any],
                      namespace: Mapping[str, Any] | None = None) -> list[str]:
    """The source files of ``function`` and of every Python function it can call, sorted.

    With, for each of those functions, the files of the hitchtrack modules its module imports
    from (where the constants it reads are defined).

    Parameters
    ----------
    function : callable
        A Python function or a numba dispatcher.
    namespace : mapping, optional
        The globals ``function`` is compiled with (by default its own ``__globals__``).
    """
    start = _python_function(function)
    if start is None:
        raise TypeError(f"{function!r} is not a Python function")
    files: set[str] = set()
    seen: set[int] = set()
    pending: list[tuple[types.FunctionType, Mapping[str, Any]]] = [
        (start, namespace if namespace is not None else start.__globals__)]
    while pending:
        current, scope = pending.pop()
        if id(current) in seen:
            continue
        seen.add(id(current))
        files.add(current.__code__.co_filename)
        files |= _module_sources(current.__module__)
        names = _names(current.__code__)
        values = [scope.get(name) for name in names]
        if current.__closure__:
            values += [cell.cell_contents for cell in current.__closure__]
        for value in values:
            if isinstance(value, types.ModuleType):
                for name in names:
                    found = _python_function(getattr(value, name, None))
                    if found is not None:
                        pending.append((found, found.__globals__))
                continue
            found = _python_function(value)
            if found is not None:
                pending.append((found, found.__globals__))
    return sorted(files)


def source_tag(function: Callable[..., Any],
               namespace: Mapping[str, Any] | None = None) -> str:
    """A short hash of :func:`reachable_sources` (their names and contents)."""
    digest = hashlib.sha1()
    for name in reachable_sources(function, namespace):
        digest.update(name.encode())
        with open(name, "rb") as stream:
            digest.update(stream.read())
    return digest.hexdigest()[:12]


def _binding_suffix(names: Mapping[str, Any]) -> str:
    """A short hash naming what ``names`` binds, the same in every process.

    numba names a compiled function's symbol after its ``__qualname__`` and a counter of the
    compiling process. Two copies of one kernel bound differently, compiled by two processes,
    can get the same symbol; loaded from the cache into one process, the one loaded second then
    calls the first one's code. A copy's qualified name carries this suffix so that it cannot.
    """
    digest = hashlib.sha1()
    for key in sorted(names):
        value = _python_function(names[key]) or names[key]
        label = (f"{getattr(value, '__module__', '')}.{getattr(value, '__qualname__', '')}"
                 if isinstance(value, types.FunctionType)
                 else repr(value) if isinstance(value, (bool, int, float, str))
                 else type(value).__name__)
        digest.update(f"{key}={label};".encode())
    return digest.hexdigest()[:8]


def rebound(function: Callable[..., Any], **names: Any) -> Callable[..., Any]:
    """A jitable copy of ``function`` that sees ``names`` in place of its globals of that name.

    How a generic kernel calls a kernel chosen at run time and still compiles (and caches)
    ahead: the batch engine's run loop is rebound to each registered controller's tick.
    """
    scope = dict(function.__globals__)
    scope.update(names)
    copy = types.FunctionType(function.__code__, scope, function.__name__,
                              function.__defaults__, function.__closure__)
    copy.__qualname__ = f"{function.__qualname__}__{_binding_suffix(names)}"
    copy.__doc__ = function.__doc__
    copy.__module__ = function.__module__
    return jitable(copy)


def specialised(functions: Mapping[str, Callable[..., Any]], *,
                inline: frozenset[str] = frozenset(), **names: Any
                ) -> dict[str, Callable[..., Any]]:
    """Jitable copies of a set of kernels that call each other, seeing ``names`` instead.

    :func:`rebound` for a call tree: every copy resolves the others' names to their copies and
    ``names`` to the values given, so a loop written once (e.g. calling ``plant_derivative``)
    is specialised to one plant module without editing it.

    Parameters
    ----------
    functions : mapping of str to function
        The kernels, under the names they call each other by (all from one module).
    inline : frozenset of str
        Names of the kernels whose copies are inlined into their compiled callers
        (:func:`jitable` with ``inline``).
    **names
        Globals to replace (e.g. ``plant_derivative=...``).

    Returns
    -------
    dict of str to function
        The copies, under the same names.
    """
    first = next(iter(functions.values()))
    scope = dict(first.__globals__)
    scope.update(names)
    copies: dict[str, Callable[..., Any]] = {}
    suffix = _binding_suffix(names)
    for name, function in functions.items():
        copy = types.FunctionType(function.__code__, scope, function.__name__,
                                  function.__defaults__, function.__closure__)
        copy.__qualname__ = f"{function.__qualname__}__{suffix}"
        copy.__doc__ = function.__doc__
        copy.__module__ = function.__module__
        copies[name] = jitable(copy, inline=name in inline)
    scope.update(copies)
    return copies


def compiled(function: Callable[..., Any], *, parallel: bool = False,
             namespace: Mapping[str, Any] | None = None, name: str = "") -> Any:
    """``numba.njit(cache=True)`` of a copy of ``function`` named after its source tag.

    Parameters
    ----------
    function : callable
        The Python kernel.
    parallel : bool
        Compile with ``parallel=True`` (``numba.prange`` loops run on threads).
    namespace : mapping, optional
        Globals to compile the copy with instead of the function's own (how one generic kernel
        is specialised: e.g. the batch engine binds its ``tick`` name to one controller's).
    name : str
        Added to the copy's qualified name (the cache file name) to tell specialisations apart.

    Returns
    -------
    numba dispatcher
        Compiled on first call, or loaded from the cache when no reachable source changed;
        with the :data:`FASTMATH` flags and numpy's error model (a division by zero gives
        ±inf or NaN, as in numpy, instead of raising).
    """
    scope = dict(namespace) if namespace is not None else function.__globals__
    tag = source_tag(function, scope)
    copy = types.FunctionType(function.__code__, scope, function.__name__,
                              function.__defaults__, function.__closure__)
    suffix = f"_{name}" if name else ""
    copy.__qualname__ = f"{function.__qualname__}{suffix}_{tag}"
    copy.__doc__ = function.__doc__
    copy.__module__ = function.__module__
    return numba.njit(cache=True, parallel=parallel, fastmath=set(FASTMATH),
                      error_model="numpy")(copy)


#: What :func:`compile_notice` prints when numba starts compiling.
COMPILE_NOTICE = ("hitchtrack: compiling the numerical kernels (after an install or a change of "
                  "hitchtrack; cached for the next runs) ...")


class _CompileNotice(event.Listener):  # type: ignore[misc]
    """Prints :data:`COMPILE_NOTICE` once, at the first compilation in this process."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.process = os.getpid()
        self.told = False

    def on_start(self, event: Any) -> None:
        if not self.told and os.getpid() == self.process:
            self.told = True
            print(COMPILE_NOTICE, file=self.stream, flush=True)

    def on_end(self, event: Any) -> None:
        pass


@contextmanager
def compile_notice(stream: TextIO | None = None) -> Iterator[None]:
    """Within this block, say once on ``stream`` (standard error) when numba compiles.

    A kernel loaded from numba's cache is not compiled and says nothing; the first run after
    an install compiles for tens of seconds, which a command line should not spend silently.
    Worker processes forked inside the block stay silent.
    """
    listener = _CompileNotice(sys.stderr if stream is None else stream)
    with event.install_listener("numba:compile", listener):
        yield
