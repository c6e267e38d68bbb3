"""Text files for every reader and writer of :mod:`hitchtrack.io`: decoding, writing, atomic writes.

Private to :mod:`hitchtrack.io`. :func:`decode_utf8` turns the bytes of a file into text, or
into an error naming the line of the first bad byte; :func:`write_text` writes to a file name
or a stream; :func:`atomic_text_file` writes a result file so that an interrupted write never
leaves a truncated file behind.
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
    r"""Write ``text`` to a file name (UTF-8, ``\n`` line ends, overwritten) or a text stream."""
    if isinstance(file, (str, os.PathLike)):
        with open(file, "w", encoding="utf-8", newline="\n") as stream:
            stream.write(text)
    else:
        file.write(text)


@contextlib.contextmanager
def atomic_text_file(file: str | os.PathLike[str], *, suffix: str,
                     newline: str | None = None) -> Iterator[IO[str]]:
    """A UTF-8 text stream whose content replaces ``file`` only once it is all written.

    Writes to a temporary file beside ``file`` (its folder made if missing), renamed over
    ``file`` when the ``with`` block ends normally and removed if it raises.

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
    target = os.fspath(file)
    directory = os.path.dirname(os.path.abspath(target))
    os.makedirs(directory, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=suffix)
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline=newline) as stream:
            yield stream
        os.replace(temporary, target)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
