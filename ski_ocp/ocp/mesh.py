"""Meshes (interval breakpoints as fractions of the final time) .

A mesh is the increasing sequence 0 = xi_0 < xi_1 < ... < xi_N = 1; interval k spans
[xi_k tf, xi_{k+1} tf], so one mesh serves a free final time. Refinement (``refine.py``) splits
intervals of a mesh and interpolates a solution onto the new one.
"""

from __future__ import annotations

import numpy as np

from ski_ocp.errors import InputError

__all__ = ["Mesh"]


class Mesh:
    def __init__(self, breakpoints):
        xi = np.asarray(breakpoints, dtype=float).ravel()
        if (xi.size < 2 or abs(xi[0]) > 1e-14 or abs(xi[-1] - 1.0) > 1e-14
                or np.any(np.diff(xi) <= 0)):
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
