"""Meshes (interval breakpoints as fractions of the final time) and mesh refinement.

A mesh is the increasing sequence 0 = xi_0 < xi_1 < ... < xi_N = 1; interval k spans
[xi_k tf, xi_{k+1} tf], so one mesh serves a free final time. Refinement splits the intervals
whose re-integration defect (``solve.interval_defects``) exceeds a tolerance and re-solves,
warm-started from the previous solution interpolated onto the new mesh.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ski_ocp.errors import InputError

__all__ = ["Mesh", "refine", "RefinementResult"]


class Mesh:
    def __init__(self, breakpoints):
        xi = np.asarray(breakpoints, dtype=float).ravel()
        if xi.size < 2 or abs(xi[0]) > 1e-14 or abs(xi[-1] - 1.0) > 1e-14 or np.any(np.diff(xi) <= 0):
            raise InputError("a mesh is an increasing sequence of fractions from 0 to 1",
                             field="mesh")
        xi[0], xi[-1] = 0.0, 1.0
        self.breakpoints = xi

    @classmethod
    def uniform(cls, intervals: int) -> "Mesh":
        if int(intervals) != intervals or intervals < 1:
            raise InputError("the interval count must be a positive integer", field="intervals")
        return cls(np.linspace(0.0, 1.0, int(intervals) + 1))

    @classmethod
    def from_lengths(cls, lengths) -> "Mesh":
        """Mesh with interval lengths proportional to ``lengths`` (non-uniform meshes)."""
        lengths = np.asarray(lengths, dtype=float)
        if np.any(lengths <= 0):
            raise InputError("interval lengths must be positive", field="mesh")
        return cls(np.concatenate([[0.0], np.cumsum(lengths) / lengths.sum()]))

    @classmethod
    def coerce(cls, mesh) -> "Mesh":
        if isinstance(mesh, Mesh):
            return mesh
        if np.ndim(mesh) == 0:
            return cls.uniform(mesh)
        return cls(mesh)

    @property
    def intervals(self) -> int:
        return self.breakpoints.size - 1

    @property
    def starts(self) -> np.ndarray:
        return self.breakpoints[:-1]

    @property
    def lengths(self) -> np.ndarray:
        return np.diff(self.breakpoints)

    def split(self, which) -> "Mesh":
        """A new mesh with each interval in ``which`` (indices) cut in half."""
        which = sorted(set(int(k) for k in which))
        mids = [0.5 * (self.breakpoints[k] + self.breakpoints[k + 1]) for k in which]
        return Mesh(np.sort(np.concatenate([self.breakpoints, mids])))

    def interval_of(self, fraction) -> np.ndarray:
        """Index of the interval containing each fraction (the right end belongs to the last)."""
        k = np.searchsorted(self.breakpoints, np.asarray(fraction), side="right") - 1
        return np.clip(k, 0, self.intervals - 1)

    def same_as(self, other: "Mesh") -> bool:
        return (other.intervals == self.intervals
                and np.allclose(other.breakpoints, self.breakpoints, rtol=0, atol=1e-14))

    def to_list(self) -> list:
        return self.breakpoints.tolist()

    def __repr__(self):
        return f"Mesh(intervals={self.intervals})"


@dataclass
class RefinementResult:
    solution: object
    rounds: int
    history: list          # per round: intervals, max defect (scaled), success
    converged: bool


def _excess(defects, tol) -> np.ndarray:
    """Per interval, the largest defect divided by its tolerance (by state, kind or global)."""
    per = defects.per_interval          # (N, nx_scalar)
    if isinstance(tol, dict):
        limits = np.array([tol.get(name, tol.get(kind, tol.get("default", np.inf)))
                           for name, kind in zip(defects.component_names, defects.component_kinds)])
    else:
        limits = np.full(per.shape[1], float(tol))
    return np.max(per / limits[None, :], axis=1)


def refine(ocp, solution, tol, max_rounds: int = 5, max_split_fraction: float = 1.0,
           **solve_options) -> RefinementResult:
    """Split the intervals whose re-integration defect exceeds ``tol`` and re-solve.

    ``tol``: a number (same units as every state) or a dict keyed by state name or kind
    ('position': 1e-3, 'angle': 1e-3, 'default': ...). Each round splits every offending interval
    (at most ``max_split_fraction`` of the intervals, worst first) and warm-starts the new solve
    from the previous solution. Stops when all defects are within tolerance or after
    ``max_rounds`` re-solves.
    """
    from ski_ocp.ocp.solve import interval_defects, solve

    history = []
    current = solution
    for rounds in range(max_rounds + 1):
        defects = interval_defects(current)
        excess = _excess(defects, tol)
        history.append({"intervals": current.mesh.intervals, "max_defect": defects.max,
                        "worst_excess": float(excess.max()), "success": current.success})
        if np.all(excess <= 1.0):
            return RefinementResult(current, rounds, history, True)
        if rounds == max_rounds:
            break
        bad = np.flatnonzero(excess > 1.0)
        limit = max(1, int(max_split_fraction * current.mesh.intervals))
        bad = bad[np.argsort(-excess[bad])][:limit]
        mesh = current.mesh.split(bad)
        current = solve(ocp, current.transcription, intervals=mesh, guess=current,
                        **solve_options)
    return RefinementResult(current, max_rounds, history, False)
