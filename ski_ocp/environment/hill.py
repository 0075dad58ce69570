"""Landing hill profile ``y = h(x)`` and jump distance (docs/MODELLING.md).

Origin at the take-off edge T, x forward, y up. The profile is a C^2 cubic B-spline (CasADi
``interpolant(..., 'bspline')``) through sampled points, so a surveyed profile and the
generated FIS ICR-1992-style profile are handled alike, and ``height``, ``slope`` and
``arc_length`` are smooth functions an optimiser can differentiate (SX/MX or numpy in).

For ``x < 0`` (behind the edge) the profile is continued a few metres along its tangent at
``x = 0``: the ski tails are still behind the edge at take-off and an optimiser must see a
smooth function there. That continuation lies below the knoll base F, well under the take-off
table, so it never takes part in a real touchdown.

Jump distance is the arc length along the profile from F (x = 0) to the ankle's x.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError, finite_number, read_text_file

#: length of the tangent continuation behind the edge [m]
BACK_EXTENSION = 5.0


def _is_symbolic(x) -> bool:
    return isinstance(x, (ca.SX, ca.MX))


def _eval(fun: ca.Function, x):
    if _is_symbolic(x):
        return fun(x)
    arr = np.asarray(x, dtype=float)
    out = np.array(fun(arr.reshape(1, -1)).full()).reshape(arr.shape)
    return float(out) if out.shape == () else out


def piecewise(pieces, x, which: int) -> np.ndarray:
    """Evaluate ``[(name, x_start, x_end, height, slope)]`` pieces of an analytic profile at
    ``x``: their height (``which=3``) or slope (``which=4``); NaN outside every piece."""
    x = np.asarray(x, dtype=float)
    out = np.full(x.shape, np.nan)
    for piece in pieces:
        sel = (x >= piece[1]) & (x <= piece[2])
        out[sel] = piece[which](x[sel])
    return out


def knoll_cubic(s: float, tan_beta0: float, xP: float, u: float, v: float):
    """The FIS knoll from F = (0, -s) to P: ``y = -s - x tanβ0 - (3u - v)(x/xP)² +
    (2u - v)(x/xP)³`` with ``u = -yP - s - xP tanβ0``, ``v = xP (tanβP - tanβ0)`` (slope β0 at
    F, the point P reached with slope βP), as ``(height(x), slope(x))`` on numpy arrays; the
    one cubic of the ICR 1992 and ICR 2008 profiles."""
    def height(x):
        z = x / xP
        return -s - x * tan_beta0 - (3 * u - v) * z ** 2 + (2 * u - v) * z ** 3

    def slope(x):
        z = x / xP
        return -tan_beta0 - (2 * (3 * u - v) * z - 3 * (2 * u - v) * z ** 2) / xP

    return height, slope


@dataclass(frozen=True)
class ICR1992Profile:
    """Analytic FIS ICR-1992-style profile: cubic knoll F->P, straight P->K->L, circle, outrun.

    Key points (x, y): T take-off edge, F knoll base, P start of the straight landing slope,
    K critical (construction) point, L end of the landing area, U end of the circular transition.
    """

    w: float
    h_over_n: float
    s: float
    beta_p: float      # rad
    beta0: float       # rad
    l1: float
    l2: float
    r2: float
    x_end: float

    @property
    def n(self) -> float:
        return self.w / math.hypot(1.0, self.h_over_n)

    @property
    def h(self) -> float:
        return self.n * self.h_over_n

    @property
    def T(self):
        return (0.0, 0.0)

    @property
    def F(self):
        return (0.0, -self.s)

    @property
    def K(self):
        return (self.n, -self.h)

    @property
    def P(self):
        return (self.n - self.l1 * math.cos(self.beta_p), -self.h + self.l1 * math.sin(self.beta_p))

    @property
    def L(self):
        return (self.n + self.l2 * math.cos(self.beta_p), -self.h - self.l2 * math.sin(self.beta_p))

    @property
    def transition_centre(self):
        xL, yL = self.L
        # Normal to the slope direction (cos b, -sin b), rotated +90 deg: the centre lies above.
        return (xL + self.r2 * math.sin(self.beta_p), yL + self.r2 * math.cos(self.beta_p))

    @property
    def U(self):
        cx, cy = self.transition_centre
        return (cx, cy - self.r2)

    def _knoll_coefficients(self):
        xP, yP = self.P
        tb0, tbp = math.tan(self.beta0), math.tan(self.beta_p)
        u = -yP - self.s - xP * tb0
        v = xP * (tbp - tb0)
        return xP, tb0, u, v

    def pieces(self):
        """``[(name, x_start, x_end, height(x), slope(x))]`` of the analytic profile (numpy)."""
        xP, tb0, u, v = self._knoll_coefficients()
        xU = self.U[0]
        cx, cy = self.transition_centre
        tbp = math.tan(self.beta_p)
        _, yP = self.P

        knoll, knoll_slope = knoll_cubic(self.s, tb0, xP, u, v)

        def straight(x):
            return yP - (x - xP) * tbp

        def circle(x):
            return cy - np.sqrt(self.r2 ** 2 - (x - cx) ** 2)

        def circle_slope(x):
            return (x - cx) / np.sqrt(self.r2 ** 2 - (x - cx) ** 2)

        return [
            ("knoll", 0.0, xP, knoll, knoll_slope),
            ("landing slope", xP, self.L[0], straight, lambda x: -tbp + 0 * x),
            ("transition", self.L[0], xU, circle, circle_slope),
            ("outrun", xU, self.x_end, lambda x: self.U[1] + 0 * x, lambda x: 0 * x),
        ]

    def _piecewise(self, x, which: int):
        """Evaluate the analytic pieces' height (which=3) or slope (which=4); NaN outside."""
        return piecewise(self.pieces(), x, which)

    def height(self, x):
        return self._piecewise(x, 3)

    def slope(self, x):
        return self._piecewise(x, 4)


