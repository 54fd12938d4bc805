"""Bounded input: a file is opened, refused if it is larger than its reader reads, and every
failure is one line that names the file (README "Command line")."""

from __future__ import annotations

import os
import stat
from typing import BinaryIO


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
