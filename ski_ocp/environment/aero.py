"""Aerodynamics of the ski jumper: the ``hubbard1989`` surrogate and tabulated data
(docs/MODELLING.md).

Both models answer the same question: given the angle of attack ``alpha`` (skis vs relative
wind) and the posture angles ``theta`` (ankle), ``sigma`` (hip), ``phi`` (shoulder) of Hubbard
et al. (1989), eq. 12, all in radians, return the lift area ``L/q`` [m^2], the drag area
``D/q`` [m^2] and the pitching-moment volume ``PM/q`` [m^3] (moment about the system CM,
counter-clockwise positive), where ``q = rho |u|^2 / 2`` is the dynamic pressure. Inputs may be
numbers, numpy arrays or CasADi SX/MX expressions (both models are smooth, so optimisers can
differentiate them).
"""

from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError, finite_number, read_text_file

_DEG = math.pi / 180.0


def _lib(*args):
    """casadi for symbolic arguments, numpy otherwise (keeps numeric evaluation vectorised)."""
    return ca if any(isinstance(a, (ca.SX, ca.MX, ca.DM)) for a in args) else np


def _softplus(z, lib):
    # log(1 + e^z) written so that it neither overflows for large z nor loses accuracy.
    return lib.fmax(z, 0) + lib.log1p(lib.exp(-lib.fabs(z))) if lib is ca else \
        np.logaddexp(0.0, z)


@dataclass(frozen=True)
class Hubbard1989Aero:
    """Smooth surrogate of the Tani & Iuchi (1971) wind-tunnel data used by Hubbard et al. 1989.

    Tani & Iuchi's tables are not public; this is the stand-in of docs/MODELLING.md. Angles inside
    the formulas are in degrees (``a = alpha`` in deg), as in the fit they come from:

    - lift plateau above ``plateau_deg``: ``a_s = a - w softplus((a - plateau_deg)/w)``, ``w =
      plateau_width_deg``;
    - base areas (Chikazumi's "form 1" fit): ``L0 = lift_c0 + lift_c1 a_s``,
      ``D0 = drag_c0 + drag_c1 a + drag_c2 a^2`` [m^2];
    - posture factors about the max-L/D posture of Table 3 (``dT = theta - theta_ref`` etc.):
      ``fL = 1 - lift_theta sin^2 dT - lift_sigma sin^2 dS``,
      ``fD = 1 + drag_theta sin^2 dT + drag_sigma sin^2 dS + drag_phi sin^2 dP``;
    - ``L/q = lift_scale L0 fL``, ``D/q = drag_scale D0 fD`` (the paper's 1.2 and 0.85
      corrections);
    - ``PM/q = pm_scale (pm_alpha sin(pm_alpha_trim - alpha) + pm_phi sin(pm_phi_trim - phi))``
      [m^3] (``pm_scale`` 1 by default).
    """

    rho: float = 1.1                 # kg/m^3, Calgary altitude
    lift_scale: float = 1.2
    drag_scale: float = 0.85
    lift_c0: float = 0.067           # m^2
    lift_c1: float = 0.0123          # m^2 / deg
    drag_c0: float = 0.133           # m^2
    drag_c1: float = 0.00357         # m^2 / deg
    drag_c2: float = 0.000175        # m^2 / deg^2
    plateau_deg: float = 45.0
    plateau_width_deg: float = 3.0
    theta_ref_deg: float = 20.0
    sigma_ref_deg: float = 20.0
    phi_ref_deg: float = 165.0
    lift_theta: float = 0.7
    lift_sigma: float = 0.3
    drag_theta: float = 2.0
    drag_sigma: float = 0.8
    drag_phi: float = 0.3
    pm_alpha: float = 0.15           # m^3
    pm_phi: float = 0.05             # m^3
    pm_alpha_trim_deg: float = 35.0
    pm_phi_trim_deg: float = 165.0
    pm_scale: float = 1.0            # multiplies PM/q (1: the surrogate as fitted)
    knee_lift: float = 0.3           # five-link jumper: fL - knee_lift sin^2 kappa
    knee_drag: float = 0.5           # five-link jumper: fD + knee_drag sin^2 kappa

    kind = "hubbard1989"

    def areas(self, alpha, theta, sigma, phi, kappa=None):
        """``(L/q [m^2], D/q [m^2], PM/q [m^3])`` for angles in radians, scales included.

        ``kappa`` (the five-link jumper's knee flexion, 0 = straight) adds the bent knee's
        loss of lift and extra drag to the posture factors: ``fL - knee_lift sin^2 kappa``,
        ``fD + knee_drag sin^2 kappa`` (a surrogate, docs/MODELLING.md)."""
        lib = _lib(alpha, theta, sigma, phi)
        a = alpha / _DEG
        w = self.plateau_width_deg
        a_s = a - w * _softplus((a - self.plateau_deg) / w, lib)
        L0 = self.lift_c0 + self.lift_c1 * a_s
        D0 = self.drag_c0 + self.drag_c1 * a + self.drag_c2 * a ** 2
        sT2 = lib.sin(theta - self.theta_ref_deg * _DEG) ** 2
        sS2 = lib.sin(sigma - self.sigma_ref_deg * _DEG) ** 2
        sP2 = lib.sin(phi - self.phi_ref_deg * _DEG) ** 2
        fL = 1 - self.lift_theta * sT2 - self.lift_sigma * sS2
        fD = 1 + self.drag_theta * sT2 + self.drag_sigma * sS2 + self.drag_phi * sP2
        if kappa is not None:
            sK2 = lib.sin(kappa) ** 2
            fL = fL - self.knee_lift * sK2
            fD = fD + self.knee_drag * sK2
        pm = (self.pm_alpha * lib.sin(self.pm_alpha_trim_deg * _DEG - alpha)
              + self.pm_phi * lib.sin(self.pm_phi_trim_deg * _DEG - phi))
        return self.lift_scale * L0 * fL, self.drag_scale * D0 * fD, self.pm_scale * pm

    def loads(self, alpha, theta, sigma, phi, dynamic_pressure, kappa=None):
        """``(L [N], D [N], PM [N m])`` at dynamic pressure ``q = rho |u|^2 / 2`` [Pa]."""
        return tuple(dynamic_pressure * c for c in self.areas(alpha, theta, sigma, phi, kappa))


