"""The trajectory figure draws the wind: one arrow per station on the flight's range."""

from __future__ import annotations

import numpy as np
from matplotlib.text import Annotation

from ski_ocp.jumper.plots import wind_arrows
from ski_ocp.results.figures import subplots


def _arrows(summary):
    x = np.linspace(0.0, 90.0, 50)
    tr = {"x_cm": x, "y_cm": -0.5 * x}
    fig, ax = subplots()
    wind_arrows(ax, summary, tr)
    return [a for a in ax.texts if isinstance(a, Annotation)]


def test_an_arrow_at_each_station_along_the_flight_pointing_with_the_wind():
    field = [{"x": 10.0, "wx": 0.0, "wy": 0.0}, {"x": 40.0, "wx": -3.0, "wy": 1.0},
             {"x": 300.0, "wx": 1.0, "wy": 0.0}]           # the last one is beyond the flight
    arrows = _arrows({"wind_field": field})
    assert len(arrows) == 2
    tail, head = np.array(arrows[1].xyann), np.array(arrows[1].xy)
    d = head - tail
    assert d[0] < 0 < d[1] and abs(d[1] / d[0] + 1 / 3) < 1e-12   # along (-3, 1)


def test_a_constant_wind_is_drawn_at_the_measuring_positions_and_calm_not_at_all():
    meas = [{"x_m": x} for x in (15.0, 30.0, 45.0)]
    assert len(_arrows({"wind_field": [{"x": 0.0, "wx": 2.0, "wy": 0.0}],
                        "wind_measurements": meas})) == 3
    assert _arrows({"wind_field": [{"x": 0.0, "wx": 0.0, "wy": 0.0}],
                    "wind_measurements": meas}) == []
