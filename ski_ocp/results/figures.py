"""Figure helpers shared by the sports' plots: figures made without pyplot, so drawing never
changes the matplotlib backend of a program that imports ski_ocp.

Conventions every figure follows (see ``docs/FIGURES.md``): every axis names its quantity
and one unit; no offset tick labels (an axis reading "+1.286e2" turns noise into a trend);
a series whose range is below a tolerance is drawn flat and labelled "constant (±x)";
bounds an optimum can ride are dashed lines.
"""

from __future__ import annotations

import contextlib
import contextvars
from pathlib import Path

import numpy as np

from ski_ocp.results import FORMATS

__all__ = ["FORMATS", "subplots", "no_offsets", "figure_paths", "save_figure", "captured",
           "label_axes", "constant_band", "flat_if_constant", "bound_lines", "save_each"]

# while ``captured()`` is active in this context: the list that collects (name, figure) pairs
_CAPTURE: contextvars.ContextVar[list | None] = contextvars.ContextVar("figures", default=None)


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=None, **kwargs):
    """A new figure and its axes, like ``pyplot.subplots`` but owned by no global state."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def no_offsets(fig) -> None:
    """Turn off matplotlib's offset tick labels on every axis of ``fig`` (tick labels then
    show the values themselves, so a change of 3 µm on 18 mm cannot pass for a trend)."""
    from matplotlib.ticker import ScalarFormatter
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            fmt = axis.get_major_formatter()
            if isinstance(fmt, ScalarFormatter):
                fmt.set_useOffset(False)


def figure_paths(path, formats=None) -> list[Path]:
    """The files a figure is written to: ``path`` itself, or ``path`` with each suffix of
    ``formats`` (e.g. ``("png", "svg")``)."""
    path = Path(path)
    if not formats:
        return [path]
    return [path.with_suffix("." + f.lower().lstrip(".")) for f in formats]


def save_figure(fig, path, dpi: int = 110, formats=None, tight: bool = True,
                **savefig) -> list[Path]:
    """Lay out and write a figure; returns the paths written.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path-like
        File name; its suffix gives the format unless ``formats`` is given.
    dpi : int
        Resolution of raster formats [dots per inch].
    formats : sequence of str, optional
        Write one file per format (``"png"``, ``"svg"``, ``"pdf"``), ``path`` with each suffix.
    tight : bool
        Apply ``tight_layout`` first (off for figures with a colour bar spanning panels).
    """
    no_offsets(fig)
    if tight:
        fig.tight_layout()
    collected = _CAPTURE.get()
    if collected is not None:   # in memory (``captured``): nothing written
        collected.append((Path(path).stem, fig))
        return []
    paths = figure_paths(path, formats)
    for p in paths:
        fig.savefig(p, dpi=dpi, **savefig)
    return paths


@contextlib.contextmanager
def captured():
    """Collect the figures :func:`save_figure` is given in this context instead of writing
    them: ``with captured() as figures: ...`` leaves ``[(name, Figure), ...]`` in ``figures``
    (name: the file name without suffix). Context-local (``contextvars``), not pyplot state."""
    collected: list = []
    token = _CAPTURE.set(collected)
    try:
        yield collected
    finally:
        _CAPTURE.reset(token)


def label_axes(ax, xlabel, ylabel, title, **legend):
    """Labels, title, legend and a light grid: every panel of the project's figures."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(**legend)
    ax.grid(alpha=0.3)


def constant_band(values, tol: float):
    """Half the range of the finite ``values`` if that range is at most ``tol`` (the series is
    constant up to ``tol``), else None."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    spread = float(np.ptp(v))
    return 0.5 * spread if spread <= tol else None


def flat_if_constant(ax, values, *, rel_tol: float = 1e-3, abs_tol: float = 0.0,
                     unit: str = "", axis: str = "y") -> str:
    """Draw a series that is constant up to a tolerance on a flat axis.

    If the range of ``values`` is at most ``max(rel_tol * |mean|, abs_tol)``, the axis is
    centred on the mean with a margin of 5 % of it, so the points lie on a level line
    instead of filling the axis as a steep trend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    values : array_like
        The plotted series, in the axis' unit.
    rel_tol, abs_tol : float
        Tolerance relative to the mean's magnitude, and absolute [axis unit].
    unit : str
        Unit for the returned label.
    axis : {"y", "x"}

    Returns
    -------
    str
        ``"constant (±half-range unit)"`` when the axis was flattened, else ``""``.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return ""
    mean = float(np.mean(v))
    half = constant_band(v, max(rel_tol * abs(mean), abs_tol))
    if half is None:
        return ""
    pad = max(0.05 * abs(mean), 10 * half, abs_tol, 1e-12)
    (ax.set_ylim if axis == "y" else ax.set_xlim)(mean - pad, mean + pad)
    return f"constant (±{half:.2g}{(' ' + unit) if unit else ''})"


def bound_lines(ax, values, *, color="k", label=None, axis: str = "y", lw: float = 1.0):
    """Dashed lines at the bounds in ``values`` (None entries skipped); the first carries
    ``label``. Returns the lines drawn."""
    lines = []
    for v in values:
        if v is None or not np.isfinite(v):
            continue
        draw = ax.axhline if axis == "y" else ax.axvline
        lines.append(draw(v, color=color, ls="--", lw=lw,
                          label=label if not lines else None))
    return lines


# what a figure of bad data (a failed iterate full of NaN, a missing column) raises
DRAWING_ERRORS = (ValueError, ArithmeticError, RuntimeError, KeyError, TypeError, IndexError)


class FiguresSkipped(RuntimeError):
    """Some figures of a folder could not be drawn; the others were written (``paths``)."""

    def __init__(self, skipped: list[str], paths: list[Path]):
        super().__init__("skipped " + "; ".join(skipped))
        self.paths = paths


def save_each(figures, result_dir, formats=None) -> list[Path]:
    """Draw and write ``(file name, draw)`` pairs one by one: a figure that cannot be drawn is
    skipped and the others are still written; raises :class:`FiguresSkipped` at the end,
    naming the skipped ones. Returns the files written."""
    paths, skipped = [], []
    for name, draw in figures:
        try:
            fig = draw()
            if fig is not None:
                paths += save_figure(fig, Path(result_dir) / name, formats=formats)
        except DRAWING_ERRORS as exc:
            skipped.append(f"{name} ({type(exc).__name__}: {exc})".splitlines()[0])
    if skipped:
        raise FiguresSkipped(skipped, paths)
    return paths
