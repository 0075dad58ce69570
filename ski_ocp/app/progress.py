"""Progress of long solves on stderr (rich), silent when not interactive."""

from __future__ import annotations

import sys
import time


class IterationDisplay:
    """Callable receiving Ipopt iterations: shows iteration, objective and infeasibilities."""

    def __init__(self, label: str = "Ipopt"):
        from rich.console import Console
        from rich.live import Live
        from rich.text import Text
        self._Text = Text
        self._console = Console(file=sys.stderr)
        self._live = Live(Text(f"{label}: building…"), console=self._console,
                          refresh_per_second=8, transient=True)
        self._live.start()
        self._label = label
        self._t0 = time.perf_counter()

    def status(self, text: str):
        self._live.update(self._Text(f"{self._label}: {text}"))

    def __call__(self, iteration: int, objective: float, inf_pr: float, inf_du: float):
        dt = time.perf_counter() - self._t0
        self._live.update(self._Text(
            f"{self._label}: iter {iteration:4d}  objective {objective: .6e}  "
            f"inf_pr {inf_pr:.1e}  inf_du {inf_du:.1e}  {dt:5.1f} s"))

    def close(self):
        self._live.stop()