# a fine 4-D grid is a few MB; far larger is not a table
DATA_FILE_BYTES = 50_000_000
GRID_COLUMNS = ("alpha_deg", "theta_deg", "sigma_deg", "phi_deg")
VALUE_COLUMNS = ("lift_area_m2", "drag_area_m2", "pitch_moment_m3")


class TableAero:
    """Aerodynamic areas tabulated on a full tensor grid, interpolated by a CasADi B-spline.

    This is what Hubbard et al. did with Tani & Iuchi's data (smooth in every angle, differentiable,
    callable with SX). Grid axes absent from the table do not affect the result. The B-spline
    interpolates the grid values exactly and extrapolates its end polynomials outside the grid.
    Axes with 2 or 3 values use linear or quadratic B-splines, 4 or more cubic ones.
    """

    kind = "table"

    def __init__(self, axes: dict, values: np.ndarray, *, lift_scale: float = 1.0,
                 drag_scale: float = 1.0, rho: float = 1.1, source: str | None = None):
        """``axes``: ordered ``{grid column: increasing degrees}``; ``values``: array of shape
        ``(3, n_axis1, n_axis2, ...)`` holding (L/q, D/q, PM/q) on the grid."""
        self.axes = {k: np.asarray(v, dtype=float) for k, v in axes.items()}
        self.values = np.asarray(values, dtype=float)
        self.lift_scale = float(lift_scale)
        self.drag_scale = float(drag_scale)
        self.rho = float(rho)
        self.source = source
        grid = [np.radians(v) for v in self.axes.values()]
        degree = [min(3, len(v) - 1) for v in grid]
        self.interpolant = ca.interpolant("aero_table", "bspline", grid,
                                          self.values.ravel(order="F"), {"degree": degree})

    @classmethod
    def from_csv(cls, path, lift_scale: float = 1.0, drag_scale: float = 1.0,
                 rho: float = 1.1) -> "TableAero":
        axes, values = _read_table(Path(path))
        return cls(axes, values, lift_scale=lift_scale, drag_scale=drag_scale, rho=rho,
                   source=str(path))

    def areas(self, alpha, theta, sigma, phi, kappa=None):
        """The grid's areas at the angles [rad]; a bent knee (``kappa``, five-link jumper; the
        grid is for straight knees) scales lift by ``1 - 0.3 sin^2 kappa`` and drag by
        ``1 + 0.5 sin^2 kappa`` (docs/MODELLING.md)."""
        L, D, PM = self._grid_areas(alpha, theta, sigma, phi)
        if kappa is None:
            return L, D, PM
        sK2 = _lib(kappa).sin(kappa) ** 2
        return L * (1 - 0.3 * sK2), D * (1 + 0.5 * sK2), PM

    def _grid_areas(self, alpha, theta, sigma, phi):
        angles = dict(zip(GRID_COLUMNS, (alpha, theta, sigma, phi)))
        args = [angles[name] for name in self.axes]
        lib = _lib(*args)
        if lib is ca:
            out = self.interpolant(ca.vertcat(*args))
            return self.lift_scale * out[0], self.drag_scale * out[1], out[2]
        shape = np.broadcast(*args).shape
        pts = np.vstack([np.broadcast_to(np.asarray(a, float), shape).ravel() for a in args])
        out = np.array(self.interpolant(pts).full()).reshape((3,) + shape)
        if shape == ():
            out = [float(v) for v in out]
        return self.lift_scale * out[0], self.drag_scale * out[1], out[2]

    def loads(self, alpha, theta, sigma, phi, dynamic_pressure, kappa=None):
        return tuple(dynamic_pressure * c for c in self.areas(alpha, theta, sigma, phi, kappa))


