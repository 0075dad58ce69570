"""What a run produced, independent of how it is stored."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ski_ocp.results import store


@dataclass(eq=False)
class RunResult:
    """What a run produced, independent of how it is stored. Two results are equal only if
    they are the same object (their arrays are not compared)."""
    kind: str                      # 'jumper' or 'skier'
    task: str
    success: bool
    summary: dict                  # goes to solution.json (numbers, status, timings)
    columns: dict[str, np.ndarray]  # trajectory.csv, in order
    units: dict[str, str] = field(default_factory=dict)
    tables: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # extra CSVs
    solution: object = field(default=None, repr=False)  # the engine's Solution, if any

    def brief(self) -> dict:
        """The one JSON object ``--json`` prints."""
        keys = ("problem", "status", "success", "objective", "iterations", "solve_time_s",
                "distance_m", "flight_time_s", "max_constraint_drift", "final_speed_mps",
                "max_interval_defect", "touch_point", "parameters", "parameter_std_errors",
                "residual_rms_sigma", "wind_tangential_mean_mps",
                "hill_size_m", "fis_wind_compensation_m", "wind_measurements")
        out = {k: self.summary[k] for k in keys if k in self.summary}
        out["output"] = self.summary.get("output")
        return out

    def save(self, out) -> Path:
        """Write this result's folder (``solution.json``, ``trajectory.csv``, tables) atomically;
        a failed run goes to ``<out>.failed/``. Returns the folder written. Figures are drawn
        by the application layer (``ski_ocp.app.figures``), not here."""
        return store.save(self, out)
