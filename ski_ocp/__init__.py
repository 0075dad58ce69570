"""ski_ocp — trajectory optimisation for ski sports.

The four-link ski jumper of Hubbard, Hibbard, Yeadon & Komor (1989) and a three-body
skate-skier DAE, their environments (aerodynamics, hill, wind, snow), a direct-collocation
optimal-control engine on Ipopt (CasADi), and the ``ski-ocp`` command line. From Python:

    import ski_ocp
    result = ski_ocp.solve("hubbard1989-optimal", overrides={"takeoff.vy": -0.5})
    print(result.success, result.summary["distance_m"])
    result.save("my-run")
    again = ski_ocp.open_result("my-run")

The names below are loaded on first use (PEP 562): ``import ski_ocp`` itself loads neither
CasADi, numpy, pydantic nor matplotlib.

Layers (``docs/ARCHITECTURE.md``): ``ocp`` the engine, ``mechanics``, ``environment``,
``problems`` (the file format and the named problems), ``jumper`` and ``skier`` (one package
per sport), ``results`` (records and files), ``app`` (command line, sweeps, report, API).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ski_ocp.errors import InputError, SolverError
from ski_ocp.version import __version__

if TYPE_CHECKING:   # for editors and type checkers; at run time see __getattr__
    from ski_ocp.app.api import Problem, Result, load, open_result, solve
    from ski_ocp.app.api_sweep import sweep
    from ski_ocp.app.sweep.folder import SweepResult
    from ski_ocp.ocp.solution import Solution

# public name -> the module that defines it, imported on first use
_LAZY = {
    "load": "ski_ocp.app.api",
    "solve": "ski_ocp.app.api",
    "open_result": "ski_ocp.app.api",
    "Result": "ski_ocp.app.api",
    "Problem": "ski_ocp.app.api",
    "sweep": "ski_ocp.app.api_sweep",
    "SweepResult": "ski_ocp.app.sweep.folder",
    "Solution": "ski_ocp.ocp.solution",
}

__all__ = ["load", "solve", "open_result", "sweep", "Problem", "Result", "Solution",
           "SweepResult", "InputError", "SolverError", "__version__"]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ski_ocp' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