class Hill:
    """Hill profile as a C^2 cubic B-spline through points ``(x_k, y_k)``, ``x_0 = 0`` at F."""

    def __init__(self, x, y, name: str = "hill", *, profile: ICR1992Profile | None = None,
                 source: str | None = None):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        _check_points(x, y, source)
        self.name = name
        self.source = source
        self.profile = profile
        self.x_points = x
        self.y_points = y
        self.x_min = float(x[0])
        self.x_max = float(x[-1])
        # Tangent at the first point from the cubic through the first four samples: exact for
        # a cubic profile, so the continuation meets the spline without a kink.
        c = np.polyfit(x[:4] - x[0], y[:4], 3)
        slope0 = c[-2]
        # the median spacing of the first points (sorted by hand: np.median imports numpy.ma,
        # some 15 ms of every solve's start)
        gaps = np.sort(np.diff(x[: min(len(x), 20)]))
        mid = gaps.size // 2
        spacing = float(gaps[mid] if gaps.size % 2 else 0.5 * (gaps[mid - 1] + gaps[mid]))
        n_back = max(4, int(math.ceil(BACK_EXTENSION / spacing)))
        x_back = x[0] - spacing * np.arange(n_back, 0, -1)
        y_back = y[0] + slope0 * (x_back - x[0])
        xs = np.concatenate([x_back, x])
        ys = np.concatenate([y_back, y])
        self._h = ca.interpolant(f"{_ident(name)}_h", "bspline", [xs], ys)
        xsym = ca.SX.sym("x")
        h = self._h(xsym)
        dh = ca.jacobian(h, xsym)
        self._height = ca.Function("height", [xsym], [h])
        self._slope = ca.Function("slope", [xsym], [dh])
        # Arc length: 5-point Gauss-Legendre on every spline interval of sqrt(1 + h'^2), whose
        # integrand is smooth there (h' is a piecewise quadratic), then a cubic B-spline of the
        # cumulative length; exact for straight pieces.
        gx, gw = np.polynomial.legendre.leggauss(5)
        a, b = xs[:-1], xs[1:]
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        nodes = mid[:, None] + half[:, None] * gx[None, :]
        hp = np.array(self._slope.map(nodes.size)(nodes.reshape(1, -1)).full()).reshape(nodes.shape)
        seg = half * (np.sqrt(1.0 + hp ** 2) @ gw)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        s -= np.interp(0.0, xs, s)          # measured from F (x = 0)
        self._s = ca.interpolant(f"{_ident(name)}_s", "bspline", [xs], s)
        self._x_of_s = ca.interpolant(f"{_ident(name)}_x_of_s", "bspline", [s], xs)
        self._s_nodes = s
        self._x_nodes = xs

    # -- constructors -------------------------------------------------------------------------
    @classmethod
    def from_points(cls, x, y, name: str = "hill") -> "Hill":
        return cls(x, y, name)

    @classmethod
    def from_csv(cls, path, name: str | None = None) -> "Hill":
        """Surveyed profile: CSV with header ``x,y`` (metres, x increasing, x = 0 at the edge)."""
        path = Path(path)
        file = str(path)
        text = read_text_file(path, "hill profile", limit=50_000_000)
        lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
                 if ln.strip() and not ln.lstrip().startswith("#")]
        if not lines:
            raise InputError("empty hill profile", file=file)
        header = [h.strip() for h in next(csv.reader([lines[0][1]]))]
        if header != ["x", "y"]:
            raise InputError(f"header must be 'x,y', got {','.join(header)!r}", file=file,
                             line=lines[0][0])
        xs, ys = [], []
        for lineno, ln in lines[1:]:
            row = next(csv.reader([ln]))
            if len(row) != 2:
                raise InputError(f"{len(row)} fields, expected 2", file=file, line=lineno)
            vals = []
            for name_, cell in zip(("x", "y"), row):
                vals.append(finite_number(cell, file=file, field=name_, line=lineno))
            xs.append(vals[0])
            ys.append(vals[1])
        for k in range(1, len(xs)):
            if not xs[k] > xs[k - 1]:
                raise InputError(f"x must increase strictly ({xs[k]:g} after {xs[k - 1]:g})",
                                 file=file, field="x", line=lines[k + 1][0])
            if xs[k] - xs[k - 1] < MIN_SPACING:
                raise InputError(_spacing_message(xs[k - 1], xs[k]), file=file, field="x",
                                 line=lines[k + 1][0])
        return cls(xs, ys, name or path.stem, source=file)

    def to_csv(self, path) -> Path:
        path = Path(path)
        with path.open("w", newline="") as fh:
            out = csv.writer(fh)
            out.writerow(["x", "y"])
            for xv, yv in zip(self.x_points, self.y_points):
                out.writerow([f"{xv:.6f}", f"{yv:.6f}"])
        return path

    @classmethod
    def icr1992(cls, w: float, h_over_n: float, s: float, beta_p_deg: float,
                beta0_deg: float | None = None, l1: float = 12.0, l2: float = 15.0,
                r2: float = 95.0, x_end: float = 250.0, spacing: float = 0.25,
                name: str = "icr1992") -> "Hill":
        """FIS ICR-1992-style profile sampled every ``spacing`` metres (docs/MODELLING.md).

        ``w`` is the hill size measured along the chord from T to K, ``h_over_n`` its slope
        ratio, ``s`` the height of the edge above the knoll base F, ``beta_p_deg`` the landing
        slope angle at P and K, ``beta0_deg`` (default ``beta_p/6``) the knoll angle at F.
        """
        if beta0_deg is None:
            beta0_deg = beta_p_deg / 6.0
        prof = ICR1992Profile(w=w, h_over_n=h_over_n, s=s, beta_p=math.radians(beta_p_deg),
                              beta0=math.radians(beta0_deg), l1=l1, l2=l2, r2=r2, x_end=x_end)
        if not (0 < prof.P[0] < prof.K[0] < prof.L[0] < prof.U[0] < x_end):
            raise InputError("hill parameters give key points out of order (need "
                             "0 < xP < xK < xL < xU < x_end)", field="hill")
        n_pts = int(round(x_end / spacing))
        x = np.linspace(0.0, x_end, n_pts + 1)
        hill = cls(x, prof.height(x), name, profile=prof)
        for key in ("T", "F", "P", "K", "L", "U"):
            setattr(hill, key, getattr(prof, key))
        return hill

    @classmethod
    def k89(cls) -> "Hill":
        """Default hill: stand-in for the 1988 Calgary normal hill (K = 89 m). The same
        (read-only) instance is returned on every call: building it takes ~0.2 s."""
        return _k89(cls)

    @classmethod
    def _build_k89(cls) -> "Hill":
        return cls.icr1992(w=89.0, h_over_n=0.54, s=3.2, beta_p_deg=37.0, l1=12.0, l2=15.0,
                           r2=95.0, x_end=250.0, name="k89")

    # -- geometry -----------------------------------------------------------------------------
    def height(self, x):
        """Profile height ``h(x)`` [m]."""
        return _eval(self._height, x)

    def slope(self, x):
        """``dh/dx``."""
        return _eval(self._slope, x)

    def arc_length(self, x):
        """Arc length along the profile from F (x = 0) to ``x`` (negative behind the edge)."""
        return _eval(self._s, x)

    def jump_distance(self, x_ankle):
        """Jump distance (docs/MODELLING.md): arc length from F to the ankle's x at touchdown."""
        return self.arc_length(x_ankle)

    def x_at_distance(self, s):
        """Inverse of ``arc_length``: the x lying ``s`` metres of arc from F."""
        return _eval(self._x_of_s, s)

    def clearance(self, point):
        """Height of ``point = (x, y)`` above the profile, ``y - h(x)``."""
        if _is_symbolic(point):
            return point[1] - self._height(point[0])
        p = np.asarray(point, dtype=float)
        return p[1] - self.height(p[0])

    def normal_speed(self, x, v):
        """Speed into the slope at ``x`` of a velocity ``v = (vx, vy)`` (positive = towards
        the snow): the landing-hardness measure of docs/MODELLING.md. Symbolic or numeric."""
        s = self.slope(x)
        lib = ca if _is_symbolic(x) or _is_symbolic(v) else np
        return (s * v[0] - v[1]) / lib.sqrt(1.0 + s ** 2)

    @property
    def hill_size(self) -> float | None:
        """Hill size HS [m]: arc length along the profile from F to the end of the landing
        area L (k89: about 103.7 m); None for a profile without L (one read from CSV)."""
        L = getattr(self, "L", None)
        return None if L is None else float(self.arc_length(L[0]))

    def __repr__(self) -> str:
        return (f"Hill({self.name!r}, {len(self.x_points)} points, "
                f"x in [{self.x_min:g}, {self.x_max:g}])")


