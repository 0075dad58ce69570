"""Exceptions with one-line messages that the CLI prints as they are, and the one reader of
user text files that turns every way a file can be unreadable into such a message."""

from __future__ import annotations

import contextlib
import math
import os
import signal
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


class Interrupted(KeyboardInterrupt):
    """The command was stopped by SIGINT (Ctrl-C) or SIGTERM; its exit code is 128 + signal."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


_received: list[int] = []


def _on_signal(signum, frame):
    _received.append(signum)
    raise Interrupted(signum)


@contextlib.contextmanager
def interrupts_caught():
    """Within this block SIGINT and SIGTERM raise :class:`Interrupted` in the main thread and
    are remembered, so that an interrupt that a C library (Ipopt) swallowed is still seen by
    :func:`check_interrupt`; the previous handlers come back afterwards. Used by the command
    line; outside the main thread it changes nothing."""
    _received.clear()
    previous = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, _on_signal)
    except ValueError:  # not the main thread: signals are not ours to take
        pass
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _received.clear()


def check_interrupt() -> None:
    """Raise :class:`Interrupted` if a signal arrived inside :func:`interrupts_caught`.

    Ipopt stops with ``User_Requested_Stop`` (or CasADi raises a ``RuntimeError``) when Ctrl-C
    lands in the middle of a solve; the caller asks here before taking that as a failed solve.
    Signals are remembered only inside :func:`interrupts_caught`.
    """
    if _received:
        raise Interrupted(_received[-1])


def finite_number(cell: str, *, file=None, field: str | None = None,
                  line: int | None = None) -> float:
    """The number in one cell of a data file; text that is not a number, NaN or ±inf is an
    :class:`InputError` naming the file, the column (``field``) and the line."""
    text = str(cell).strip()
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"not a number: {text!r}", file=file, field=field, line=line) from None
    if not math.isfinite(value):
        raise InputError(f"non-finite value {text!r}: every value must be a finite number",
                         file=file, field=field, line=line)
    return value
