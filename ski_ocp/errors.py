"""Exceptions with one-line messages that the CLI prints as they are, and the one reader of
user text files that turns every way a file can be unreadable into such a message."""

from __future__ import annotations

import os
import stat

# Problem files and data tables are small text; larger files are refused unread
MAX_FILE_BYTES = 1_000_000


class InputError(ValueError):
    """Bad input: a YAML/CSV file, a field or a CLI flag.

    ``str(err)`` is one line: ``FILE:LINE: FIELD: MESSAGE`` (parts omitted when unknown).
    """

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None,
                 line: int | None = None):
        self.message = message
        self.file = None if file is None else str(file)
        self.field = field
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = self.file + (f":{self.line}" if self.line else "") + ": "
        what = f"{self.field}: " if self.field else ""
        return (where + what + self.message).replace("\n", " ")


class SolverError(RuntimeError):
    """The NLP solver did not converge; carries the failed solution for reporting."""

    def __init__(self, message: str, solution=None):
        super().__init__(message)
        self.solution = solution


def read_text_file(path, what: str = "file", limit: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes; anything else (a folder, a
    FIFO, a device, a binary or oversized file) is an :class:`InputError` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    what : str
        What the file is, for the message ("problem file", "hill profile").
    limit : int
        Largest size accepted [bytes].
    """
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError("file not found", file=path) from None
    except OSError as err:
        raise InputError(f"cannot read {what}: {err.strerror}", file=path) from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise InputError(f"{what} is {kind}", file=path)
    if info.st_size > limit:
        raise InputError(f"{what} is larger than {limit // 1000} kB", file=path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as err:
        raise InputError(f"cannot read {what}: {err.strerror}", file=path) from None
    if len(raw) > limit:
        raise InputError(f"{what} is larger than {limit // 1000} kB", file=path)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{what} is not UTF-8 text (byte {err.start} is 0x{raw[err.start]:02x})",
                         file=path) from None