@lru_cache(maxsize=None)
def _k89(cls) -> Hill:
    return cls._build_k89()


def _ident(name: str) -> str:
    ident = "".join(ch if ch.isalnum() else "_" for ch in name)
    return ident if ident and ident[0].isalpha() else "hill_" + ident


MAX_COORDINATE = 2000.0    # m
#: closest two profile points may be [m]: a survey resolves centimetres; closer points are a
#: unit or typing slip, and would make the spline's tangent continuation behind the edge
#: (``BACK_EXTENSION`` / spacing points) and its arc-length table absurdly large
MIN_SPACING = 1e-3


def _check_points(x, y, source):
    if x.ndim != 1 or y.shape != x.shape:
        raise InputError("hill x and y must be 1-D arrays of equal length", file=source)
    if len(x) < 4:
        raise InputError(f"a hill profile needs at least 4 points, got {len(x)}", file=source)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("hill profile contains NaN or infinite values", file=source)
    # a hill is at most a few hundred metres long and high; beyond, a value is a typo
    far = np.nonzero((np.abs(x) > MAX_COORDINATE) | (np.abs(y) > MAX_COORDINATE))[0]
    if far.size:
        k = int(far[0])
        raise InputError(f"point {k}: ({x[k]:g}, {y[k]:g}) is more than {MAX_COORDINATE:g} m "
                         "from the take-off edge", file=source)
    bad = np.nonzero(np.diff(x) <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(f"x must increase strictly (point {k}: {x[k]:g} after {x[k - 1]:g})",
                         file=source, field="x")
    close = np.nonzero(np.diff(x) < MIN_SPACING)[0]
    if close.size:
        k = int(close[0]) + 1
        raise InputError(_spacing_message(x[k - 1], x[k]) + f" (points {k - 1} and {k})",
                         file=source, field="x")


def _spacing_message(x_before: float, x_after: float) -> str:
    return (f"points {x_after - x_before:.3g} m apart (x = {x_after:.12g} after "
            f"{x_before:.12g}): consecutive points must be at least {MIN_SPACING:g} m apart")