def _read_table(path: Path):
    """Parse and validate an aero table CSV; every defect is an InputError naming the place."""
    file = str(path)
    text = read_text_file(path, "aerodynamic table", limit=DATA_FILE_BYTES)
    rows = list(csv.reader(line for line in text.splitlines()
                           if line.strip() and not line.lstrip().startswith("#")))
    if not rows:
        raise InputError("empty aerodynamic table", file=file)
    header = [h.strip() for h in rows[0]]
    known = GRID_COLUMNS + VALUE_COLUMNS
    for name in header:
        if name not in known:
            raise InputError(f"unknown column {name!r}; grid columns are {', '.join(GRID_COLUMNS)}"
                             f", value columns {', '.join(VALUE_COLUMNS)}", file=file, field=name,
                             line=1)
    for name in set(header):
        if header.count(name) > 1:
            raise InputError("column appears twice", file=file, field=name, line=1)
    for name in VALUE_COLUMNS:
        if name not in header:
            raise InputError("missing value column", file=file, field=name, line=1)
    grid_cols = [c for c in GRID_COLUMNS if c in header]
    if not grid_cols:
        raise InputError("no grid column (need at least one of " + ", ".join(GRID_COLUMNS) + ")",
                         file=file, line=1)
    # Line numbers count the physical lines of the file, comments included.
    line_numbers = [i + 1 for i, line in enumerate(text.splitlines())
                    if line.strip() and not line.lstrip().startswith("#")]
    data = np.empty((len(rows) - 1, len(header)))
    for r, row in enumerate(rows[1:]):
        lineno = line_numbers[r + 1]
        if len(row) != len(header):
            raise InputError(f"{len(row)} fields, header has {len(header)}", file=file,
                             line=lineno)
        for c, cell in enumerate(row):
            value = finite_number(cell, file=file, field=header[c], line=lineno)
            # a drag area is never negative (lift and pitching moment change sign with the
            # angle of attack); a grid angle beyond a turn or an area beyond 100 m² is a typo
            if header[c] == "drag_area_m2" and value < 0:
                raise InputError(f"negative drag area {value:g} m²", file=file,
                                 field=header[c], line=lineno)
            if abs(value) > (360.0 if header[c] in GRID_COLUMNS else 100.0):
                raise InputError(f"implausible value {value:g}", file=file, field=header[c],
                                 line=lineno)
            data[r, c] = value
    col = {name: data[:, header.index(name)] for name in header}
    axes = {}
    for name in grid_cols:
        axis = np.unique(col[name])
        if len(axis) < 2:
            raise InputError(f"only {len(axis)} distinct value(s); a grid axis needs at least 2 "
                             "(drop the column if the table does not depend on this angle)",
                             file=file, field=name)
        axes[name] = axis
    shape = tuple(len(a) for a in axes.values())
    index = np.stack([np.searchsorted(axes[name], col[name]) for name in grid_cols], axis=1)
    seen = {}
    for r, idx in enumerate(map(tuple, index)):
        if idx in seen:
            raise InputError(f"duplicate grid point (same as line {line_numbers[seen[idx] + 1]})",
                             file=file, field=",".join(grid_cols), line=line_numbers[r + 1])
        seen[idx] = r
    expected = int(np.prod(shape))
    if len(seen) != expected:
        missing = next(p for p in itertools.product(*[range(n) for n in shape]) if p not in seen)
        where = ", ".join(f"{name}={axes[name][i]:g}" for name, i in zip(grid_cols, missing))
        raise InputError(f"ragged grid: {len(seen)} points, a full grid over the distinct values "
                         f"needs {expected}; missing e.g. {where}", file=file,
                         field=",".join(grid_cols))
    values = np.empty((3,) + shape)
    for k, name in enumerate(VALUE_COLUMNS):
        values[(k,) + tuple(index.T)] = col[name]
    return axes, values


def write_table(aero, path, grid: dict) -> Path:
    """Sample ``aero.areas`` on the tensor ``grid`` (``{grid column: degrees}``) into a CSV."""
    for name in grid:
        if name not in GRID_COLUMNS:
            raise InputError(f"unknown grid column {name!r}", field=name)
    names = [c for c in GRID_COLUMNS if c in grid]
    defaults = {"alpha_deg": 30.0, "theta_deg": 20.0, "sigma_deg": 20.0, "phi_deg": 165.0}
    path = Path(path)
    with path.open("w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(names + list(VALUE_COLUMNS))
        for point in itertools.product(*[grid[n] for n in names]):
            ang = dict(defaults, **dict(zip(names, point)))
            L, D, PM = aero.areas(*(math.radians(ang[c]) for c in GRID_COLUMNS))
            out.writerow([f"{v:g}" for v in point] + [f"{float(L):.10g}", f"{float(D):.10g}",
                                                       f"{float(PM):.10g}"])
    return path
