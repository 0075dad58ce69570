"""Exceptions with one-line messages that the CLI prints as they are."""

from __future__ import annotations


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
