"""``ski-ocp show``: a problem with every default filled in, and for a jumper the links, the
effective aerodynamic scales and the take-off a preset stands for written out too."""

from __future__ import annotations

import numpy as np
import yaml

from ski_ocp.jumper import build
from ski_ocp.problems.schema import JumperProblem


def resolved(problem) -> dict:
    """The problem with every default filled in: for a jumper, the links, the effective lift
    and drag scales and the take-off a preset stands for are written out too."""
    data = problem.model_dump(mode="json")
    if isinstance(problem, JumperProblem):
        links = build.jumper_links(problem)
        data["jumper"]["links"] = {k: v for k, v in links.items() if k != "g"}
        if problem.aerodynamics.kind != "table":
            aero = build.aerodynamics(problem)
            data["aerodynamics"]["lift_scale"] = aero.lift_scale
            data["aerodynamics"]["drag_scale"] = aero.drag_scale
        else:
            data["aerodynamics"]["lift_scale"] = problem.aerodynamics.lift_scale or 1.0
            data["aerodynamics"]["drag_scale"] = problem.aerodynamics.drag_scale or 1.0
        data["wind"] = _wind_shown(problem, data["wind"])
        data["hill"]["hill_size"] = build.hill_size(problem)
        t = build.takeoff(problem)
        data["takeoff"].update(vx=t.vx, vy=t.vy, angles_deg=list(t.th_deg),
                               omega=t.omega if np.ndim(t.omega) == 0 else list(t.omega))
    return data


def resolved_yaml(problem) -> str:
    """The problem with every default filled in, as YAML."""
    return yaml.safe_dump(resolved(problem), sort_keys=False)


def _wind_shown(problem, wind: dict) -> dict:
    """The wind as it acts: a station field without the unused constant x, y; the FIS
    measuring positions written out."""
    if problem.wind.stations is not None:
        wind = {k: v for k, v in wind.items() if k not in ("x", "y")}
    wind["measure_at"] = list(build.measuring_positions(problem))
    return wind
