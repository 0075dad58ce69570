"""Wind along the hill and the FIS wind compensation (see ``docs/WIND.md``).

A wind field is a list of stations ``(x_k, wx_k, wy_k)`` with x strictly increasing: the wind
is piecewise linear in x between stations and constant outside (``w_1`` before the first,
``w_K`` after the last). A constant wind is the field of one station. x is the horizontal
coordinate of the hill frame (origin at the take-off edge); the jumper's aerodynamics evaluate
the field at the x of its centre of mass. wx > 0 blows towards the landing (tailwind), wx < 0
against the flight (headwind); wy > 0 blows upwards.

The field is written as ``w(x) = w_1 + sum_k s_k (clip(x, x_k, x_k+1) - x_k)`` with the
segment slopes ``s_k``: one formula for numpy and for CasADi SX/MX, linear in the station
values, so that an optimal-control problem can take the values as NLP constants and re-solve
for other winds without being rebuilt. It has kinks at the stations (its x-derivative jumps),
which Ipopt tolerates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

#: FIS measuring positions along x [m] used when a problem lists none
DEFAULT_MEASURE_AT = (15.0, 30.0, 45.0, 60.0, 75.0)


def _is_symbolic(*args) -> bool:
    return any(isinstance(a, (ca.SX, ca.MX)) for a in args)


@dataclass(frozen=True)
class WindField:
    """Stations ``x`` [m] with wind components ``wx``, ``wy`` [m/s] (hill frame)."""

    x: tuple[float, ...]
    wx: tuple[float, ...]
    wy: tuple[float, ...]

    def __post_init__(self):
        x, wx, wy = (tuple(float(v) for v in a) for a in (self.x, self.wx, self.wy))
        if not x or len(wx) != len(x) or len(wy) != len(x):
            raise ValueError("a wind field needs at least one station and wx, wy for each")
        if not all(map(math.isfinite, x + wx + wy)):
            raise ValueError("wind stations must be finite")
        if any(b <= a for a, b in zip(x, x[1:])):
            raise ValueError("wind station x must increase strictly")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "wx", wx)
        object.__setattr__(self, "wy", wy)

    @classmethod
    def constant(cls, wx: float = 0.0, wy: float = 0.0) -> "WindField":
        """The same wind ``(wx, wy)`` [m/s] everywhere: one station (at x = 0)."""
        return cls((0.0,), (float(wx),), (float(wy),))

    @property
    def stations(self) -> int:
        return len(self.x)

    @property
    def is_calm(self) -> bool:
        return not any(self.wx) and not any(self.wy)

    @property
    def values(self) -> np.ndarray:
        """The station values as one vector ``[wx_1..wx_K, wy_1..wy_K]`` [m/s]."""
        return np.array(self.wx + self.wy, dtype=float)

    def with_values(self, values) -> "WindField":
        """The same stations with other values (``values`` as in :attr:`values`)."""
        v = np.ravel(np.asarray(values, dtype=float))
        k = self.stations
        return WindField(self.x, tuple(v[:k]), tuple(v[k:]))

    def at(self, x, values=None):
        """Wind ``(wx, wy)`` [m/s] at horizontal position(s) ``x`` [m].

        ``values`` (optional) replaces the station values, as in :attr:`values`; it may be
        symbolic (an NLP constant). Symbolic ``x`` or ``values`` give a 2x1 CasADi expression;
        numbers give a numpy array of shape ``(2,)`` for scalar x, ``(2, N)`` for N positions.
        """
        vals = self.values if values is None else values
        k = self.stations
        symbolic = _is_symbolic(x, vals)
        if symbolic:
            w = [vals[0], vals[k]]
            for j in range(k - 1):
                a, b = self.x[j], self.x[j + 1]
                s = ca.fmin(ca.fmax(x, a), b) - a
                w[0] = w[0] + (vals[j + 1] - vals[j]) / (b - a) * s
                w[1] = w[1] + (vals[k + j + 1] - vals[k + j]) / (b - a) * s
            return ca.vertcat(w[0], w[1])
        vals = np.ravel(np.asarray(vals, dtype=float))
        xa = np.asarray(x, dtype=float)
        w = [np.full(xa.shape, vals[0]), np.full(xa.shape, vals[k])]
        for j in range(k - 1):
            a, b = self.x[j], self.x[j + 1]
            s = np.clip(xa, a, b) - a
            w[0] = w[0] + (vals[j + 1] - vals[j]) / (b - a) * s
            w[1] = w[1] + (vals[k + j + 1] - vals[k + j]) / (b - a) * s
        return np.array(w)

    def describe(self) -> list[dict]:
        """The stations as ``[{x, wx, wy}]`` (for result files and figures)."""
        return [{"x": a, "wx": b, "wy": c} for a, b, c in zip(self.x, self.wx, self.wy)]


def tangential_wind(field: WindField, x_cm, vx_cm, vy_cm, t=None,
                    measure_at=DEFAULT_MEASURE_AT) -> list[dict]:
    """The wind's component along the flight path at each measuring position.

    The flight passes position ``x_m`` when its centre of mass does (the first crossing of
    ``x_cm`` through ``x_m``, linearly interpolated between samples); there the unit tangent is
    ``v_cm / |v_cm|`` and the tangential wind ``w(x_m) . t`` [m/s], positive for a tailwind.
    A position the flight never reaches is returned with ``passed: False`` and no value.

    Parameters
    ----------
    field : WindField
    x_cm, vx_cm, vy_cm : array
        Samples of the CM's x [m] and velocity [m/s] along the flight, in time order.
    t : array, optional
        Sample times [s], to report when each position was passed.
    measure_at : sequence of float
        Measuring positions along x [m].
    """
    x = np.asarray(x_cm, dtype=float)
    vx, vy = np.asarray(vx_cm, dtype=float), np.asarray(vy_cm, dtype=float)
    out = []
    for xm in measure_at:
        xm = float(xm)
        hit = np.flatnonzero((x[:-1] <= xm) & (x[1:] >= xm))
        if hit.size == 0:
            out.append({"x_m": xm, "passed": False, "t_s": None, "wind_x_mps": None,
                        "wind_y_mps": None, "tangential_mps": None})
            continue
        i = int(hit[0])
        f = 0.0 if x[i + 1] == x[i] else (xm - x[i]) / (x[i + 1] - x[i])
        v = np.array([vx[i] + f * (vx[i + 1] - vx[i]), vy[i] + f * (vy[i + 1] - vy[i])])
        tangent = v / np.linalg.norm(v)
        w = field.at(xm)
        out.append({"x_m": xm, "passed": True,
                    "t_s": None if t is None else float(t[i] + f * (t[i + 1] - t[i])),
                    "wind_x_mps": float(w[0]), "wind_y_mps": float(w[1]),
                    "tangential_mps": float(w @ tangent)})
    return out


def fis_wind_compensation(twg: float | None, hill_size: float | None) -> float | None:
    """FIS wind compensation ``TWG (HS - 36) / 20`` [m]: added to the distance (a tailwind,
    TWG > 0, adds metres; a headwind subtracts). None when either input is unknown."""
    if twg is None or hill_size is None:
        return None
    return float(twg) * (float(hill_size) - 36.0) / 20.0


def fis_numbers(field: WindField, hill_size: float | None, x_cm, vx_cm, vy_cm, t=None,
                measure_at=None) -> dict:
    """Tangential wind at the measuring positions, their mean TWG [m/s], the hill size HS [m]
    and the FIS compensation [m] of one flight, as the keys of a result's summary."""
    meas = tangential_wind(field, x_cm, vx_cm, vy_cm, t,
                           DEFAULT_MEASURE_AT if measure_at is None else measure_at)
    passed = [m["tangential_mps"] for m in meas if m["passed"]]
    twg = float(np.mean(passed)) if passed else None
    return {"wind_tangential_mean_mps": twg, "hill_size_m": hill_size,
            "fis_wind_compensation_m": fis_wind_compensation(twg, hill_size),
            "wind_measurements": meas, "wind_field": field.describe()}
