"""Reading saved result folders for a report's sections (``ski-ocp report``): the summary of
a folder (or of its ``.failed`` twin), numbers formatted as the report prints them, and the
figure block of a result (its animation and key figures embedded, the others linked). Used
by the sports' report sections and the app's report alike."""

from __future__ import annotations

from pathlib import Path

from ski_ocp.results.store import read_summary


def summary_of(results_dir: Path, name: str):
    """The ``solution.json`` of ``results_dir/name`` (or of ``name.failed``), or None."""
    p = results_dir / name / "solution.json"
    if p.exists():
        return read_summary(p)
    f = results_dir / (name + ".failed") / "solution.json"
    if f.exists():
        return read_summary(f)
    return None


def converged_summary(results_dir: Path, name: str) -> dict | None:
    """The ``solution.json`` of ``results_dir/name`` when its solver converged, else None
    (missing, or a result that did not succeed)."""
    p = Path(results_dir) / name / "solution.json"
    if not p.exists():
        return None
    data = read_summary(p)
    return data if data.get("success") else None


def formatted(v, spec=".2f", unit=""):
    """A number in the format ``spec`` followed by ``unit`` (no space); '—' for None."""
    return "—" if v is None else f"{format(v, spec)}{unit}"


def fmt(v, unit="", digits=2):
    """A number with ``digits`` decimals and its unit; '—' for None."""
    if v is None:
        return "—"
    if isinstance(v, (int, float)):
        return f"{v:.{digits}f}{(' ' + unit) if unit else ''}"
    return str(v)


def sci(v):
    """A number in scientific notation (one decimal); '—' for None."""
    return "—" if v is None else f"{v:.1e}"


def get(results_dir, name, *keys):
    """A value inside a result's summary by its keys, or None when absent."""
    s = summary_of(results_dir, name)
    for k in keys:
        if not isinstance(s, dict) or k not in s:
            return None
        s = s[k]
    return s


def figure_lines(results_dir: Path, name: str, key, animations=()) -> list[str]:
    """The key figures of a result embedded (after its animations ``animations``, those of
    the GIF files named there that the folder has), the others linked."""
    folder = results_dir / name
    pngs = sorted(p.name for p in folder.glob("*.png")) if folder.exists() else []
    if not pngs:
        return []
    out = [f"### {name}", ""]
    gifs = {p.name for p in folder.glob("*.gif")}
    out += [f"![{name}: animation ({gif})]({name}/{gif})" for gif in animations if gif in gifs]
    out += [f"![{name}: {png}]({name}/{png})" for png in key if png in pngs]
    rest = [png for png in pngs if png not in key]
    if rest:
        out.append("Also: " + ", ".join(f"[{png}]({name}/{png})" for png in rest))
    return out + [""]
