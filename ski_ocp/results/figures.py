"""Figure helpers shared by the sports' plots: figures made without pyplot, so drawing never
changes the matplotlib backend of a program that imports ski_ocp."""

from __future__ import annotations

from matplotlib.figure import Figure


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=None, **kwargs):
    """A new figure and its axes, like ``pyplot.subplots`` but owned by no global state."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save_figure(fig, path, dpi: int = 110):
    """Lay out and write a figure (format from the file's suffix: .png, .svg, .pdf)."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)


def label_axes(ax, xlabel, ylabel, title, **legend):
    """Labels, title, legend and a light grid: every panel of the project's figures."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(**legend)
    ax.grid(alpha=0.3)
