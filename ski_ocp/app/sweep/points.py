"""A sweep's point files: ``points/<key>.json`` (the record, written last: the mark of a finished
point) and ``points/<key>.csv`` (its trajectory), each written atomically."""

from __future__ import annotations

from pathlib import Path

from ski_ocp.errors import InputError
from ski_ocp.results.store import read_summary
from ski_ocp.results.tables import dumps, write_atomic


def points_dir(out) -> Path:
    return Path(out) / "points"


def read_point(out, key: str, expected_hash: str | None = None) -> dict | None:
    """The finished record of a point, or None if it is absent, unreadable, for another
    problem (hash) or missing its trajectory. Never a partial record: files are atomic."""
    d = points_dir(out)
    try:   # a FIFO, a binary or a 100000-deep file there is never read (nor waited on)
        rec = read_summary(d / f"{key}.json", "sweep point")
    except InputError:
        return None
    if not isinstance(rec, dict) or rec.get("key") != key:
        return None
    if expected_hash is not None and rec.get("problem_hash") != expected_hash:
        return None
    if rec.get("success") and not (d / f"{key}.csv").exists():
        return None
    return rec


def write_point(out, record: dict, csv: str | None):
    """Trajectory first, then the JSON that marks the point finished (both atomic)."""
    d = points_dir(out)
    if csv is not None:
        write_atomic(d / f"{record['key']}.csv", csv)
    write_atomic(d / f"{record['key']}.json", dumps(record) + "\n")
