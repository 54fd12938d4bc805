"""Files in and out, bounded and whole (README "Command line").

An input file is refused, in one line that names it, if it cannot be read or is larger than
its reader reads. An output file (:class:`Output`) is written beside its target and put in
place whole, or not at all, and may be capped in size (:class:`~reference.errors.TooLarge`).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from reference.errors import TooLarge


def read_input(
    path: str | os.PathLike[str], what: str, error: type[ValueError], limit: int
) -> bytes:
    """The bytes of an input file, or ``error`` saying in one line why they cannot be read.

    At most ``limit`` bytes are read: a larger file (or an endless one, ``/dev/zero``) is
    refused before it fills the memory."""
    name = os.fspath(path)
    with open_input(name, what, error, limit) as f:
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise error(cannot_read(name, what, exc)) from None
    if len(data) > limit:
        raise error(too_large(name, what, limit))
    return data


def open_input(
    path: str | os.PathLike[str], what: str, error: type[ValueError], limit: int
) -> BinaryIO:
    """An input file opened for reading in binary, or ``error`` saying why it cannot be.

    A regular file larger than ``limit`` bytes is refused at once, so a reader that goes
    line by line refuses it before reading a line, as :func:`read_input` does; one of unknown
    size (a pipe, a device) is the reader's to count (:func:`too_large`)."""
    name = os.fspath(path)
    try:
        f = open(name, "rb")  # noqa: SIM115 - the caller closes it, the with block is theirs
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the name
        raise error(cannot_read(name, what, exc)) from None
    try:
        info = os.fstat(f.fileno())
    except OSError as exc:
        f.close()
        raise error(cannot_read(name, what, exc)) from None
    if stat.S_ISREG(info.st_mode) and info.st_size > limit:
        f.close()
        raise error(too_large(name, what, limit))
    return f


def cannot_read(name: str, what: str, exc: OSError | ValueError) -> str:
    """Why the input file ``name`` cannot be opened or read, in one line."""
    if not name:
        return f"'': cannot read {what}: expected a file name, found an empty one"
    if isinstance(exc, FileNotFoundError):
        return f"{name}: cannot read {what}: no such file"
    if isinstance(exc, IsADirectoryError):
        return f"{name}: cannot read {what}: it is a directory"
    if isinstance(exc, OSError):
        return f"{name}: cannot read {what}: {exc.strerror or exc}"
    return f"{name!r}: cannot read {what}: {exc}"


def too_large(name: str, what: str, limit: int) -> str:
    """The refusal of an input file larger than ``limit`` bytes."""
    return f"{name}: cannot read {what}: expected at most {size_text(limit)}, found more"


def size_text(limit: int) -> str:
    """A byte count as messages give it: in MiB when it is one or more."""
    return f"{limit >> 20} MiB" if limit >= 1 << 20 else f"{limit} bytes"


class Output:
    """A file written piece by piece and put in place whole, or not at all.

    Opening tries the target at once, before any work. The text goes into a temporary file
    beside the file the target names (through any symbolic links), renamed onto it by
    :meth:`place`, so a reader never sees half a file and a run that fails (an error,
    Ctrl-C, SIGTERM, :class:`TooLarge`) leaves none and the old file as it was, its mode
    kept; a link stays a link. A target that is not a regular file (``/dev/null``, a pipe)
    is written through, never replaced. Text of more than ``limit`` bytes raises
    :class:`TooLarge` before the piece that passes it is written. An error of the file names
    the target, not the temporary file. As a context manager it places the file when the
    block ends without an error and discards it otherwise."""

    def __init__(self, path: str | os.PathLike[str], limit: int | None = None) -> None:
        self.target = Path(path)
        self.limit = limit
        self.size = 0
        self._tmp: str | None = None
        self._real = Path(os.path.realpath(self.target))
        with _naming(self.target):
            if self._real.exists() and not self._real.is_file():
                fd = os.open(self.target, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
            else:
                # A short name of its own: the target's name may be as long as names can be.
                fd, self._tmp = tempfile.mkstemp(dir=self._real.parent, prefix=".help-alliance-")
        try:
            self._file = os.fdopen(fd, "wb")
        except BaseException:
            self.discard()
            raise

    def write(self, text: str) -> None:
        data = text.encode("utf-8")
        self.size += len(data)
        if self.limit is not None and self.size > self.limit:
            raise TooLarge(self.target, self.limit)
        with _naming(self.target):
            self._file.write(data)

    def finish(self) -> None:
        """Flush and close: every error of writing shows here, before anything is placed."""
        with _naming(self.target):
            self._file.close()

    def place(self) -> None:
        """Rename the finished text onto the target (nothing to do for one written through)."""
        if self._tmp is None:
            return
        with _naming(self.target):
            if self._real.is_file():
                mode = os.stat(self._real).st_mode & 0o7777  # a private file stays private
            else:
                umask = os.umask(0)
                os.umask(umask)
                mode = 0o666 & ~umask  # as open() would have made it, not mkstemp's 0600
            os.chmod(self._tmp, mode)
            os.replace(self._tmp, self._real)
        self._tmp = None

    def discard(self) -> None:
        if hasattr(self, "_file"):
            with contextlib.suppress(OSError):  # the error that brought us here says more
                self._file.close()
        if self._tmp is not None:
            Path(self._tmp).unlink(missing_ok=True)
            self._tmp = None

    def __enter__(self) -> Output:
        return self

    def __exit__(self, kind: type[BaseException] | None, *_: object) -> None:
        try:
            if kind is None:
                self.finish()
                self.place()
        finally:
            self.discard()


def write_text(
    path: str | os.PathLike[str], text: str | Iterable[str], limit: int | None = None
) -> None:
    """Write ``text``, a string or its pieces as they are made, as :class:`Output` does. An
    error of making the pieces passes as it is, and leaves no file."""
    with Output(path, limit) as out:
        for piece in [text] if isinstance(text, str) else text:
            out.write(piece)


@contextmanager
def _naming(target: Path) -> Iterator[None]:
    """An error of the file as one of ``target``: the temporary file is not the user's."""
    try:
        yield
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(target)) from None
