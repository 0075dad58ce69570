"""Figure helpers: near-constant series drawn flat, no offset tick labels, one file per
requested format, bounds as dashed lines."""

from __future__ import annotations

import numpy as np
import pytest

from ski_ocp.results.figures import bound_lines, flat_if_constant, save_figure, subplots


def test_series_varying_less_than_the_tolerance_is_drawn_on_a_flat_axis():
    fig, ax = subplots()
    y = 18.5539 - 0.00092 * np.arange(5)  # mm: a 3.7 µm variation on 18.55 mm
    ax.plot(np.arange(5), y)
    label = flat_if_constant(ax, y, rel_tol=1e-3, unit="mm")
    lo, hi = ax.get_ylim()
    assert label.startswith("constant (±") and label.endswith(" mm)")
    assert lo < y.min() and hi > y.max()
    assert np.ptp(y) / (hi - lo) < 0.01  # the variation fills under 1 % of the axis
    assert 0.5 * (lo + hi) == pytest.approx(np.mean(y))


def test_series_varying_more_than_the_tolerance_keeps_its_scaled_axis():
    fig, ax = subplots()
    y = np.linspace(2.8, 1.8, 5)
    ax.plot(np.arange(5), y)
    before = ax.get_ylim()
    assert flat_if_constant(ax, y, rel_tol=1e-3) == ""
    assert ax.get_ylim() == before


def test_saved_figures_carry_no_offset_tick_labels(tmp_path):
    fig, ax = subplots()
    ax.plot([0, 1, 2], [128.7226, 128.6727, 128.6226])
    save_figure(fig, tmp_path / "f.png")
    assert ax.yaxis.get_major_formatter().get_offset() == ""
    ticks = [float(t.get_text().replace("−", "-")) for t in ax.get_yticklabels()
             if t.get_text()]
    assert min(ticks) > 100  # the tick labels are the values, not offsets from 128


def test_save_figure_writes_one_file_per_requested_format(tmp_path):
    fig, ax = subplots()
    ax.plot([0, 1], [0, 1])
    paths = save_figure(fig, tmp_path / "f.png", formats=("png", "svg"))
    assert [p.name for p in paths] == ["f.png", "f.svg"]
    assert paths[0].read_bytes()[:4] == b"\x89PNG"
    assert "<svg" in paths[1].read_text()[:2000]


def test_svg_alone_writes_no_png(tmp_path):
    fig, ax = subplots()
    ax.plot([0, 1], [0, 1])
    save_figure(fig, tmp_path / "f.png", formats=("svg",))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.svg"]


def test_bound_lines_are_dashed_at_each_bound_and_skip_missing_ones():
    fig, ax = subplots()
    lines = bound_lines(ax, [-300.0, None, 300.0], label="bounds")
    assert len(lines) == 2
    assert {ln.get_linestyle() for ln in lines} == {"--"}
    assert sorted(float(ln.get_ydata()[0]) for ln in lines) == [-300.0, 300.0]
    assert [ln.get_label() for ln in lines][0] == "bounds"
