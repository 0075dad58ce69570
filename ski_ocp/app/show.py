"""``ski-ocp show``: a problem with every default filled in, and what its sport derives from
it written out too (for a jumper: the links, the effective aerodynamic scales, the take-off a
preset stands for; see ``ski_ocp.jumper.show``)."""

from __future__ import annotations

import yaml

from ski_ocp.app.sports import resolve, sport_of


def resolved(problem) -> dict:
    """The problem with every default filled in and its sport's derived values written out."""
    data = problem.model_dump(mode="json")
    entry = sport_of(problem)
    if entry.resolved is not None:
        data = resolve(entry.resolved)(problem, data)
    return data


def resolved_yaml(problem) -> str:
    """The problem with every default filled in, as YAML."""
    return yaml.safe_dump(resolved(problem), sort_keys=False)
