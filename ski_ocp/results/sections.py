"""Markdown files made of named sections that different commands update independently.

A section is the text between ``<!-- bench:NAME -->`` and ``<!-- /bench:NAME -->`` (the prefix
``bench`` is a parameter). :func:`update_sections` replaces the named sections in place,
appends new ones at the end, and keeps every other byte of the file: ``ski-ocp bench`` rewrites
its own tables without dropping sections that other commands (a sweep benchmark, a solver
comparison) wrote into the same file. The format is described in docs/ARCHITECTURE.md.
"""

from __future__ import annotations

import re
from pathlib import Path

from ski_ocp.errors import InputError
from ski_ocp.results.tables import write_atomic


def _markers(prefix: str, name: str) -> tuple[str, str]:
    return f"<!-- {prefix}:{name} -->", f"<!-- /{prefix}:{name} -->"


def section_names(text: str, prefix: str = "bench") -> list[str]:
    """The names of the sections in ``text``, in order."""
    return re.findall(rf"<!-- {re.escape(prefix)}:([\w.-]+) -->", text)


def read_section(text: str, name: str, prefix: str = "bench") -> str | None:
    """The body of section ``name`` (without its markers), or None if absent."""
    start, end = _markers(prefix, name)
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        return None
    return text[i + len(start):j].strip("\n")


def replace_sections(text: str, sections: dict[str, str], prefix: str = "bench") -> str:
    """``text`` with each named section's body replaced (or appended at the end if absent)."""
    for name, body in sections.items():
        if not re.fullmatch(r"[\w.-]+", name):
            raise ValueError(f"bad section name {name!r}")
        start, end = _markers(prefix, name)
        block = f"{start}\n{body.strip(chr(10))}\n{end}"
        i, j = text.find(start), text.find(end)
        if i >= 0 and j > i:
            text = text[:i] + block + text[j + len(end):]
        else:
            text = text.rstrip("\n") + ("\n\n" if text.strip() else "") + block + "\n"
    return text


def update_sections(path, sections: dict[str, str], title: str, prefix: str = "bench") -> Path:
    """Replace ``sections`` in the Markdown file ``path`` (atomically); a new file starts with
    ``title``. A file written before sections existed (no markers at all) is started afresh
    from ``title``, since nothing in it can be told apart."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8") if path.exists() else ""
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", file=path) from None
    if not section_names(text, prefix):
        text = title.rstrip("\n") + "\n"
    write_atomic(path, replace_sections(text, sections, prefix))
    return path
