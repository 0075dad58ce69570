"""Plain-text result files: JSON with non-finite numbers as null, CSV with a header row, and
atomic writes (temporary file + rename, never a half-written file)."""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ski_ocp.errors import InputError, read_text_file


def jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def dumps(obj) -> str:
    return json.dumps(jsonable(obj), indent=2)


def csv_text(columns: dict[str, np.ndarray]) -> str:
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float).ravel() for n in names])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in data:
        w.writerow([f"{v:.10g}" for v in row])
    return buf.getvalue()


def rows_text(rows: list[dict], columns: list[str]) -> str:
    """CSV of records (one dict a row) in the given columns: floats to 10 significant digits,
    missing values and non-finite floats empty, anything else as it is."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        vals = []
        for c in columns:
            v = r.get(c)
            if isinstance(v, float):
                v = f"{v:.10g}" if np.isfinite(v) else ""
            elif v is None:
                v = ""
            vals.append(v)
        w.writerow(vals)
    return buf.getvalue()


# the largest table a result folder holds (a trajectory of a fine mesh is a few MB)
MAX_TABLE_BYTES = 200_000_000


def read_csv(path, what: str = "table") -> dict[str, np.ndarray]:
    """A table a result folder holds: a header row of column names, then rows of numbers
    (``nan``/``inf`` as ski_ocp writes them). Anything else (a missing, empty, binary or
    special file, a ragged row, text where a number belongs) is an
    :class:`~ski_ocp.errors.InputError` naming the file and the line."""
    text = read_text_file(path, what, limit=MAX_TABLE_BYTES)
    try:
        rows = [r for r in csv.reader(io.StringIO(text, newline="")) if r]
    except csv.Error as err:
        raise InputError(f"not a CSV table: {err}", file=path) from None
    if not rows:
        raise InputError(f"{what} is empty", file=path)
    names = [n.strip() for n in rows[0]]
    if not all(names) or len(set(names)) != len(names):
        raise InputError("the header row must name every column once, got "
                         f"{','.join(names)[:60]!r}", file=path, line=1)
    try:
        body = np.array(rows[1:], dtype=float).reshape(-1, len(names))
    except ValueError:
        body = None
    if body is None:   # find the first bad row for the message
        lines = [i + 1 for i, ln in enumerate(text.splitlines()) if ln.strip()]
        for lineno, row in zip(lines[1:], rows[1:]):
            if len(row) != len(names):
                raise InputError(f"{len(row)} fields, expected {len(names)}", file=path,
                                 line=lineno)
            for name, cell in zip(names, row):
                try:
                    float(cell)
                except ValueError:
                    raise InputError(f"not a number: {cell.strip()[:40]!r}", file=path,
                                     field=name, line=lineno) from None
        raise InputError("not a table of numbers", file=path)
    return {n: body[:, i] for i, n in enumerate(names)}


def write_atomic(path: Path, text: str):
    """Write a file by temporary file + rename (never a half-written file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        mask = os.umask(0o022)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)   # mkstemp makes 0600; a result is the user's usual file
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
