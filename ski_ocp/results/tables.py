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
from ski_ocp.results.phases import phase_labels, phase_records, span_phase

#: the one text column of a result's tables: a trajectory row's phase name
PHASE_COLUMN = "phase"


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


def csv_text(columns: dict[str, np.ndarray], phase=None) -> str:
    """CSV of number columns (10 significant digits); ``phase``, a name per row, is written as
    a last column ``phase`` (a trajectory's, ``results.phases``)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float).ravel() for n in names])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names + ([PHASE_COLUMN] if phase is not None else []))
    # a row at a time through one format string ('%.10g' writes what format(v, '.10g') does;
    # numbers need no CSV quoting): several times faster than a writer call per row
    fmt = ",".join(["%.10g"] * len(names))
    rows = [fmt % tuple(row) for row in data.tolist()]
    if phase is None:
        return buf.getvalue() + "".join(r + "\n" for r in rows)
    fields = {}
    for label in {str(x) for x in phase}:     # each distinct label quoted once, as csv does
        one = io.StringIO()
        csv.writer(one, lineterminator="").writerow([label])
        fields[label] = one.getvalue()
    return buf.getvalue() + "".join(f"{r},{fields[str(x)]}\n" for r, x in zip(rows, phase))


def trajectory_text(columns: dict[str, np.ndarray], phases) -> str:
    """``trajectory.csv`` of a result: its columns and the ``phase`` of every row, from the
    result's ``phases`` records (``results.phases.phase_labels``)."""
    return csv_text(columns, phase=phase_labels(phases, columns["t"]))


def with_phases(text: str, phases) -> tuple[str, list[dict]]:
    """A trajectory's CSV text (``csv_text``, with a ``t`` column) and a solution's ``phases``:
    the text with the ``phase`` column added as ``trajectory_text`` writes it, and the phase
    records on its clock (``results.phases.phase_records``) — a sweep point's files."""
    rows = list(csv.reader(io.StringIO(text, newline="")))
    if not rows or "t" not in rows[0] or len(rows) < 2:
        return text, []
    t = np.array([float(r[rows[0].index("t")]) for r in rows[1:]], dtype=float)
    records = phase_records(phases or [], t) or [span_phase("main", t)]
    if PHASE_COLUMN in rows[0]:
        return text, records
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(rows[0] + [PHASE_COLUMN])
    for r, label in zip(rows[1:], phase_labels(records, t)):
        w.writerow(r + [str(label)])
    return buf.getvalue(), records


def number_or_nan(value) -> float:
    """A table cell as a finite float, NaN where it is empty, text or not finite (a sweep's
    failed point), so that figures draw it as a gap."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return np.nan
    return value if np.isfinite(value) else np.nan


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


def read_csv(path, what: str = "table", with_phase: bool = False) -> dict[str, np.ndarray]:
    """A table a result folder holds: a header row of column names, then rows of numbers
    (``nan``/``inf`` as ski_ocp writes them). A trajectory's ``phase`` column (text) is left
    out, every column returned being numbers, unless ``with_phase`` (then an array of names).
    Anything else (a missing, empty, binary or special file, a ragged row, text where a number
    belongs) is an :class:`~ski_ocp.errors.InputError` naming the file and the line."""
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
    text_at = [i for i, n in enumerate(names) if n == PHASE_COLUMN]
    body = None
    if all(len(r) == len(names) for r in rows[1:]):
        keep = [i for i in range(len(names)) if i not in text_at]
        try:
            body = np.array([[r[i] for i in keep] for r in rows[1:]],
                            dtype=float).reshape(-1, len(keep))
        except ValueError:
            body = None
    if body is None:   # find the first bad row for the message
        lines = [i + 1 for i, ln in enumerate(text.splitlines()) if ln.strip()]
        for lineno, row in zip(lines[1:], rows[1:]):
            if len(row) != len(names):
                raise InputError(f"{len(row)} fields, expected {len(names)}", file=path,
                                 line=lineno)
            for name, cell in zip(names, row):
                if name == PHASE_COLUMN:
                    continue
                try:
                    float(cell)
                except ValueError:
                    raise InputError(f"not a number: {cell.strip()[:40]!r}", file=path,
                                     field=name, line=lineno) from None
        raise InputError("not a table of numbers", file=path)
    out, k = {}, 0
    for i, n in enumerate(names):
        if i in text_at:
            if with_phase:
                out[n] = np.array([r[i].strip() for r in rows[1:]], dtype=object)
        else:
            out[n] = body[:, k]
            k += 1
    return out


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
