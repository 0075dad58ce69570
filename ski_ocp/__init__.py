"""ski_ocp — trajectory optimisation for ski sports.

The four-link ski jumper of Hubbard et al. (1989) and a three-body skate-skier DAE, their
environments (aerodynamics, hill, wind, snow), a direct-collocation optimal-control engine on
Ipopt (CasADi), and the ``ski-ocp`` command line. From Python:

    import ski_ocp
    result = ski_ocp.solve("hubbard1989-optimal", set={"takeoff.vy": -0.5})
    print(result.success, result.summary["distance_m"])
    result.save("my-run")

Layers (``docs/ARCHITECTURE.md``): ``ocp`` the engine, ``mechanics``, ``environment``,
``problems`` (the file format and the named problems), ``jumper`` and ``skier`` (one package
per sport), ``results`` (records and files), ``app`` (command line, sweeps, report, API).
"""

from ski_ocp.app.api import Result, load, solve, sweep
from ski_ocp.errors import InputError, SolverError
from ski_ocp.version import __version__

__all__ = ["load", "solve", "sweep", "Result", "InputError", "SolverError", "__version__"]
