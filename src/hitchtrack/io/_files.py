"""Text files for every reader and writer of :mod:`hitchtrack.io`: decoding, writing, atomic writes.

Private to :mod:`hitchtrack.io`. :func:`decode_utf8` turns the bytes of a file into text, or
into an error naming the line of the first bad byte; :func:`write_text` writes to a file name
or a stream; :func:`atomic_path` and :func:`atomic_text_file` write a result file so that an
interrupted write never leaves a truncated file behind (with the normal mode of a new file,
replacing a symbolic link rather than writing through it).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from typing import IO

from hitchtrack.paths import PathError


def decode_utf8(data: bytes, source: str, kind: str | None, *,
                error: type[ValueError] = PathError) -> str:
    """UTF-8 text of ``data``, a leading byte-order mark dropped.

    Parameters
    ----------
    data : bytes
        The content of the file.
    source : str
        The file name, for messages.
    kind : str or None
        The format (``"CSV"``), for the hint "save it as UTF-8 (or plain ASCII) CSV" that ends
        the message; ``None`` for no hint.
    error : type
        The exception raised (a ``ValueError``: :class:`~hitchtrack.paths.PathError`, or
        :class:`~hitchtrack.io.logs.LogError` for pose logs).

    Returns
    -------
    str
        The text.

    Raises
    ------
    ValueError
        ``error``, naming the file, the line, the byte and its offset, if ``data`` is not UTF-8.
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as bad:
        line = data.count(b"\n", 0, bad.start) + 1
        hint = f"; save it as UTF-8 (or plain ASCII) {kind}" if kind is not None else ""
        raise error(
            f"{source}: line {line}: the file is not UTF-8 text (byte "
            f"{data[bad.start:bad.start + 1]!r} at offset {bad.start}){hint}"
        ) from None


def write_text(file: str | os.PathLike[str] | IO[str], text: str) -> None:
    r"""Write ``text`` to a file name (UTF-8, ``\n`` line ends) or a text stream.

    A file name is replaced atomically (:func:`atomic_text_file`).
    """
    if isinstance(file, (str, os.PathLike)):
        with atomic_text_file(file, suffix=".tmp", newline="\n") as stream:
            stream.write(text)
    else:
        file.write(text)


def normal_mode() -> int:
    """The mode a new file gets from :func:`open`: ``0o666`` less the process's umask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(file: str | os.PathLike[str], *, suffix: str) -> Iterator[str]:
    """A temporary file name whose file replaces ``file`` once the ``with`` block ends.

    The temporary file is made beside ``file`` (its folder made if missing) with the mode a
    new file gets from :func:`open` (:func:`normal_mode`); it is renamed over ``file`` when the
    block ends normally and removed if it raises. The rename replaces a symbolic link at
    ``file`` by the new file: the link's target is never written.

    Parameters
    ----------
    file : str or os.PathLike
        The destination.
    suffix : str
        Extension of the temporary file (``".json"``; a figure's format comes from it).

    Yields
    ------
    str
        The temporary file to write.
    """
    target = os.fspath(file)
    directory = os.path.dirname(os.path.abspath(target))
    os.makedirs(directory, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=suffix)
    try:
        os.fchmod(handle, normal_mode())
        os.close(handle)
        yield temporary
        os.replace(temporary, target)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


@contextlib.contextmanager
def atomic_text_file(file: str | os.PathLike[str], *, suffix: str,
                     newline: str | None = None) -> Iterator[IO[str]]:
    """A UTF-8 text stream whose content replaces ``file`` only once it is all written.

    :func:`atomic_path` with a stream: the file gets the normal mode of a new file and a
    symbolic link at ``file`` is replaced, not written through.

    Parameters
    ----------
    file : str or os.PathLike
        The destination.
    suffix : str
        Extension of the temporary file (``".json"``).
    newline : str or None
        As :func:`open` (``""`` for the :mod:`csv` module).

    Yields
    ------
    text stream
        The stream to write to.
    """
    with atomic_path(file, suffix=suffix) as temporary, open(
            temporary, "w", encoding="utf-8", newline=newline) as stream:
        yield stream
