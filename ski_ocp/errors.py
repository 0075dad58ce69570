"""Exceptions with one-line messages that the CLI prints as they are."""

from __future__ import annotations

import contextlib
import signal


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
